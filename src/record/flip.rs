//! The flip report, from ground truth and the controller's phase messages, measured **hover to
//! hover**: one definition, used by the run summary, `batch`, the plots and the golden test.
//!
//! The window starts at the first tick of the flip phase (the mission starts a flip only from a
//! steady hover) and ends at the first of:
//! - **back in hover**: after the roll has passed 360°, tilt < 5°, |ω| < 0.5 rad/s **and**
//!   |v| < 0.2 m/s, held for 0.2 s (the window ends when the 0.2 s are over, so a dip during them
//!   is counted);
//! - **the next mission phase** (anything but flip, recovery and the hold that follows them:
//!   a landing, a waypoint, another flip) — the flip was handed over, a failure;
//! - the end of the run — a failure too.
//!
//! A flip whose roll never reached 360° in the window (its plan refused, aborted, timed out)
//! fails as [`FlipFailure::NeverTurned`]. Inside the window: altitude loss (start altitude minus
//! the lowest), climb (highest minus start), largest horizontal distance from the start point,
//! over-rotation (largest cumulative roll beyond 360°), peak body rate and the fraction of ticks
//! with a rotor command at a limit. Times: to 360°, from 360° to upright (tilt and rate only, the
//! figure reported before hover-to-hover metrics), from 360° to back in hover (re-stabilise) and
//! the whole flip from start to back in hover. Solve times are wall-clock figures and kept apart
//! (`timing`): everything else is deterministic.

use serde::{Deserialize, Serialize};

use crate::math::attitude::{tilt, RollCounter};
use crate::math::{Quat, Vec3};
use crate::messages::{phase_ids, FlightPhase, VehicleOdometry};

/// Upright: tilt below this, deg ...
pub const UPRIGHT_TILT_DEG: f64 = 5.0;
/// ... and |ω| below this, rad/s.
pub const UPRIGHT_RATE_RAD_S: f64 = 0.5;
/// Back in hover: upright and |v| below this, m/s ...
pub const HOVER_SPEED_M_S: f64 = 0.2;
/// ... held this long, s.
pub const HOVER_HELD_S: f64 = 0.2;
/// One full turn, rad.
const TURN_RAD: f64 = 2.0 * std::f64::consts::PI;

/// The optimiser's work during a flip's window (solve times are wall clock, not reproducible).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FlipTiming {
    /// Ticks that carried an optimiser solve (iterations or a solve time).
    pub mpc_solves: u64,
    /// Median iterations per solve.
    pub iterations_median: f64,
    /// Most iterations of a solve.
    pub iterations_max: f64,
    /// Median solve time, µs (wall clock).
    pub solve_time_median_us: f64,
    /// Longest solve time, µs (wall clock).
    pub solve_time_max_us: f64,
}

/// Why a flip failed (module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FlipFailure {
    /// The roll never reached 360° in the window (plan refused, aborted or timed out).
    NeverTurned,
    /// The next mission phase began before the vehicle was back in hover.
    HandedOver,
    /// The run ended before the vehicle was back in hover.
    RunEnded,
}

impl FlipFailure {
    /// The failure in a few words, for reports.
    pub fn describe(self) -> &'static str {
        match self {
            FlipFailure::NeverTurned => "never turned 360 deg",
            FlipFailure::HandedOver => "handed over before back in hover",
            FlipFailure::RunEnded => "not back in hover when the run ended",
        }
    }
}

impl std::fmt::Display for FlipFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.describe())
    }
}

/// The hover-to-hover metrics of one vehicle's flip (module docs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FlipReport {
    /// Name of the vehicle.
    pub vehicle: String,
    /// The roll passed 360° and the vehicle was back in hover (held 0.2 s).
    pub completed: bool,
    /// Why not, when not completed.
    pub failure: Option<FlipFailure>,
    /// Start altitude minus the lowest altitude in the window, m (≥ 0).
    pub altitude_loss_m: f64,
    /// Highest altitude in the window minus the start altitude, m (≥ 0).
    pub max_climb_m: f64,
    /// Largest horizontal distance from the start point in the window, m.
    pub max_horizontal_deviation_m: f64,
    /// Largest cumulative roll beyond 360° in the window, deg.
    pub over_rotation_deg: f64,
    /// From 360° to the first upright tick (tilt and rate only), s.
    pub time_to_upright_s: Option<f64>,
    /// From 360° to back in hover (the start of the 0.2 s held), s.
    pub time_to_restabilise_s: Option<f64>,
    /// Peak body rate in the window, rad/s.
    pub peak_rate_rad_s: f64,
    /// Fraction of the window's ticks with a rotor command at a limit.
    pub saturated_fraction: f64,
    /// Flip start (first tick of the flip phase), s since the run began.
    pub start_s: f64,
    /// From the start to 360°, s.
    pub rotation_s: Option<f64>,
    /// The flip hover to hover: from the start to back in hover, s.
    pub duration_s: Option<f64>,
    /// From the start to the end of the window (back in hover plus the 0.2 s held, the next
    /// mission phase, or the end of the run), s.
    pub window_s: f64,
    /// Cumulative roll at the end of the window, deg.
    pub total_roll_deg: f64,
    /// Wall-clock figures of the optimiser (not deterministic).
    pub timing: FlipTiming,
}

/// Accumulates a [`FlipReport`] tick by tick from ground truth and the phase messages.
#[derive(Debug, Clone)]
pub struct FlipTracker {
    vehicle: String,
    start: Option<(f64, Vec3)>,
    /// Unwrapped roll since the flip began (the same counter the mission flies on).
    roll: RollCounter,
    max_roll: f64,
    t360: Option<f64>,
    upright: Option<f64>,
    /// First tick of the current run of hover ticks (after 360°).
    hover_since: Option<f64>,
    /// Time of the last tick inside the window, and how the window ended (None: it has not).
    last_t: f64,
    ended: Option<End>,
    min_z: f64,
    max_z: f64,
    max_xy: f64,
    peak_rate: f64,
    ticks: u64,
    saturated: u64,
    iterations: Vec<f64>,
    solve_us: Vec<f64>,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum End {
    /// Back in hover since this time, held 0.2 s.
    Hover(f64),
    NextPhase,
}

fn median_max(v: &mut [f64]) -> (f64, f64) {
    if v.is_empty() {
        return (0.0, 0.0);
    }
    v.sort_by(f64::total_cmp);
    (v[v.len() / 2], v[v.len() - 1])
}

/// The phases a flip's window spans: the flip, its recovery and the hold that follows.
fn in_flip_phases(phase: u32) -> bool {
    matches!(phase, phase_ids::FLIP | phase_ids::RECOVERY | phase_ids::HOLD)
}

impl FlipTracker {
    /// A tracker for vehicle `vehicle`, before any flip.
    pub fn new(vehicle: &str) -> Self {
        FlipTracker {
            vehicle: vehicle.into(),
            start: None,
            roll: RollCounter::default(),
            max_roll: 0.0,
            t360: None,
            upright: None,
            hover_since: None,
            last_t: 0.0,
            ended: None,
            min_z: f64::INFINITY,
            max_z: f64::NEG_INFINITY,
            max_xy: 0.0,
            peak_rate: 0.0,
            ticks: 0,
            saturated: 0,
            iterations: Vec::new(),
            solve_us: Vec::new(),
        }
    }

    /// One control tick: ground truth and the phase the controller reported for it.
    pub fn observe(&mut self, truth: &VehicleOdometry, phase: &FlightPhase) {
        let t = truth.stamp.time_ns as f64 * 1e-9;
        let p = Vec3::from(truth.position_m);
        let q: Quat = truth.q_wb();
        if self.start.is_none() {
            if phase.phase != phase_ids::FLIP {
                return;
            }
            self.start = Some((t, p));
            self.roll.reset(&q);
        }
        if self.ended.is_some() {
            return;
        }
        if !in_flip_phases(phase.phase) {
            // This tick belongs to what the mission flies next (e.g. a landing), not the flip.
            self.ended = Some(End::NextPhase);
            return;
        }
        let (_, p0) = self.start.expect("started");
        self.last_t = t;
        let roll = self.roll.update(&q);
        self.max_roll = self.max_roll.max(roll);
        self.min_z = self.min_z.min(p.z);
        self.max_z = self.max_z.max(p.z);
        self.max_xy = self.max_xy.max((p - p0).xy().norm());
        let rate = Vec3::from(truth.angular_velocity_rad_s).norm();
        self.peak_rate = self.peak_rate.max(rate);
        self.ticks += 1;
        self.saturated += (phase.flags & 1) as u64;
        if phase.iterations > 0 || phase.solve_time_us > 0.0 {
            self.iterations.push(phase.iterations as f64);
            self.solve_us.push(phase.solve_time_us);
        }
        if self.t360.is_none() && roll >= TURN_RAD {
            self.t360 = Some(t);
        }
        if self.t360.is_none() {
            return;
        }
        let upright = tilt(&q).to_degrees() < UPRIGHT_TILT_DEG && rate < UPRIGHT_RATE_RAD_S;
        if upright && self.upright.is_none() {
            self.upright = Some(t);
        }
        let hover = upright && Vec3::from(truth.velocity_m_s).norm() < HOVER_SPEED_M_S;
        if !hover {
            self.hover_since = None;
            return;
        }
        let since = *self.hover_since.get_or_insert(t);
        if t - since >= HOVER_HELD_S - 1e-9 {
            self.ended = Some(End::Hover(since));
        }
    }

    /// The report, if a flip started; a window still open counts as ended with the run.
    pub fn report(&self) -> Option<FlipReport> {
        let (t0, p0) = self.start?;
        let (it_med, it_max) = median_max(&mut self.iterations.clone());
        let (us_med, us_max) = median_max(&mut self.solve_us.clone());
        let hover = match self.ended {
            Some(End::Hover(since)) => Some(since),
            _ => None,
        };
        let failure = match (self.t360, self.ended) {
            (None, _) => Some(FlipFailure::NeverTurned),
            (Some(_), Some(End::Hover(_))) => None,
            (Some(_), Some(End::NextPhase)) => Some(FlipFailure::HandedOver),
            (Some(_), None) => Some(FlipFailure::RunEnded),
        };
        let since_360 = |t: Option<f64>| Some(t? - self.t360?);
        let z0 = p0.z;
        let ticked = self.ticks > 0;
        Some(FlipReport {
            vehicle: self.vehicle.clone(),
            completed: failure.is_none(),
            failure,
            altitude_loss_m: if ticked { (z0 - self.min_z).max(0.0) } else { 0.0 },
            max_climb_m: if ticked { (self.max_z - z0).max(0.0) } else { 0.0 },
            max_horizontal_deviation_m: self.max_xy,
            over_rotation_deg: (self.max_roll.to_degrees() - 360.0).max(0.0),
            time_to_upright_s: since_360(self.upright),
            time_to_restabilise_s: since_360(hover),
            peak_rate_rad_s: self.peak_rate,
            saturated_fraction: if ticked {
                self.saturated as f64 / self.ticks as f64
            } else {
                0.0
            },
            start_s: t0,
            rotation_s: self.t360.map(|t| t - t0),
            duration_s: hover.map(|t| t - t0),
            window_s: if ticked { self.last_t - t0 } else { 0.0 },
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

/// The report of a planned trajectory, measured like a flight: `states` are `dt_s` apart from
/// the first tick of the flip, and the vehicle is held at rest at the last one for `hold_s`
/// afterwards (so a plan that ends in hover is back in hover). For plans (open loop, on the
/// controller's model): examples/flip_tradeoff.
pub fn report_of_trajectory(
    vehicle: &str,
    states: &[crate::controller::model::QuadState],
    dt_s: f64,
    hold_s: f64,
) -> Option<FlipReport> {
    let last = *states.last()?;
    let mut tracker = FlipTracker::new(vehicle);
    let extra = (hold_s / dt_s).ceil() as usize;
    for k in 0..states.len() + extra {
        let (x, moving) = match states.get(k) {
            Some(x) => (*x, true),
            None => (last, false),
        };
        let still = |v: Vec3| if moving { v.into() } else { [0.0; 3] };
        let truth = VehicleOdometry {
            stamp: crate::messages::Stamp {
                time_ns: (k as f64 * dt_s * 1e9).round() as u64,
                ..Default::default()
            },
            position_m: x.p_w.into(),
            velocity_m_s: still(x.v_w),
            q_wxyz: [x.q_wb.w, x.q_wb.i, x.q_wb.j, x.q_wb.k],
            angular_velocity_rad_s: still(x.omega_b),
            ..Default::default()
        };
        let phase = FlightPhase {
            phase: phase_ids::FLIP,
            ..Default::default()
        };
        tracker.observe(&truth, &phase);
    }
    tracker.report()
}

#[cfg(test)]
mod tests {
    //! The metric against trajectories written down here (not the controller's output).
    use super::*;
    use crate::messages::Stamp;

    const DT: f64 = 0.004;
    /// Roll at the end of the 1 s roll below: 360° and 3.6° more.
    const ROLLED: f64 = TURN_RAD * 1.01;

    /// One tick: sideways `y`, height `z`, vertical speed `vz`, rolled `roll` about x at `rate`.
    #[derive(Clone, Copy)]
    struct At {
        y: f64,
        z: f64,
        vz: f64,
        roll: f64,
        rate: f64,
        phase: u32,
    }

    fn hover_at(z: f64, roll: f64, phase: u32) -> At {
        At {
            y: 0.0,
            z,
            vz: 0.0,
            roll,
            rate: 0.0,
            phase,
        }
    }

    struct Flight {
        tracker: FlipTracker,
        t: f64,
    }

    impl Flight {
        fn new() -> Self {
            Flight {
                tracker: FlipTracker::new("quad"),
                t: 2.0,
            }
        }

        /// Ticks for `duration` s: `g(s)` with s the time since this segment began.
        fn fly(&mut self, duration: f64, g: impl Fn(f64) -> At) -> &mut Self {
            let n = (duration / DT).round() as usize;
            for k in 0..n {
                let s = k as f64 * DT;
                let a = g(s);
                let q = Quat::from_axis_angle(&Vec3::x_axis(), a.roll);
                let truth = VehicleOdometry {
                    stamp: Stamp {
                        time_ns: ((self.t + s) * 1e9).round() as u64,
                        ..Default::default()
                    },
                    position_m: [0.0, a.y, a.z],
                    velocity_m_s: [0.0, 0.0, a.vz],
                    q_wxyz: [q.w, q.i, q.j, q.k],
                    angular_velocity_rad_s: [a.rate, 0.0, 0.0],
                    ..Default::default()
                };
                let phase = FlightPhase {
                    phase: a.phase,
                    flags: (a.rate > 5.0) as u32,
                    ..Default::default()
                };
                self.tracker.observe(&truth, &phase);
            }
            self.t += n as f64 * DT;
            self
        }

        /// 0.3 s of the flip phase still in hover at 6 m (the flip is not over before it turns),
        /// then a 1 s roll of 363.6° at 2π rad/s that climbs 1 m and comes back to 6 m falling
        /// at π m/s.
        fn hover_then_roll(&mut self) -> &mut Self {
            self.fly(0.3, |_| hover_at(6.0, 0.0, phase_ids::FLIP)).fly(1.0, |s| At {
                y: 0.02 * (std::f64::consts::PI * s).sin(),
                z: 6.0 + (std::f64::consts::PI * s).sin(),
                vz: std::f64::consts::PI * (std::f64::consts::PI * s).cos(),
                roll: ROLLED * s,
                rate: TURN_RAD,
                phase: phase_ids::FLIP,
            })
        }

        fn report(&self) -> FlipReport {
            self.tracker.report().expect("a flip started")
        }
    }

    /// Upright with no rate right after 360°, but still falling at 3 m/s; it brakes at 24 m/s²
    /// and stops 0.1875 m below the start: that dip is the altitude lost. Upright is at once,
    /// back in hover only once |v| < 0.2 m/s (0.12 s into the braking), and the window runs
    /// 0.2 s on.
    #[test]
    fn a_dip_after_upright_is_counted_and_a_falling_upright_vehicle_is_not_in_hover() {
        let mut f = Flight::new();
        f.hover_then_roll()
            .fly(0.128, |s| At {
                z: 6.0 - 3.0 * s + 12.0 * s * s,
                vz: -3.0 + 24.0 * s,
                ..hover_at(0.0, ROLLED, phase_ids::RECOVERY)
            })
            .fly(1.0, |_| hover_at(5.8125, ROLLED, phase_ids::HOLD));
        let r = f.report();
        assert!(r.completed && r.failure.is_none(), "{r:?}");
        assert!((r.altitude_loss_m - 0.1875).abs() < 1e-9, "{r:?}");
        assert!((r.max_climb_m - 1.0).abs() < 1e-9, "{r:?}");
        assert!((r.max_horizontal_deviation_m - 0.02).abs() < 1e-9, "{r:?}");
        assert!((r.over_rotation_deg - 3.6).abs() < 1e-6, "{r:?}");
        // 360° at the first tick past 1/1.01 of the roll (0.992 s); upright on the next tick
        // with no rate (1.0 s); in hover at 1.12 s.
        assert!((r.rotation_s.unwrap() - 1.292).abs() < 1e-6, "{r:?}");
        assert!((r.time_to_upright_s.unwrap() - 0.008).abs() < 1e-6, "{r:?}");
        assert!((r.time_to_restabilise_s.unwrap() - 0.128).abs() < 1e-6, "{r:?}");
        assert!((r.duration_s.unwrap() - 1.42).abs() < 1e-6, "{r:?}");
        assert!((r.window_s - 1.62).abs() < 1e-6, "{r:?}");
        // Saturated (here: rate above 5 rad/s) in the roll's 250 of the window's 406 ticks.
        assert!((r.saturated_fraction - 250.0 / 406.0).abs() < 1e-9, "{r:?}");
    }

    /// Upright and still falling at 0.5 m/s until the mission lands: the flip was handed over
    /// before the vehicle was back in hover — a failure — and the landing's descent is not
    /// counted.
    #[test]
    fn a_flip_handed_over_while_still_falling_fails_and_the_landing_is_not_counted() {
        let mut f = Flight::new();
        f.hover_then_roll()
            .fly(0.5, |s| At {
                z: 6.0 - 0.5 * s,
                vz: -0.5,
                ..hover_at(0.0, ROLLED, phase_ids::RECOVERY)
            })
            .fly(2.0, |s| At {
                z: 5.75 - 0.5 * s,
                vz: -0.5,
                ..hover_at(0.0, ROLLED, phase_ids::LAND)
            });
        let r = f.report();
        assert!(!r.completed);
        assert_eq!(r.failure, Some(FlipFailure::HandedOver));
        assert!(r.time_to_upright_s.is_some() && r.time_to_restabilise_s.is_none() && r.duration_s.is_none());
        assert!((r.altitude_loss_m - 0.248).abs() < 1e-9, "{r:?}");
        assert!((r.window_s - 1.796).abs() < 1e-6, "{r:?}");
    }

    /// Back in hover for 0.1 s, a sink at 0.3 m/s for 0.1 s, then hover: the flip ends with
    /// the hover that is held, and the sink is in the window.
    #[test]
    fn hover_must_be_held_for_0_2_s() {
        let mut f = Flight::new();
        f.hover_then_roll()
            .fly(0.1, |_| hover_at(6.0, ROLLED, phase_ids::RECOVERY))
            .fly(0.1, |s| At {
                z: 6.0 - 0.3 * s,
                vz: -0.3,
                ..hover_at(0.0, ROLLED, phase_ids::HOLD)
            })
            .fly(1.0, |_| hover_at(5.97, ROLLED, phase_ids::HOLD));
        let r = f.report();
        assert!(r.completed, "{r:?}");
        assert!((r.duration_s.unwrap() - 1.5).abs() < 1e-6, "{r:?}");
        assert!((r.altitude_loss_m - 0.03).abs() < 1e-9, "{r:?}");
    }

    /// The 0.2 s held are part of the window: a slow sink during them (|v| < 0.2 m/s) counts.
    #[test]
    fn a_sink_while_hover_is_held_is_counted() {
        let mut f = Flight::new();
        f.hover_then_roll().fly(1.0, |s| At {
            z: 6.0 - 0.15 * s,
            vz: -0.15,
            ..hover_at(0.0, ROLLED, phase_ids::HOLD)
        });
        let r = f.report();
        assert!(r.completed, "{r:?}");
        assert!((r.duration_s.unwrap() - 1.3).abs() < 1e-6, "{r:?}");
        assert!((r.altitude_loss_m - 0.03).abs() < 1e-9, "{r:?}");
    }

    /// A flip handed over without turning (e.g. its plan refused) and followed by a landing:
    /// a failure with that reason, and the landing is not counted as altitude lost in the flip.
    #[test]
    fn a_flip_that_never_turns_fails_with_its_reason() {
        let mut f = Flight::new();
        f.fly(0.1, |s| At {
            z: 6.0 - 0.2 * s,
            vz: -0.2,
            ..hover_at(0.0, 0.0, phase_ids::FLIP)
        })
        .fly(0.1, |_| hover_at(5.98, 0.0, phase_ids::RECOVERY))
        .fly(1.0, |_| hover_at(5.98, 0.0, phase_ids::HOLD))
        .fly(4.0, |s| At {
            z: 5.98 - 0.5 * s,
            vz: -0.5,
            ..hover_at(0.0, 0.0, phase_ids::LAND)
        });
        let r = f.report();
        assert!(!r.completed);
        assert_eq!(r.failure, Some(FlipFailure::NeverTurned));
        assert!((r.altitude_loss_m - 0.02).abs() < 1e-3, "{r:?}");
        assert!(r.rotation_s.is_none() && r.duration_s.is_none());
    }

    /// Still tumbling when the run ends: a failure; a flip that never started has no report.
    #[test]
    fn a_run_that_ends_mid_flip_fails_and_no_flip_no_report() {
        let mut f = Flight::new();
        f.hover_then_roll().fly(0.5, |s| At {
            roll: ROLLED + TURN_RAD * s,
            rate: TURN_RAD,
            ..hover_at(6.0, 0.0, phase_ids::RECOVERY)
        });
        assert_eq!(f.report().failure, Some(FlipFailure::RunEnded));
        let mut none = Flight::new();
        none.fly(1.0, |_| hover_at(6.0, 0.0, phase_ids::HOLD));
        assert!(none.tracker.report().is_none());
    }
}
