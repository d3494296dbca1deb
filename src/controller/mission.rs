//! The flight modes: a phase machine over the cascade — takeoff, hold, waypoints, flip
//! (prepare → flip → recovery), land with touchdown detection and disarm. Every transition is
//! on feedback (altitude reached, point reached and slow, rotation complete, upright with small
//! rates, no vertical motion while descending); timeouts exist only as failsafes.

use super::cascade::{Cascade, FlightState, PositionSetpoint};
use super::flip::{adaptive_gain, FlipExecutor};
use super::hold::flight_state;
use super::{ControlOutput, Controller};
use crate::math::attitude::{tilt, RollCounter};
use crate::math::Vec3;
use crate::messages::{health_bits, phase_ids, ActuatorMotors, FlightPhase, VehicleStateEstimate};
use crate::model::VehicleModel;
use crate::world::MissionConfig;

/// Thresholds of the transitions.
const ALTITUDE_TOLERANCE_M: f64 = 0.15;
const SLOW_M_S: f64 = 0.3;
const STILL_RAD_S: f64 = 0.3;
const UPRIGHT_TILT_RAD: f64 = 5.0 * std::f64::consts::PI / 180.0;
const UPRIGHT_RATE_RAD_S: f64 = 0.5;
const LAND_SPEED_M_S: f64 = 0.5;
/// Touchdown: no vertical motion for this long while commanding descent, s.
const TOUCHDOWN_S: f64 = 0.4;
/// Time constant of the hover command's low-pass before a flip, s.
const HOVER_COMMAND_TAU_S: f64 = 0.2;
/// Failsafe: a flip that has not finished after its planned duration plus this hands over.
const FLIP_TIMEOUT_MARGIN_S: f64 = 1.5;

#[derive(Debug, Clone, Copy, PartialEq)]
enum Phase {
    Takeoff,
    Hold {
        until_stable_for: f64,
    },
    Waypoint(usize),
    FlipPrepare,
    Flip {
        started: f64,
    },
    /// After the rotation; `flying` while the flip executor still flies its plan.
    Recovery {
        flying: bool,
    },
    Land,
    Disarmed,
}

/// The `mission` controller: the phase machine takeoff → hold → waypoints → flip-prepare → flip
/// → recovery → land → disarmed of the world's `[vehicles.mission]`, flown with the cascade, the
/// flip handed to a [`FlipExecutor`]. Phases change on feedback (altitude reached, settled,
/// rotation complete, upright, touchdown), never on time alone.
pub struct Mission {
    cascade: Cascade,
    cfg: MissionConfig,
    flip: Option<Box<dyn FlipExecutor>>,
    flip_duration: f64,
    phase: Phase,
    /// What comes after the current step, in order.
    plan: Vec<Step>,
    target: Vec3,
    yaw: f64,
    dt: f64,
    t: f64,
    stable_for: f64,
    still_for: f64,
    roll: RollCounter,
    hover_speed: f64,
    rotors: usize,
    max_speed: f64,
    ground_z: Option<f64>,
    /// Low-passed mean commanded ω² while steady before a flip, (rad/s)².
    hover_w2: Option<f64>,
    /// "Slow" for [`Self::stable`], m/s: [`SLOW_M_S`], or after a flip the flip report's hover
    /// speed, so the mission moves on only once the flip is over by the report's definition.
    slow_m_s: f64,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Step {
    Waypoint(usize),
    Flip,
    Land,
}

impl Mission {
    /// A mission for a vehicle starting at `start` (base link, world) with heading `yaw`;
    /// `flip` flies the flip step if the mission has one.
    pub fn new(
        model: &VehicleModel,
        gravity: f64,
        dt: f64,
        cfg: &MissionConfig,
        start: Vec3,
        yaw: f64,
        flip: Option<Box<dyn FlipExecutor>>,
    ) -> Self {
        let mut plan: Vec<Step> = (0..cfg.waypoints.len()).map(Step::Waypoint).collect();
        if cfg.flip.is_some() && flip.is_some() {
            plan.push(Step::Flip);
        }
        if cfg.land {
            plan.push(Step::Land);
        }
        plan.reverse();
        let phase = match cfg.takeoff_altitude {
            Some(_) => Phase::Takeoff,
            None => Phase::Hold {
                until_stable_for: cfg.hold_s,
            },
        };
        let target = match cfg.takeoff_altitude {
            Some(h) => start + Vec3::new(0.0, 0.0, h),
            None => start,
        };
        Mission {
            cascade: Cascade::new(model, gravity, dt),
            flip_duration: cfg.flip.as_ref().map(|f| f.duration_s).unwrap_or(1.0),
            cfg: cfg.clone(),
            flip,
            phase,
            plan,
            target,
            yaw,
            dt,
            t: 0.0,
            stable_for: 0.0,
            still_for: 0.0,
            roll: RollCounter::default(),
            hover_speed: model.hover_speed(gravity),
            rotors: model.rotors.len(),
            max_speed: model
                .rotors
                .iter()
                .map(|r| r.max_speed_rad_s)
                .fold(f64::INFINITY, f64::min),
            ground_z: cfg.takeoff_altitude.map(|_| start.z),
            hover_w2: None,
            slow_m_s: SLOW_M_S,
        }
    }

    fn next_step(&mut self, s: &FlightState) {
        self.stable_for = 0.0;
        self.slow_m_s = SLOW_M_S;
        self.phase = match self.plan.pop() {
            Some(Step::Waypoint(i)) => {
                self.target = Vec3::from(self.cfg.waypoints[i]);
                Phase::Waypoint(i)
            }
            Some(Step::Flip) => {
                let z = self
                    .cfg
                    .flip
                    .as_ref()
                    .and_then(|f| f.altitude)
                    .unwrap_or(s.position_w.z + 2.0);
                self.target = Vec3::new(s.position_w.x, s.position_w.y, z);
                Phase::FlipPrepare
            }
            Some(Step::Land) => {
                self.target = s.position_w;
                self.still_for = 0.0;
                Phase::Land
            }
            None => {
                self.target = s.position_w;
                Phase::Hold {
                    until_stable_for: f64::INFINITY,
                }
            }
        };
    }

    fn stable(&self, s: &FlightState) -> bool {
        s.velocity_w.norm() < self.slow_m_s
            && s.omega_b.norm() < STILL_RAD_S
            && (s.position_w - self.target).norm() < self.cfg.acceptance_radius.max(ALTITUDE_TOLERANCE_M)
    }

    fn hold(&mut self, s: &FlightState) -> super::mixer::Mix {
        self.cascade.position(
            &PositionSetpoint {
                position_w: self.target,
                velocity_ff_w: Vec3::zeros(),
                yaw: self.yaw,
            },
            s,
        )
    }

    fn phase_id(&self) -> (u32, u32) {
        match self.phase {
            Phase::Takeoff => (phase_ids::TAKEOFF, 0),
            Phase::Hold { .. } => (phase_ids::HOLD, 0),
            Phase::Waypoint(i) => (phase_ids::WAYPOINT, i as u32),
            Phase::FlipPrepare => (phase_ids::FLIP_PREPARE, 0),
            Phase::Flip { .. } => (phase_ids::FLIP, 0),
            Phase::Recovery { .. } => (phase_ids::RECOVERY, 0),
            Phase::Land => (phase_ids::LAND, 0),
            Phase::Disarmed => (phase_ids::DISARMED, 0),
        }
    }
}

impl Controller for Mission {
    fn update(&mut self, e: &VehicleStateEstimate) -> ControlOutput {
        let stamp = e.stamp;
        self.t = stamp.time_ns as f64 * 1e-9;
        let mut phase_msg = FlightPhase {
            stamp,
            ..Default::default()
        };
        if e.health & health_bits::VALID == 0 && self.phase != Phase::Disarmed {
            self.cascade.reset();
            let (p, w) = self.phase_id();
            phase_msg.phase = p;
            phase_msg.waypoint = w;
            let idle = if self.ground_z.is_some() && self.phase == Phase::Takeoff {
                0.0
            } else {
                self.hover_speed
            };
            return ControlOutput {
                motors: ActuatorMotors::new(stamp, &vec![idle; self.rotors], true),
                phase: Some(phase_msg),
            };
        }
        let s = flight_state(e);
        let rolled = self.roll.update(&s.q_wb);
        let mut armed = true;
        let mix = match self.phase {
            Phase::Takeoff => {
                if (s.position_w.z - self.target.z).abs() < ALTITUDE_TOLERANCE_M && s.velocity_w.norm() < SLOW_M_S {
                    self.phase = Phase::Hold {
                        until_stable_for: self.cfg.hold_s,
                    };
                }
                self.hold(&s)
            }
            Phase::Hold { until_stable_for } => {
                self.stable_for = if self.stable(&s) {
                    self.stable_for + self.dt
                } else {
                    0.0
                };
                if self.stable_for >= until_stable_for {
                    self.next_step(&s);
                }
                self.hold(&s)
            }
            Phase::Waypoint(_) => {
                if (s.position_w - self.target).norm() < self.cfg.acceptance_radius && s.velocity_w.norm() < SLOW_M_S {
                    self.phase = Phase::Hold {
                        until_stable_for: self.cfg.hold_s,
                    };
                }
                self.hold(&s)
            }
            Phase::FlipPrepare => {
                self.stable_for = if self.stable(&s) && tilt(&s.q_wb) < UPRIGHT_TILT_RAD {
                    self.stable_for + self.dt
                } else {
                    0.0
                };
                let mix = self.hold(&s);
                // What hovering takes, over the steady hold (the flip plans on it).
                let w2 = mix.speeds.iter().map(|w| w * w).sum::<f64>() / mix.speeds.len().max(1) as f64;
                self.hover_w2 = match (self.stable_for > 0.0, self.hover_w2) {
                    (true, Some(prev)) => Some(prev + (w2 - prev) * (self.dt / HOVER_COMMAND_TAU_S).min(1.0)),
                    (true, None) => Some(w2),
                    (false, _) => None,
                };
                if self.stable_for >= 0.5 {
                    if let Some(f) = self.flip.as_mut() {
                        if let Some(w2) = self.hover_w2 {
                            f.hover_command(w2);
                        }
                        f.begin(&s, self.t);
                    }
                    self.roll.reset(&s.q_wb);
                    self.phase = Phase::Flip { started: self.t };
                }
                mix
            }
            Phase::Flip { started } => {
                let f = self.flip.as_mut().expect("a flip step has an executor");
                let step = f.step(&s, self.t, rolled);
                phase_msg.adaptive_gain = step.adaptive_gain;
                phase_msg.solve_time_us = step.solve_time_us;
                phase_msg.iterations = step.iterations;
                if phase_msg.adaptive_gain == 0.0 {
                    phase_msg.adaptive_gain = adaptive_gain(1.0, self.t - started, self.flip_duration, rolled);
                }
                let timed_out = self.t - started > self.flip_duration + FLIP_TIMEOUT_MARGIN_S;
                if step.rotation_complete || timed_out {
                    self.slow_m_s = crate::record::flip::HOVER_SPEED_M_S;
                    self.phase = Phase::Recovery {
                        flying: !step.done && !timed_out,
                    };
                    // The velocity integral is the hover's from before the flip (the cascade did
                    // not fly it): the thrust this vehicle needs, kept for the hold after it.
                    self.cascade.reset_rates();
                }
                super::mixer::Mix {
                    speeds: step.speeds,
                    saturated: step.saturated,
                }
            }
            Phase::Recovery { flying: true } => {
                let f = self.flip.as_mut().expect("a flip step has an executor");
                let step = f.step(&s, self.t, rolled);
                phase_msg.solve_time_us = step.solve_time_us;
                phase_msg.iterations = step.iterations;
                if tilt(&s.q_wb) < UPRIGHT_TILT_RAD
                    && s.omega_b.norm() < UPRIGHT_RATE_RAD_S
                    && s.velocity_w.norm() < SLOW_M_S
                {
                    self.target = s.position_w;
                    self.phase = Phase::Hold {
                        until_stable_for: self.cfg.hold_s,
                    };
                } else if step.done {
                    self.phase = Phase::Recovery { flying: false };
                }
                super::mixer::Mix {
                    speeds: step.speeds,
                    saturated: step.saturated,
                }
            }
            Phase::Recovery { flying: false } => {
                // Level out and brake where we are; the altitude target is kept.
                self.target.x = s.position_w.x;
                self.target.y = s.position_w.y;
                if tilt(&s.q_wb) < UPRIGHT_TILT_RAD && s.omega_b.norm() < UPRIGHT_RATE_RAD_S {
                    self.target = s.position_w;
                    self.phase = Phase::Hold {
                        until_stable_for: self.cfg.hold_s,
                    };
                }
                let sp = PositionSetpoint {
                    position_w: self.target,
                    velocity_ff_w: Vec3::zeros(),
                    yaw: self.yaw,
                };
                self.cascade.velocity(
                    &Vec3::new(0.0, 0.0, (sp.position_w.z - s.position_w.z).clamp(-1.0, 1.0)),
                    self.yaw,
                    &s,
                )
            }
            Phase::Land => {
                // Descend at a fixed rate; touchdown when the vehicle stops moving down.
                let v_d = Vec3::new(
                    (self.target.x - s.position_w.x) * 0.5,
                    (self.target.y - s.position_w.y) * 0.5,
                    -LAND_SPEED_M_S,
                );
                self.still_for = if s.velocity_w.z.abs() < 0.1 {
                    self.still_for + self.dt
                } else {
                    0.0
                };
                if self.still_for >= TOUCHDOWN_S {
                    self.phase = Phase::Disarmed;
                }
                self.cascade.velocity(&v_d, self.yaw, &s)
            }
            Phase::Disarmed => {
                armed = false;
                super::mixer::Mix {
                    speeds: vec![0.0; self.rotors],
                    saturated: false,
                }
            }
        };
        let (p, w) = self.phase_id();
        phase_msg.phase = p;
        phase_msg.waypoint = w;
        phase_msg.target_m = self.target.into();
        phase_msg.cumulative_roll_rad = if matches!(self.phase, Phase::Flip { .. } | Phase::Recovery { .. }) {
            rolled
        } else {
            0.0
        };
        let saturated = mix.saturated || mix.speeds.iter().any(|w| *w <= 0.0 || *w >= self.max_speed);
        phase_msg.flags = saturated as u32;
        ControlOutput {
            motors: ActuatorMotors::new(stamp, &mix.speeds, armed),
            phase: Some(phase_msg),
        }
    }
}
