//! Phase margin of the cascade's body-rate loop, one axis at a time, linearised at hover: the
//! PI of [`super::cascade::Cascade::rates`] sampled at the control period, the rotors' torque
//! through the first-order motor lag held constant between ticks (zero-order hold), the
//! reaction to rotor acceleration (J_r: a zero that lifts the high-frequency gain of the yaw
//! channel), the body's inertia, and the gyro as the controller sees it (the rate averaged
//! over a window ending at the tick, held when the IMU is slower than the control loop).
//!
//! Loop broken at the torque command, in angular-acceleration units (the controller scales by
//! the same inertia the body has, so it cancels):
//!
//! ```text
//! C(z) = w_r + (w_r² / 4) · T / (z − 1)             (PI, integral updated after use)
//! ẋ_m = (u − x_m) / τ,   ω̇ = x_m + r ẋ_m,   θ̇ = ω    (motor lag, J_r lead, body)
//! y_k = (θ(t_k) − θ(t_k − T_g)) / T_g                (gyro averaged over T_g; T_g = 0: ω(t_k))
//! ```
//!
//! The plant is discretised exactly (matrix exponential); L = C · Y is evaluated on the unit
//! circle up to the Nyquist frequency. Cross-axis couplings (gyroscopic torque of an unbalanced
//! rotor momentum, products of inertia) are left out: at hover the rotors' momenta cancel.

use nalgebra::{Complex, Matrix3, Matrix4, Vector3};

use super::mixer::Mixer;
use crate::model::VehicleModel;

/// The phase margin the cascade's gains keep on every axis, degrees.
pub const TARGET_PHASE_MARGIN_DEG: f64 = 45.0;

/// One axis of the body-rate loop (see the module documentation for the model).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RateLoop {
    /// PI bandwidth w_r, rad/s (proportional gain w_r, integral gain w_r²/4).
    pub bandwidth_rad_s: f64,
    /// Control period T, s.
    pub control_period_s: f64,
    /// Motor lag time constant τ, s (0: none).
    pub motor_time_constant_s: f64,
    /// r, s: the torque the rotor acceleration adds per unit of commanded torque rate
    /// (Σ d J_r a δω̇ over the commanded torque); 0 for roll and pitch of a flat vehicle.
    pub rotor_inertia_lead_s: f64,
    /// Window the measured rate is averaged over, ending at the tick, s (0: the exact rate).
    pub gyro_window_s: f64,
    /// Extra age of the measurement, s: half the IMU period beyond the control period when
    /// the IMU is slower (its sample is reused), approximated as a pure delay.
    pub gyro_hold_s: f64,
}

/// The plant matrices over a time step h: x(t+h) = Φ x(t) + Γ u (u held).
fn discretise(a: &Matrix3<f64>, b: &Vector3<f64>, h: f64) -> (Matrix3<f64>, Vector3<f64>) {
    let mut m = Matrix4::zeros();
    m.fixed_view_mut::<3, 3>(0, 0).copy_from(&(a * h));
    m.fixed_view_mut::<3, 1>(0, 3).copy_from(&(b * h));
    let e = m.exp();
    (
        e.fixed_view::<3, 3>(0, 0).into_owned(),
        e.fixed_view::<3, 1>(0, 3).into_owned(),
    )
}

fn to_complex3(m: &Matrix3<f64>) -> Matrix3<Complex<f64>> {
    m.map(|v| Complex::new(v, 0.0))
}

impl RateLoop {
    fn plant(&self) -> (Matrix3<f64>, Vector3<f64>) {
        // A tiny lag stands in for none (the rotor speed then follows the command within a
        // step), so the J_r lead stays finite.
        let tau = self.motor_time_constant_s.max(1e-6);
        let r = self.rotor_inertia_lead_s;
        let a = Matrix3::new(-1.0 / tau, 0.0, 0.0, 1.0 - r / tau, 0.0, 0.0, 0.0, 1.0, 0.0);
        (a, Vector3::new(1.0 / tau, r / tau, 0.0))
    }

    /// Open-loop response L(e^{jωT}) at angular frequency `w_rad_s` (below π/T).
    pub fn response(&self, w_rad_s: f64) -> Complex<f64> {
        let t = self.control_period_s;
        let z = Complex::from_polar(1.0, w_rad_s * t);
        let (a, b) = self.plant();
        let (phi, gamma) = discretise(&a, &b, t);
        // x_k per u_k: (zI − Φ)^{-1} Γ.
        let zi_phi = Matrix3::from_diagonal_element(z) - to_complex3(&phi);
        let x = zi_phi
            .lu()
            .solve(&gamma.map(|v| Complex::new(v, 0.0)))
            .unwrap_or_else(|| Vector3::repeat(Complex::new(f64::INFINITY, 0.0)));
        let tg = self.gyro_window_s;
        let y = if tg <= 0.0 {
            x[1]
        } else {
            // θ(t_k − T_g) from x_{k−n} propagated by n T − T_g under u_{k−n}.
            let n = (tg / t).ceil().max(1.0);
            let (phi_p, gamma_p) = discretise(&a, &b, n * t - tg);
            let back = z.powf(-n);
            let theta_now = x[2];
            let earlier = (to_complex3(&phi_p) * x)[2] + Complex::new(gamma_p[2], 0.0);
            (theta_now - earlier * back) / tg
        };
        let y = y * Complex::from_polar(1.0, -w_rad_s * self.gyro_hold_s);
        let wr = self.bandwidth_rad_s;
        let c = Complex::new(wr, 0.0) + Complex::new(wr * wr / 4.0 * t, 0.0) / (z - 1.0);
        c * y
    }

    /// The smallest phase margin over the gain crossovers below the Nyquist frequency,
    /// degrees; `None` when the loop gain stays above 1 up to Nyquist (the loop is unstable
    /// there).
    pub fn phase_margin_deg(&self) -> Option<f64> {
        let nyquist = std::f64::consts::PI / self.control_period_s;
        let lo = 1e-3 * self.bandwidth_rad_s.min(nyquist);
        let n = 2000;
        let freq = |i: usize| lo * (0.9999 * nyquist / lo).powf(i as f64 / n as f64);
        let mut margin: Option<f64> = None;
        let mut prev_w = freq(0);
        let mut prev = self.response(prev_w);
        // Unwrapped phase, starting near −180° (two integrators at low frequency).
        let mut phase = {
            let p = prev.arg().to_degrees();
            if p > 0.0 {
                p - 360.0
            } else {
                p
            }
        };
        for i in 1..=n {
            let w = freq(i);
            let l = self.response(w);
            let mut step = (l.arg() - prev.arg()).to_degrees();
            step -= 360.0 * (step / 360.0).round();
            let next_phase = phase + step;
            if (prev.norm() - 1.0) * (l.norm() - 1.0) <= 0.0 && prev.norm() != l.norm() {
                // Bisect the crossover on the log axis; the phase there by the same unwrapping.
                let (mut a, mut b) = (prev_w, w);
                for _ in 0..60 {
                    let m = (a * b).sqrt();
                    if (self.response(m).norm() - 1.0) * (prev.norm() - 1.0) > 0.0 {
                        a = m;
                    } else {
                        b = m;
                    }
                }
                let at = self.response((a * b).sqrt());
                let mut d = (at.arg() - prev.arg()).to_degrees();
                d -= 360.0 * (d / 360.0).round();
                let pm = 180.0 + phase + d;
                margin = Some(margin.map_or(pm, |m: f64| m.min(pm)));
            }
            phase = next_phase;
            prev = l;
            prev_w = w;
        }
        if prev.norm() >= 1.0 {
            return None;
        }
        margin
    }
}

/// The rate loops of a vehicle (x, y, z body axes) under the cascade's gains.
#[derive(Debug, Clone, PartialEq)]
pub struct RateMargins {
    /// Per axis, the loop of the slower and of the faster motor time constant (up, down).
    pub loops: [[RateLoop; 2]; 3],
}

impl RateMargins {
    /// Smallest phase margin of each axis over both motor time constants, degrees; `None` for
    /// an axis whose loop is unstable.
    pub fn phase_margins_deg(&self) -> [Option<f64>; 3] {
        self.loops.map(|pair| {
            let a = pair[0].phase_margin_deg()?;
            let b = pair[1].phase_margin_deg()?;
            Some(a.min(b))
        })
    }
}

/// r of each body axis: torque from rotor acceleration per unit of commanded torque rate, s
/// (see [`RateLoop::rotor_inertia_lead_s`]), from the mixer's hover solution.
pub fn rotor_inertia_leads_s(model: &VehicleModel, gravity: f64) -> [f64; 3] {
    if !model.effects.rotor_gyroscopic {
        return [0.0; 3];
    }
    let mixer = Mixer::new(model);
    let per_unit = mixer.speeds_sq_per_unit();
    let hover_sq = per_unit.column(0) * (model.mass_kg * gravity);
    std::array::from_fn(|k| {
        let p = per_unit.column(k + 1);
        model
            .rotors
            .iter()
            .enumerate()
            .map(|(i, r)| {
                let w0 = hover_sq[i].max(1e-9).sqrt();
                -r.spin.sign() * r.inertia_kg_m2 * r.axis_b[k] * p[i] / (2.0 * w0)
            })
            .sum()
    })
}

/// The rate loops of `model` with per-axis PI bandwidths `bandwidth_rad_s`, control period
/// `control_period_s`, a gyro averaged over `gyro_window_s` and reused for `gyro_hold_s`.
pub fn rate_loops(
    model: &VehicleModel,
    gravity: f64,
    bandwidth_rad_s: [f64; 3],
    control_period_s: f64,
    gyro_window_s: f64,
    gyro_hold_s: f64,
) -> RateMargins {
    let leads = rotor_inertia_leads_s(model, gravity);
    let taus = motor_time_constants_s(model);
    RateMargins {
        loops: std::array::from_fn(|k| {
            taus.map(|tau| RateLoop {
                bandwidth_rad_s: bandwidth_rad_s[k],
                control_period_s,
                motor_time_constant_s: tau,
                rotor_inertia_lead_s: leads[k],
                gyro_window_s,
                gyro_hold_s,
            })
        }),
    }
}

/// The largest motor lag time constants up and down over the rotors, s (0 with the lag off).
pub fn motor_time_constants_s(model: &VehicleModel) -> [f64; 2] {
    if !model.effects.motor_lag {
        return [0.0; 2];
    }
    let up = model.rotors.iter().map(|r| r.time_constant_up_s).fold(0.0, f64::max);
    let down = model.rotors.iter().map(|r| r.time_constant_down_s).fold(0.0, f64::max);
    [up, down]
}

/// The largest bandwidth ≤ `nominal_rad_s` whose loop (both motor time constants) keeps
/// `target_deg` of phase margin: `nominal_rad_s` itself when it does.
pub fn bandwidth_for_margin(template: &[RateLoop; 2], nominal_rad_s: f64, target_deg: f64) -> f64 {
    let margin = |wr: f64| {
        template
            .iter()
            .map(|l| {
                RateLoop {
                    bandwidth_rad_s: wr,
                    ..*l
                }
                .phase_margin_deg()
                .unwrap_or(f64::NEG_INFINITY)
            })
            .fold(f64::INFINITY, f64::min)
    };
    if margin(nominal_rad_s) >= target_deg {
        return nominal_rad_s;
    }
    // Bisect on the log axis between a bandwidth with the margin and the nominal one.
    let mut lo = nominal_rad_s;
    for _ in 0..40 {
        lo *= 0.5;
        if margin(lo) >= target_deg {
            break;
        }
    }
    let mut hi = nominal_rad_s;
    for _ in 0..50 {
        let m = (lo * hi).sqrt();
        if margin(m) >= target_deg {
            lo = m;
        } else {
            hi = m;
        }
    }
    lo
}
