//! The run directory: a run writes summary.json, log.csv, recording.mcap and plots; the MCAP
//! recording read back agrees with the log and the summary; plots are PNG files.

mod common;
#[path = "common/procs.rs"]
mod procs;

use common::repo_path;
use procs::TempDir;
use rotorsim::record::mcap::read_messages;

#[test]
fn a_run_writes_its_directory_and_the_recording_reads_back_as_the_run() {
    let dir = TempDir::new("recording");
    let run_dir = dir.join("run");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_rotorsim"))
        .args([
            "run",
            repo_path("worlds/hover.toml").to_str().unwrap(),
            "--run-dir",
            run_dir.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(String::from_utf8_lossy(&out.stdout).contains(&format!("run directory: {}", run_dir.display())));
    for f in ["summary.json", "log.csv", "recording.mcap"] {
        assert!(run_dir.join(f).is_file(), "{f}");
    }
    let plots: Vec<_> = std::fs::read_dir(run_dir.join("plots"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    assert!(plots.len() >= 5, "{plots:?}");
    for p in &plots {
        let bytes = std::fs::read(p).unwrap();
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{} is a PNG", p.display());
    }

    let messages = read_messages(&run_dir.join("recording.mcap")).unwrap();
    let odometry: Vec<&serde_json::Value> = messages
        .iter()
        .filter(|m| m.0 == "/quad/vehicle_odometry")
        .map(|m| &m.2)
        .collect();
    let log = std::fs::read_to_string(run_dir.join("log.csv")).unwrap();
    let rows: Vec<Vec<&str>> = log.lines().skip(1).map(|l| l.split(',').collect()).collect();
    assert_eq!(odometry.len(), rows.len(), "one odometry message per logged tick");
    for (o, r) in odometry.iter().zip(&rows) {
        let z: f64 = r[5].parse().unwrap();
        assert_eq!(
            o["position_m"][2].as_f64().unwrap(),
            z,
            "the recording holds the logged state exactly"
        );
        assert_eq!(o["stamp"]["tick"].as_u64().unwrap().to_string(), r[0]);
    }
    for topic in [
        "/quad/vehicle_imu",
        "/quad/sensor_baro",
        "/quad/sensor_mag",
        "/quad/sensor_gps",
        "/quad/vehicle_state_estimate",
        "/quad/actuator_motors",
        "/tf",
    ] {
        assert!(messages.iter().any(|m| m.0 == topic), "{topic} recorded");
    }
    let tf = messages.iter().find(|m| m.0 == "/tf").unwrap();
    assert_eq!(tf.2["child_frame_id"], "quad/base_link");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run_dir.join("summary.json")).unwrap()).unwrap();
    let last = odometry.last().unwrap();
    assert_eq!(summary["vehicles"][0]["final_position_m"], last["position_m"]);
    assert_eq!(summary["estimator"][0]["estimator"], "ekf");
}

#[test]
fn every_subcommand_has_help() {
    for cmd in [
        "sitl",
        "run",
        "world",
        "estimator",
        "controller",
        "plot",
        "check",
        "replay",
        "simulate",
        "messages",
    ] {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_rotorsim"))
            .args([cmd, "--help"])
            .output()
            .unwrap();
        assert!(out.status.success(), "{cmd} --help");
        assert!(
            String::from_utf8_lossy(&out.stdout).contains("Usage"),
            "{cmd} --help prints usage"
        );
    }
}

/// `--log-rate 10` on a 250 Hz world: log.csv and the MCAP file hold every 25th tick and the
/// last one (25 times smaller), the summary is the full run's (it sees every tick).
#[test]
fn log_rate_thins_the_log_and_the_recording_but_not_the_summary() {
    let dir = TempDir::new("lograte");
    let run = |tag: &str, extra: &[&str]| -> (std::path::PathBuf, serde_json::Value) {
        let run_dir = dir.join(tag);
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_rotorsim"))
            .args([
                "run",
                repo_path("worlds/hover.toml").to_str().unwrap(),
                "--no-plots",
                "--quiet",
            ])
            .args(["--run-dir", run_dir.to_str().unwrap()])
            .args(extra)
            .output()
            .unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let mut s: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(run_dir.join("summary.json")).unwrap()).unwrap();
        for wall in ["wall_time_s", "real_time_factor"] {
            s.as_object_mut().unwrap().remove(wall);
        }
        (run_dir, s)
    };
    let (full, full_summary) = run("full", &[]);
    let (thin, thin_summary) = run("thin", &["--log-rate", "10"]);
    assert_eq!(full_summary, thin_summary, "the summary sees every tick either way");
    let ticks = |d: &std::path::Path| -> Vec<u64> {
        std::fs::read_to_string(d.join("log.csv"))
            .unwrap()
            .lines()
            .skip(1)
            .map(|l| l.split(',').next().unwrap().parse().unwrap())
            .collect()
    };
    assert_eq!(ticks(&full).len(), 2501);
    let expected: Vec<u64> = (0..=2500).step_by(25).collect();
    assert_eq!(ticks(&thin), expected, "every 25th tick, the last included");
    let clocks = read_messages(&thin.join("recording.mcap"))
        .unwrap()
        .iter()
        .filter(|(t, _, _)| t == "/quad/clock")
        .count();
    assert_eq!(clocks, expected.len());
    let bad = std::process::Command::new(env!("CARGO_BIN_EXE_rotorsim"))
        .args([
            "run",
            repo_path("worlds/hover.toml").to_str().unwrap(),
            "--no-record",
            "--log-rate",
            "7",
        ])
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&bad.stderr).contains("--log-rate 7: must divide the control rate 250 Hz"),
        "{}",
        String::from_utf8_lossy(&bad.stderr)
    );
}
