//! A stand-in for ArduPilot on the JSON bridge: sends servo packets in lockstep, reads the
//! replies, and reports the round trip and the bridge's own latency per frame over loopback.
//! The flight, open loop (no controller): 1 s on the ground with the motors stopped, 3 s of
//! climbing at 5 % above the hover PWM, then the motors stop and the x500 falls back and rests
//! on the ground (so the figures cover contact, free flight and an impact).
//!
//! Run: `cargo run --release --example ardupilot_client [-- --frames 20000] [--world W.toml]`
//! (starts a bridge in this process on an ephemeral port; `--record DIR` has it write log.csv
//! and recording.mcap there, as `rotorsim ardupilot` does), or against a running
//! `rotorsim ardupilot` with `--connect 127.0.0.1:9002`.

use std::net::{SocketAddr, UdpSocket};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use rotorsim::bridge::ardupilot::packet::ServoPacket;
use rotorsim::bridge::ardupilot::{Bridge, BridgeOptions};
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
    let frames: u32 = arg("--frames")
        .map(|f| f.parse().expect("--frames N"))
        .unwrap_or(20_000);
    let world_path = arg("--world").unwrap_or_else(|| concat!(env!("CARGO_MANIFEST_DIR"), "/worlds/x500.toml").into());
    let world = WorldModel::load(std::path::Path::new(&world_path)).unwrap_or_else(|e| panic!("{e}"));
    let m = &world.vehicles()[0].model;
    let hover_pwm = 1000.0 + 1000.0 * m.hover_speed(STANDARD_GRAVITY) / m.rotors[0].max_speed_rad_s;
    let climb_pwm = (1000.0 + 1.05 * (hover_pwm - 1000.0)).round() as u16;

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
    let sock = UdpSocket::bind("127.0.0.1:0").unwrap();
    sock.set_read_timeout(Some(Duration::from_secs(10))).unwrap();
    let mut buf = [0u8; 2048];
    let mut round_trip_us = Vec::with_capacity(frames as usize);
    let mut last = String::new();
    let start = Instant::now();
    for k in 0..frames {
        let pwm = if (1000..4000).contains(&k) { climb_pwm } else { 1000 };
        let packet = ServoPacket {
            frame_rate_hz: 1000,
            frame_count: k,
            pwm: vec![pwm; 4],
        }
        .encode();
        let t0 = Instant::now();
        sock.send_to(&packet, addr).unwrap();
        let (n, _) = sock.recv_from(&mut buf).expect("reply");
        round_trip_us.push(t0.elapsed().as_secs_f64() * 1e6);
        if k + 1 == frames {
            last = String::from_utf8_lossy(&buf[..n]).trim().to_string();
        }
    }
    let wall = start.elapsed().as_secs_f64();
    round_trip_us.sort_by(f64::total_cmp);
    println!(
        "{frames} frames in {wall:.3} s wall ({:.1}x real time at 1 kHz): client round trip p50 {:.1} us, p99 {:.1} us, max {:.1} us",
        frames as f64 * 1e-3 / wall,
        percentile(&round_trip_us, 0.5),
        percentile(&round_trip_us, 0.99),
        percentile(&round_trip_us, 1.0)
    );
    println!("last reply: {last}");
    if let Some(h) = bridge {
        stop.store(true, Ordering::SeqCst);
        let out = h.join().unwrap().unwrap_or_else(|e| panic!("{e}"));
        if let Some(l) = &out.report.latency {
            println!(
                "bridge (packet in -> reply out, {} frames): p50 {:.1} us, p99 {:.1} us, max {:.1} us",
                l.cycles, l.cycle_p50_us, l.cycle_p99_us, l.cycle_max_us
            );
        }
        let v = &out.summary.vehicles[0];
        println!(
            "{}: altitude {:.3}..{:.3} m",
            v.name, v.min_altitude_m, v.max_altitude_m
        );
        // The claim: 3 s at 5 % above hover PWM lifts the vehicle well clear of the ground.
        if v.max_altitude_m < v.min_altitude_m + 1.0 {
            eprintln!("the climb did not happen: altitude never rose 1 m above its minimum");
            std::process::exit(1);
        }
    }
}
