//! The rate loop's phase margin against closed forms of the same sampled loop, and the gains
//! derived from it: a heavy-rotor vehicle's yaw loop keeps the stated margin, the reference
//! quad keeps its nominal gains.

mod common;
use common::*;
use nalgebra::Complex;
use rotorsim::controller::margin::{rate_loops, RateLoop, TARGET_PHASE_MARGIN_DEG};
use rotorsim::controller::CascadeGains;
use rotorsim::math::STANDARD_GRAVITY;
use rotorsim::model::{load_vehicle, ModelOverrides};

/// The same loop written out by partial fractions: the zero-order-hold transforms of
/// 1/s, 1/s² and 1/(τ s + 1), the PI, and the gyro as the exact rate (window 0) or the mean
/// over the last control period (window T).
fn analytic(l: &RateLoop, w: f64) -> Complex<f64> {
    let (t, tau, r) = (l.control_period_s, l.motor_time_constant_s, l.rotor_inertia_lead_s);
    let z = Complex::from_polar(1.0, w * t);
    let a = (-t / tau).exp();
    let one = Complex::new(1.0, 0.0);
    let y = if l.gyro_window_s == 0.0 {
        // ω/u = (1 + r s) / (s (τ s + 1)) = 1/s + (r − τ)/(τ s + 1)
        one * t / (z - 1.0) + one * ((r - tau) * (1.0 - a)) / (z - a)
    } else {
        assert_eq!(l.gyro_window_s, t);
        // θ/u = 1/s² + (r − τ)/s − τ (r − τ)/(τ s + 1); y_k = (θ_k − θ_{k−1}) / T
        let theta = (z + 1.0) * (t * t / 2.0) / ((z - 1.0) * (z - 1.0)) + one * ((r - tau) * t) / (z - 1.0)
            - one * (tau * (r - tau) * (1.0 - a)) / (z - a);
        theta * (one - one / z) / t
    };
    let wr = l.bandwidth_rad_s;
    (one * wr + one * (wr * wr / 4.0 * t) / (z - 1.0)) * y
}

/// Phase margin of `analytic` by a plain scan for the single crossover and bisection.
fn analytic_margin(l: &RateLoop) -> f64 {
    let nyquist = std::f64::consts::PI / l.control_period_s;
    let (mut lo, mut hi) = (1e-2, 0.999 * nyquist);
    assert!(analytic(l, lo).norm() > 1.0 && analytic(l, hi).norm() < 1.0);
    for _ in 0..200 {
        let m = 0.5 * (lo + hi);
        if analytic(l, m).norm() > 1.0 {
            lo = m;
        } else {
            hi = m;
        }
    }
    // The phase is between −270° and −90° at a crossover of this loop.
    let mut p = analytic(l, lo).arg().to_degrees();
    if p > 0.0 {
        p -= 360.0;
    }
    180.0 + p
}

fn loop_with(tau: f64, r: f64, window: f64) -> RateLoop {
    RateLoop {
        bandwidth_rad_s: 20.0,
        control_period_s: 0.004,
        motor_time_constant_s: tau,
        rotor_inertia_lead_s: r,
        gyro_window_s: window,
        gyro_hold_s: 0.0,
    }
}

#[test]
fn the_margin_matches_the_closed_form_of_the_sampled_loop() {
    for (tau, r, window) in [
        (0.02, 0.0, 0.0),
        (0.02, 0.0, 0.004),
        (0.0125, 0.03, 0.0),
        (0.025, 0.01, 0.004),
    ] {
        let l = loop_with(tau, r, window);
        for w in [0.5, 5.0, 20.0, 200.0, 700.0] {
            let (a, b) = (l.response(w), analytic(&l, w));
            assert!(
                (a - b).norm() < 1e-9 * b.norm().max(1.0),
                "τ {tau} r {r} window {window} at {w} rad/s: {a} vs {b}"
            );
        }
        let pm = l.phase_margin_deg().expect("stable");
        let expected = analytic_margin(&l);
        assert!(
            (pm - expected).abs() < 1e-6,
            "τ {tau} r {r} window {window}: {pm} vs {expected}"
        );
    }
}

#[test]
fn a_continuous_pi_on_an_integrator_has_its_textbook_margin() {
    // No lag, a fast sampler: L = w_r (1 + w_r / (4 s)) / s crosses at ω_c with
    // ω_c² = w_r² (1 + √(5/4)) / 2 and keeps 90° − atan(w_r / (4 ω_c)) = 76.35°.
    let l = RateLoop {
        control_period_s: 1e-5,
        motor_time_constant_s: 0.0,
        ..loop_with(0.0, 0.0, 0.0)
    };
    let wc = 20.0 * ((1.0 + 1.25f64.sqrt()) / 2.0).sqrt();
    let expected = 90.0 - (20.0 / (4.0 * wc)).atan().to_degrees();
    let pm = l.phase_margin_deg().expect("stable");
    assert!((pm - expected).abs() < 0.05, "{pm} vs {expected}");
}

#[test]
fn a_lead_far_above_the_motor_lag_leaves_no_margin_at_the_nominal_gain() {
    // The mis-read RotorS pelican: J_r ten times too large gives r ≈ 0.86 s against τ = 0.025 s.
    let l = loop_with(0.025, 0.86, 0.004);
    assert!(l.phase_margin_deg().is_none_or(|pm| pm < 0.0));
}

fn heavy_pelican() -> rotorsim::model::VehicleModel {
    let m = load_vehicle(&repo_path("tests/data/compat/rotors_pelican_like.urdf")).expect("loads");
    // As heavy as the rotor link read without the slowdown, and beyond.
    let heavy = ModelOverrides {
        rotor_inertia: Some(1.5e-4),
        ..Default::default()
    };
    heavy.apply(&m).expect("valid")
}

#[test]
fn gains_keep_the_target_margin_on_every_axis_of_a_heavy_rotor_vehicle() {
    for m in [heavy_pelican(), x_quad(), x500()] {
        let g = CascadeGains::from_model(&m, STANDARD_GRAVITY, 0.004);
        let loops = rate_loops(&m, STANDARD_GRAVITY, g.rate_bandwidth_axes, 0.004, 0.004, 0.0);
        for (k, pm) in loops.phase_margins_deg().iter().enumerate() {
            let pm = pm.expect("stable");
            assert!(pm >= TARGET_PHASE_MARGIN_DEG - 1e-6, "{} axis {k}: {pm:.2} deg", m.name);
        }
    }
    // The heavy rotors cost yaw bandwidth only.
    let g = CascadeGains::from_model(&heavy_pelican(), STANDARD_GRAVITY, 0.004);
    assert_eq!(g.rate_bandwidth_axes[0], g.rate_bandwidth);
    assert_eq!(g.rate_bandwidth_axes[1], g.rate_bandwidth);
    assert!(
        g.rate_bandwidth_axes[2] < 0.5 * g.rate_bandwidth,
        "{:?}",
        g.rate_bandwidth_axes
    );
}

#[test]
fn the_reference_quads_keep_their_nominal_gains() {
    for m in [x_quad(), x500()] {
        let g = CascadeGains::from_model(&m, STANDARD_GRAVITY, 0.004);
        assert_eq!(g.rate_bandwidth_axes, [g.rate_bandwidth; 3], "{}", m.name);
    }
}
