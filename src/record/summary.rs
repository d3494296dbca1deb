//! The machine-readable run summary (`--summary file.json`). Later sections (estimator, flip)
//! are added by the components that produce them.

use serde::Serialize;

/// How one vehicle's flight ended and the envelope it flew, from ground truth.
#[derive(Debug, Clone, Serialize, serde::Deserialize, PartialEq)]
pub struct VehicleSummary {
    /// The vehicle's name in the world file.
    pub name: String,
    /// Final base link position, world ENU, m.
    pub final_position_m: [f64; 3],
    /// Final base link velocity, world ENU, m/s.
    pub final_velocity_m_s: [f64; 3],
    /// Final attitude, w x y z.
    pub final_q_wxyz: [f64; 4],
    /// Lowest altitude (base link z, world) reached, m.
    pub min_altitude_m: f64,
    /// Highest altitude (base link z, world) reached, m.
    pub max_altitude_m: f64,
    /// Largest horizontal distance from the start, m.
    pub max_horizontal_excursion_m: f64,
}

/// Everything a run reports (`summary.json`): what ran, how long, each vehicle's flight, and
/// the estimator and flip sections. Deterministic except the wall-clock fields.
#[derive(Debug, Clone, Serialize, serde::Deserialize, PartialEq)]
pub struct RunSummary {
    /// Path of the world file, as given.
    pub world: String,
    /// The world's `name`.
    pub scenario: String,
    /// `run` (one process), `sitl` (separate processes), `ardupilot` or `px4` (a bridge).
    pub mode: String,
    /// Control ticks run, the first (tick 0) included.
    pub ticks: u64,
    /// Simulated time at the end, s.
    pub sim_time_s: f64,
    /// Wall time of the run, s (not reproducible).
    pub wall_time_s: f64,
    /// `sim_time_s / wall_time_s`.
    pub real_time_factor: f64,
    /// One per vehicle, in world order.
    pub vehicles: Vec<VehicleSummary>,
    /// Wall time of one lockstep cycle (world notifies the estimators → every command is in),
    /// for `sitl` runs.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lockstep: Option<LockstepStats>,
    /// Estimator errors against ground truth, per vehicle (absent for the ground-truth mode).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub estimator: Vec<crate::estimator::EstimatorReport>,
    /// Flip figures per vehicle that flipped.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub flip: Vec<crate::record::flip::FlipReport>,
}

/// Percentiles of a wall-clock cycle time (from [`super::CycleTimes`]).
#[derive(Debug, Clone, Serialize, serde::Deserialize, PartialEq)]
pub struct LockstepStats {
    /// Cycles measured.
    pub cycles: u64,
    /// Median, µs (within 1.6 %: a histogram bucket).
    pub cycle_p50_us: f64,
    /// 99th percentile, µs (within 1.6 %).
    pub cycle_p99_us: f64,
    /// Longest, µs (exact).
    pub cycle_max_us: f64,
}

impl RunSummary {
    /// The first vehicle whose estimator never gave a valid estimate (never aligned): its
    /// controller flew on nothing, which fails the run however it ended.
    pub fn without_valid_estimate(&self) -> Option<crate::run::RunError> {
        self.estimator
            .iter()
            .find(|e| e.valid_ticks == 0)
            .map(|e| crate::run::RunError::NoValidEstimate {
                vehicle: e.vehicle.clone(),
                estimator: e.estimator.clone(),
                ticks: e.ticks,
            })
    }

    /// Writes the summary to `path` as pretty-printed JSON (floats round-trip exactly).
    pub fn write(&self, path: &std::path::Path) -> std::io::Result<()> {
        let text = serde_json::to_string_pretty(self).expect("summary serialises");
        std::fs::write(path, text + "\n")
    }
}

/// The human-readable report the CLI prints after a run (and the examples print).
impl std::fmt::Display for RunSummary {
    fn fmt(&self, out: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let s = self;
        for v in &s.vehicles {
            let p = v.final_position_m;
            writeln!(
                out,
                "{}: final position [{:.3}, {:.3}, {:.3}] m, altitude {:.3}..{:.3} m, max horizontal excursion {:.3} m",
                v.name, p[0], p[1], p[2], v.min_altitude_m, v.max_altitude_m, v.max_horizontal_excursion_m
            )?;
        }
        for e in &s.estimator {
            if e.valid_ticks == 0 {
                // Errors over no ticks would read as zero: say that nothing was estimated.
                writeln!(
                    out,
                    "{} {}: no valid estimate in {} ticks (never aligned or never got a position)",
                    e.vehicle, e.estimator, e.ticks
                )?;
                continue;
            }
            // Only a filter with a covariance has a NEES (the dead-reckoning baseline has none).
            let nees = if e.average_nees.is_finite() {
                format!("{:.1}", e.average_nees)
            } else {
                "n/a".to_string()
            };
            writeln!(
                out,
                "{} {} error: position RMS {:.3} m (max {:.3}), velocity RMS {:.3} m/s, attitude RMS {:.2} deg (max {:.2}), average NEES {nees}",
                e.vehicle, e.estimator, e.position_m.rms, e.position_m.max, e.velocity_m_s.rms, e.attitude_deg.rms, e.attitude_deg.max
            )?;
        }
        for f in &s.flip {
            let secs = |x: Option<f64>| x.map_or("-".to_string(), |v| format!("{v:.2}"));
            let outcome = match f.failure {
                None => "completed".to_string(),
                Some(why) => format!("FAILED ({why})"),
            };
            writeln!(
                out,
                "{} flip (hover to hover): {outcome} in {} s, altitude loss {:.3} m, climb {:.3} m, max horizontal deviation {:.3} m, over-rotation {:.1} deg, upright {} s and back in hover {} s after 360 deg, peak rate {:.1} rad/s, rotors saturated {:.0} % of the flip",
                f.vehicle,
                secs(f.duration_s),
                f.altitude_loss_m,
                f.max_climb_m,
                f.max_horizontal_deviation_m,
                f.over_rotation_deg,
                secs(f.time_to_upright_s),
                secs(f.time_to_restabilise_s),
                f.peak_rate_rad_s,
                f.saturated_fraction * 100.0
            )?;
            let t = &f.timing;
            if t.mpc_solves > 0 {
                writeln!(
                    out,
                    "{} MPC: {} re-solves, iterations median {:.0} (max {:.0}), solve time median {:.0} us (max {:.0})",
                    f.vehicle,
                    t.mpc_solves,
                    t.iterations_median,
                    t.iterations_max,
                    t.solve_time_median_us,
                    t.solve_time_max_us
                )?;
            }
        }
        writeln!(
            out,
            "{} ticks, {:.2} s simulated in {:.3} s wall: {:.0}x real time ({})",
            s.ticks, s.sim_time_s, s.wall_time_s, s.real_time_factor, s.mode
        )?;
        if let Some(l) = &s.lockstep {
            writeln!(
                out,
                "lockstep cycle (world -> estimator -> controller -> world): p50 {:.1} us, p99 {:.1} us, max {:.1} us",
                l.cycle_p50_us, l.cycle_p99_us, l.cycle_max_us
            )?;
        }
        Ok(())
    }
}

/// Collects the per-vehicle figures of a [`VehicleSummary`] tick by tick.
#[derive(Debug, Clone)]
pub struct VehicleTracker {
    name: String,
    start: [f64; 3],
    last: Option<crate::messages::VehicleOdometry>,
    min_z: f64,
    max_z: f64,
    max_xy: f64,
}

impl VehicleTracker {
    /// A tracker for vehicle `name` starting at `start` (base link, world ENU, m), the point
    /// horizontal excursions are measured from.
    pub fn new(name: &str, start: [f64; 3]) -> Self {
        VehicleTracker {
            name: name.into(),
            start,
            last: None,
            min_z: f64::INFINITY,
            max_z: f64::NEG_INFINITY,
            max_xy: 0.0,
        }
    }

    /// One tick's ground truth.
    pub fn observe(&mut self, o: &crate::messages::VehicleOdometry) {
        let p = o.position_m;
        self.min_z = self.min_z.min(p[2]);
        self.max_z = self.max_z.max(p[2]);
        self.max_xy = self
            .max_xy
            .max(((p[0] - self.start[0]).powi(2) + (p[1] - self.start[1]).powi(2)).sqrt());
        self.last = Some(*o);
    }

    /// The figures so far (final state all zero and altitudes infinite if nothing was observed).
    pub fn summary(&self) -> VehicleSummary {
        let o = self.last.unwrap_or_default();
        VehicleSummary {
            name: self.name.clone(),
            final_position_m: o.position_m,
            final_velocity_m_s: o.velocity_m_s,
            final_q_wxyz: o.q_wxyz,
            min_altitude_m: self.min_z,
            max_altitude_m: self.max_z,
            max_horizontal_excursion_m: self.max_xy,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::estimator::Evaluator;
    use crate::math::Vec3;
    use crate::messages::{VehicleOdometry, VehicleStateEstimate};

    #[test]
    fn an_estimator_that_never_gave_a_valid_estimate_is_reported_so_not_as_zero_error() {
        let mut eval = Evaluator::new("quad", "ekf");
        for _ in 0..3 {
            // health 0: not valid.
            eval.observe(
                &VehicleOdometry::default(),
                &VehicleStateEstimate::default(),
                (Vec3::zeros(), Vec3::zeros()),
            );
        }
        let s = RunSummary {
            world: "w.toml".into(),
            scenario: "w".into(),
            mode: "run".into(),
            ticks: 3,
            sim_time_s: 0.012,
            wall_time_s: 0.001,
            real_time_factor: 12.0,
            vehicles: Vec::new(),
            lockstep: None,
            estimator: vec![eval.report()],
            flip: Vec::new(),
        };
        let text = s.to_string();
        assert!(text.contains("quad ekf: no valid estimate in 3 ticks"), "{text}");
        assert!(!text.contains("position RMS"), "{text}");
    }
}
