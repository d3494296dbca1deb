//! The lockstep server: ArduPilot sends a servo packet, the world applies its PWM, steps one
//! ArduPilot frame and answers with the state; ArduPilot waits for that answer before it runs its
//! next step, so the two advance together whatever the machine's load.
//!
//! Per datagram:
//! - not a servo packet (short, wrong magic or length, 0 Hz): a warning, no reply, no step;
//! - a new `frame_count`: apply the PWM, advance the world 1/frame_rate (see [`steps_per_frame`]),
//!   reply to the sender;
//! - the `frame_count` just served again (ArduPilot lost the reply and resent): the same reply
//!   byte for byte, without stepping;
//! - `frame_count` jumped ahead or went back (frames lost, ArduPilot restarted): logged, then
//!   served as a new frame; the world is never reset or rewound.
//!
//! The run ends when ArduPilot goes quiet for `timeout` after having sent servo packets, when
//! `duration` of simulated time has passed, or on request (the `stop` flag, e.g. Ctrl-C); the
//! recording is then finished like a `run`'s.

use std::net::{SocketAddr, UdpSocket};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use thiserror::Error;

use super::frames::{attitude_to_ned_frd, enu_to_ned, euler_ned_frd, flu_to_frd};
use super::mapping::{MappingError, MotorMap};
use super::packet::{self, ServoPacket};
use super::reply::Reply;
use crate::bridge::{RefusedSetting, SocketError};
use crate::controller::ControlOutput;
use crate::estimator::Estimator;
use crate::estimator::GroundTruth;
use crate::math::Vec3;
use crate::messages::{phase_ids, ActuatorMotors, FlightPhase, SensorFrame, VehicleImu};
use crate::record::CycleTimes;
use crate::record::{LockstepStats, RunSummary};
use crate::run::{RecordPaths, Recorder};
use crate::run::{RunError, WorldRunner};
use crate::world::WorldModel;

/// ArduPilot's JSON backend sends to this port of the physics host.
pub const DEFAULT_BIND: &str = "127.0.0.1:9002";
/// How long the receive call waits before the loop looks at the clock and the stop flag.
const POLL: Duration = Duration::from_millis(20);
/// Ignored datagrams reported one by one before they are only counted.
const REJECTIONS_SHOWN: u64 = 20;
/// Messages kept in the report.
const MESSAGES_KEPT: usize = 200;

/// How the ArduPilot bridge listens and runs (the `rotorsim ardupilot` flags as a value).
#[derive(Debug, Clone)]
pub struct BridgeOptions {
    /// Address to listen on; None: the vehicle's `autopilot.bind`, else [`DEFAULT_BIND`].
    pub bind: Option<SocketAddr>,
    /// Vehicle ArduPilot flies (default: the first); the others hold their initial commands.
    pub vehicle: Option<String>,
    /// Wall time without a servo packet, after the first, that means ArduPilot has gone, s.
    pub timeout_s: f64,
    /// Stop after this much simulated time, s; None: only when ArduPilot goes or on request.
    pub duration_s: Option<f64>,
    /// Set from outside (signal handler, test) to stop at the next poll.
    pub stop: Option<Arc<AtomicBool>>,
    /// Print messages to stderr as they happen (they are in the report either way).
    pub echo: bool,
}

impl Default for BridgeOptions {
    fn default() -> Self {
        BridgeOptions {
            bind: None,
            vehicle: None,
            timeout_s: 10.0,
            duration_s: None,
            stop: None,
            echo: false,
        }
    }
}

/// Why the ArduPilot bridge could not start or did not finish; each message is one line for the
/// user.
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
    /// The UDP socket could not be bound or set up, or receiving on it failed.
    #[error(transparent)]
    Socket(#[from] SocketError),
    /// The world side of the run failed (records, numerical divergence).
    #[error(transparent)]
    Run(#[from] RunError),
}

/// What happened on the link, for the user and for `ardupilot.json` in the run directory.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct BridgeReport {
    /// Name of the vehicle ArduPilot flies.
    pub vehicle: String,
    /// The UDP address the bridge listened on.
    pub address: String,
    /// Last address servo packets came from.
    pub peer: Option<String>,
    /// New frames served (each stepped the world).
    pub frames: u64,
    /// Physics steps taken in all ([`steps_per_frame`] per new frame).
    pub physics_steps: u64,
    /// Repeated frame_counts answered with the previous reply, without stepping.
    pub resent: u64,
    /// frame_count skipped ahead.
    pub jumps: u64,
    /// frame_count went back (ArduPilot restarted).
    pub restarts: u64,
    /// Datagrams that were not servo packets.
    pub rejected: u64,
    /// Last frame rate ArduPilot asked for, Hz.
    pub frame_rate_hz: Option<u16>,
    /// Simulated time at the end, s.
    pub sim_time_s: f64,
    /// Why the bridge stopped.
    pub stop: String,
    /// Wall time from a servo packet's arrival to its reply leaving, per new frame.
    pub latency: Option<LockstepStats>,
    /// Warnings and events in order (the first 200).
    pub messages: Vec<String>,
}

/// A bridge run that ended (stop requested, duration reached, ArduPilot gone).
pub struct BridgeOutcome {
    /// The world's run summary, as `rotorsim run` writes it.
    pub summary: RunSummary,
    /// What happened on the link.
    pub report: BridgeReport,
}

/// Physics steps per ArduPilot frame: the whole number k ≥ 1 closest to physics rate /
/// frame rate. When the frame rate divides the physics rate that is exactly 1/frame_rate per
/// frame. Otherwise each frame still takes k steps and ArduPilot, whose JSON backend takes its
/// clock from the reply timestamps (it sets its frame time from their differences), runs at
/// physics rate / k frames per second (400 Hz asked of a 1 kHz world: 3 steps, 333 Hz). A fixed
/// k rather than a running remainder, because ArduPilot's `frame_rate` field wobbles by a hertz
/// or so while it adapts to those timestamps: a remainder would turn that into stray extra
/// steps. `SIM_RATE_HZ` equal to the physics rate gives one step per frame.
pub fn steps_per_frame(dt_ns: u64, frame_rate_hz: u16) -> u64 {
    let k = (1e9 / (dt_ns as f64 * frame_rate_hz.max(1) as f64)).round();
    (k as u64).max(1)
}

/// The true motion integrated over one ArduPilot frame, as an ideal IMU at the centre of mass
/// would measure it: body rates and specific force, body FLU.
#[derive(Debug, Clone, Copy, Default)]
struct ImuSum {
    delta_angle: Vec3,
    delta_velocity: Vec3,
    dt_ns: u64,
}

/// Sums two consecutive IMU messages into the one covering both intervals.
fn merge_imu(a: &VehicleImu, b: &VehicleImu) -> VehicleImu {
    let add = |x: [f64; 3], y: [f64; 3]| [x[0] + y[0], x[1] + y[1], x[2] + y[2]];
    VehicleImu {
        integral_dt_ns: a.integral_dt_ns + b.integral_dt_ns,
        delta_angle_rad: add(a.delta_angle_rad, b.delta_angle_rad),
        delta_velocity_m_s: add(a.delta_velocity_m_s, b.delta_velocity_m_s),
        samples: a.samples + b.samples,
        clipping: a.clipping | b.clipping,
        ..*b
    }
}

/// Folds frame `b` into the pending record `a`: the newest of each sensor, IMU integrals summed.
fn merge_frame(a: SensorFrame, b: SensorFrame) -> SensorFrame {
    let imu = match (a.imu, b.imu) {
        (Some(x), Some(y)) => Some(merge_imu(&x, &y)),
        (x, y) => y.or(x),
    };
    let mut f = SensorFrame {
        clock: b.clock,
        imu,
        baro: b.baro.or(a.baro),
        mag: b.mag.or(a.mag),
        gps: b.gps.or(a.gps),
        range: b.range.or(a.range),
        esc: b.esc.or(a.esc),
        odometry: b.odometry,
    };
    f.clock.sensors = f.mask();
    f
}

/// An ArduPilot bridge bound to its UDP port with the world loaded ([`Bridge::new`]), ready to
/// [`Bridge::run`].
pub struct Bridge {
    socket: UdpSocket,
    addr: SocketAddr,
    runner: WorldRunner,
    recorder: Recorder,
    map: MotorMap,
    vehicle: usize,
    /// The bridged vehicle's start position: ArduPilot's home, the origin of its NED positions.
    home_w: Vec3,
    gravity_w: Vec3,
    /// Record every this many physics steps (the world's control period).
    record_every: u64,
    pending: Vec<Option<SensorFrame>>,
    latest: SensorFrame,
    frame_imu: ImuSum,
    last_range_m: Option<f64>,
    commands: Vec<f64>,
    steps_per_frame: u64,
    /// Frames served since `steps_per_frame` last changed.
    frames_at_rate: u64,
    end_tick: Option<u64>,
    opts: BridgeOptions,
    report: BridgeReport,
    latencies_ns: CycleTimes,
    last_count: Option<u32>,
    last_reply: Option<Vec<u8>>,
    peer: Option<SocketAddr>,
    warned_channels: bool,
    intro: Vec<String>,
}

impl Bridge {
    /// Prepares the world and binds the socket; nothing is stepped until ArduPilot sends.
    pub fn new(world: WorldModel, opts: BridgeOptions, paths: &RecordPaths) -> Result<Bridge, BridgeError> {
        let file = world.source().display().to_string();
        let vehicle = match &opts.vehicle {
            Some(name) => world.vehicle_index(name).ok_or_else(|| {
                BridgeError::from(RefusedSetting::new(file.clone(), format!("no vehicle named {name:?}")))
            })?,
            None => 0,
        };
        if !(opts.timeout_s.is_finite() && opts.timeout_s > 0.0 && opts.timeout_s <= 86_400.0) {
            return Err(RefusedSetting::new(
                format!("timeout {} s", opts.timeout_s),
                "must be a positive number of seconds, at most a day",
            )
            .into());
        }
        let spec = &world.vehicles()[vehicle];
        let map = MotorMap::new(&spec.model, &spec.autopilot).map_err(|source| BridgeError::Channels {
            field: format!("{file}: vehicles[{vehicle}].autopilot.channels"),
            source,
        })?;
        let bind = match opts.bind.or(spec.autopilot.bind) {
            Some(a) => a,
            None => DEFAULT_BIND.parse().expect("valid default address"),
        };
        let home_w = spec.pose.translation;
        let q0 = spec.pose.rotation;
        let home = spec.sensors.home;
        let mut intro = vec![format!(
            "vehicle {:?} ({}), {} rotors; {}; PWM {}..{} us, {:?} curve",
            spec.name,
            spec.model.source.display(),
            spec.model.rotors.len(),
            map.describe(&spec.model).join(", "),
            map.pwm_min_us,
            map.pwm_max_us,
            map.curve
        )];
        let (lat, lon, alt) = home.to_geodetic(&home_w);
        let yaw_ned = euler_ned_frd(attitude_to_ned_frd([q0.w, q0.i, q0.j, q0.k]))[2]
            .to_degrees()
            .rem_euclid(360.0);
        intro.push(format!(
            "home (origin of the NED positions) = the vehicle's start; matching ArduPilot option: --home {lat:.7},{lon:.7},{alt:.2},{yaw_ned:.1}"
        ));

        // One world tick per physics step, so a frame can be any whole number of steps; the
        // bridged vehicle's IMU publishes every step so each reply carries the freshest samples
        // (the IMU samples every physics step anyway; only its publication period changes).
        let record_every = world.sitl().control_steps;
        let mut bridged = world.to_builder();
        bridged.control_steps(1);
        bridged.vehicles_mut()[vehicle].sensors.imu.rate_hz = 1e9 / world.dt_ns() as f64;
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
        let gravity_w = world.gravity_w();
        let name = world.vehicles()[vehicle].name.clone();
        let n = world.vehicles().len();
        let recorder = Recorder::new(&world, paths)?;
        let runner = WorldRunner::new(world)?;
        let socket = UdpSocket::bind(bind).map_err(SocketError::on("cannot listen on", bind))?;
        let setting_up = SocketError::on("setting up", bind);
        socket.set_read_timeout(Some(POLL)).map_err(setting_up)?;
        let addr = socket.local_addr().map_err(setting_up)?;
        let commands = runner
            .sim()
            .vehicle(vehicle)
            .expect("a vehicle of the world")
            .motor_commands()
            .to_vec();
        let mut bridge = Bridge {
            socket,
            addr,
            latest: SensorFrame::default(),
            runner,
            recorder,
            map,
            vehicle,
            home_w,
            gravity_w,
            record_every,
            pending: vec![None; n],
            frame_imu: ImuSum::default(),
            last_range_m: None,
            commands,
            steps_per_frame: 0,
            frames_at_rate: 0,
            end_tick,
            report: BridgeReport {
                vehicle: name,
                address: addr.to_string(),
                ..Default::default()
            },
            opts,
            latencies_ns: CycleTimes::new(),
            last_count: None,
            last_reply: None,
            peer: None,
            warned_channels: false,
            intro,
        };
        bridge.observe_tick()?;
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
            eprintln!("rotorsim ardupilot: {message}");
        }
        if self.report.messages.len() < MESSAGES_KEPT {
            self.report.messages.push(message);
        }
    }

    /// Samples every vehicle at the current tick; records at the world's control period.
    fn observe_tick(&mut self) -> Result<(), RunError> {
        let tick = self.runner.tick();
        for v in 0..self.pending.len() {
            let f = self.runner.frame(v).expect("a vehicle of the world");
            if v == self.vehicle {
                if let Some(r) = &f.range {
                    // ArduPilot's SITL rangefinder reads a negative distance as "no data".
                    self.last_range_m = Some(if r.signal_quality > 0 { r.distance_m } else { -1.0 });
                }
                self.latest = f;
            }
            self.pending[v] = Some(match self.pending[v].take() {
                Some(acc) => merge_frame(acc, f),
                None => f,
            });
        }
        if tick.is_multiple_of(self.record_every) {
            let dt_ns = self.runner.world().dt_ns();
            for v in 0..self.pending.len() {
                let Some(mut f) = self.pending[v].take() else {
                    continue;
                };
                f.clock.control_period_ns = dt_ns * self.record_every;
                let est = GroundTruth.update(&f);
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
                let armed = cmds.iter().any(|c| *c > 0.0);
                let out = ControlOutput {
                    motors: ActuatorMotors::new(f.clock.stamp, cmds, armed),
                    phase: Some(FlightPhase {
                        stamp: f.clock.stamp,
                        phase: phase_ids::IDLE,
                        flags: saturated as u32,
                        ..Default::default()
                    }),
                };
                self.recorder.record(&self.runner, v, &f, &est, &out)?;
            }
        }
        Ok(())
    }

    /// Applies the frame's commands and steps the world one ArduPilot frame.
    fn step_frame(&mut self, p: &ServoPacket) -> Result<Reply, BridgeError> {
        self.commands = self.map.rotor_commands(&p.pwm);
        let steps = steps_per_frame(self.runner.world().dt_ns(), p.frame_rate_hz);
        self.frame_imu = ImuSum::default();
        for _ in 0..steps {
            let tick = self.runner.tick();
            let stamp = crate::messages::Stamp {
                tick,
                time_ns: tick * self.runner.world().dt_ns(),
            };
            let cmd = ActuatorMotors::new(stamp, &self.commands, true);
            self.runner.apply(self.vehicle, &cmd)?;
            self.runner.advance()?;
            self.observe_tick()?;
            self.integrate_truth();
        }
        self.report.physics_steps += steps;
        Ok(self.reply())
    }

    /// Adds the physics step just taken to the frame's true motion. ArduPilot SITL models its
    /// own IMU (noise, bias, range) on what it is sent, so it gets the truth, not rotorsim's
    /// sensor IMU: that one's 16 g range clipped a touchdown's ~50 g, 1 ms spike (~0.33 m/s
    /// of velocity change never reached ArduPilot, whose EKF then sat 0.1–0.25 m below the
    /// ground after every landing), and its bias and noise came on top of ArduPilot's own.
    /// The world's acceleration is the mean over the step, so the frame's sum is its exact
    /// velocity change.
    fn integrate_truth(&mut self) {
        let o = &self.latest.odometry;
        let dt_ns = self.runner.world().dt_ns();
        let dt = dt_ns as f64 * 1e-9;
        let specific_force_w = Vec3::from(o.acceleration_m_s2) - self.gravity_w;
        self.frame_imu.delta_velocity += o.q_wb().inverse_transform_vector(&specific_force_w) * dt;
        self.frame_imu.delta_angle += Vec3::from(o.angular_velocity_rad_s) * dt;
        self.frame_imu.dt_ns += dt_ns;
    }

    /// The reply for the world's current state, in ArduPilot's frames.
    fn reply(&self) -> Reply {
        let o = &self.latest.odometry;
        let (gyro_b, accel_b) = if self.frame_imu.dt_ns > 0 {
            let t = self.frame_imu.dt_ns as f64 * 1e-9;
            (self.frame_imu.delta_angle / t, self.frame_imu.delta_velocity / t)
        } else {
            // Before the first frame: the state now.
            let q = o.q_wb();
            let f_w = Vec3::from(o.acceleration_m_s2) - self.gravity_w;
            (Vec3::from(o.angular_velocity_rad_s), q.inverse_transform_vector(&f_w))
        };
        let p = Vec3::from(o.position_m) - self.home_w;
        Reply {
            timestamp_s: self.runner.sim().time_s(),
            gyro_frd: flu_to_frd(gyro_b.into()),
            accel_body_frd: flu_to_frd(accel_b.into()),
            position_ned: enu_to_ned(p.into()),
            velocity_ned: enu_to_ned(o.velocity_m_s),
            quaternion: attitude_to_ned_frd(o.q_wxyz),
            rangefinder_m: self.last_range_m,
        }
    }

    fn send(&mut self, bytes: &[u8], to: SocketAddr) {
        if let Err(e) = self.socket.send_to(bytes, to) {
            self.say(format!("cannot send the reply to {to}: {e}"));
        }
    }

    /// One valid servo packet.
    fn serve(&mut self, p: ServoPacket, from: SocketAddr, arrived: Instant) -> Result<(), BridgeError> {
        if self.peer != Some(from) {
            let msg = match self.peer {
                None => format!(
                    "ArduPilot connected from {from}: {} servo outputs, frame rate {} Hz, first frame_count {}",
                    p.pwm.len(),
                    p.frame_rate_hz,
                    p.frame_count
                ),
                Some(old) => format!("servo packets now come from {from} (before: {old})"),
            };
            self.say(msg);
            self.peer = Some(from);
            self.report.peer = Some(from.to_string());
        }
        let dt_ns = self.runner.world().dt_ns();
        let k = steps_per_frame(dt_ns, p.frame_rate_hz);
        if k != self.steps_per_frame {
            self.steps_per_frame = k;
            self.frames_at_rate = 0;
        }
        self.frames_at_rate += 1;
        // ArduPilot sends its compiled-in rate until it has loaded SIM_RATE_HZ: the rate is
        // reported once it has held for a second of frames, not for those first packets.
        if self.frames_at_rate == (p.frame_rate_hz as u64).max(1) {
            let physics_hz = 1e9 / dt_ns as f64;
            let mut msg = format!(
                "frame rate {} Hz: {k} physics step{} of {} ms per frame",
                p.frame_rate_hz,
                if k == 1 { "" } else { "s" },
                dt_ns as f64 * 1e-6
            );
            if (p.frame_rate_hz as f64 * k as f64 / physics_hz - 1.0).abs() > 0.01 {
                msg.push_str(&format!(
                    "; not a whole fraction of the physics rate {physics_hz:.0} Hz, so ArduPilot will run at {:.0} Hz \
                     (it follows the reply timestamps; SIM_RATE_HZ {physics_hz:.0} gives one step per frame)",
                    physics_hz / k as f64
                ));
            }
            self.say(msg);
        }
        self.report.frame_rate_hz = Some(p.frame_rate_hz);
        if let Some(last) = self.last_count {
            let (now, last) = (p.frame_count as u64, last as u64);
            if now == last {
                if let Some(r) = self.last_reply.take() {
                    self.send(&r, from);
                    self.last_reply = Some(r);
                }
                self.report.resent += 1;
                return Ok(());
            }
            if now > last + 1 {
                self.report.jumps += 1;
                self.say(format!(
                    "frame_count jumped from {last} to {now} ({} frames never arrived); serving it as the next frame",
                    now - last - 1
                ));
            } else if now < last {
                self.report.restarts += 1;
                let t = self.runner.sim().time_s();
                self.say(format!(
                    "frame_count went back from {last} to {now}: ArduPilot restarted; the world goes on from t = {t:.3} s (not reset)"
                ));
            }
        }
        if !self.warned_channels && p.pwm.len() < self.map.max_servo() {
            self.warned_channels = true;
            self.say(format!(
                "the servo packet carries {} outputs but the mapping uses servo {}: those rotors stay stopped (set SERVO_32_ENABLE 1 in ArduPilot)",
                p.pwm.len(),
                self.map.max_servo()
            ));
        }
        let reply = self.step_frame(&p)?;
        if !reply.is_finite() {
            return Err(BridgeError::Run(RunError::Diverged {
                vehicle: self.report.vehicle.clone(),
                t_s: self.runner.sim().time_s(),
            }));
        }
        let bytes = reply.to_text().into_bytes();
        self.send(&bytes, from);
        self.last_reply = Some(bytes);
        self.last_count = Some(p.frame_count);
        self.report.frames += 1;
        self.latencies_ns
            .record_ns(arrived.elapsed().as_nanos().min(u64::MAX as u128) as u64);
        Ok(())
    }

    fn reject(&mut self, from: SocketAddr, e: packet::PacketError) {
        self.report.rejected += 1;
        if self.report.rejected <= REJECTIONS_SHOWN {
            self.say(format!("warning: ignored a datagram from {from}: {e}"));
            if self.report.rejected == REJECTIONS_SHOWN {
                self.say("warning: further ignored datagrams are only counted".into());
            }
        }
    }

    fn finished(&self) -> bool {
        self.end_tick.is_some_and(|end| self.runner.tick() >= end)
    }

    /// Serves until ArduPilot goes quiet, the duration is reached or a stop is requested.
    pub fn run(mut self) -> Result<BridgeOutcome, BridgeError> {
        let start = Instant::now();
        let timeout = Duration::from_secs_f64(self.opts.timeout_s);
        let mut buf = vec![0u8; 65_536];
        let mut last_packet: Option<Instant> = None;
        self.say(format!("waiting for ArduPilot's servo packets on {}", self.addr));
        let outcome: Result<String, BridgeError> = loop {
            if self.opts.stop.as_ref().is_some_and(|s| s.load(Ordering::SeqCst)) {
                break Ok("stopped on request".into());
            }
            if self.finished() {
                break Ok(format!("duration reached ({} s simulated)", self.runner.sim().time_s()));
            }
            if let Some(t) = last_packet {
                if t.elapsed() > timeout {
                    break Ok(format!(
                        "ArduPilot went away: no servo packet for {} s",
                        self.opts.timeout_s
                    ));
                }
            }
            match self.socket.recv_from(&mut buf) {
                Ok((len, from)) => {
                    let arrived = Instant::now();
                    match packet::parse(&buf[..len]) {
                        Ok(p) => {
                            last_packet = Some(arrived);
                            if let Err(e) = self.serve(p, from, arrived) {
                                break Err(e);
                            }
                        }
                        Err(e) => self.reject(from, e),
                    }
                }
                Err(e)
                    if matches!(
                        e.kind(),
                        std::io::ErrorKind::WouldBlock
                            | std::io::ErrorKind::TimedOut
                            | std::io::ErrorKind::Interrupted
                            // An earlier reply hit a closed port (ArduPilot exited): not an
                            // error of this socket.
                            | std::io::ErrorKind::ConnectionRefused
                            | std::io::ErrorKind::ConnectionReset
                    ) => {}
                Err(e) => break Err(SocketError::on("receiving on", self.addr)(e).into()),
            }
        };
        let wall = start.elapsed().as_secs_f64();
        self.report.sim_time_s = self.runner.sim().time_s();
        self.report.latency = self.latencies_ns.stats();
        if let Ok(stop) = &outcome {
            self.say(format!("stopping: {stop}"));
            self.report.stop = stop.clone();
        }
        // The recording is finished on every path, so a failed run leaves readable logs.
        let finished = self.recorder.finish(&self.runner, "ardupilot", wall, None);
        outcome?;
        Ok(BridgeOutcome {
            summary: finished?,
            report: self.report,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steps_per_frame_is_the_nearest_whole_number() {
        let ms = 1_000_000;
        assert_eq!(steps_per_frame(ms, 1000), 1);
        assert_eq!(steps_per_frame(ms, 999), 1);
        assert_eq!(steps_per_frame(ms, 1001), 1);
        assert_eq!(steps_per_frame(ms, 1200), 1);
        assert_eq!(steps_per_frame(ms, 5000), 1);
        assert_eq!(steps_per_frame(ms, 500), 2);
        assert_eq!(steps_per_frame(ms, 400), 3);
        assert_eq!(steps_per_frame(ms, 333), 3);
        assert_eq!(steps_per_frame(ms, 250), 4);
        assert_eq!(steps_per_frame(500_000, 1000), 2);
    }
}
