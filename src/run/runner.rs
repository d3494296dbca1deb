//! The world side of a run: the physics [`Sim`] plus every vehicle's [`SensorSuite`], advanced
//! one control tick at a time. Both `rotorsim run` (one process) and `rotorsim world` (the world
//! process of `sitl`) drive this same type, which is why their results are bit-identical.

use rayon::prelude::*;
use thiserror::Error;

use crate::messages::{clock_flags, motor_flags, ActuatorMotors, SensorFrame};
use crate::sensors::{SensorConfigError, SensorSuite, VehicleTruth};
use crate::sim::{Sim, SimError, StepOutcome};
use crate::world::WorldModel;

/// Why a run (in one process, as a SITL process, or under a bridge) failed.
#[derive(Debug, Error)]
pub enum RunError {
    /// The world could not be built or was driven wrongly.
    #[error(transparent)]
    Sim(#[from] SimError),
    #[error("vehicle {vehicle}: {error}")]
    Sensors { vehicle: String, error: SensorConfigError },
    #[error("vehicle {vehicle}: motor command for tick {got}, expected tick {expected}")]
    WrongTick { vehicle: String, expected: u64, got: u64 },
    #[error("vehicle {vehicle} diverged (non-finite state) at t = {t_s} s")]
    Diverged { vehicle: String, t_s: f64 },
    /// A vehicle asks for something its estimator or controller cannot do.
    #[error("vehicle {vehicle}: {source}")]
    Component {
        vehicle: String,
        #[source]
        source: ComponentError,
    },
    #[error("{components} estimator/controller pairs for a world of {vehicles} vehicles")]
    ComponentCount { components: usize, vehicles: usize },
    /// A model mismatch (batch variation) that makes the model invalid.
    #[error("vehicle {vehicle}: mismatch {}: {}", .error.field, .error.message)]
    Mismatch {
        vehicle: String,
        error: crate::model::OverrideError,
    },
    /// Something this build of rotorsim leaves out (a Cargo feature).
    #[error("{0} needs rotorsim built with the `{1}` feature")]
    Unsupported(&'static str, &'static str),
    #[error(transparent)]
    Transport(#[from] crate::transport::TransportError),
    /// The lockstep between processes broke (a peer died, stalled or left).
    #[error(transparent)]
    Lockstep(#[from] LockstepError),
    /// A vehicle file named by a run option (a batch condition's vehicle) could not be loaded.
    #[error(transparent)]
    Vehicle(Box<crate::model::ModelError>),
    /// A world made from another (a batch variation) is not valid.
    #[error(transparent)]
    World(#[from] crate::world::WorldError),
    /// A record (log, summary) could not be written.
    #[error("{}: {source}", .path.display())]
    Io {
        path: std::path::PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// The MCAP recording or the live view failed.
    #[error(transparent)]
    Record(#[from] crate::record::RecordError),
    /// A one-process run was asked to stop (Ctrl-C, SIGTERM) before its end; its records up to
    /// then are complete.
    #[error("interrupted at t = {t_s:.3} s (the log and recording up to then are complete)")]
    Interrupted { t_s: f64 },
    /// A vehicle's estimator never gave a valid estimate, so its controller flew blind.
    #[error("vehicle {vehicle}: the {estimator} estimator gave no valid estimate in {ticks} ticks (never aligned): the vehicle flew open loop")]
    NoValidEstimate {
        vehicle: String,
        estimator: String,
        ticks: u64,
    },
}

/// Why an estimator or controller cannot fly a vehicle.
#[derive(Debug, Error)]
pub enum ComponentError {
    #[error(
        "thrust/weight is {thrust_to_weight:.3}: the `{controller}` controller cannot fly a vehicle that cannot hover"
    )]
    CannotHover {
        controller: &'static str,
        thrust_to_weight: f64,
    },
    #[error("iLQR flip: {0}")]
    Flip(#[from] crate::controller::ilqr::IlqrError),
}

/// How the lockstep between the SITL processes broke: each names the process or vehicle.
#[derive(Debug, Error)]
pub enum LockstepError {
    #[error("timed out after {} s waiting for {waiting_for}", .after.as_secs())]
    ConnectTimeout {
        waiting_for: String,
        after: std::time::Duration,
    },
    #[error("tick {tick}: the clock arrived without odometry")]
    MissingOdometry { tick: u64 },
    #[error("tick {tick}: sensors {announced:#x} announced, {received:#x} received")]
    MissingSensors { tick: u64, announced: u32, received: u32 },
    #[error("tick {tick}: no estimate for {vehicle} within {:.1} s although its controller answered", .timeout.as_secs_f64())]
    MissingEstimate {
        tick: u64,
        vehicle: String,
        timeout: std::time::Duration,
    },
    #[error("process {process} (pid {pid}) died; no motor command for tick {tick}")]
    PeerDied { process: String, pid: u32, tick: u64 },
    /// A process of the lockstep chain stopped answering (stopped by a signal, hung, or too
    /// slow): named by the message of its that is missing, which the waiting process can tell
    /// apart from one upstream of it.
    #[error("{process} ({}) stopped answering: no {missing} for tick {tick} within {:.3} s", describe_process(*.pid, *.stopped), .timeout.as_secs_f64())]
    Stalled {
        /// "the controller of quad", "the estimator of quad", "the world", "observer 2".
        process: String,
        /// Its process id, if it is still alive.
        pid: Option<u32>,
        /// It is stopped (SIGSTOP, Ctrl-Z) rather than running.
        stopped: bool,
        /// The message it did not send ("motor command", "estimate", "clock", "ack").
        missing: &'static str,
        tick: u64,
        timeout: std::time::Duration,
    },
    /// Lossless observers did not all acknowledge a tick in time.
    #[error("tick {tick}: {} of {expected} lossless observer(s) sent no ack within {:.3} s", .expected - .acked, .timeout.as_secs_f64())]
    ObserversLate {
        tick: u64,
        acked: usize,
        expected: usize,
        timeout: std::time::Duration,
    },
    /// SIGINT, SIGTERM or SIGHUP asked this process to stop.
    #[error("interrupted by {}", crate::transport::signals::name(*.signal))]
    Interrupted { signal: i32 },
    #[error("the world process is gone")]
    WorldGone,
    #[error("no world process in this instance: start `rotorsim world` with the same --instance first")]
    NoWorld,
    #[error("no tick for {} s", .after.as_secs())]
    Silent { after: std::time::Duration },
}

/// "pid 4711, stopped", "pid 4711" or "not running".
fn describe_process(pid: Option<u32>, stopped: bool) -> String {
    match (pid, stopped) {
        (Some(p), true) => format!("pid {p}, stopped"),
        (Some(p), false) => format!("pid {p}"),
        (None, _) => "not running".into(),
    }
}

/// From this many vehicles on, per-vehicle work (sensor sampling here, estimators and
/// controllers in [`super::run_in_process`]) is spread over rayon's threads: below it the
/// hand-over costs more than it saves. Results are the same either way.
pub const PARALLEL_VEHICLES: usize = 4;

pub struct WorldRunner {
    sim: Sim,
    /// Contacts that began during the last advance.
    contacts: Vec<crate::sim::ContactEvent>,
    suites: Vec<SensorSuite>,
    tick: u64,
    control_steps: u64,
    end_tick: u64,
}

fn truth(sim: &Sim, v: usize) -> VehicleTruth<'_> {
    let vehicle = sim.vehicle(v).expect("the runner only asks for its world's vehicles");
    let s = vehicle.state();
    VehicleTruth {
        position_w: s.position_w,
        velocity_w: s.velocity_w,
        q_wb: s.q_wb,
        omega_b: s.omega_b,
        accel_w: vehicle.last_step_accel_w(),
        rotor_speeds: vehicle.rotor_speeds(),
        failed: vehicle.rotor_failed(),
    }
}

impl WorldRunner {
    pub fn new(world: WorldModel) -> Result<Self, RunError> {
        let control_steps = world.sitl().control_steps;
        let end_tick = world.duration_ticks().div_ceil(control_steps);
        let sim = Sim::new(world)?;
        let w = sim.world();
        let mut suites = Vec::new();
        for (i, v) in w.vehicles().iter().enumerate() {
            let mut suite = SensorSuite::new(
                &v.sensors,
                w.seed(),
                &v.name,
                w.dt_ns(),
                control_steps,
                w.gravity_w(),
                v.pose.rotation,
            )
            .map_err(|error| RunError::Sensors {
                vehicle: v.name.clone(),
                error,
            })?;
            suite.sample(0, &truth(&sim, i), &|o, d, max| sim.cast_ray(o, d, max, Some(i)));
            suites.push(suite);
        }
        Ok(WorldRunner {
            sim,
            contacts: Vec::new(),
            suites,
            tick: 0,
            control_steps,
            end_tick,
        })
    }

    pub fn sim(&self) -> &Sim {
        &self.sim
    }

    pub fn world(&self) -> &WorldModel {
        self.sim.world()
    }

    /// Current control tick.
    pub fn tick(&self) -> u64 {
        self.tick
    }

    /// Last tick of the scenario (its frame carries the END flag).
    pub fn end_tick(&self) -> u64 {
        self.end_tick
    }

    pub fn finished(&self) -> bool {
        self.tick >= self.end_tick
    }

    /// The sensor frame of `vehicle` for the current tick.
    pub fn frame(&mut self, vehicle: usize) -> SensorFrame {
        let mut f = self.suites[vehicle].frame(self.tick, &truth(&self.sim, vehicle));
        if self.finished() {
            f.clock.flags |= clock_flags::END;
        }
        f
    }

    /// The sensor frames of every vehicle for the current tick (in parallel from
    /// [`PARALLEL_VEHICLES`] on; the same frames as [`WorldRunner::frame`] one by one).
    pub fn frames(&mut self) -> Vec<SensorFrame> {
        let (tick, end) = (self.tick, self.finished());
        let sim = &self.sim;
        let frame = |(i, suite): (usize, &mut SensorSuite)| {
            let mut f = suite.frame(tick, &truth(sim, i));
            if end {
                f.clock.flags |= clock_flags::END;
            }
            f
        };
        if self.suites.len() >= PARALLEL_VEHICLES {
            self.suites.par_iter_mut().enumerate().map(frame).collect()
        } else {
            self.suites.iter_mut().enumerate().map(frame).collect()
        }
    }

    /// True IMU biases of a vehicle now (accelerometer, gyroscope), for estimator evaluation.
    pub fn true_imu_biases(&self, vehicle: usize) -> (crate::math::Vec3, crate::math::Vec3) {
        self.suites[vehicle].imu_biases()
    }

    /// Latches a vehicle's motor command for the current tick. A command without the
    /// [`motor_flags::ARMED`] bit commands every rotor to zero, whatever its speeds say (the
    /// contract of `ActuatorMotors.flags` in docs/messages.md).
    pub fn apply(&mut self, vehicle: usize, cmd: &ActuatorMotors) -> Result<(), RunError> {
        if cmd.stamp.tick != self.tick {
            let name = self.world().vehicles()[vehicle].name.clone();
            return Err(RunError::WrongTick {
                vehicle: name,
                expected: self.tick,
                got: cmd.stamp.tick,
            });
        }
        let commands = cmd.commands();
        if cmd.flags & motor_flags::ARMED == 0 {
            let stopped = [0.0; crate::messages::MAX_ROTORS];
            self.sim.set_motor_commands(vehicle, &stopped[..commands.len()])?;
        } else {
            self.sim.set_motor_commands(vehicle, commands)?;
        }
        Ok(())
    }

    /// Contacts that began during the last [`WorldRunner::advance`].
    pub fn contacts(&self) -> &[crate::sim::ContactEvent] {
        &self.contacts
    }

    /// Physics steps to the next tick, sampling the sensors after each.
    pub fn advance(&mut self) -> Result<(), RunError> {
        self.contacts.clear();
        for _ in 0..self.control_steps {
            if let StepOutcome::Diverged { vehicle } = self.sim.step() {
                let name = self.world().vehicles()[vehicle].name.clone();
                return Err(RunError::Diverged {
                    vehicle: name,
                    t_s: self.sim.time_s(),
                });
            }
            self.contacts.extend_from_slice(self.sim.contact_events());
            let step = self.sim.tick();
            let sim = &self.sim;
            let sample = |(i, suite): (usize, &mut SensorSuite)| {
                suite.sample(step, &truth(sim, i), &|o, d, max| sim.cast_ray(o, d, max, Some(i)));
            };
            // Each vehicle's sensors are its own (their noise streams too): in parallel or not,
            // the samples are the same.
            if self.suites.len() >= PARALLEL_VEHICLES {
                self.suites.par_iter_mut().enumerate().for_each(sample);
            } else {
                self.suites.iter_mut().enumerate().for_each(sample);
            }
        }
        self.tick += 1;
        Ok(())
    }
}
