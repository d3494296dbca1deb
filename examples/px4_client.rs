//! A stand-in for PX4 on the MAVLink HIL bridge: connects over TCP as PX4's `simulator_mavlink`
//! does (HEARTBEAT, then the HIL_STATE_QUATERNION request), answers every HIL_SENSOR with a
//! HIL_ACTUATOR_CONTROLS of the same `time_usec`, and reports the round trip and the bridge's
//! own latency per step over loopback. The flight, open loop (no controller): 1 s on the ground
//! with the motors stopped, 3 s of climbing at 5 % above the hover control, then the motors stop
//! and the x500 falls back and rests on the ground (contact, free flight and an impact).
//!
//! Run: `cargo run --release --example px4_client [-- --steps 5000] [--world W.toml]` (starts a
//! bridge in this process on an ephemeral port; `--record DIR` has it write log.csv and
//! recording.mcap there), or against a running `rotorsim px4` with `--connect 127.0.0.1:4560`.

use std::net::{SocketAddr, TcpStream};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use mavlink::dialects::common::*;
use mavlink::{MavHeader, MavlinkReader};
use rotorsim::bridge::px4::{Bridge, BridgeOptions};
use rotorsim::math::STANDARD_GRAVITY;
use rotorsim::run::RecordPaths;
use rotorsim::world::WorldModel;

fn arg(name: &str) -> Option<String> {
    let args: Vec<String> = std::env::args().collect();
    args.iter()
        .position(|a| a == name)
        .and_then(|i| args.get(i + 1).cloned())
}

fn percentile(sorted: &[f64], q: f64) -> f64 {
    sorted[((sorted.len() - 1) as f64 * q).round() as usize]
}

fn main() {
    let steps: usize = arg("--steps").map(|f| f.parse().expect("--steps N")).unwrap_or(5000);
    let world_path =
        arg("--world").unwrap_or_else(|| concat!(env!("CARGO_MANIFEST_DIR"), "/worlds/x500_px4.toml").into());
    let world = WorldModel::load(std::path::Path::new(&world_path)).unwrap_or_else(|e| panic!("{e}"));
    let m = &world.vehicles()[0].model;
    let hover_u = m.hover_speed(STANDARD_GRAVITY) / m.rotors[0].max_speed_rad_s;
    let climb_u = (1.05 * hover_u) as f32;
    let tick_s = 1.0 / world.vehicles()[0].sensors.imu.rate_hz;

    let stop = Arc::new(AtomicBool::new(false));
    let (addr, bridge): (SocketAddr, Option<std::thread::JoinHandle<_>>) = match arg("--connect") {
        Some(a) => (a.parse().expect("--connect ip:port"), None),
        None => {
            let opts = BridgeOptions {
                bind: Some("127.0.0.1:0".parse().unwrap()),
                stop: Some(stop.clone()),
                ..Default::default()
            };
            let paths = match arg("--record") {
                Some(dir) => {
                    let dir = std::path::PathBuf::from(dir);
                    std::fs::create_dir_all(&dir).expect("--record directory");
                    RecordPaths {
                        log: Some(dir.join("log.csv")),
                        mcap: Some(dir.join("recording.mcap")),
                        live: None,
                        ..Default::default()
                    }
                }
                None => RecordPaths::default(),
            };
            let b = Bridge::new(world, opts, &paths).unwrap_or_else(|e| panic!("{e}"));
            (b.local_addr(), Some(std::thread::spawn(move || b.run())))
        }
    };
    let stream = TcpStream::connect(addr).expect("connect to the bridge");
    stream.set_nodelay(true).unwrap();
    stream.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
    let mut out = stream.try_clone().unwrap();
    let mut reader = MavlinkReader::new(stream);
    let mut header = MavHeader {
        system_id: 1,
        component_id: 1,
        sequence: 0,
    };
    let mut send = |m: &MavMessage| {
        mavlink::write_v2_msg(&mut out, header, m).expect("send");
        header.sequence = header.sequence.wrapping_add(1);
    };
    send(&MavMessage::HEARTBEAT(HEARTBEAT_DATA {
        autopilot: MavAutopilot::MAV_AUTOPILOT_PX4,
        ..HEARTBEAT_DATA::DEFAULT
    }));
    send(&MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
        command: MavCmd::MAV_CMD_SET_MESSAGE_INTERVAL,
        param1: 115.0,
        param2: 5000.0,
        ..COMMAND_LONG_DATA::DEFAULT
    }));
    let mut round_trip_us = Vec::with_capacity(steps);
    let mut last: Option<HIL_SENSOR_DATA> = None;
    let mut max_alt_mm = i32::MIN;
    let mut min_alt_mm = i32::MAX;
    let mut answered_at: Option<Instant> = None;
    let start = Instant::now();
    let mut k = 0;
    while k < steps {
        let (_, msg) = reader
            .read_any_message::<MavMessage>()
            .expect("a message from the bridge");
        match msg {
            MavMessage::HIL_SENSOR(s) => {
                if let Some(t) = answered_at.take() {
                    round_trip_us.push(t.elapsed().as_secs_f64() * 1e6);
                }
                let t = s.time_usec as f64 * 1e-6;
                let u = if (1.0..4.0).contains(&t) { climb_u } else { 0.0 };
                let mut controls = [0f32; 16];
                controls[..4].fill(u);
                send(&MavMessage::HIL_ACTUATOR_CONTROLS(HIL_ACTUATOR_CONTROLS_DATA {
                    time_usec: s.time_usec,
                    flags: HilActuatorControlsFlags::HIL_ACTUATOR_CONTROLS_FLAGS_LOCKSTEP,
                    controls,
                    mode: MavModeFlag::MAV_MODE_FLAG_SAFETY_ARMED | MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
                }));
                answered_at = Some(Instant::now());
                last = Some(s);
                k += 1;
            }
            MavMessage::HIL_STATE_QUATERNION(s) => {
                max_alt_mm = max_alt_mm.max(s.alt);
                min_alt_mm = min_alt_mm.min(s.alt);
            }
            _ => {}
        }
    }
    let wall = start.elapsed().as_secs_f64();
    round_trip_us.sort_by(f64::total_cmp);
    let sim = steps as f64 * tick_s;
    println!(
        "{steps} steps in {wall:.3} s wall ({:.1}x real time at {:.0} Hz): stand-in round trip (answer out -> next HIL_SENSOR in) p50 {:.1} us, p99 {:.1} us, max {:.1} us",
        sim / wall,
        1.0 / tick_s,
        percentile(&round_trip_us, 0.5),
        percentile(&round_trip_us, 0.99),
        percentile(&round_trip_us, 1.0)
    );
    let s = last.expect("HIL_SENSOR");
    println!(
        "last HIL_SENSOR: t {} us, accel FRD [{:.3}, {:.3}, {:.3}] m/s^2, gyro FRD [{:.4}, {:.4}, {:.4}] rad/s",
        s.time_usec, s.xacc, s.yacc, s.zacc, s.xgyro, s.ygyro, s.zgyro
    );
    let climbed = (max_alt_mm - min_alt_mm) as f64 * 1e-3;
    println!("altitude range {climbed:.3} m (ground truth, HIL_STATE_QUATERNION)");
    if let Some(h) = bridge {
        stop.store(true, Ordering::SeqCst);
        let out = h.join().unwrap().unwrap_or_else(|e| panic!("{e}"));
        let r = &out.report;
        if let Some(l) = &r.latency {
            println!(
                "bridge (answer in -> HIL_SENSOR out, {} steps): p50 {:.1} us, p99 {:.1} us, max {:.1} us",
                l.cycles, l.cycle_p50_us, l.cycle_p99_us, l.cycle_max_us
            );
        }
        println!(
            "link: {} steps ({} free-running), {} answers, {} missed, {} duplicated",
            r.steps, r.free_run_steps, r.replies, r.missed_steps, r.duplicate_replies
        );
    }
    // The claim: 3 s at 5 % above the hover control lifts the vehicle well clear of the ground.
    if climbed < 1.0 {
        eprintln!("the climb did not happen: altitude rose {climbed:.3} m");
        std::process::exit(1);
    }
}
