//! The Clover-style open-loop flip (COEX Clover's flip example, as the thesis flew it, SPEC.md
//! §7): fixed thrust and fixed body-rate commands for fixed times — ACCELERATE (climb at high
//! thrust, level), ROTATE (maximum roll rate at low thrust), BRAKE (zero roll rate) — then hand
//! over to recovery. The stage times are computed once from the nominal model (the time to
//! roll through 180° at the vehicle's peak roll acceleration, so a perfect vehicle would come
//! to rest after 360°) and never adapted: the timed baseline the feedback-driven flip is
//! compared against.

use super::cascade::{Cascade, FlightState};
use super::flip::{FlipExecutor, FlipStep};
use crate::math::Vec3;
use crate::model::VehicleModel;

/// The `clover` flip executor: the timed open-loop ACCELERATE / ROTATE / BRAKE sequence, with the
/// cascade's rate loop tracking the commanded body rates.
#[derive(Debug, Clone)]
pub struct CloverFlip {
    cascade: Cascade,
    max_thrust: f64,
    start: f64,
    /// ACCELERATE: duration (s) and thrust fraction of maximum.
    pub accelerate: (f64, f64),
    /// ROTATE and BRAKE: each lasts this long (s), at this roll rate (rad/s) and thrust fraction.
    pub rotate: (f64, f64, f64),
}

/// Peak roll acceleration of a vehicle: the rotors on one side at full speed, the others
/// stopped, rad/s².
pub fn peak_roll_acceleration(model: &VehicleModel) -> f64 {
    let torque: f64 = model
        .rotors
        .iter()
        .map(|r| {
            let arm = r.position_b - model.com_b;
            (arm.cross(&r.axis_b).x * r.motor_constant * r.max_speed_rad_s.powi(2)).max(0.0)
        })
        .sum();
    torque / model.inertia_b[(0, 0)]
}

impl CloverFlip {
    /// The sequence for `model` under `gravity` (m/s²) at a control period of `dt` seconds: a 0.25
    /// s climb at 90 % of maximum thrust, then ROTATE and BRAKE each lasting the time to roll 180°
    /// at the vehicle's peak roll acceleration, at the cascade's maximum rate and 30 % thrust.
    pub fn new(model: &VehicleModel, gravity: f64, dt: f64) -> Self {
        let max_thrust: f64 = model
            .rotors
            .iter()
            .map(|r| r.motor_constant * r.max_speed_rad_s.powi(2))
            .sum();
        let cascade = Cascade::new(model, gravity, dt);
        let rate = cascade.gains.max_rate;
        let half_turn = (2.0 * std::f64::consts::PI / peak_roll_acceleration(model)).sqrt();
        CloverFlip {
            cascade,
            max_thrust,
            start: 0.0,
            accelerate: (0.25, 0.9),
            rotate: (half_turn, rate, 0.3),
        }
    }
}

impl FlipExecutor for CloverFlip {
    fn begin(&mut self, _s: &FlightState, t: f64) {
        self.start = t;
        self.cascade.reset();
    }

    fn step(&mut self, s: &FlightState, t: f64, _rolled: f64) -> FlipStep {
        let dt = t - self.start;
        let (t_acc, f_acc) = self.accelerate;
        let (t_rot, rate, f_rot) = self.rotate;
        let (w_d, thrust, done) = if dt < t_acc {
            (Vec3::zeros(), f_acc, false)
        } else if dt < t_acc + t_rot {
            (Vec3::new(rate, 0.0, 0.0), f_rot, false)
        } else if dt < t_acc + 2.0 * t_rot {
            (Vec3::zeros(), f_rot, false)
        } else {
            (Vec3::zeros(), f_rot, true)
        };
        let mix = self.cascade.rates(&w_d, thrust * self.max_thrust, s);
        FlipStep {
            speeds: mix.speeds,
            saturated: mix.saturated,
            rotation_complete: done,
            done,
            adaptive_gain: 0.0,
            solve_time_us: 0.0,
            iterations: 0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_x_quad_peak_roll_acceleration_is_about_31() {
        let m = crate::model::load_vehicle(std::path::Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/models/x_quad.urdf"
        )))
        .unwrap();
        let a = peak_roll_acceleration(&m);
        // The X layout of the reference quad gives at most ≈ 31 rad/s² of roll acceleration.
        assert!((a - 30.8).abs() < 0.2, "{a}");
    }
}
