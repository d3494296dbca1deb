//! Motor step response and free fall against their closed forms.
//!
//! - First-order lag: ω(t) = ω_c + (ω₀ − ω_c) e^(−t/τ), so 63.2 % of a step is reached at
//!   t = τ_up going up and τ_down going down.
//! - Free fall without drag: z(t) = z₀ − ½ g t² (the kick-drift-kick step is exact for constant
//!   acceleration, so only rounding remains).
//! - Free fall with linear drag c: v(t) = −(m g / c)(1 − e^(−c t / m)),
//!   z(t) = z₀ − (m g / c)(t − (m / c)(1 − e^(−c t / m))).

mod common;
use common::*;
use rotorsim::math::{Vec3, STANDARD_GRAVITY};
use rotorsim::model::{EffectOverrides, ModelOverrides};

const FREE_FALL_REL_TOL: f64 = 1e-6;

#[test]
fn motor_step_response_reaches_63_percent_at_tau_up_and_tau_down() {
    // x500: τ_up = 0.0125 s, τ_down = 0.025 s (different on purpose).
    let model = x500();
    let (tau_up, tau_down) = (model.rotors[0].time_constant_up_s, model.rotors[0].time_constant_down_s);
    assert_eq!((tau_up, tau_down), (0.0125, 0.025));
    let mut sim = sim_with(model, Vec3::new(0.0, 0.0, 50.0), false, false);
    let target = 800.0;
    sim.set_motor_commands(0, &[target; 4]).unwrap();
    let mut crossing_up = None;
    for k in 1..=200 {
        sim.step();
        if crossing_up.is_none() && sim.vehicle(0).unwrap().rotor_speeds()[0] >= 0.632 * target {
            crossing_up = Some(k as f64 * DT);
        }
        // The exact discretisation matches the closed form at every step.
        let expected = target * (1.0 - (-(k as f64) * DT / tau_up).exp());
        assert!(
            (sim.vehicle(0).unwrap().rotor_speeds()[0] - expected).abs() < 1e-9 * target,
            "step {k}"
        );
    }
    let t_up = crossing_up.expect("reached 63.2 %");
    assert!(
        (t_up - tau_up).abs() <= DT,
        "63.2 % going up at {t_up} s, τ_up = {tau_up} s"
    );

    let start = sim.vehicle(0).unwrap().rotor_speeds()[0];
    sim.set_motor_commands(0, &[0.0; 4]).unwrap();
    let mut crossing_down = None;
    for k in 1..=200 {
        sim.step();
        if crossing_down.is_none() && sim.vehicle(0).unwrap().rotor_speeds()[0] <= (1.0 - 0.632) * start {
            crossing_down = Some(k as f64 * DT);
        }
    }
    let t_down = crossing_down.expect("fell by 63.2 %");
    assert!(
        (t_down - tau_down).abs() <= DT,
        "63.2 % going down at {t_down} s, τ_down = {tau_down} s"
    );
}

#[test]
fn commands_are_clamped_to_the_rotor_speed_range() {
    let mut sim = sim_with(x_quad(), Vec3::new(0.0, 0.0, 50.0), false, false);
    sim.set_motor_commands(0, &[5000.0, -10.0, 1000.0, 2100.0]).unwrap();
    assert_eq!(sim.vehicle(0).unwrap().motor_commands(), &[2100.0, 0.0, 1000.0, 2100.0]);
    assert!(sim.set_motor_commands(0, &[f64::NAN, 0.0, 0.0, 0.0]).is_err());
    assert!(sim.set_motor_commands(0, &[1.0, 2.0]).is_err());
    assert_eq!(
        sim.vehicle(0).unwrap().motor_commands(),
        &[2100.0, 0.0, 1000.0, 2100.0],
        "a refused command changes nothing"
    );
}

#[test]
fn free_fall_without_drag_matches_half_g_t_squared() {
    let z0 = 100.0;
    let mut sim = sim_with(without_aero(&x_quad()), Vec3::new(0.0, 0.0, z0), false, false);
    for k in 1..=3000u64 {
        sim.step();
        let t = k as f64 * DT;
        let fall = z0 - sim.vehicle(0).unwrap().state().position_w.z;
        let expected = 0.5 * STANDARD_GRAVITY * t * t;
        assert!(
            (fall - expected).abs() <= FREE_FALL_REL_TOL * expected,
            "t = {t}: fell {fall} m, expected {expected} m"
        );
        let v = sim.vehicle(0).unwrap().state().velocity_w.z;
        assert!(
            (v + STANDARD_GRAVITY * t).abs() <= FREE_FALL_REL_TOL * STANDARD_GRAVITY * t,
            "t = {t}: v = {v}"
        );
    }
}

#[test]
fn free_fall_with_linear_drag_matches_the_analytic_solution() {
    let c = 0.1;
    let m = x_quad().mass_kg;
    let model = ModelOverrides {
        linear_drag: Some([c; 3]),
        effects: Some(EffectOverrides {
            body_drag: Some(true),
            ..Default::default()
        }),
        ..Default::default()
    }
    .apply(&without_aero(&x_quad()))
    .unwrap();
    let z0 = 1000.0;
    let mut sim = sim_with(model, Vec3::new(0.0, 0.0, z0), false, false);
    let g = STANDARD_GRAVITY;
    let v_term = m * g / c;
    for k in 1..=10_000u64 {
        sim.step();
        let t = k as f64 * DT;
        let decay = 1.0 - (-c * t / m).exp();
        let fall = v_term * (t - (m / c) * decay);
        let v = -v_term * decay;
        let s = sim.vehicle(0).unwrap().state();
        // Relative to the distance fallen, plus 10 nm: the scheme's O(dt³) local error
        // (dt³ c g / 6m ≈ 2e-10 m per step) accumulates linearly and dominates only while the
        // fall itself is tiny (t < 0.1 s).
        let tol = FREE_FALL_REL_TOL * fall + 1e-8;
        assert!(
            ((z0 - s.position_w.z) - fall).abs() <= tol,
            "t = {t}: fell {} m, expected {fall} m",
            z0 - s.position_w.z
        );
        assert!(
            (s.velocity_w.z - v).abs() <= FREE_FALL_REL_TOL * v.abs(),
            "t = {t}: v = {} expected {v}",
            s.velocity_w.z
        );
    }
}
