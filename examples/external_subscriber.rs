//! An external subscriber: a process of your own that reads a vehicle's IMU stream straight
//! from iceoryx2 shared memory while a SITL run flies — the pattern for attaching your own
//! estimator, controller or logger. It is woken with the estimator every control tick (the
//! world never waits for it: a slow reader loses samples, it cannot stall the run) and prints
//! what it saw.
//!
//! Self-contained: `cargo run --release --example external_subscriber` starts a 5 s hover SITL
//! run (world, estimator and controller in a child process) and reads it from this one.
//! Attached: start `rotorsim sitl --instance demo` elsewhere, then
//! `cargo run --release --example external_subscriber -- --instance demo [--vehicle quad]`.

mod common;
use std::time::{Duration, Instant};

use common::*;
use rotorsim::math::Vec3;
use rotorsim::messages::{clock_flags, Clock, VehicleImu};
use rotorsim::run::components::{ControllerKind, EstimatorKind};
use rotorsim::sitl::processes::{controller_process, estimator_process, world_process, WorldOptions};
use rotorsim::transport::ipc::{remove_instance, Bus, Woke};
use rotorsim::transport::{Instance, Topic, Wake};
use rotorsim::world::WorldModel;

/// The SITL side of the self-contained demo: three lockstep peers over `instance`.
fn simulate(instance: &Instance) -> Result<(), String> {
    let loaded = WorldModel::load(&repo("worlds/hover.toml")).map_err(|e| e.to_string())?;
    let world = loaded
        .to_builder()
        .duration_s(loaded.duration_s().min(5.0))
        .build()
        .map_err(|e| e.to_string())?;
    let (w1, w2) = (world.clone(), world.clone());
    let (i1, i2) = (instance.clone(), instance.clone());
    let est = std::thread::spawn(move || estimator_process(&w1, 0, EstimatorKind::Ekf, &i1).map_err(|e| e.to_string()));
    let ctl =
        std::thread::spawn(move || controller_process(&w2, 0, ControllerKind::Hold, &i2).map_err(|e| e.to_string()));
    let opts = WorldOptions::default();
    let summary = world_process(world, instance, &opts).map_err(|e| format!("world: {e}"))?;
    est.join().map_err(|_| "estimator thread panicked")??;
    ctl.join().map_err(|_| "controller thread panicked")??;
    eprintln!(
        "[sitl] {} ticks, {:.0}x real time",
        summary.ticks, summary.real_time_factor
    );
    Ok(())
}

/// How long the reader waits for the first sample (the run may take a while to start).
const STARTUP_WAIT: Duration = Duration::from_secs(60);
/// How long the reader waits, once samples flow, for the next sample or wake-up before it
/// takes the run as over.
const SILENCE: Duration = Duration::from_secs(5);

#[derive(Default)]
struct ImuStats {
    samples: u64,
    gaps: u64,
    /// Samples whose timestamp is not after the one before (dropped from the statistics).
    out_of_order: u64,
    first_ns: Option<u64>,
    last_ns: Option<u64>,
    period_ns: u64,
    accel_sum: Vec3,
    gyro_sum: Vec3,
    gyro_sq: Vec3,
}

impl ImuStats {
    fn add(&mut self, m: &VehicleImu) {
        if let Some(last) = self.last_ns {
            if m.timestamp_sample_ns <= last {
                self.out_of_order += 1;
                return;
            }
            let step = m.timestamp_sample_ns - last;
            if self.period_ns == 0 {
                self.period_ns = step;
            } else if step > self.period_ns {
                self.gaps += step / self.period_ns - 1;
            }
        }
        self.first_ns.get_or_insert(m.timestamp_sample_ns);
        self.last_ns = Some(m.timestamp_sample_ns);
        self.samples += 1;
        let g = Vec3::from(m.gyro_rad_s);
        self.accel_sum += Vec3::from(m.accel_m_s2);
        self.gyro_sum += g;
        self.gyro_sq += g.component_mul(&g);
    }
}

/// The reader's ports on `vehicle`'s IMU and clock, and the estimator's wake-up event. Services
/// are opened or created, so the ports may exist before the run starts: nothing is missed.
struct Ports {
    _bus: Bus,
    imu: rotorsim::transport::ipc::Sub<VehicleImu>,
    clock: rotorsim::transport::ipc::Sub<Clock>,
    waiter: rotorsim::transport::ipc::Waiter,
}

fn attach(instance: &Instance, vehicle: &str) -> Result<Ports, String> {
    let bus = Bus::open(instance, "external_subscriber", true).map_err(|e| e.to_string())?;
    let imu = bus
        .subscriber::<VehicleImu>(vehicle, Topic::Imu)
        .map_err(|e| e.to_string())?;
    let clock = bus
        .subscriber::<Clock>(vehicle, Topic::Clock)
        .map_err(|e| e.to_string())?;
    let waiter = bus.waiter(vehicle, Wake::Estimator).map_err(|e| e.to_string())?;
    Ok(Ports {
        _bus: bus,
        imu,
        clock,
        waiter,
    })
}

/// Reads the IMU until the run's last tick (or Ctrl-C, or [`SILENCE`] without a sample or
/// wake-up once samples flow, or no sample in the first [`STARTUP_WAIT`]).
fn subscribe(ports: &Ports) -> Result<ImuStats, String> {
    let Ports { imu, clock, waiter, .. } = ports;
    let mut stats = ImuStats::default();
    let started = Instant::now();
    let mut last_heard = started;
    loop {
        let woke = waiter.wait(Duration::from_millis(100)).map_err(|e| e.to_string())?;
        let before = stats.samples + stats.out_of_order;
        while let Some(m) = imu.receive().map_err(|e| e.to_string())? {
            stats.add(&m);
        }
        let mut end = false;
        while let Some(c) = clock.receive().map_err(|e| e.to_string())? {
            end |= c.flags & clock_flags::END != 0;
        }
        let heard = stats.samples + stats.out_of_order > before;
        match woke {
            Woke::Interrupted => break,
            Woke::Notified => last_heard = Instant::now(),
            Woke::TimedOut if heard => last_heard = Instant::now(),
            Woke::TimedOut => {}
        }
        let silent = if stats.samples == 0 {
            started.elapsed() > STARTUP_WAIT
        } else {
            last_heard.elapsed() > SILENCE
        };
        if end || silent {
            break;
        }
    }
    Ok(stats)
}

fn arg(name: &str) -> Option<String> {
    let args: Vec<String> = std::env::args().collect();
    args.iter()
        .position(|a| a == name)
        .and_then(|i| args.get(i + 1).cloned())
}

fn main() -> std::process::ExitCode {
    main_with(|| {
        if let Some(id) = arg("--simulate") {
            return simulate(&Instance::new(&id).map_err(|e| e.to_string())?);
        }
        let vehicle = arg("--vehicle").unwrap_or_else(|| "quad".into());
        let (instance, ports, child) = match arg("--instance") {
            Some(id) => {
                let instance = Instance::new(&id).map_err(|e| e.to_string())?;
                let ports = attach(&instance, &vehicle)?;
                (instance, ports, None)
            }
            None => {
                // Attach before the run starts, so the demo sees the stream from its first sample.
                let instance = Instance::unique();
                let ports = attach(&instance, &vehicle)?;
                let exe = std::env::current_exe().map_err(|e| e.to_string())?;
                let child = std::process::Command::new(exe)
                    .args(["--simulate", &instance.id])
                    .spawn()
                    .map_err(|e| format!("cannot start the SITL child: {e}"))?;
                (instance, ports, Some(child))
            }
        };
        let result = subscribe(&ports);
        drop(ports);
        if let Some(mut child) = child {
            let status = child.wait().map_err(|e| e.to_string())?;
            remove_instance(&instance);
            if !status.success() {
                return Err(format!("the SITL child failed ({status})"));
            }
        }
        let s = result?;
        if s.samples == 0 {
            return Err(format!("no IMU samples on rotorsim/{}/{vehicle}/imu", instance.id));
        }
        let n = s.samples as f64;
        let accel = s.accel_sum / n;
        let gyro_mean = s.gyro_sum / n;
        let gyro_std = (s.gyro_sq / n - gyro_mean.component_mul(&gyro_mean)).map(|x| x.max(0.0).sqrt());
        println!(
            "read {} IMU samples from rotorsim/{}/{vehicle}/imu ({} missed), every {:.1} ms of simulated time",
            s.samples,
            instance.id,
            s.gaps,
            s.period_ns as f64 * 1e-6
        );
        let span_s = |ns: Option<u64>| ns.unwrap_or(0) as f64 * 1e-9;
        println!(
            "sample times from {:.3} s to {:.3} s; out of order: {}",
            span_s(s.first_ns),
            span_s(s.last_ns),
            s.out_of_order
        );
        println!(
            "mean specific force [{:.3}, {:.3}, {:.3}] m/s^2 (|f| = {:.3}: hover holds gravity), gyro mean [{:.4}, {:.4}, {:.4}] std [{:.4}, {:.4}, {:.4}] rad/s",
            accel.x, accel.y, accel.z, accel.norm(), gyro_mean.x, gyro_mean.y, gyro_mean.z, gyro_std.x, gyro_std.y, gyro_std.z
        );
        Ok(())
    })
}
