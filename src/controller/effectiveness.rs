//! In-flight identification of the roll effectiveness: how much roll acceleration the real vehicle
//! gets from a rotor command, relative to what the controller's model predicts.
//!
//! Why: the flip plan brakes the rotation with nearly all of the vehicle's authority. A vehicle
//! whose rotors are 10 % weaker or whose inertia is 10 % larger than the controller believes
//! cannot follow that braking and over-rotates by 10–15°, whatever the feedback does (the rotors
//! are already at their limits). The plan's pre-climb begins with a small counter-roll, so by a
//! few tenths of a second into the flip the vehicle has been excited about its roll axis; the
//! flip executor then re-plans on a model corrected by what was identified here.
//!
//! The estimate is the least-squares ratio of observed to predicted changes of the roll rate over
//! one control tick, ε = Σ Δω_obs Δω_pred / Σ Δω_pred², using only ticks where the model predicts a
//! clear acceleration (so gyro noise and unmodelled disturbances do not dominate). Mass, inertia
//! and kf mismatch all show up in ε together; the correction applies it as an inertia scale 1/ε.

use super::model::{Control, QuadModel, QuadState};

/// Ticks count only where the model predicts at least this roll acceleration, rad/s².
const MIN_PREDICTED_ACCEL_RAD_S2: f64 = 10.0;
/// Σ α_pred² dt needed before the estimate is trusted, rad²/s³ (e.g. 25 ms at 10 rad/s²).
const MIN_EXCITATION: f64 = 2.5;
/// The estimate is clamped to this range: a larger discrepancy is not a parameter error.
const RANGE: (f64, f64) = (0.7, 1.4);

/// The running least-squares estimate ε of the roll effectiveness (observed over predicted roll
/// acceleration), fed one control tick at a time by the flip executor.
#[derive(Debug, Clone)]
pub struct RollEffectiveness {
    /// The controller's model over one control tick.
    tick_model: QuadModel,
    previous: Option<(QuadState, Control)>,
    /// Σ Δω_obs Δω_pred, Σ Δω_pred² (body x, (rad/s)²).
    sums: (f64, f64),
}

impl RollEffectiveness {
    /// `tick_model` must step one control period.
    pub fn new(tick_model: QuadModel) -> Self {
        RollEffectiveness {
            tick_model,
            previous: None,
            sums: (0.0, 0.0),
        }
    }

    /// Forgets the accumulated sums and the previous tick, so the next flip identifies from
    /// scratch.
    pub fn reset(&mut self) {
        self.previous = None;
        self.sums = (0.0, 0.0);
    }

    /// One control tick: `x` is the state now (estimate, with the model's rotor speeds),
    /// `u` the command about to be sent.
    pub fn update(&mut self, x: &QuadState, u: &Control) {
        if let Some((xp, up)) = &self.previous {
            let dt = self.tick_model.dt_s();
            let predicted = self.tick_model.step(xp, up).omega_b.x - xp.omega_b.x;
            let observed = x.omega_b.x - xp.omega_b.x;
            if predicted.abs() > MIN_PREDICTED_ACCEL_RAD_S2 * dt {
                self.sums.0 += observed * predicted;
                self.sums.1 += predicted * predicted;
            }
        }
        self.previous = Some((*x, *u));
    }

    /// ε (observed / predicted roll acceleration), once the excitation suffices.
    pub fn estimate(&self) -> Option<f64> {
        let dt = self.tick_model.dt_s();
        (self.sums.1 / dt > MIN_EXCITATION).then(|| (self.sums.0 / self.sums.1).clamp(RANGE.0, RANGE.1))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Vec3;

    fn vehicle() -> crate::model::VehicleModel {
        crate::model::load_vehicle(&std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("models/x_quad.urdf"))
            .expect("bundled model")
    }

    /// A vehicle 15 % harder to roll than the model: the estimate finds 1/1.15 from a few
    /// differential-thrust pulses with noise on the measured rate.
    #[test]
    fn recovers_an_inertia_mismatch_from_rate_measurements() {
        let dt = 0.004;
        let nominal = vehicle();
        let mut real = nominal.clone();
        real.inertia_b *= 1.15;
        let model = QuadModel::from_vehicle(&nominal, 9.81, dt).unwrap();
        let truth = QuadModel::from_vehicle(&real, 9.81, dt).unwrap();
        let mut id = RollEffectiveness::new(model.clone());
        let hover = model.hover_control();
        let mut x = model.hover_state(Vec3::new(0.0, 0.0, 5.0));
        let mut noise = 0.37_f64;
        assert!(id.estimate().is_none());
        for k in 0..100 {
            // Alternating roll pulses (left rotors up, right rotors down, and back).
            let s = if (k / 10) % 2 == 0 { 1.0 } else { -1.0 };
            let u = hover + Control::new(-1.0, 1.0, 1.0, -1.0) * (500.0 * s);
            // Measured rate: truth plus a deterministic pseudo-random 2 mrad/s error.
            noise = (noise * 3.7 + 0.123).fract();
            let mut measured = x;
            measured.omega_b.x += (noise - 0.5) * 0.004;
            id.update(&measured, &u);
            x = truth.step(&x, &u);
        }
        let eff = id.estimate().expect("excited enough");
        assert!((eff - 1.0 / 1.15).abs() < 0.02, "ε = {eff}");
    }

    #[test]
    fn no_estimate_without_excitation() {
        let model = QuadModel::from_vehicle(&vehicle(), 9.81, 0.004).unwrap();
        let mut id = RollEffectiveness::new(model.clone());
        let x = model.hover_state(Vec3::new(0.0, 0.0, 5.0));
        for _ in 0..100 {
            id.update(&x, &model.hover_control());
        }
        assert!(id.estimate().is_none());
    }
}
