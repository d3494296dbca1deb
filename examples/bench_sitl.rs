//! Lockstep SITL figures: the cycle latency world → estimator → controller → world (p50/p99)
//! and the real-time factor of `sitl` (pinned to one CPU, and unpinned) and `run`, at 1 kHz
//! physics, 1 kHz IMU sampling and 250 Hz control, on `worlds/hover.toml`. Medians of 5 runs.
//! Each `sitl` mode runs with the default blocking wait and with the polling hand-off
//! (`sitl::handoff`: `ROTORSIM_HANDOFF=yield:50` pinned, `spin:100` unpinned), so the two are
//! compared in the same run.
//!
//! Run: `cargo build --release && cargo run --release --example bench_sitl`

use std::path::PathBuf;
use std::process::Command;

use rotorsim::record::RunSummary;

fn rotorsim_exe() -> PathBuf {
    // target/release/examples/bench_sitl -> target/release/rotorsim
    let me = std::env::current_exe().expect("own path");
    me.parent()
        .and_then(|p| p.parent())
        .map(|p| p.join("rotorsim"))
        .expect("target dir")
}

fn once(args: &[&str], handoff: Option<&str>) -> RunSummary {
    let summary = std::env::temp_dir().join(format!("rotorsim-bench-{}.json", std::process::id()));
    let world = concat!(env!("CARGO_MANIFEST_DIR"), "/worlds/hover.toml");
    let mut cmd = Command::new(rotorsim_exe());
    if let Some(h) = handoff {
        cmd.env("ROTORSIM_HANDOFF", h);
    }
    let out = cmd
        .args(args)
        .arg(world)
        // The transport and lockstep cost, not the EKF's or the recorder's.
        .args([
            "--estimator",
            "ground-truth",
            "--no-record",
            "--summary",
            summary.to_str().unwrap(),
        ])
        .output()
        .expect("rotorsim runs (build it first: cargo build --release)");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let s: RunSummary = serde_json::from_str(&std::fs::read_to_string(&summary).unwrap()).unwrap();
    let _ = std::fs::remove_file(summary);
    s
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    for (label, args, handoff) in [
        ("sitl pinned (default)", vec!["sitl", "--quiet"], None),
        ("sitl pinned, yield:50", vec!["sitl", "--quiet"], Some("yield:50")),
        ("sitl unpinned (default)", vec!["sitl", "--quiet", "--no-pin"], None),
        (
            "sitl unpinned, spin:100",
            vec!["sitl", "--quiet", "--no-pin"],
            Some("spin:100"),
        ),
        ("run (one process)", vec!["run"], None),
    ] {
        let runs: Vec<RunSummary> = (0..5).map(|_| once(&args, handoff)).collect();
        let rtf = median(runs.iter().map(|s| s.real_time_factor).collect());
        print!("{label:<26} real-time factor {rtf:>6.0}x (median of 5)");
        if runs[0].lockstep.is_some() {
            let p50 = median(runs.iter().map(|s| s.lockstep.as_ref().unwrap().cycle_p50_us).collect());
            let p99 = median(runs.iter().map(|s| s.lockstep.as_ref().unwrap().cycle_p99_us).collect());
            print!(", lockstep cycle p50 {p50:.1} us, p99 {p99:.1} us");
        }
        println!();
    }
}
