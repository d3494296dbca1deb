//! Limits, checked before anything starts or made to work: 32 vehicles fly in `sitl` (more than
//! its services are sized for are refused before any process starts, naming the limit); a
//! control rate above the IMU rate flies on a valid estimate; a run whose estimator never gives
//! a valid estimate fails `run` and `sitl` with the same line and exit code.

mod common;
#[path = "common/procs.rs"]
mod procs;

use std::path::PathBuf;
use std::process::Command;
use std::time::Duration;

use common::repo_path;
use procs::{find_processes, output_within, TempDir, TestInstance};

fn rotorsim() -> Command {
    Command::new(env!("CARGO_BIN_EXE_rotorsim"))
}

/// A world of `n` reference quads hovering at 5 m on a 2 m grid, `duration` s long.
fn fleet(dir: &TempDir, n: usize, duration: f64) -> PathBuf {
    let model = repo_path("models/x_quad.urdf");
    let mut text = format!(
        "[scenario]\nname = \"fleet\"\nduration = {duration:.1}\n\n[physics]\ndt = 0.001\nseed = 3\n\n[sitl]\ncontrol_rate = 250.0\ncommand_timeout = 60.0\n"
    );
    for i in 0..n {
        let (x, y) = ((i % 8) as f64 * 2.0, (i / 8) as f64 * 2.0);
        text.push_str(&format!(
            "\n[[vehicles]]\nname = \"q{i}\"\nmodel = \"{}\"\nposition = [{x:.1}, {y:.1}, 5.0]\nhover = true\n",
            model.display()
        ));
    }
    let path = dir.join(&format!("fleet{n}.toml"));
    std::fs::write(&path, text).unwrap();
    path
}

/// Rows of a run log as (vehicle, pz).
fn vehicle_altitudes(log: &std::path::Path) -> Vec<(String, f64)> {
    let text = std::fs::read_to_string(log).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let v = header.iter().position(|h| *h == "vehicle").unwrap();
    let z = header.iter().position(|h| *h == "pz").unwrap();
    lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            (f[v].to_string(), f[z].parse().unwrap())
        })
        .collect()
}

#[test]
fn thirty_two_vehicles_fly_in_sitl() {
    let dir = TempDir::new("fleet32");
    let inst = TestInstance::new("f32");
    let world = fleet(&dir, 32, 1.0);
    let log = dir.join("log.csv");
    let out = output_within(
        rotorsim().args([
            "sitl",
            world.to_str().unwrap(),
            "--instance",
            inst.id(),
            "--estimator",
            "ground-truth",
            "--controller",
            "hold",
            "--no-record",
            "--quiet",
            "--log",
            log.to_str().unwrap(),
        ]),
        Duration::from_secs(600),
    );
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let rows = vehicle_altitudes(&log);
    assert_eq!(
        rows.len(),
        32 * 251,
        "every vehicle logged at every tick of 1 s at 250 Hz"
    );
    for i in 0..32 {
        let name = format!("q{i}");
        let worst = rows
            .iter()
            .filter(|(v, _)| *v == name)
            .map(|(_, z)| (z - 5.0).abs())
            .fold(0.0, f64::max);
        assert!(worst < 0.05, "{name} holds 5 m (off by up to {worst} m)");
    }
    assert!(inst.shm_files().is_empty(), "{:?}", inst.shm_files());
}

#[test]
fn more_vehicles_than_sitl_is_sized_for_are_refused_before_any_process_starts() {
    let dir = TempDir::new("fleet65");
    let inst = TestInstance::new("f65");
    let world = fleet(&dir, 65, 1.0);
    let out = output_within(
        rotorsim().args(["sitl", world.to_str().unwrap(), "--instance", inst.id(), "--no-record"]),
        Duration::from_secs(120),
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "bad input: {err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains("fleet65.toml") && err.contains("65 vehicles") && err.contains("at most 64"),
        "names the file and the limit: {err}"
    );
    assert!(inst.shm_files().is_empty(), "nothing was started");
    assert!(find_processes(&["--instance", inst.id()]).is_empty());
}

/// worlds/hover.toml flown at `control_rate` Hz (the thesis IMU stays at 250 Hz).
fn hover_at(dir: &TempDir, control_rate: f64) -> PathBuf {
    let text = std::fs::read_to_string(repo_path("worlds/hover.toml"))
        .unwrap()
        .replace("control_rate = 250.0", &format!("control_rate = {control_rate:.1}"))
        .replace("duration = 10.0", "duration = 6.0")
        .replace("command_timeout = 1.0", "command_timeout = 60.0")
        .replace("../models/", &format!("{}/", repo_path("models").display()));
    let path = dir.join(&format!("hover{control_rate}.toml"));
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn a_control_rate_above_the_imu_rate_flies_on_a_valid_estimate() {
    let dir = TempDir::new("rates");
    for rate in [500.0, 1000.0] {
        let world = hover_at(&dir, rate);
        let summary = dir.join(&format!("s{rate}.json"));
        let out = output_within(
            rotorsim().args([
                "run",
                world.to_str().unwrap(),
                "--no-record",
                "--quiet",
                "--summary",
                summary.to_str().unwrap(),
            ]),
            Duration::from_secs(300),
        );
        assert!(
            out.status.success(),
            "{rate} Hz: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let s: rotorsim::record::RunSummary =
            serde_json::from_str(&std::fs::read_to_string(&summary).unwrap()).unwrap();
        let e = &s.estimator[0];
        assert!(
            e.valid_ticks as f64 > 0.9 * e.ticks as f64,
            "{rate} Hz: valid {} of {} ticks",
            e.valid_ticks,
            e.ticks
        );
        assert!(e.position_m.rms < 0.3, "{rate} Hz: position RMS {} m", e.position_m.rms);
        let v = &s.vehicles[0];
        assert!(
            v.min_altitude_m > 4.7 && v.max_altitude_m < 5.3,
            "{rate} Hz: holds 5 m ({}..{})",
            v.min_altitude_m,
            v.max_altitude_m
        );
    }
}

/// A world whose magnetometer reads a 28 Gauss field (the Earth's is about 0.5): the EKF refuses
/// every reading as implausible, so it never aligns and never gives a valid estimate.
fn never_aligned(dir: &TempDir) -> PathBuf {
    let text = format!(
        "[scenario]\nname = \"nomag\"\nduration = 1.0\n\n[sitl]\ncommand_timeout = 60.0\n\n[[vehicles]]\nname = \"quad\"\nmodel = \"{}\"\nposition = [0.0, 0.0, 5.0]\nhover = true\n\n[vehicles.sensors.mag]\nfield = [0.0, 20.0, -20.0]\n",
        repo_path("models/x_quad.urdf").display()
    );
    let path = dir.join("nomag.toml");
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn a_run_without_a_valid_estimate_fails_run_and_sitl_with_the_same_line() {
    let dir = TempDir::new("novalid");
    let world = never_aligned(&dir);
    let inst = TestInstance::new("nv");
    let summaries = [dir.join("run.json"), dir.join("sitl.json")];
    let lines: Vec<(Option<i32>, String)> = [vec!["run"], vec!["sitl", "--instance", inst.id()]]
        .iter()
        .zip(&summaries)
        .map(|(mode, summary)| {
            let out = output_within(
                rotorsim().args(mode).args([
                    world.to_str().unwrap(),
                    "--no-record",
                    "--quiet",
                    "--controller",
                    "hold",
                    "--summary",
                    summary.to_str().unwrap(),
                ]),
                Duration::from_secs(300),
            );
            let err = String::from_utf8_lossy(&out.stderr).to_string();
            (out.status.code(), err.lines().last().unwrap_or("").to_string())
        })
        .collect();
    assert_eq!(lines[0].0, Some(1), "run fails: {}", lines[0].1);
    assert!(
        lines[0]
            .1
            .contains("vehicle quad: the ekf estimator gave no valid estimate in 251 ticks"),
        "{}",
        lines[0].1
    );
    assert_eq!(lines[0], lines[1], "run and sitl fail alike");
    // The summary the user asked for is kept: it says what the failed run did.
    for summary in &summaries {
        let s: rotorsim::record::RunSummary = serde_json::from_str(
            &std::fs::read_to_string(summary).unwrap_or_else(|e| panic!("{}: {e}", summary.display())),
        )
        .unwrap();
        assert_eq!(s.estimator[0].valid_ticks, 0, "{}", summary.display());
    }
}
