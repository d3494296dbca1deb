//! The lockstep server: PX4 connects over TCP, the world steps one IMU period per exchange,
//! the bridge sends that period's `HIL_SENSOR` (plus `HIL_GPS` when the GPS model delivers a
//! fix and `HIL_STATE_QUATERNION` at the rate PX4 asks for), and waits for PX4's
//! `HIL_ACTUATOR_CONTROLS` answering it before it steps again.
//!
//! PX4's clock stands at 0 until the first `HIL_SENSOR` and it answers only once its outputs
//! run (60–80 ms of its time later), so each connection starts **free-running**: the world
//! steps at `free_run_speed` × real time (1 by default, as Gazebo does before lockstep starts)
//! without waiting. The first `HIL_ACTUATOR_CONTROLS` switches to **lockstep**: every step waits
//! for the answer whose `time_usec` is that step's (answers to earlier free-running steps may
//! still arrive first; they are applied in order and counted as late). Nothing paces the
//! lockstep phase: it runs as fast as PX4 and the world compute.
//!
//! Per connection:
//! - the first message must come from PX4's system id (instance + 1): another system id, no
//!   MAVLink within `timeout`, or bytes that are not MAVLink close it with one line;
//! - no answer within `timeout` in lockstep: the run fails (a stalled PX4);
//! - PX4 closing the connection: one line; the bridge waits `timeout` for PX4 to reconnect
//!   (a restarted PX4, whose clock starts over at the world's time) and ends cleanly otherwise;
//! - a control that is NaN or outside 0..1: one line (the first few), the nearest valid value.
//!
//! The world is never reset or rewound; the recording is finished like a `run`'s on every path.

use std::net::{SocketAddr, TcpListener, TcpStream};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use mavlink::dialects::common::{MavCmd, MavMessage, MavModeFlag};
use mavlink::MavHeader;
use thiserror::Error;

use super::controls::ControlMap;
use super::hil;
use super::link::{Link, Received};
use crate::bridge::ardupilot::mapping::MappingError;
use crate::bridge::{RefusedSetting, SocketError};
use crate::controller::ControlOutput;
use crate::estimator::Estimator;
use crate::estimator::GroundTruth;
use crate::math::Vec3;
use crate::messages::{phase_ids, ActuatorMotors, FlightPhase, SensorFrame, Stamp};
use crate::record::CycleTimes;
use crate::record::{LockstepStats, RunSummary};
use crate::run::{RecordPaths, Recorder};
use crate::run::{RunError, WorldRunner};
use crate::sensors::Home;
use crate::world::WorldModel;

/// PX4 instance N connects to TCP port 4560 + N.
pub const DEFAULT_PORT: u16 = 4560;
/// How long a receive waits before the loop looks at the clock and the stop flag.
const POLL: Duration = Duration::from_millis(20);
/// Faults of one kind reported one by one before they are only counted.
const SHOWN: u64 = 10;
/// Messages kept in the report.
const MESSAGES_KEPT: usize = 200;
/// MAVLink id of HIL_STATE_QUATERNION (PX4 asks for it with MAV_CMD_SET_MESSAGE_INTERVAL).
const HIL_STATE_QUATERNION_ID: f32 = 115.0;
/// PX4's request: HIL_STATE_QUATERNION every 5 ms.
const DEFAULT_STATE_INTERVAL_US: f64 = 5_000.0;
/// PX4's inner loop runs at most `IMU_GYRO_RATEMAX` (800 Hz for multicopters): a faster IMU
/// would leave HIL_SENSOR messages unanswered, which in lockstep is a deadlock.
pub const MAX_IMU_RATE_HZ: f64 = 800.0;

/// How the PX4 bridge listens and runs (the `rotorsim px4` flags as a value).
#[derive(Debug, Clone)]
pub struct BridgeOptions {
    /// Address to listen on; None: 127.0.0.1:(4560 + instance).
    pub bind: Option<SocketAddr>,
    /// PX4 instance (`px4 -i N`): port 4560 + N, system id N + 1, vehicle N by default.
    pub instance: u32,
    /// Vehicle PX4 flies (default: vehicle number `instance`); the others hold their commands.
    pub vehicle: Option<String>,
    /// PX4's system id; None: instance + 1 (PX4's SITL start-up sets `MAV_SYS_ID` so).
    pub system_id: Option<u8>,
    /// Wall time allowed for PX4's first message, for each answer in lockstep, and for a
    /// reconnection after PX4 has gone, s.
    pub timeout_s: f64,
    /// Stop after this much simulated time, s; None: only when PX4 goes or on request.
    pub duration_s: Option<f64>,
    /// Pace of the free-running start, × real time.
    pub free_run_speed: f64,
    /// Set from outside (signal handler, test) to stop at the next poll.
    pub stop: Option<Arc<AtomicBool>>,
    /// Print messages to stderr as they happen (they are in the report either way).
    pub echo: bool,
}

impl Default for BridgeOptions {
    fn default() -> Self {
        BridgeOptions {
            bind: None,
            instance: 0,
            vehicle: None,
            system_id: None,
            timeout_s: 10.0,
            duration_s: None,
            free_run_speed: 1.0,
            stop: None,
            echo: false,
        }
    }
}

/// Why the PX4 bridge could not start or did not finish; each message is one line for the user.
#[derive(Debug, Error)]
pub enum BridgeError {
    /// The world, vehicle or options cannot be served (user input).
    #[error(transparent)]
    Config(#[from] RefusedSetting),
    /// The vehicle's rotors cannot be mapped to the autopilot's outputs (user input).
    #[error("{field}: {source}")]
    Channels {
        /// The world file and field, `FILE: vehicles[N].autopilot.channels`.
        field: String,
        /// Why not.
        #[source]
        source: MappingError,
    },
    /// The world adapted for the bridge (its control rate, duration) does not build.
    #[error(transparent)]
    World(#[from] crate::world::WorldError),
    /// The TCP listener could not be bound or set up, or accepting a connection failed.
    #[error(transparent)]
    Socket(#[from] SocketError),
    /// PX4 stopped answering in lockstep.
    #[error(
        "PX4 stalled: no HIL_ACTUATOR_CONTROLS for the HIL_SENSOR of t = {t_s:.3} s within {timeout_s} s \
         (the connection from {peer} is still open; {replies} steps were answered)"
    )]
    Stalled {
        /// Simulated time of the HIL_SENSOR left unanswered, s.
        t_s: f64,
        /// How long the bridge waited, wall s.
        timeout_s: f64,
        /// PX4's address.
        peer: String,
        /// Steps PX4 had answered.
        replies: u64,
    },
    /// The bridged vehicle's IMU did not publish on a tick (the bridge makes the IMU period the
    /// tick: a defect of the bridge, not of the input).
    #[error("vehicle {vehicle}: no IMU message at t = {t_s} s (the IMU period is the tick)")]
    NoImu {
        /// The vehicle's name.
        vehicle: String,
        /// Simulated time of the tick, s.
        t_s: f64,
    },
    /// The world side of the run failed (records, numerical divergence).
    #[error(transparent)]
    Run(#[from] RunError),
}

/// What happened on the link, for the user and for `px4.json` in the run directory.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct BridgeReport {
    /// Name of the vehicle PX4 flies.
    pub vehicle: String,
    /// The TCP address the bridge listened on.
    pub address: String,
    /// The MAVLink system id accepted from PX4.
    pub system_id: u8,
    /// Last address PX4 connected from.
    pub peer: Option<String>,
    /// PX4 connections served; every one after the first is a restarted PX4.
    pub connections: u64,
    /// Connections after the first (`connections` − 1 once PX4 has connected).
    pub restarts: u64,
    /// Connections closed before serving (wrong system id, not MAVLink, silent).
    pub refused: u64,
    /// World steps (one IMU period each) and the physics steps in them.
    pub steps: u64,
    /// Physics steps taken in all (`steps` × physics steps per IMU period).
    pub physics_steps: u64,
    /// World steps taken free-running (before PX4's first answer on each connection).
    pub free_run_steps: u64,
    /// World steps taken in lockstep (each waited for its answer).
    pub lockstep_steps: u64,
    /// HIL_ACTUATOR_CONTROLS received.
    pub replies: u64,
    /// Answers to free-running steps that arrived after lockstep began (applied in order).
    pub late_replies: u64,
    /// Answers repeating the previous answer's time_usec.
    pub duplicate_replies: u64,
    /// Lockstep steps taken without their answer, or answered for a step not yet sent: 0
    /// unless PX4's clock disagrees with the bridge's (the bridge waits for every answer, or
    /// fails as stalled).
    pub missed_steps: u64,
    /// HIL_GPS messages sent (one per fix the GPS model delivered).
    pub gps_messages: u64,
    /// HIL_STATE_QUATERNION messages sent (ground truth, at the interval PX4 asked for).
    pub state_messages: u64,
    /// Controls outside 0..1 or not numbers.
    pub control_faults: u64,
    /// Messages from another system id, and frames the common dialect cannot decode.
    pub ignored_messages: u64,
    /// Frames that were MAVLink but could not be decoded (the second half of the line above).
    pub undecodable_messages: u64,
    /// Simulated time at the end, s.
    pub sim_time_s: f64,
    /// Simulated and wall time spent in lockstep, and their ratio.
    pub lockstep_sim_s: f64,
    /// Wall time spent in lockstep, s.
    pub lockstep_wall_s: f64,
    /// `lockstep_sim_s / lockstep_wall_s`; `None` if the bridge never reached lockstep.
    pub real_time_factor: Option<f64>,
    /// Why the bridge stopped.
    pub stop: String,
    /// Wall time from PX4's answer arriving to the next HIL_SENSOR leaving (world step and
    /// encoding), per lockstep step.
    pub latency: Option<LockstepStats>,
    /// Wall time from a HIL_SENSOR leaving to PX4's answer arriving, per lockstep step.
    pub px4_latency: Option<LockstepStats>,
    /// Warnings and events in order (the first 200).
    pub messages: Vec<String>,
}

/// A bridge run that ended cleanly (stop requested, duration reached, PX4 gone for good).
pub struct BridgeOutcome {
    /// The world's run summary (the vehicle PX4 flew among the others), as `rotorsim run`
    /// writes it.
    pub summary: RunSummary,
    /// What happened on the link.
    pub report: BridgeReport,
}

/// A run that failed: the error, with what the link and the (finished) recording had.
#[derive(Debug)]
pub struct BridgeFailed {
    /// Why it failed.
    pub error: BridgeError,
    /// What happened on the link up to the failure.
    pub report: BridgeReport,
    /// The summary of the recording, finished on the way out (`None` if it could not be).
    pub summary: Option<RunSummary>,
}

impl std::fmt::Display for BridgeFailed {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        self.error.fmt(f)
    }
}

impl std::error::Error for BridgeFailed {}

/// How serving one connection ended.
enum Ended {
    /// The run is over (stop requested, duration reached).
    Stop(String),
    /// PX4 went away; it may reconnect.
    Disconnected,
}

/// A PX4 bridge bound to its TCP port with the world loaded ([`Bridge::new`]), ready to
/// [`Bridge::run`].
pub struct Bridge {
    listener: TcpListener,
    addr: SocketAddr,
    runner: WorldRunner,
    recorder: Recorder,
    map: ControlMap,
    vehicle: usize,
    system_id: u8,
    home: Home,
    wind_w: Vec3,
    /// Physics steps per world tick (= per IMU period).
    steps_per_tick: u64,
    commands: Vec<f64>,
    armed: bool,
    state_every: u64,
    opts: BridgeOptions,
    report: BridgeReport,
    bridge_ns: CycleTimes,
    px4_ns: CycleTimes,
    last_reply_us: Option<u64>,
    intro: Vec<String>,
}

fn elapsed_ns(since: Instant) -> u64 {
    since.elapsed().as_nanos().min(u64::MAX as u128) as u64
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect::<Vec<_>>().join(" ")
}

impl Bridge {
    /// Prepares the world and listens; nothing is stepped until PX4 connects.
    pub fn new(world: WorldModel, opts: BridgeOptions, paths: &RecordPaths) -> Result<Bridge, BridgeError> {
        let file = world.source().display().to_string();
        let vehicle = match &opts.vehicle {
            Some(name) => world.vehicle_index(name).ok_or_else(|| {
                BridgeError::from(RefusedSetting::new(file.clone(), format!("no vehicle named {name:?}")))
            })?,
            None => {
                let v = opts.instance as usize;
                if v >= world.vehicles().len() {
                    return Err(RefusedSetting::new(
                        file,
                        format!(
                            "PX4 instance {v} flies vehicle {v} by default, but the world has {} vehicle{} (name one with --vehicle)",
                            world.vehicles().len(),
                            if world.vehicles().len() == 1 { "" } else { "s" }
                        ),
                    )
                    .into());
                }
                v
            }
        };
        if !(opts.timeout_s.is_finite() && opts.timeout_s > 0.0 && opts.timeout_s <= 86_400.0) {
            return Err(RefusedSetting::new(
                format!("timeout {} s", opts.timeout_s),
                "must be a positive number of seconds, at most a day",
            )
            .into());
        }
        if !(opts.free_run_speed.is_finite() && opts.free_run_speed > 0.0) {
            return Err(RefusedSetting::new(
                format!("free-run speed {}", opts.free_run_speed),
                "must be a positive factor of real time",
            )
            .into());
        }
        let system_id = match opts.system_id {
            Some(id) => id,
            None => u8::try_from(opts.instance + 1).map_err(|_| {
                RefusedSetting::new(
                    format!("instance {}", opts.instance),
                    "PX4's system id (instance + 1) must be at most 255",
                )
            })?,
        };
        let spec = &world.vehicles()[vehicle];
        let spec_rotors = spec.model.rotors.len();
        let map = ControlMap::new(&spec.model, &spec.autopilot).map_err(|source| BridgeError::Channels {
            field: format!("{file}: vehicles[{vehicle}].autopilot.channels"),
            source,
        })?;
        let imu_hz = spec.sensors.imu.rate_hz;
        if imu_hz > MAX_IMU_RATE_HZ {
            return Err(RefusedSetting::new(
                format!("{file}: vehicles[{vehicle}].sensors.imu.rate = {imu_hz} Hz"),
                format!(
                    "PX4 answers HIL_SENSOR at most at its inner-loop rate (IMU_GYRO_RATEMAX, {MAX_IMU_RATE_HZ} Hz for \
                     multicopters), so lockstep needs an IMU rate up to that (PX4's own is 250 Hz)"
                ),
            )
            .into());
        }
        let steps_per_tick = crate::time::steps_per_period(world.dt_ns(), imu_hz)
            .map_err(|e| RefusedSetting::new(format!("{file}: vehicles[{vehicle}].sensors.imu.rate"), e.to_string()))?;
        let port = opts
            .instance
            .checked_add(DEFAULT_PORT as u32)
            .and_then(|p| u16::try_from(p).ok())
            .ok_or_else(|| {
                RefusedSetting::new(
                    format!("instance {}", opts.instance),
                    "port 4560 + instance exceeds 65535",
                )
            })?;
        let bind = opts.bind.unwrap_or_else(|| SocketAddr::from(([127, 0, 0, 1], port)));
        let home = spec.sensors.home;
        let mut intro = vec![format!(
            "vehicle {:?} ({}), {} rotors; {}; controls 0..1, {:?} curve (THR_MDL_FAC {})",
            spec.name,
            spec.model.source.display(),
            spec.model.rotors.len(),
            map.describe(&spec.model).join(", "),
            map.curve,
            map.thrust_model_factor()
        )];
        let (lat, lon, alt) = home.to_geodetic(&spec.pose.translation);
        intro.push(format!(
            "PX4 system id {system_id}; HIL_SENSOR at the IMU rate {imu_hz} Hz ({steps_per_tick} physics steps each), \
             HIL_GPS at {} Hz; the vehicle starts at {lat:.7}, {lon:.7}, {alt:.2} m",
            spec.sensors.gps.rate_hz
        ));

        // One world tick per IMU period: every tick carries exactly one IMU message, and is one
        // exchange with PX4. The log records every tick.
        let mut bridged = world.to_builder();
        bridged.control_steps(steps_per_tick);
        let end_tick = match opts.duration_s {
            Some(d) if d.is_finite() && d > 0.0 => Some(crate::time::step_at_or_after(world.dt_ns(), d)),
            Some(d) => {
                return Err(
                    RefusedSetting::new(format!("duration {d} s"), "must be a positive number of seconds").into(),
                )
            }
            None => None,
        };
        // The scenario's own duration does not end an autopilot session.
        bridged.duration_ticks(end_tick.unwrap_or(u64::MAX / 4));
        let world = bridged.build()?;
        let wind_w = world.wind_w();
        let name = world.vehicles()[vehicle].name.clone();
        let recorder = Recorder::new(&world, paths)?;
        let runner = WorldRunner::new(world)?;
        let listener = TcpListener::bind(bind).map_err(SocketError::on("cannot listen on", bind))?;
        let setting_up = SocketError::on("setting up", bind);
        listener.set_nonblocking(true).map_err(setting_up)?;
        let addr = listener.local_addr().map_err(setting_up)?;
        let commands = vec![0.0; spec_rotors];
        let tick_us = (runner.world().dt_ns() * steps_per_tick) as f64 / 1e3;
        let mut bridge = Bridge {
            listener,
            addr,
            runner,
            recorder,
            map,
            vehicle,
            system_id,
            home,
            wind_w,
            steps_per_tick,
            commands,
            armed: false,
            state_every: ((DEFAULT_STATE_INTERVAL_US / tick_us).round() as u64).max(1),
            report: BridgeReport {
                vehicle: name,
                address: addr.to_string(),
                system_id,
                ..Default::default()
            },
            opts,
            bridge_ns: CycleTimes::new(),
            px4_ns: CycleTimes::new(),
            last_reply_us: None,
            intro,
        };
        let frames = bridge.runner.frames();
        bridge.record(&frames)?;
        Ok(bridge)
    }

    /// The address the bridge listens on (the bound port when asked for port 0).
    pub fn local_addr(&self) -> SocketAddr {
        self.addr
    }

    /// What the bridge serves, for the start-up report.
    pub fn describe(&self) -> &[String] {
        &self.intro
    }

    fn say(&mut self, message: String) {
        if self.opts.echo {
            eprintln!("rotorsim px4: {message}");
        }
        if self.report.messages.len() < MESSAGES_KEPT {
            self.report.messages.push(message);
        }
    }

    fn stop_requested(&self) -> bool {
        self.opts.stop.as_ref().is_some_and(|s| s.load(Ordering::SeqCst))
    }

    fn timeout(&self) -> Duration {
        Duration::from_secs_f64(self.opts.timeout_s)
    }

    fn t_s(&self) -> f64 {
        self.runner.sim().time_s()
    }

    /// World time of the current tick, µs (PX4's clock).
    fn time_us(&self) -> u64 {
        self.runner.tick() * self.steps_per_tick * self.runner.world().dt_ns() / 1000
    }

    /// Records every vehicle's frame of the current tick.
    fn record(&mut self, frames: &[SensorFrame]) -> Result<(), RunError> {
        for (v, f) in frames.iter().enumerate() {
            let est = GroundTruth.update(f);
            let cmds = self
                .runner
                .sim()
                .vehicle(v)
                .expect("a vehicle of the world")
                .motor_commands();
            let limits = self.runner.world().vehicles()[v]
                .model
                .rotors
                .iter()
                .map(|r| r.max_speed_rad_s);
            let saturated = cmds.iter().zip(limits).any(|(c, m)| *c >= m);
            let armed = if v == self.vehicle {
                self.armed
            } else {
                cmds.iter().any(|c| *c > 0.0)
            };
            let out = ControlOutput {
                motors: ActuatorMotors::new(f.clock.stamp, cmds, armed),
                phase: Some(FlightPhase {
                    stamp: f.clock.stamp,
                    phase: phase_ids::IDLE,
                    flags: saturated as u32,
                    ..Default::default()
                }),
            };
            self.recorder.record(&self.runner, v, f, &est, &out)?;
        }
        Ok(())
    }

    /// Applies the current commands, steps one tick and queues that tick's messages.
    fn step(&mut self, link: &mut Link) -> Result<(), BridgeError> {
        let tick = self.runner.tick();
        let stamp = Stamp {
            tick,
            time_ns: tick * self.steps_per_tick * self.runner.world().dt_ns(),
        };
        // PX4's outputs already say what its rotors do when it is disarmed (HIL_ACTUATOR_CONTROLS
        // of 0): they are applied as sent, not stopped again by the world's armed rule.
        let cmd = ActuatorMotors::new(stamp, &self.commands, true);
        self.runner.apply(self.vehicle, &cmd)?;
        self.runner.advance()?;
        let frames = self.runner.frames();
        self.record(&frames)?;
        self.report.steps += 1;
        self.report.physics_steps += self.steps_per_tick;
        let f = &frames[self.vehicle];
        let t_us = self.time_us();
        let Some(imu) = &f.imu else {
            return Err(BridgeError::NoImu {
                vehicle: self.report.vehicle.clone(),
                t_s: self.t_s(),
            });
        };
        let sensor = hil::hil_sensor(t_us, imu, f.mag.as_ref(), f.baro.as_ref());
        let finite = [
            sensor.xacc,
            sensor.yacc,
            sensor.zacc,
            sensor.xgyro,
            sensor.ygyro,
            sensor.zgyro,
        ]
        .iter()
        .all(|x| x.is_finite());
        if !finite || !f.odometry.position_m.iter().all(|x| x.is_finite()) {
            return Err(BridgeError::Run(RunError::Diverged {
                vehicle: self.report.vehicle.clone(),
                t_s: self.t_s(),
            }));
        }
        link.queue(&MavMessage::HIL_SENSOR(sensor));
        if let Some(gps) = &f.gps {
            link.queue(&MavMessage::HIL_GPS(hil::hil_gps(gps)));
            self.report.gps_messages += 1;
        }
        if self.state_every > 0 && tick.is_multiple_of(self.state_every) {
            link.queue(&MavMessage::HIL_STATE_QUATERNION(hil::hil_state_quaternion(
                t_us,
                &f.odometry,
                &self.home,
                &self.wind_w,
            )));
            self.report.state_messages += 1;
        }
        Ok(())
    }

    /// One message from PX4; the answer's time_usec when it is HIL_ACTUATOR_CONTROLS.
    fn handle(&mut self, h: MavHeader, m: &MavMessage) -> Option<u64> {
        if h.system_id != self.system_id as u32 {
            self.report.ignored_messages += 1;
            if self.report.ignored_messages <= SHOWN {
                self.say(format!(
                    "warning: ignored a {} from system {} (PX4 is system {} here)",
                    message_name(m),
                    h.system_id,
                    self.system_id
                ));
            }
            return None;
        }
        match m {
            MavMessage::HIL_ACTUATOR_CONTROLS(c) => {
                self.report.replies += 1;
                if self.last_reply_us == Some(c.time_usec) {
                    self.report.duplicate_replies += 1;
                    if self.report.duplicate_replies <= SHOWN {
                        self.say(format!(
                            "warning: a second HIL_ACTUATOR_CONTROLS for t = {} us (applied again)",
                            c.time_usec
                        ));
                    }
                }
                self.last_reply_us = Some(c.time_usec);
                let (commands, faults) = self.map.rotor_commands(&c.controls);
                for fault in faults {
                    self.report.control_faults += 1;
                    if self.report.control_faults <= SHOWN {
                        let t = c.time_usec as f64 * 1e-6;
                        self.say(format!("warning: HIL_ACTUATOR_CONTROLS at t = {t:.3} s: {fault}"));
                        if self.report.control_faults == SHOWN {
                            self.say("warning: further control faults are only counted".into());
                        }
                    }
                }
                let armed = c.mode.contains(MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED);
                if armed != self.armed {
                    let t = self.t_s();
                    self.say(format!(
                        "PX4 {} at t = {t:.3} s",
                        if armed { "armed" } else { "disarmed" }
                    ));
                }
                self.armed = armed;
                self.commands = commands;
                Some(c.time_usec)
            }
            MavMessage::COMMAND_LONG(c)
                if c.command == MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL && c.param1 == HIL_STATE_QUATERNION_ID =>
            {
                let tick_us = (self.runner.world().dt_ns() * self.steps_per_tick) as f64 / 1e3;
                let interval = c.param2 as f64;
                self.state_every = if interval < 0.0 {
                    0
                } else if interval == 0.0 {
                    ((DEFAULT_STATE_INTERVAL_US / tick_us).round() as u64).max(1)
                } else {
                    ((interval / tick_us).round() as u64).max(1)
                };
                let msg = match self.state_every {
                    0 => "PX4 asked for no HIL_STATE_QUATERNION".to_string(),
                    k => format!(
                        "PX4 asked for HIL_STATE_QUATERNION every {interval} us: sent every {k} step{} ({:.0} Hz)",
                        if k == 1 { "" } else { "s" },
                        1e6 / (k as f64 * tick_us)
                    ),
                };
                self.say(msg);
                None
            }
            _ => None,
        }
    }

    fn undecodable(&mut self, e: String) {
        self.report.undecodable_messages += 1;
        if self.report.undecodable_messages <= SHOWN {
            self.say(format!(
                "warning: ignored a MAVLink frame the common dialect cannot decode: {e}"
            ));
        }
    }

    fn refuse(&mut self, link: &Link, why: String) {
        self.report.refused += 1;
        link.close();
        self.say(format!("refused the connection from {}: {why}", link.peer()));
    }

    /// Waits for the new connection's first message from PX4's system id.
    fn handshake(&mut self, stream: TcpStream) -> Result<Option<(Link, MavHeader, MavMessage)>, BridgeError> {
        let mut link = match Link::new(stream, self.system_id) {
            Ok(l) => l,
            Err(e) => {
                self.say(format!("warning: could not set up an accepted connection: {e}"));
                return Ok(None);
            }
        };
        let since = Instant::now();
        loop {
            if self.stop_requested() {
                link.close();
                return Ok(None);
            }
            match link.recv(Some(POLL)) {
                Received::Message(h, m) => {
                    if h.system_id != self.system_id as u32 {
                        let why = format!(
                            "its first message ({}) is from MAVLink system {}, but PX4 instance {} is system {} \
                             (PX4 sets MAV_SYS_ID = instance + 1; start the bridge with the matching --instance)",
                            message_name(&m),
                            h.system_id,
                            self.opts.instance,
                            self.system_id
                        );
                        self.refuse(&link, why);
                        return Ok(None);
                    }
                    return Ok(Some((link, h, *m)));
                }
                Received::Idle => {
                    if link.looks_like_not_mavlink() {
                        let why = format!(
                            "{} bytes and no MAVLink message (it begins {}); PX4's simulator_mavlink speaks MAVLink 2",
                            link.bytes_in(),
                            hex(link.first_bytes())
                        );
                        self.refuse(&link, why);
                        return Ok(None);
                    }
                    if since.elapsed() > self.timeout() {
                        let why = if link.bytes_in() == 0 {
                            format!(
                                "it sent nothing in {} s (PX4 sends a HEARTBEAT at once)",
                                self.opts.timeout_s
                            )
                        } else {
                            format!(
                                "{} bytes in {} s and no MAVLink message (it begins {})",
                                link.bytes_in(),
                                self.opts.timeout_s,
                                hex(link.first_bytes())
                            )
                        };
                        self.refuse(&link, why);
                        return Ok(None);
                    }
                }
                Received::Closed(e) => {
                    let peer = link.peer();
                    self.say(format!(
                        "the connection from {peer} ended before any MAVLink message: {e}"
                    ));
                    return Ok(None);
                }
                Received::Undecodable(e) => self.undecodable(e),
            }
        }
    }

    /// Serves one PX4 connection until it ends or the run does.
    fn serve(&mut self, mut link: Link, first: (MavHeader, MavMessage)) -> Result<Ended, BridgeError> {
        self.report.connections += 1;
        let peer = link.peer();
        self.report.peer = Some(peer.to_string());
        let t = self.t_s();
        if self.report.connections == 1 {
            self.say(format!(
                "PX4 connected from {peer} (system {}, first message {}); free-running at {}x real time until its first HIL_ACTUATOR_CONTROLS",
                first.0.system_id,
                message_name(&first.1),
                self.opts.free_run_speed
            ));
        } else {
            self.report.restarts += 1;
            self.say(format!(
                "PX4 connected again from {peer} (connection {}): a restarted PX4, its clock starts at the world's t = {t:.3} s \
                 (the world is not reset); free-running until its first HIL_ACTUATOR_CONTROLS",
                self.report.connections
            ));
        }
        // A new PX4 commands nothing until its outputs run.
        self.commands.iter_mut().for_each(|c| *c = 0.0);
        self.armed = false;
        self.last_reply_us = None;
        self.handle(first.0, &first.1);
        let mut lockstep = false;
        let mut free_start = (Instant::now(), self.t_s());
        let mut lockstep_start: Option<(Instant, f64)> = None;
        let mut reply_at: Option<Instant> = None;
        let ended = loop {
            if self.stop_requested() {
                break Ended::Stop("stopped on request".into());
            }
            if self.runner.finished() {
                break Ended::Stop(format!("duration reached ({} s simulated)", self.t_s()));
            }
            self.step(&mut link)?;
            let t_us = self.time_us();
            if let Err(e) = link.flush() {
                self.say(format!(
                    "PX4 closed the connection (sending failed: {e}) at t = {:.3} s",
                    self.t_s()
                ));
                break Ended::Disconnected;
            }
            let sent = Instant::now();
            if let Some(r) = reply_at.take() {
                self.bridge_ns
                    .record_ns(sent.duration_since(r).as_nanos().min(u64::MAX as u128) as u64);
            }
            if !lockstep {
                self.report.free_run_steps += 1;
                // Until the step is due on the free-running clock, take what PX4 sends: its
                // first answer ends the free run at once.
                let due = Duration::from_secs_f64((self.t_s() - free_start.1).max(0.0) / self.opts.free_run_speed);
                if free_start.0.elapsed() > due + Duration::from_secs(1) {
                    // Fell behind (a loaded machine): do not try to catch up in a burst.
                    free_start = (Instant::now(), self.t_s());
                }
                let mut closed = None;
                loop {
                    let left = due.saturating_sub(free_start.0.elapsed());
                    let poll = (left >= Duration::from_millis(1)).then(|| left.min(POLL));
                    match link.recv(poll) {
                        Received::Message(h, m) => {
                            if self.handle(h, &m).is_some() {
                                lockstep = true;
                                let n = self.report.free_run_steps;
                                let ms = (self.t_s() - free_start.1) * 1e3;
                                self.say(format!(
                                    "first HIL_ACTUATOR_CONTROLS after {n} free-running step{} ({ms:.0} ms simulated): lockstep from t = {:.3} s",
                                    if n == 1 { "" } else { "s" },
                                    self.t_s()
                                ));
                                lockstep_start = Some((Instant::now(), self.t_s()));
                                reply_at = Some(Instant::now());
                                break;
                            }
                        }
                        Received::Idle => {
                            if poll.is_none() || self.stop_requested() {
                                break;
                            }
                        }
                        Received::Closed(e) => {
                            closed = Some(e);
                            break;
                        }
                        Received::Undecodable(e) => self.undecodable(e),
                    }
                }
                if let Some(e) = closed {
                    self.say(format!("PX4 {e} at t = {:.3} s (before lockstep began)", self.t_s()));
                    break Ended::Disconnected;
                }
                continue;
            }
            self.report.lockstep_steps += 1;
            let waited = Instant::now();
            let answered = loop {
                match link.recv(Some(POLL)) {
                    Received::Message(h, m) => match self.handle(h, &m) {
                        Some(reply_us) if reply_us >= t_us => {
                            if reply_us > t_us {
                                // PX4's clock is ours: an answer from the future is a confused peer.
                                self.report.missed_steps += 1;
                                self.say(format!(
                                    "warning: HIL_ACTUATOR_CONTROLS for t = {reply_us} us while waiting for t = {t_us} us"
                                ));
                            }
                            break Ok(());
                        }
                        Some(_) => self.report.late_replies += 1,
                        None => {}
                    },
                    Received::Idle => {
                        if self.stop_requested() {
                            break Err(Ended::Stop("stopped on request".into()));
                        }
                        if waited.elapsed() > self.timeout() {
                            let t = self.t_s();
                            return Err(BridgeError::Stalled {
                                t_s: t,
                                timeout_s: self.opts.timeout_s,
                                peer: peer.to_string(),
                                replies: self.report.replies,
                            });
                        }
                    }
                    Received::Closed(e) => {
                        self.say(format!("PX4 {e} at t = {:.3} s", self.t_s()));
                        break Err(Ended::Disconnected);
                    }
                    Received::Undecodable(e) => self.undecodable(e),
                }
            };
            match answered {
                Ok(()) => {
                    let now = Instant::now();
                    self.px4_ns.record_ns(elapsed_ns(sent));
                    reply_at = Some(now);
                }
                Err(end) => break end,
            }
        };
        if let Some((wall, sim)) = lockstep_start {
            self.report.lockstep_wall_s += wall.elapsed().as_secs_f64();
            self.report.lockstep_sim_s += self.t_s() - sim;
        }
        link.close();
        Ok(ended)
    }

    /// Serves until PX4 has gone for good, the duration is reached or a stop is requested.
    fn serve_all(&mut self) -> Result<String, BridgeError> {
        self.say(format!(
            "waiting for PX4 on {} (PX4 instance {} connects to port 4560 + {})",
            self.addr, self.opts.instance, self.opts.instance
        ));
        let mut gone_since: Option<Instant> = None;
        loop {
            if self.stop_requested() {
                return Ok("stopped on request".into());
            }
            if self.runner.finished() {
                return Ok(format!("duration reached ({} s simulated)", self.t_s()));
            }
            if let Some(t) = gone_since {
                if t.elapsed() > self.timeout() {
                    return Ok(format!(
                        "PX4 disconnected and did not reconnect within {} s",
                        self.opts.timeout_s
                    ));
                }
            }
            match self.listener.accept() {
                Ok((stream, _)) => {
                    if let Err(e) = stream.set_nonblocking(false) {
                        self.say(format!("warning: could not set up an accepted connection: {e}"));
                        continue;
                    }
                    let Some((link, h, m)) = self.handshake(stream)? else {
                        continue;
                    };
                    match self.serve(link, (h, m))? {
                        Ended::Stop(reason) => return Ok(reason),
                        Ended::Disconnected => {
                            self.say(format!(
                                "waiting up to {} s for PX4 to reconnect on {}",
                                self.opts.timeout_s, self.addr
                            ));
                            gone_since = Some(Instant::now());
                        }
                    }
                }
                Err(e)
                    if matches!(
                        e.kind(),
                        std::io::ErrorKind::WouldBlock | std::io::ErrorKind::Interrupted
                    ) =>
                {
                    std::thread::sleep(POLL)
                }
                Err(e) => return Err(SocketError::on("accepting on", self.addr)(e).into()),
            }
        }
    }

    /// Serves until PX4 has gone for good, the duration is reached or a stop is requested;
    /// the recording is finished on every path.
    pub fn run(mut self) -> Result<BridgeOutcome, Box<BridgeFailed>> {
        let start = Instant::now();
        let outcome = self.serve_all();
        let wall = start.elapsed().as_secs_f64();
        self.report.sim_time_s = self.t_s();
        self.report.latency = self.bridge_ns.stats();
        self.report.px4_latency = self.px4_ns.stats();
        if self.report.lockstep_wall_s > 0.0 {
            self.report.real_time_factor = Some(self.report.lockstep_sim_s / self.report.lockstep_wall_s);
        }
        match &outcome {
            Ok(stop) => {
                self.say(format!("stopping: {stop}"));
                self.report.stop = stop.clone();
            }
            Err(e) => self.report.stop = e.to_string(),
        }
        let finished = self
            .recorder
            .finish(&self.runner, "px4", wall, self.report.latency.clone());
        let report = self.report;
        match (outcome, finished) {
            (Ok(_), Ok(summary)) => Ok(BridgeOutcome { summary, report }),
            (Err(error), summary) => Err(Box::new(BridgeFailed {
                error,
                report,
                summary: summary.ok(),
            })),
            (Ok(_), Err(e)) => Err(Box::new(BridgeFailed {
                error: e.into(),
                report,
                summary: None,
            })),
        }
    }
}

/// The MAVLink name of a message (for messages to the user).
pub fn message_name(m: &MavMessage) -> &'static str {
    use mavlink::Message;
    m.message_name()
}
