//! The three processes of a lockstep SITL run. Each wakes once per control tick:
//!
//! ```text
//! world:      publish sensors(k), clock(k) ─notify→ estimator
//! estimator:  read sensors(k), publish estimate(k) ─notify→ controller
//! controller: read estimate(k), publish motors(k) ─notify→ world
//! world:      read motors(k), log tick k, step physics to k+1, ...
//! ```
//!
//! Correctness rests on the stamps (every message carries its tick), never on timing. Each
//! process creates its subscribers and waiter before its publishers and notifiers, so when the
//! world sees a peer's publisher, the peer is ready; the world starts only when all are.

use std::path::Path;
use std::time::{Duration, Instant};

use super::handoff::Handoff;
use crate::messages::*;
use crate::record::CycleTimes;
use crate::record::RunSummary;
use crate::run::components::{make_controller, make_estimator, ControllerKind, EstimatorKind};
use crate::run::{LockstepError, RunError, WorldRunner};
use crate::run::{RecordPaths, Recorder};
use crate::transport::ipc::Notify;
use crate::transport::WORLD_SCOPE;
use crate::transport::{signals, Bus, Instance, Pub, Sub, Topic, Waiter, Wake, Woke};
use crate::world::WorldModel;

/// This process's place in an instance: its bus and, on leaving, the clean-up that lets a run of
/// processes started by hand leave nothing behind (the last one out removes the instance; a
/// supervisor removes it anyway). Only a process that joined cleans up: one that failed
/// before could remove the files of a peer still joining.
struct Membership {
    bus: Option<Bus>,
    /// How long to wait on leaving for the others to leave first.
    linger: Duration,
}

impl Membership {
    fn join(instance: &Instance, name: &str) -> Result<Membership, RunError> {
        Ok(Membership {
            bus: Some(Bus::open(instance, name, true).map_err(t)?),
            linger: Duration::ZERO,
        })
    }
}

impl std::ops::Deref for Membership {
    type Target = Bus;
    fn deref(&self) -> &Bus {
        self.bus.as_ref().expect("the bus lives until drop")
    }
}

impl Drop for Membership {
    fn drop(&mut self) {
        if let Some(bus) = self.bus.take() {
            let instance = bus.instance().clone();
            drop(bus);
            // A signal stops every process of a run at once (Ctrl-C to the group, or a dead
            // supervisor's children): each waits a moment for the others, so that the last one
            // out sees that it is the last and removes the instance.
            let linger = match signals::requested() {
                Some(_) => self.linger.max(SIGNALLED_LINGER),
                None => self.linger,
            };
            crate::transport::ipc::remove_instance_when_unused(&instance, linger);
        }
    }
}

/// How long a process stopped by a signal waits for the others of its instance to leave.
const SIGNALLED_LINGER: Duration = Duration::from_secs(1);

/// How long the world waits after a run for its estimator and controller processes to leave
/// (they do as soon as they see the last tick) so that it is the one to remove the instance.
pub const PEERS_LEAVING_WAIT: Duration = Duration::from_secs(2);

/// How long processes wait for each other to connect, wall s.
pub const CONNECT_TIMEOUT: Duration = Duration::from_secs(20);
/// Waits are cut into slices this long: between them a process checks that its peers live,
/// and a timeout counts only the slices it waited, at most this much each, so that the time a
/// process itself was stopped (Ctrl-Z of the whole group) does not count against the others.
const SLICE: Duration = Duration::from_millis(100);
/// A peer waits this long for a world that is not (yet) there before giving up.
pub const WORLD_START_GRACE: Duration = Duration::from_secs(5);
/// Before the first tick, a peer gives up after this long without one (the world waits up to
/// [`CONNECT_TIMEOUT`] for every peer to join).
pub const PEER_SILENCE_LIMIT: Duration = Duration::from_secs(30);

/// Once the run is under way, how long an estimator or controller waits for its next message
/// before it reports the process upstream of it as stalled: twice the world's command timeout,
/// so that when a controller stalls the world, which waits for it and knows, reports it first.
pub fn peer_stall_limit(world: &WorldModel) -> Duration {
    Duration::from_secs_f64(2.0 * world.sitl().command_timeout_s)
}

/// A pacing under which the world would sit longer between two ticks than its peers wait
/// before they report it as stalled.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error(
    "--speed {speed}: one control tick would take {gap_s:.3} s of wall time, longer than sitl.command_timeout = {command_timeout_s} s after which the processes report each other as stalled"
)]
pub struct PacingError {
    /// The factor of real time asked for.
    pub speed: f64,
    /// Wall time between two control ticks at that pace, s.
    pub gap_s: f64,
    /// The world's `sitl.command_timeout`, s.
    pub command_timeout_s: f64,
}

/// Refuses a pacing under which the world would sit longer between two ticks than its peers
/// wait before they report it as stalled (`--speed` far below 1 on a short command timeout).
pub fn check_pacing(world: &WorldModel, speed: Option<f64>) -> Result<(), PacingError> {
    let Some(speed) = speed else { return Ok(()) };
    let gap_s = world.control_period_ns() as f64 * 1e-9 / speed;
    let command_timeout_s = world.sitl().command_timeout_s;
    if gap_s > command_timeout_s {
        return Err(PacingError {
            speed,
            gap_s,
            command_timeout_s,
        });
    }
    Ok(())
}

fn t(e: crate::transport::TransportError) -> RunError {
    RunError::Transport(e)
}

/// The termination signal this process received, as the error that ends its run.
fn interrupted() -> RunError {
    LockstepError::Interrupted {
        signal: signals::requested().unwrap_or(libc::SIGINT),
    }
    .into()
}

/// Ends the run if a termination signal has arrived. A signal that comes while the process
/// computes or polls for its next message (not blocked in a wait, which it ends) is only seen
/// here: once, every message of an unpaced run arrived during the poll, no wait ever blocked,
/// and a SIGTERMed process flew on.
fn stop_if_signalled() -> Result<(), RunError> {
    match signals::requested() {
        Some(_) => Err(interrupted()),
        None => Ok(()),
    }
}

/// Whether process `pid` exists.
fn process_alive(pid: u32) -> bool {
    // SAFETY: signal 0 only checks that the process exists and may be signalled.
    let r = unsafe { libc::kill(pid as libc::pid_t, 0) };
    r == 0 || std::io::Error::last_os_error().raw_os_error() == Some(libc::EPERM)
}

/// Whether process `pid` is stopped (SIGSTOP, Ctrl-Z): state `T` or `t` in /proc/<pid>/stat.
fn is_stopped(pid: u32) -> bool {
    std::fs::read_to_string(format!("/proc/{pid}/stat"))
        .ok()
        .and_then(|s| {
            s.rsplit_once(')')
                .map(|(_, rest)| rest.trim_start().starts_with(['T', 't']))
        })
        .unwrap_or(false)
}

/// `role` of `vehicle` ("estimator", "controller"; `None`: the world) stopped answering: it
/// sent no `missing` for `tick` within `timeout`.
fn stalled(
    bus: &Bus,
    role: &str,
    vehicle: Option<&str>,
    missing: &'static str,
    tick: u64,
    timeout: Duration,
) -> LockstepError {
    let node = Instance::node_name(role, vehicle);
    let pid = bus.alive_pid(&node);
    LockstepError::Stalled {
        process: match vehicle {
            Some(v) => format!("the {role} of {v}"),
            None => format!("the {role}"),
        },
        pid,
        stopped: pid.is_some_and(is_stopped),
        missing,
        tick,
        timeout,
    }
}

/// Pins this process to one CPU: the lockstep chain runs one process at a time, and a wake-up
/// on the same core costs ~5 µs instead of ~40 µs across cores on this kind of VM.
/// Fails for a CPU this process may not run on (or beyond what a CPU set holds).
pub fn pin_to_cpu(cpu: usize) -> std::io::Result<()> {
    if cpu >= libc::CPU_SETSIZE as usize {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            "beyond the largest CPU index",
        ));
    }
    // SAFETY: a zeroed cpu_set_t is valid; CPU_SET (index checked above) and sched_setaffinity
    // only read/write it.
    let r = unsafe {
        let mut set: libc::cpu_set_t = std::mem::zeroed();
        libc::CPU_SET(cpu, &mut set);
        libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set)
    };
    match r {
        0 => Ok(()),
        _ if std::io::Error::last_os_error().raw_os_error() == Some(libc::EINVAL) => Err(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            "not a CPU this process may run on (see `nproc`)",
        )),
        _ => Err(std::io::Error::last_os_error()),
    }
}

/// The CPU this process runs on now.
pub fn current_cpu() -> usize {
    // SAFETY: sched_getcpu has no arguments and no preconditions.
    let c = unsafe { libc::sched_getcpu() };
    c.max(0) as usize
}

/// Waits until `ready`, for at most [`CONNECT_TIMEOUT`]; a termination signal ends the wait at
/// once.
fn wait_until(what: &str, mut ready: impl FnMut() -> bool) -> Result<(), RunError> {
    let start = Instant::now();
    while !ready() {
        if signals::requested().is_some() {
            return Err(interrupted());
        }
        if start.elapsed() > CONNECT_TIMEOUT {
            return Err(LockstepError::ConnectTimeout {
                waiting_for: what.to_string(),
                after: CONNECT_TIMEOUT,
            }
            .into());
        }
        std::thread::sleep(Duration::from_millis(1));
    }
    Ok(())
}

struct SensorPubs {
    clock: Pub<Clock>,
    imu: Pub<VehicleImu>,
    baro: Pub<SensorBaro>,
    mag: Pub<SensorMag>,
    gps: Pub<SensorGps>,
    range: Pub<SensorRange>,
    esc: Pub<EscStatus>,
    odometry: Pub<VehicleOdometry>,
}

impl SensorPubs {
    fn new(bus: &Bus, v: &str) -> Result<Self, RunError> {
        Ok(SensorPubs {
            clock: bus.publisher(v, Topic::Clock).map_err(t)?,
            imu: bus.publisher(v, Topic::Imu).map_err(t)?,
            baro: bus.publisher(v, Topic::Baro).map_err(t)?,
            mag: bus.publisher(v, Topic::Mag).map_err(t)?,
            gps: bus.publisher(v, Topic::Gps).map_err(t)?,
            range: bus.publisher(v, Topic::Range).map_err(t)?,
            esc: bus.publisher(v, Topic::Esc).map_err(t)?,
            odometry: bus.publisher(v, Topic::Odometry).map_err(t)?,
        })
    }

    /// Sensors first, the clock last: when a peer sees the clock, the tick's data is there.
    fn send(&self, f: &SensorFrame) -> Result<(), RunError> {
        if let Some(m) = &f.imu {
            self.imu.send(m).map_err(t)?;
        }
        if let Some(m) = &f.baro {
            self.baro.send(m).map_err(t)?;
        }
        if let Some(m) = &f.mag {
            self.mag.send(m).map_err(t)?;
        }
        if let Some(m) = &f.gps {
            self.gps.send(m).map_err(t)?;
        }
        if let Some(m) = &f.range {
            self.range.send(m).map_err(t)?;
        }
        if let Some(m) = &f.esc {
            self.esc.send(m).map_err(t)?;
        }
        self.odometry.send(&f.odometry).map_err(t)?;
        self.clock.send(&f.clock).map_err(t)
    }
}

struct SensorSubs {
    clock: Sub<Clock>,
    imu: Sub<VehicleImu>,
    baro: Sub<SensorBaro>,
    mag: Sub<SensorMag>,
    gps: Sub<SensorGps>,
    range: Sub<SensorRange>,
    esc: Sub<EscStatus>,
    odometry: Sub<VehicleOdometry>,
}

/// The newest message stamped `tick` from a subscriber (older ones are dropped).
fn take_tick<T: crate::transport::ipc::Message>(
    sub: &Sub<T>,
    tick: u64,
    stamp: impl Fn(&T) -> u64,
) -> Result<Option<T>, RunError> {
    let mut out = None;
    while let Some(m) = sub.receive().map_err(t)? {
        if stamp(&m) == tick {
            out = Some(m);
        }
    }
    Ok(out)
}

/// [`take_tick`], waiting up to `timeout` for the message to arrive. A publisher delivers to its
/// subscribers one after another, so a message another process has already acted on (the
/// controller answered the estimate) can still be on its way to this subscriber when the
/// publishing process is preempted between the two deliveries.
fn take_tick_within<T: crate::transport::ipc::Message>(
    sub: &Sub<T>,
    tick: u64,
    stamp: impl Fn(&T) -> u64,
    timeout: Duration,
) -> Result<Option<T>, RunError> {
    let deadline = Instant::now() + timeout;
    loop {
        if let Some(m) = take_tick(sub, tick, &stamp)? {
            return Ok(Some(m));
        }
        if Instant::now() >= deadline {
            return Ok(None);
        }
        std::thread::yield_now();
    }
}

impl SensorSubs {
    fn new(bus: &Bus, v: &str) -> Result<Self, RunError> {
        Ok(SensorSubs {
            clock: bus.subscriber(v, Topic::Clock).map_err(t)?,
            imu: bus.subscriber(v, Topic::Imu).map_err(t)?,
            baro: bus.subscriber(v, Topic::Baro).map_err(t)?,
            mag: bus.subscriber(v, Topic::Mag).map_err(t)?,
            gps: bus.subscriber(v, Topic::Gps).map_err(t)?,
            range: bus.subscriber(v, Topic::Range).map_err(t)?,
            esc: bus.subscriber(v, Topic::Esc).map_err(t)?,
            odometry: bus.subscriber(v, Topic::Odometry).map_err(t)?,
        })
    }

    /// Rebuilds the frame of `clock` from the sensor topics.
    fn frame(&self, clock: Clock) -> Result<SensorFrame, RunError> {
        let k = clock.stamp.tick;
        let has = |bit| clock.sensors & bit != 0;
        let odometry =
            take_tick(&self.odometry, k, |m| m.stamp.tick)?.ok_or(LockstepError::MissingOdometry { tick: k })?;
        let mut f = SensorFrame {
            clock,
            odometry,
            ..Default::default()
        };
        if has(sensor_bits::IMU) {
            f.imu = take_tick(&self.imu, k, |m| m.stamp.tick)?;
        }
        if has(sensor_bits::BARO) {
            f.baro = take_tick(&self.baro, k, |m| m.stamp.tick)?;
        }
        if has(sensor_bits::MAG) {
            f.mag = take_tick(&self.mag, k, |m| m.stamp.tick)?;
        }
        if has(sensor_bits::GPS) {
            f.gps = take_tick(&self.gps, k, |m| m.stamp.tick)?;
        }
        if has(sensor_bits::RANGE) {
            f.range = take_tick(&self.range, k, |m| m.stamp.tick)?;
        }
        if has(sensor_bits::ESC) {
            f.esc = take_tick(&self.esc, k, |m| m.stamp.tick)?;
        }
        if f.mask() != clock.sensors {
            return Err(LockstepError::MissingSensors {
                tick: k,
                announced: clock.sensors,
                received: f.mask(),
            }
            .into());
        }
        Ok(f)
    }
}

/// Options of the world process.
#[derive(Debug, Clone, Default)]
pub struct WorldOptions {
    /// Write `log.csv` here.
    pub log: Option<std::path::PathBuf>,
    /// Write the MCAP recording here (feature `mcap`).
    pub mcap: Option<std::path::PathBuf>,
    /// Write the run's summary JSON here (how `sitl` gets the world's summary back).
    pub summary: Option<std::path::PathBuf>,
    /// Pace to N × wall clock (None: as fast as possible).
    pub speed: Option<f64>,
    /// Serve a Foxglove live view here.
    pub foxglove: Option<std::net::SocketAddr>,
    /// Observers to wait for before tick 0: subscribers of the vehicles' `clock` beyond the
    /// estimator and controller (docs/messages.md, "Observers").
    pub observers: usize,
    /// The observers are lossless: each acknowledges every tick (`_world/observer_ack`) and
    /// the world publishes the next one only then, so none ever loses a sample.
    pub lossless: bool,
    /// Write the log and MCAP file every this many control ticks ([`RecordPaths::every_ticks`]).
    pub every_ticks: u64,
}

/// `rotorsim world`: runs the world, publishes sensors, takes motor commands, in lockstep.
pub fn world_process(world: WorldModel, instance: &Instance, opts: &WorldOptions) -> Result<RunSummary, RunError> {
    let mut bus = Membership::join(instance, "world")?;
    let names: Vec<String> = world.vehicles().iter().map(|v| v.name.clone()).collect();
    let timeout = Duration::from_secs_f64(world.sitl().command_timeout_s);
    let waiter = bus.waiter(WORLD_SCOPE, Wake::World).map_err(t)?;
    let mut motors: Vec<Sub<ActuatorMotors>> = Vec::new();
    let mut estimates: Vec<Sub<VehicleStateEstimate>> = Vec::new();
    let mut phases: Vec<Sub<FlightPhase>> = Vec::new();
    let mut pubs = Vec::new();
    let mut wake_estimator: Vec<Notify> = Vec::new();
    for v in world.vehicles() {
        motors.push(bus.subscriber(&v.name, Topic::Motors).map_err(t)?);
        estimates.push(bus.subscriber(&v.name, Topic::Estimate).map_err(t)?);
        phases.push(bus.subscriber(&v.name, Topic::Phase).map_err(t)?);
        pubs.push(SensorPubs::new(&bus, &v.name)?);
        wake_estimator.push(bus.notifier(&v.name, Wake::Estimator).map_err(t)?);
    }
    let acks = match opts.lossless && opts.observers > 0 {
        true => Some(
            bus.subscriber::<ObserverAck>(WORLD_SCOPE, Topic::ObserverAck)
                .map_err(t)?,
        ),
        false => None,
    };
    let mut recorder = Recorder::new(
        &world,
        &RecordPaths {
            log: opts.log.clone(),
            mcap: opts.mcap.clone(),
            live: opts.foxglove,
            every_ticks: opts.every_ticks,
        },
    )?;
    let mut runner = WorldRunner::new(world)?;

    let connected = (|| {
        for (i, name) in names.iter().enumerate() {
            wait_until(&format!("the estimator and controller of {name}"), || {
                motors[i].publishers() >= 1
                    && estimates[i].publishers() >= 1
                    && wake_estimator[i].listeners() >= 1
                    && pubs[i].clock.subscribers() >= 2
            })?;
        }
        wait_until("every controller's wake-up notifier", || {
            waiter.notifiers() >= names.len()
        })?;
        if opts.observers > 0 {
            wait_until(
                &format!("{} observer(s) subscribing to a clock", opts.observers),
                || {
                    let extra: usize = pubs.iter().map(|p| p.clock.subscribers().saturating_sub(2)).sum();
                    extra >= opts.observers
                },
            )?;
        }
        if let Some(acks) = &acks {
            wait_until(
                &format!("{} lossless observer(s) publishing acks", opts.observers),
                || acks.publishers() >= opts.observers && waiter.notifiers() >= names.len() + opts.observers,
            )?;
        }
        Ok(())
    })();
    if let Err(e) = connected {
        let _ = recorder.close();
        return Err(e);
    }

    let start = Instant::now();
    let mut cycles = CycleTimes::new();
    let flown = (|| -> Result<(), RunError> {
        loop {
            let tick = runner.tick();
            let mut frames = Vec::with_capacity(names.len());
            let cycle_start = Instant::now();
            for (i, p) in pubs.iter().enumerate() {
                let f = runner.frame(i).expect("a vehicle of the world");
                p.send(&f)?;
                wake_estimator[i].notify().map_err(t)?;
                frames.push(f);
            }
            let commands = collect_commands(&bus, &waiter, &motors, &estimates, &names, tick, timeout)?;
            cycles.record_ns(cycle_start.elapsed().as_nanos() as u64);
            if let Some(acks) = &acks {
                collect_acks(&waiter, acks, opts.observers, tick, timeout)?;
            }
            for (i, cmd) in commands.iter().enumerate() {
                let est = take_tick_within(&estimates[i], tick, |m| m.stamp.tick, timeout)?.ok_or_else(|| {
                    LockstepError::MissingEstimate {
                        tick,
                        vehicle: names[i].clone(),
                        timeout,
                    }
                })?;
                let phase = take_tick(&phases[i], tick, |m| m.stamp.tick)?;
                recorder.record(
                    &runner,
                    i,
                    &frames[i],
                    &est,
                    &crate::controller::ControlOutput { motors: *cmd, phase },
                )?;
                runner.apply(i, cmd)?;
            }
            if runner.finished() {
                return Ok(());
            }
            runner.advance()?;
            if let Some(speed) = opts.speed {
                let due = Duration::from_secs_f64(runner.sim().time_s() / speed);
                if let Some(wait) = due.checked_sub(start.elapsed()) {
                    std::thread::sleep(wait);
                }
            }
        }
    })();
    if let Err(e) = flown {
        // What was recorded so far stays readable: the log flushed, the MCAP file finished.
        let _ = recorder.close();
        return Err(e);
    }
    let summary = recorder.finish(&runner, "sitl", start.elapsed().as_secs_f64(), cycles.stats())?;
    if let Some(p) = &opts.summary {
        summary.write(p).map_err(|source| RunError::Io {
            path: p.clone(),
            source,
        })?;
    }
    // After a failure the error goes out at once (a supervisor reports the first process to
    // fail, and the peers may be why); after a run the peers are leaving anyway.
    bus.linger = PEERS_LEAVING_WAIT;
    Ok(summary)
}

/// Waits for every vehicle's command of `tick`, for `timeout` of this process's own waiting
/// (in [`SLICE`]s: a stop of this process does not count). A vehicle that stays silent is
/// blamed on its estimator when its estimate of the tick is missing too, else on its
/// controller; a process that died, by name.
fn collect_commands(
    bus: &Bus,
    waiter: &Waiter,
    motors: &[Sub<ActuatorMotors>],
    estimates: &[Sub<VehicleStateEstimate>],
    names: &[String],
    tick: u64,
    timeout: Duration,
) -> Result<Vec<ActuatorMotors>, RunError> {
    let mut got: Vec<Option<ActuatorMotors>> = vec![None; names.len()];
    let mut waited = Duration::ZERO;
    // The poll before each blocking wait is bounded (sitl::handoff) and not counted as waiting.
    let handoff = Handoff::for_this_process();
    loop {
        stop_if_signalled()?;
        let complete = handoff.poll(|| {
            for (i, sub) in motors.iter().enumerate() {
                if got[i].is_none() {
                    got[i] = take_tick(sub, tick, |m| m.stamp.tick)?;
                }
            }
            Ok::<_, RunError>(got.iter().all(|g| g.is_some()).then_some(()))
        })?;
        if complete.is_some() || got.iter().all(|g| g.is_some()) {
            return Ok(got.into_iter().map(|g| g.expect("checked")).collect());
        }
        if waited >= timeout {
            if let Some(d) = bus.dead_nodes().first() {
                return Err(LockstepError::PeerDied {
                    process: d.name.clone(),
                    pid: d.pid,
                    tick,
                }
                .into());
            }
            let late = got.iter().position(|g| g.is_none()).expect("one is missing");
            let name = &names[late];
            // The estimate is taken after the commands: here it is only looked for.
            let estimated = take_tick(&estimates[late], tick, |m| m.stamp.tick)?.is_some();
            return Err(if estimated {
                stalled(bus, "controller", Some(name), "motor command", tick, timeout)
            } else {
                stalled(bus, "estimator", Some(name), "estimate", tick, timeout)
            }
            .into());
        }
        let slice = (timeout - waited).min(SLICE);
        let began = Instant::now();
        let woke = waiter.wait(slice).map_err(t)?;
        waited += began.elapsed().min(slice);
        if woke == Woke::Interrupted {
            return Err(interrupted());
        }
    }
}

/// Waits until `expected` lossless observers (told apart by pid) have acknowledged `tick`,
/// for `timeout` of this process's own waiting, as [`collect_commands`] does.
fn collect_acks(
    waiter: &Waiter,
    acks: &Sub<ObserverAck>,
    expected: usize,
    tick: u64,
    timeout: Duration,
) -> Result<(), RunError> {
    let mut pids: Vec<u32> = Vec::with_capacity(expected);
    let mut waited = Duration::ZERO;
    loop {
        stop_if_signalled()?;
        while let Some(a) = acks.receive().map_err(t)? {
            if a.stamp.tick == tick && !pids.contains(&a.pid) {
                pids.push(a.pid);
            }
        }
        if pids.len() >= expected {
            return Ok(());
        }
        if waited >= timeout {
            return Err(LockstepError::ObserversLate {
                tick,
                acked: pids.len(),
                expected,
                timeout,
            }
            .into());
        }
        let slice = (timeout - waited).min(SLICE);
        let began = Instant::now();
        let woke = waiter.wait(slice).map_err(t)?;
        waited += began.elapsed().min(slice);
        if woke == Woke::Interrupted {
            return Err(interrupted());
        }
    }
}

/// How a peer waits for its next message: before the first tick for as long as the world may
/// take to connect everyone ([`PEER_SILENCE_LIMIT`]); after it, a silence of `limit` (counted
/// in [`SLICE`]s of this process's own waiting) is a stall, reported as `blame` says.
fn next<T: crate::transport::ipc::Message>(
    bus: &Bus,
    waiter: &Waiter,
    sub: &Sub<T>,
    served: u64,
    limit: Duration,
    blame: &dyn Fn() -> LockstepError,
    world_pid: &mut Option<u32>,
) -> Result<T, RunError> {
    let mut silent = Duration::ZERO;
    let mut seen_world = served > 0 || world_pid.is_some();
    let limit = if served == 0 { PEER_SILENCE_LIMIT } else { limit };
    let handoff = Handoff::for_this_process();
    loop {
        stop_if_signalled()?;
        if let Some(m) = handoff.poll(|| sub.receive().map_err(t))? {
            return Ok(m);
        }
        let began = Instant::now();
        match waiter.wait(SLICE).map_err(t)? {
            Woke::Notified => {}
            Woke::Interrupted => return Err(interrupted()),
            Woke::TimedOut => {
                silent += began.elapsed().min(SLICE);
                // Listing the instance's nodes reads a file per node: with 64 vehicles' peers
                // doing it ten times a second, the listing starved the world of its start-up.
                // Once the world is found, its process is watched instead.
                let world_alive = match *world_pid {
                    Some(pid) => process_alive(pid),
                    None => {
                        *world_pid = bus.alive_pid("world");
                        world_pid.is_some()
                    }
                };
                seen_world |= world_alive;
                // A peer started together with its world may look before the world is up.
                if !world_alive && (seen_world || silent >= WORLD_START_GRACE) {
                    return Err(if seen_world {
                        LockstepError::WorldGone
                    } else {
                        LockstepError::NoWorld
                    }
                    .into());
                }
                if silent >= limit {
                    return Err(if served == 0 {
                        LockstepError::Silent {
                            after: PEER_SILENCE_LIMIT,
                        }
                    } else {
                        blame()
                    }
                    .into());
                }
            }
        }
    }
}

/// `rotorsim estimator`: turns each tick's sensors into an estimate.
pub fn estimator_process(
    world: &WorldModel,
    vehicle: usize,
    kind: EstimatorKind,
    instance: &Instance,
) -> Result<u64, RunError> {
    serve_estimator(world, vehicle, make_estimator(kind, world, vehicle)?, instance)
}

/// Serves any [`crate::estimator::Estimator`] as the estimator peer of `vehicle` in a SITL run
/// (your own filter in your own process); returns the ticks served.
pub fn serve_estimator(
    world: &WorldModel,
    vehicle: usize,
    mut estimator: Box<dyn crate::estimator::Estimator>,
    instance: &Instance,
) -> Result<u64, RunError> {
    let name = &crate::run::components::vehicle_spec(world, vehicle)?.name;
    let bus = Membership::join(instance, &Instance::node_name("estimator", Some(name)))?;
    let subs = SensorSubs::new(&bus, name)?;
    let waiter = bus.waiter(name, Wake::Estimator).map_err(t)?;
    let estimate = bus
        .publisher::<VehicleStateEstimate>(name, Topic::Estimate)
        .map_err(t)?;
    let wake_controller = bus.notifier(name, Wake::Controller).map_err(t)?;
    let limit = peer_stall_limit(world);
    let mut world_pid = None;
    let mut ticks = 0;
    loop {
        // Only the world sends clocks: a silence is the world's.
        let world_stalled = || stalled(&bus, "world", None, "clock", ticks, limit);
        let clock = next(&bus, &waiter, &subs.clock, ticks, limit, &world_stalled, &mut world_pid)?;
        let frame = subs.frame(clock)?;
        estimate.send(&estimator.update(&frame)).map_err(t)?;
        wake_controller.notify().map_err(t)?;
        ticks += 1;
        if clock.flags & clock_flags::END != 0 {
            return Ok(ticks);
        }
    }
}

/// `rotorsim controller`: turns each tick's estimate into motor commands.
pub fn controller_process(
    world: &WorldModel,
    vehicle: usize,
    kind: ControllerKind,
    instance: &Instance,
) -> Result<u64, RunError> {
    serve_controller(world, vehicle, make_controller(kind, world, vehicle)?, instance)
}

/// Serves any [`crate::controller::Controller`] as the controller peer of `vehicle` in a SITL
/// run (your own controller in your own process); returns the ticks served.
pub fn serve_controller(
    world: &WorldModel,
    vehicle: usize,
    mut controller: Box<dyn crate::controller::Controller>,
    instance: &Instance,
) -> Result<u64, RunError> {
    let name = &crate::run::components::vehicle_spec(world, vehicle)?.name;
    let bus = Membership::join(instance, &Instance::node_name("controller", Some(name)))?;
    let estimates = bus
        .subscriber::<VehicleStateEstimate>(name, Topic::Estimate)
        .map_err(t)?;
    let clock = bus.subscriber::<Clock>(name, Topic::Clock).map_err(t)?;
    let waiter = bus.waiter(name, Wake::Controller).map_err(t)?;
    let motors = bus.publisher::<ActuatorMotors>(name, Topic::Motors).map_err(t)?;
    let phase = bus.publisher::<FlightPhase>(name, Topic::Phase).map_err(t)?;
    let wake_world = bus.notifier(WORLD_SCOPE, Wake::World).map_err(t)?;
    // The world's clock of a tick reaches the estimator and this process one after the other:
    // the estimate can be here before the clock is.
    let clock_wait = Duration::from_secs_f64(world.sitl().command_timeout_s);
    let limit = peer_stall_limit(world);
    let mut world_pid = None;
    let mut ticks = 0;
    loop {
        // No estimate: the estimator stalled if the world's clock of the tick is here, else
        // the world did.
        let upstream_stalled = || match take_tick(&clock, ticks, |c| c.stamp.tick) {
            Ok(Some(_)) => stalled(&bus, "estimator", Some(name), "estimate", ticks, limit),
            _ => stalled(&bus, "world", None, "clock", ticks, limit),
        };
        let est = next(
            &bus,
            &waiter,
            &estimates,
            ticks,
            limit,
            &upstream_stalled,
            &mut world_pid,
        )?;
        let k = est.stamp.tick;
        let end = take_tick_within(&clock, k, |c| c.stamp.tick, clock_wait)?
            .map(|c| c.flags & clock_flags::END != 0)
            .unwrap_or(false);
        let out = controller.update(&est);
        if let Some(p) = &out.phase {
            phase.send(p).map_err(t)?;
        }
        motors.send(&out.motors).map_err(t)?;
        wake_world.notify().map_err(t)?;
        ticks += 1;
        if end {
            return Ok(ticks);
        }
    }
}

/// Where a process's world file is, for messages.
pub fn describe(path: &Path) -> String {
    path.display().to_string()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::transport::ipc::remove_instance;

    /// Removes the test's instance even when the test fails.
    struct Scoped(Instance);
    impl Drop for Scoped {
        fn drop(&mut self) {
            remove_instance(&self.0);
        }
    }

    /// A message that arrives late (its publisher was preempted between two deliveries) is still
    /// taken; one that never comes is reported as missing once the wait is over.
    #[test]
    fn a_late_message_is_waited_for_and_a_missing_one_times_out() {
        let inst = Scoped(Instance::new(&format!("tlate{}", std::process::id())).unwrap());
        let bus = Bus::open(&inst.0, "world", false).unwrap();
        let sub = bus.subscriber::<VehicleStateEstimate>("quad", Topic::Estimate).unwrap();
        let stamp = |tick| VehicleStateEstimate {
            stamp: Stamp {
                tick,
                time_ns: tick * 4_000_000,
            },
            ..Default::default()
        };
        let short = Duration::from_millis(5);
        assert!(take_tick_within(&sub, 7, |m| m.stamp.tick, short).unwrap().is_none());
        std::thread::scope(|s| {
            let id = &inst.0;
            s.spawn(move || {
                // The estimator's side, in its own thread: publishes ticks 7 and 8 after a while.
                let other = Bus::open(id, "estimator", false).unwrap();
                let publisher = other
                    .publisher::<VehicleStateEstimate>("quad", Topic::Estimate)
                    .unwrap();
                std::thread::sleep(Duration::from_millis(30));
                publisher.send(&stamp(7)).unwrap();
                publisher.send(&stamp(8)).unwrap();
            });
            let got = take_tick_within(&sub, 7, |m| m.stamp.tick, Duration::from_secs(10)).unwrap();
            assert_eq!(got.map(|m| m.stamp.tick), Some(7));
        });
        assert!(
            take_tick_within(&sub, 9, |m| m.stamp.tick, short).unwrap().is_none(),
            "another tick is not this one"
        );
    }
}
