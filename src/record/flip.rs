//! The flip report, from ground truth and the controller's phase messages: did the flip
//! complete, how much altitude it cost, how far it drifted, how far it over-rotated, how long
//! it took to be upright again (tilt < 5°, |ω| < 0.5 rad/s after 360°), peak rate, rotor
//! saturation, and the optimiser's work. Solve times are wall-clock figures and kept apart
//! (`timing`): everything else is deterministic.

use serde::{Deserialize, Serialize};

use crate::math::attitude::{tilt, RollCounter};
use crate::math::{Quat, Vec3};
use crate::messages::{phase_ids, FlightPhase, VehicleOdometry};

const UPRIGHT_TILT_DEG: f64 = 5.0;
const UPRIGHT_RATE_RAD_S: f64 = 0.5;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FlipTiming {
    pub mpc_solves: u64,
    pub iterations_median: f64,
    pub iterations_max: f64,
    pub solve_time_median_us: f64,
    pub solve_time_max_us: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FlipReport {
    pub vehicle: String,
    /// The roll passed 360° and the vehicle was upright again.
    pub completed: bool,
    /// Start altitude minus the lowest altitude until upright, m.
    pub altitude_loss_m: f64,
    /// Largest horizontal distance from the start point until upright, m.
    pub max_horizontal_deviation_m: f64,
    /// Largest cumulative roll beyond 360°, deg.
    pub over_rotation_deg: f64,
    /// From 360° to upright, s.
    pub time_to_upright_s: f64,
    /// Peak body rate, rad/s.
    pub peak_rate_rad_s: f64,
    /// Fraction of flip ticks with a rotor command at a limit.
    pub saturated_fraction: f64,
    /// Flip start time, s, and its duration until upright, s.
    pub start_s: f64,
    pub duration_s: f64,
    pub total_roll_deg: f64,
    /// Wall-clock figures of the optimiser (not deterministic).
    pub timing: FlipTiming,
}

#[derive(Debug, Clone)]
pub struct FlipTracker {
    vehicle: String,
    start: Option<(f64, Vec3)>,
    /// Unwrapped roll since the flip began (the same counter the mission flies on).
    roll: RollCounter,
    max_roll: f64,
    t360: Option<f64>,
    upright: Option<f64>,
    /// The flip was handed over before it turned 360° (plan refused or aborted): tracking stopped.
    abandoned: bool,
    min_z: f64,
    max_xy: f64,
    peak_rate: f64,
    ticks: u64,
    saturated: u64,
    iterations: Vec<f64>,
    solve_us: Vec<f64>,
}

fn quat(o: &VehicleOdometry) -> Quat {
    o.q_wb()
}

fn median_max(v: &mut [f64]) -> (f64, f64) {
    if v.is_empty() {
        return (0.0, 0.0);
    }
    v.sort_by(f64::total_cmp);
    (v[v.len() / 2], v[v.len() - 1])
}

impl FlipTracker {
    pub fn new(vehicle: &str) -> Self {
        FlipTracker {
            vehicle: vehicle.into(),
            start: None,
            roll: RollCounter::default(),
            max_roll: 0.0,
            t360: None,
            upright: None,
            abandoned: false,
            min_z: f64::INFINITY,
            max_xy: 0.0,
            peak_rate: 0.0,
            ticks: 0,
            saturated: 0,
            iterations: Vec::new(),
            solve_us: Vec::new(),
        }
    }

    pub fn observe(&mut self, truth: &VehicleOdometry, phase: &FlightPhase) {
        let t = truth.stamp.time_ns as f64 * 1e-9;
        let p = Vec3::from(truth.position_m);
        let q = quat(truth);
        if self.start.is_none() {
            if phase.phase != phase_ids::FLIP {
                return;
            }
            self.start = Some((t, p));
            self.roll.reset(&q);
            self.min_z = p.z;
        }
        // A flip that left its phases without turning 360° (its plan refused, or aborted): stop at
        // the hand-over, so what the mission flies next (a landing) is not counted as the flip's.
        if self.t360.is_none() && !matches!(phase.phase, phase_ids::FLIP | phase_ids::RECOVERY) {
            self.abandoned = true;
        }
        if self.upright.is_some() || self.abandoned {
            return;
        }
        let (_, p0) = self.start.expect("started");
        let roll = self.roll.update(&q);
        self.max_roll = self.max_roll.max(roll);
        self.min_z = self.min_z.min(p.z);
        self.max_xy = self.max_xy.max((p - p0).xy().norm());
        let rate = Vec3::from(truth.angular_velocity_rad_s).norm();
        self.peak_rate = self.peak_rate.max(rate);
        if matches!(phase.phase, phase_ids::FLIP | phase_ids::RECOVERY) {
            self.ticks += 1;
            self.saturated += (phase.flags & 1) as u64;
            if phase.iterations > 0 || phase.solve_time_us > 0.0 {
                self.iterations.push(phase.iterations as f64);
                self.solve_us.push(phase.solve_time_us);
            }
        }
        if self.t360.is_none() && roll >= 2.0 * std::f64::consts::PI {
            self.t360 = Some(t);
        }
        let tilt_deg = tilt(&q).to_degrees();
        if self.t360.is_some() && tilt_deg < UPRIGHT_TILT_DEG && rate < UPRIGHT_RATE_RAD_S {
            self.upright = Some(t);
        }
    }

    /// The report, if a flip started.
    pub fn report(&self) -> Option<FlipReport> {
        let (t0, p0) = self.start?;
        let (it_med, it_max) = median_max(&mut self.iterations.clone());
        let (us_med, us_max) = median_max(&mut self.solve_us.clone());
        let end = self.upright.unwrap_or(f64::NAN);
        Some(FlipReport {
            vehicle: self.vehicle.clone(),
            completed: self.t360.is_some() && self.upright.is_some(),
            altitude_loss_m: (p0.z - self.min_z).max(0.0),
            max_horizontal_deviation_m: self.max_xy,
            over_rotation_deg: (self.max_roll.to_degrees() - 360.0).max(0.0),
            time_to_upright_s: match (self.t360, self.upright) {
                (Some(a), Some(b)) => b - a,
                _ => f64::NAN,
            },
            peak_rate_rad_s: self.peak_rate,
            saturated_fraction: if self.ticks > 0 {
                self.saturated as f64 / self.ticks as f64
            } else {
                0.0
            },
            start_s: t0,
            duration_s: end - t0,
            total_roll_deg: self.roll.total_rad().to_degrees(),
            timing: FlipTiming {
                mpc_solves: self.solve_us.len() as u64,
                iterations_median: it_med,
                iterations_max: it_max,
                solve_time_median_us: us_med,
                solve_time_max_us: us_max,
            },
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::messages::Stamp;

    fn at(t_s: f64, z: f64) -> VehicleOdometry {
        VehicleOdometry {
            stamp: Stamp {
                time_ns: (t_s * 1e9) as u64,
                ..Default::default()
            },
            position_m: [0.0, 0.0, z],
            q_wxyz: [1.0, 0.0, 0.0, 0.0],
            ..Default::default()
        }
    }

    fn phase(id: u32) -> FlightPhase {
        FlightPhase {
            phase: id,
            ..Default::default()
        }
    }

    /// A flip handed over without turning (e.g. its plan refused) and followed by a landing: the
    /// report says not completed, and the landing is not counted as altitude lost in the flip.
    #[test]
    fn a_flip_handed_over_without_turning_stops_tracking_at_the_hand_over() {
        let mut f = FlipTracker::new("quad");
        f.observe(&at(1.0, 6.0), &phase(phase_ids::FLIP));
        f.observe(&at(1.1, 5.98), &phase(phase_ids::RECOVERY));
        for k in 0..100 {
            f.observe(
                &at(1.2 + 0.05 * k as f64, 5.9 - 0.057 * k as f64),
                &phase(phase_ids::LAND),
            );
        }
        let r = f.report().expect("a flip started");
        assert!(!r.completed);
        assert!((r.altitude_loss_m - 0.02).abs() < 1e-9, "{}", r.altitude_loss_m);
    }
}
