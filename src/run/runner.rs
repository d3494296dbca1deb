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
    /// A vehicle's sensor configuration cannot be sampled at this world's rates.
    #[error("vehicle {vehicle}: {error}")]
    Sensors {
        /// The vehicle's name.
        vehicle: String,
        /// Which sensor setting is wrong, and why.
        error: SensorConfigError,
    },
    /// A motor command was stamped with another tick than the one the world is at (a
    /// controller that answered late, early or twice).
    #[error("vehicle {vehicle}: motor command for tick {got}, expected tick {expected}")]
    WrongTick {
        /// The vehicle's name.
        vehicle: String,
        /// The tick the world is at.
        expected: u64,
        /// The tick the command carried.
        got: u64,
    },
    /// A vehicle's state became NaN or infinite: the run cannot go on.
    #[error("vehicle {vehicle} diverged (non-finite state) at t = {t_s} s")]
    Diverged {
        /// The vehicle's name.
        vehicle: String,
        /// Simulated time of the step that diverged, s.
        t_s: f64,
    },
    /// A vehicle asks for something its estimator or controller cannot do.
    #[error("vehicle {vehicle}: {source}")]
    Component {
        /// The vehicle's name.
        vehicle: String,
        /// What the component cannot do.
        #[source]
        source: ComponentError,
    },
    /// A one-process run was given a different number of estimator/controller pairs than the
    /// world has vehicles.
    #[error("{components} estimator/controller pairs for a world of {vehicles} vehicles")]
    ComponentCount {
        /// Pairs given.
        components: usize,
        /// Vehicles in the world.
        vehicles: usize,
    },
    /// A model mismatch (batch variation) that makes the model invalid.
    #[error("vehicle {vehicle}: mismatch {}: {}", .error.field, .error.message)]
    Mismatch {
        /// The vehicle's name.
        vehicle: String,
        /// Which override, and why the model it gives is invalid.
        error: crate::model::OverrideError,
    },
    /// Something this build of rotorsim leaves out (a Cargo feature).
    #[error("{0} needs rotorsim built with the `{1}` feature")]
    Unsupported(&'static str, &'static str),
    /// The shared-memory transport failed (a SITL process or an observer).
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
        /// The file.
        path: std::path::PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// The MCAP recording or the live view failed.
    #[error(transparent)]
    Record(#[from] crate::record::RecordError),
    /// A one-process run was asked to stop (Ctrl-C, SIGTERM) before its end; its records up to
    /// then are complete.
    #[error("interrupted at t = {t_s:.3} s (the log and recording up to then are complete)")]
    Interrupted {
        /// Simulated time at which it stopped, s.
        t_s: f64,
    },
    /// A vehicle's estimator never gave a valid estimate, so its controller flew blind.
    #[error("vehicle {vehicle}: the {estimator} estimator gave no valid estimate in {ticks} ticks (never aligned): the vehicle flew open loop")]
    NoValidEstimate {
        /// The vehicle's name.
        vehicle: String,
        /// The estimator's name (`ekf`, `dead-reckoning`, …).
        estimator: String,
        /// Ticks flown.
        ticks: u64,
    },
}

/// Why an estimator or controller cannot fly a vehicle.
#[derive(Debug, Error)]
pub enum ComponentError {
    /// A controller that needs to hover was given a vehicle whose rotors cannot lift it.
    #[error(
        "thrust/weight is {thrust_to_weight:.3}: the `{controller}` controller cannot fly a vehicle that cannot hover"
    )]
    CannotHover {
        /// The controller's name (`mission`, `hold`, …).
        controller: &'static str,
        /// The vehicle's maximum upright thrust over its weight (below 1).
        thrust_to_weight: f64,
    },
    /// The iLQR flip could not be set up or planned for this vehicle.
    #[error("iLQR flip: {0}")]
    Flip(#[from] crate::controller::ilqr::IlqrError),
}

/// How the lockstep between the SITL processes broke: each names the process or vehicle.
#[derive(Debug, Error)]
pub enum LockstepError {
    /// The peers a process needs (subscribers, the world's services) did not appear in time.
    #[error("timed out after {} s waiting for {waiting_for}", .after.as_secs())]
    ConnectTimeout {
        /// What it waited for ("the estimator and controller of quad", "every controller's
        /// wake-up notifier", …).
        waiting_for: String,
        /// How long it waited.
        after: std::time::Duration,
    },
    /// A tick's clock arrived but its ground truth did not (the world publishes both).
    #[error("tick {tick}: the clock arrived without odometry")]
    MissingOdometry {
        /// The tick.
        tick: u64,
    },
    /// A tick's clock announced sensor messages that did not all arrive.
    #[error("tick {tick}: sensors {announced:#x} announced, {received:#x} received")]
    MissingSensors {
        /// The tick.
        tick: u64,
        /// [`sensor_bits`](crate::messages::sensor_bits) the clock announced.
        announced: u32,
        /// [`sensor_bits`](crate::messages::sensor_bits) of the messages received.
        received: u32,
    },
    /// A vehicle's controller answered a tick but its estimate (which the world records) never
    /// came.
    #[error("tick {tick}: no estimate for {vehicle} within {:.1} s although its controller answered", .timeout.as_secs_f64())]
    MissingEstimate {
        /// The tick.
        tick: u64,
        /// The vehicle's name.
        vehicle: String,
        /// How long the world waited for it.
        timeout: std::time::Duration,
    },
    /// A process of the instance died while the world waited for a motor command.
    #[error("process {process} (pid {pid}) died; no motor command for tick {tick}")]
    PeerDied {
        /// Its node name (`estimator-quad`, `controller-quad`, …).
        process: String,
        /// The process id it had.
        pid: u32,
        /// The tick the world was waiting on.
        tick: u64,
    },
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
        /// The tick it did not answer.
        tick: u64,
        /// How long the waiting process waited for it.
        timeout: std::time::Duration,
    },
    /// Lossless observers did not all acknowledge a tick in time.
    #[error("tick {tick}: {} of {expected} lossless observer(s) sent no ack within {:.3} s", .expected - .acked, .timeout.as_secs_f64())]
    ObserversLate {
        /// The tick.
        tick: u64,
        /// Observers that acknowledged it.
        acked: usize,
        /// Observers the world waits for (`--observers`).
        expected: usize,
        /// How long it waited.
        timeout: std::time::Duration,
    },
    /// SIGINT, SIGTERM or SIGHUP asked this process to stop.
    #[error("interrupted by {}", crate::transport::signals::name(*.signal))]
    Interrupted {
        /// The signal number.
        signal: i32,
    },
    /// A peer (estimator, controller) saw the world process it was serving disappear.
    #[error("the world process is gone")]
    WorldGone,
    /// A peer started on an instance where no world process appeared within the start grace.
    #[error("no world process in this instance: start `rotorsim world` with the same --instance first")]
    NoWorld,
    /// A peer got no first tick although the world is alive (it waits for something else).
    #[error("no tick for {} s", .after.as_secs())]
    Silent {
        /// How long the peer waited.
        after: std::time::Duration,
    },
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

/// The world side of a run: the [`Sim`] and every vehicle's [`SensorSuite`], advanced one
/// control tick at a time. Per tick: [`WorldRunner::frame`]s out, [`WorldRunner::apply`] each
/// vehicle's command, [`WorldRunner::advance`]; repeat until [`WorldRunner::finished`].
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
    /// Builds the simulation and the sensor suites of `world` and samples tick 0, so the first
    /// frames are ready. An invalid vehicle or sensor configuration is an error naming it.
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

    /// The simulation (read-only: the runner alone steps it).
    pub fn sim(&self) -> &Sim {
        &self.sim
    }

    /// The world being run.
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

    /// The scenario's last tick has been reached: its frames carry the END flag, and no further
    /// [`WorldRunner::advance`] is due.
    pub fn finished(&self) -> bool {
        self.tick >= self.end_tick
    }

    /// The sensor frame of `vehicle` for the current tick; `None` for a vehicle the world does
    /// not have.
    pub fn frame(&mut self, vehicle: usize) -> Option<SensorFrame> {
        let end = self.finished();
        let suite = self.suites.get_mut(vehicle)?;
        let mut f = suite.frame(self.tick, &truth(&self.sim, vehicle));
        if end {
            f.clock.flags |= clock_flags::END;
        }
        Some(f)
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

    /// True IMU biases of a vehicle now (accelerometer, gyroscope), for estimator evaluation;
    /// `None` for a vehicle the world does not have.
    pub fn true_imu_biases(&self, vehicle: usize) -> Option<(crate::math::Vec3, crate::math::Vec3)> {
        self.suites.get(vehicle).map(|s| s.imu_biases())
    }

    /// Latches a vehicle's motor command for the current tick. A command without the
    /// [`motor_flags::ARMED`] bit commands every rotor to zero, whatever its speeds say (the
    /// contract of `ActuatorMotors.flags` in docs/messages.md).
    pub fn apply(&mut self, vehicle: usize, cmd: &ActuatorMotors) -> Result<(), RunError> {
        let Some(spec) = self.world().vehicles().get(vehicle) else {
            return Err(RunError::Sim(crate::sim::SimError::NoVehicle(vehicle)));
        };
        if cmd.stamp.tick != self.tick {
            let name = spec.name.clone();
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
