//! What a run keeps: the per-tick log, the per-vehicle tracks and estimator evaluation, and the
//! summary built from them. `run` and the `sitl` world process record through this one type,
//! tick by tick in the same order, so their outputs agree byte for byte.

use std::path::Path;

use super::{RunError, WorldRunner};
use crate::controller::ControlOutput;
use crate::estimator::Evaluator;
use crate::messages::{estimate_source, SensorFrame, VehicleStateEstimate};
use crate::record::flip::FlipTracker;
#[cfg(feature = "live")]
use crate::record::live::LiveView;
#[cfg(feature = "mcap")]
use crate::record::mcap::McapRecorder;
use crate::record::VehicleTracker;
use crate::record::{LockstepStats, RunLog, RunSummary};
use crate::world::WorldModel;

/// Where a run's records go.
#[derive(Debug, Clone, Default)]
pub struct RecordPaths {
    /// Write `log.csv` (one row per recorded control tick and vehicle) here.
    pub log: Option<std::path::PathBuf>,
    /// Write the MCAP recording of every topic here (feature `mcap`; ignored without it).
    pub mcap: Option<std::path::PathBuf>,
    /// Serve a Foxglove live view here (`record::live`).
    pub live: Option<std::net::SocketAddr>,
    /// Write the log and the MCAP file every this many control ticks (0 or 1: every tick),
    /// and always the last one: an hour at 250 Hz is 0.6 GB of log and 0.9 GB of MCAP at
    /// every tick. The summary still sees every tick.
    pub every_ticks: u64,
}

/// A log rate that does not divide the control rate into whole ticks.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error(
    "--log-rate {log_rate_hz}: must divide the control rate {control_hz} Hz into whole ticks (at most {control_hz})"
)]
pub struct LogRateError {
    /// The rate asked for, Hz.
    pub log_rate_hz: f64,
    /// The world's control rate, Hz.
    pub control_hz: f64,
}

/// [`RecordPaths::every_ticks`] for `--log-rate HZ`: the control ticks between two records,
/// which must be whole (the rate divides the control rate).
pub fn every_ticks_for(world: &WorldModel, log_rate_hz: f64) -> Result<u64, LogRateError> {
    let control_hz = 1e9 / world.control_period_ns() as f64;
    let ratio = control_hz / log_rate_hz;
    let n = ratio.round();
    if !(log_rate_hz.is_finite() && log_rate_hz > 0.0) || n < 1.0 || (ratio - n).abs() > 1e-9 * ratio {
        return Err(LogRateError {
            log_rate_hz,
            control_hz,
        });
    }
    Ok(n as u64)
}

/// The recording side of a run, fed every control tick by the runner: the CSV log and MCAP file (at
/// [`RecordPaths::every_ticks`]), the Foxglove live view, and the per-vehicle trackers behind the
/// summary (flight envelope, estimator error against truth, flip metrics), which see every tick.
pub struct Recorder {
    log: Option<RunLog>,
    #[cfg(feature = "mcap")]
    mcap: Option<McapRecorder>,
    #[cfg(feature = "live")]
    live: Option<LiveView>,
    trackers: Vec<VehicleTracker>,
    evaluators: Vec<Option<Evaluator>>,
    flips: Vec<FlipTracker>,
    names: Vec<String>,
    source: String,
    scenario: String,
    every_ticks: u64,
}

fn estimator_name(source: u32) -> &'static str {
    match source {
        estimate_source::EKF => "ekf",
        estimate_source::DEAD_RECKONING => "dead-reckoning",
        estimate_source::GROUND_TRUTH => "ground-truth",
        _ => "custom",
    }
}

impl Recorder {
    /// Opens every record `paths` asks for, for the vehicles of `world`. A file that cannot be
    /// created or a live-view address that cannot be bound is an error naming it.
    pub fn new(world: &WorldModel, paths: &RecordPaths) -> Result<Self, RunError> {
        let log_path: Option<&Path> = paths.log.as_deref();
        let names: Vec<String> = world.vehicles().iter().map(|v| v.name.clone()).collect();
        let max_rotors = world.vehicles().iter().map(|v| v.model.rotors.len()).max().unwrap_or(0);
        let log = match log_path {
            Some(p) => Some(RunLog::create(p, &names, max_rotors).map_err(|source| RunError::Io {
                path: p.to_path_buf(),
                source,
            })?),
            None => None,
        };
        #[cfg(feature = "mcap")]
        let mcap = match &paths.mcap {
            Some(p) => Some(McapRecorder::create(p)?),
            None => None,
        };
        #[cfg(not(feature = "mcap"))]
        if paths.mcap.is_some() {
            return Err(RunError::Unsupported("MCAP recording", "mcap"));
        }
        #[cfg(feature = "live")]
        let live = match paths.live {
            Some(a) => Some(LiveView::start(a, world)?),
            None => None,
        };
        #[cfg(not(feature = "live"))]
        if paths.live.is_some() {
            return Err(RunError::Unsupported("the live view", "live"));
        }
        Ok(Recorder {
            log,
            #[cfg(feature = "mcap")]
            mcap,
            #[cfg(feature = "live")]
            live,
            trackers: world
                .vehicles()
                .iter()
                .map(|v| VehicleTracker::new(&v.name, v.pose.translation.into()))
                .collect(),
            evaluators: vec![None; names.len()],
            flips: names.iter().map(|n| FlipTracker::new(n)).collect(),
            names,
            source: world.source().display().to_string(),
            scenario: world.name().to_string(),
            every_ticks: paths.every_ticks,
        })
    }

    /// One vehicle's tick: what it sensed, what was estimated, what was commanded.
    pub fn record(
        &mut self,
        runner: &WorldRunner,
        vehicle: usize,
        frame: &SensorFrame,
        est: &VehicleStateEstimate,
        out: &ControlOutput,
    ) -> Result<(), RunError> {
        let cmd = &out.motors;
        self.trackers[vehicle].observe(&frame.odometry);
        let phase = out.phase_or_idle();
        self.flips[vehicle].observe(&frame.odometry, &phase);
        if est.source != estimate_source::GROUND_TRUTH {
            let name = &self.names[vehicle];
            self.evaluators[vehicle]
                .get_or_insert_with(|| Evaluator::new(name, estimator_name(est.source)))
                .observe(
                    &frame.odometry,
                    est,
                    runner.true_imu_biases(vehicle).expect("a vehicle of the run"),
                );
        }
        let due = frame.clock.stamp.tick.is_multiple_of(self.every_ticks.max(1)) || runner.finished();
        if let Some(log) = self.log.as_mut().filter(|_| due) {
            log.record(vehicle, frame, est, cmd, &phase)
                .map_err(|source| RunError::Io {
                    path: log.path().to_path_buf(),
                    source,
                })?;
        }
        #[cfg(feature = "mcap")]
        if let Some(m) = self.mcap.as_mut().filter(|_| due) {
            record_mcap(m, runner.sim(), vehicle, frame, est, out, runner.contacts())?;
        }
        #[cfg(feature = "live")]
        if let Some(l) = self.live.as_mut() {
            l.update_obstacles(|i| {
                runner
                    .sim()
                    .obstacle_pose(i)
                    .expect("the live view draws the world's own obstacles")
            });
            let o = &frame.odometry;
            l.pose(vehicle, o.stamp.time_ns, &o.position_m, &o.q_wxyz);
        }
        Ok(())
    }

    /// Completes the files so far — the log flushed, the MCAP file's summary and footer written
    /// — for a run that ends early (a signal, a failed peer) as for one that ends.
    pub fn close(&mut self) -> Result<(), RunError> {
        if let Some(log) = self.log.as_mut() {
            log.flush().map_err(|source| RunError::Io {
                path: log.path().to_path_buf(),
                source,
            })?;
        }
        #[cfg(feature = "mcap")]
        if let Some(m) = self.mcap.as_mut() {
            m.finish()?;
        }
        Ok(())
    }

    /// Closes the records ([`Recorder::close`]) and returns the run's summary.
    pub fn finish(
        mut self,
        runner: &WorldRunner,
        mode: &str,
        wall_s: f64,
        lockstep: Option<LockstepStats>,
    ) -> Result<RunSummary, RunError> {
        self.close()?;
        let sim_time = runner.sim().time_s();
        Ok(RunSummary {
            world: self.source,
            scenario: self.scenario,
            mode: mode.into(),
            ticks: runner.tick() + 1,
            sim_time_s: sim_time,
            wall_time_s: wall_s,
            real_time_factor: sim_time / wall_s.max(1e-9),
            vehicles: self.trackers.iter().map(|t| t.summary()).collect(),
            lockstep,
            estimator: self.evaluators.iter().flatten().map(|e| e.report()).collect(),
            flip: self.flips.iter().filter_map(|f| f.report()).collect(),
        })
    }
}

/// A contact event as recorded: the bodies by name.
#[cfg(feature = "mcap")]
#[derive(serde::Serialize)]
struct NamedContact<'a> {
    tick: u64,
    vehicle: &'a str,
    other: &'a str,
    impulse: f64,
    point_w: [f64; 3],
    normal_w: [f64; 3],
}

#[cfg(feature = "mcap")]
/// One vehicle's tick into the MCAP file: every sensor message, ground truth and its pose, the
/// estimate, the command, and contacts that began.
fn record_mcap(
    m: &mut McapRecorder,
    sim: &crate::sim::Sim,
    index: usize,
    f: &SensorFrame,
    est: &VehicleStateEstimate,
    out: &ControlOutput,
    contacts: &[crate::sim::ContactEvent],
) -> Result<(), crate::record::RecordError> {
    let cmd = &out.motors;
    let t = f.clock.stamp.time_ns;
    let vehicle = sim.body_name(crate::sim::Body::Vehicle(index));
    let topic = |name: &str| format!("/{vehicle}/{name}");
    m.write(&topic("clock"), "rotorsim.Clock", t, &f.clock)?;
    if let Some(x) = &f.imu {
        m.write(&topic("vehicle_imu"), "rotorsim.VehicleImu", t, x)?;
    }
    if let Some(x) = &f.baro {
        m.write(&topic("sensor_baro"), "rotorsim.SensorBaro", t, x)?;
    }
    if let Some(x) = &f.mag {
        m.write(&topic("sensor_mag"), "rotorsim.SensorMag", t, x)?;
    }
    if let Some(x) = &f.gps {
        m.write(&topic("sensor_gps"), "rotorsim.SensorGps", t, x)?;
    }
    if let Some(x) = &f.range {
        m.write(&topic("distance_sensor"), "rotorsim.SensorRange", t, x)?;
    }
    if let Some(x) = &f.esc {
        m.write(&topic("esc_status"), "rotorsim.EscStatus", t, x)?;
    }
    m.write(&topic("vehicle_odometry"), "rotorsim.VehicleOdometry", t, &f.odometry)?;
    m.write_pose(vehicle, t, &f.odometry.position_m, &f.odometry.q_wxyz)?;
    m.write(
        &topic("vehicle_state_estimate"),
        "rotorsim.VehicleStateEstimate",
        t,
        est,
    )?;
    m.write(&topic("actuator_motors"), "rotorsim.ActuatorMotors", t, cmd)?;
    if let Some(phase) = &out.phase {
        m.write(&topic("flight_phase"), "rotorsim.FlightPhase", t, phase)?;
    }
    // Contacts that began during the steps to this tick, this vehicle's, the other body named.
    for c in contacts.iter().filter(|c| c.vehicle == index) {
        let named = NamedContact {
            tick: c.tick,
            vehicle,
            other: sim.body_name(c.other),
            impulse: c.impulse,
            point_w: c.point_w,
            normal_w: c.normal_w,
        };
        m.write(&topic("contact"), "rotorsim.ContactEvent", t, &named)?;
    }
    Ok(())
}
