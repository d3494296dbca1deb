//! An hour of simulated flight (tests/data/soak_hover.toml, recording off) in `sitl` and in
//! `run`: every process's resident memory, read from the kernel's own counter for it
//! (/proc/<pid>/status VmRSS) all through the run, stays flat — the world process used to keep
//! every lockstep cycle time (+8 bytes a tick, 2.9 MB over this hour).

mod common;
#[path = "common/procs.rs"]
mod procs;

use std::collections::BTreeMap;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use common::repo_path;
use procs::{find_processes, TestInstance};

/// Most a process's resident memory may grow from a fifth of the run to its end, kB: far below
/// what 8 bytes a tick adds over the hour (2 800 kB), above what the allocator moves.
const GROWTH_LIMIT_KB: u64 = 768;

fn rss_kb(pid: i32) -> Option<u64> {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    let line = status.lines().find(|l| l.starts_with("VmRSS:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

/// Samples the resident memory of the processes `pids()` finds, every 200 ms until `child`
/// exits; returns each process's samples (by its label) and the exit status.
fn sample(
    mut child: Child,
    pids: &dyn Fn() -> Vec<(String, i32)>,
) -> (BTreeMap<String, Vec<u64>>, std::process::ExitStatus) {
    let mut series: BTreeMap<String, Vec<u64>> = BTreeMap::new();
    let start = Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            return (series, status);
        }
        assert!(
            start.elapsed() < Duration::from_secs(900),
            "the hour did not end in 15 minutes"
        );
        for (label, pid) in pids() {
            if let Some(kb) = rss_kb(pid) {
                series.entry(label).or_default().push(kb);
            }
        }
        std::thread::sleep(Duration::from_millis(200));
    }
}

/// Each series grows by less than the limit from a fifth of its samples (start-up, the first
/// allocations and page faults, is over) to its largest value after.
fn assert_flat(series: &BTreeMap<String, Vec<u64>>, expected: usize) {
    assert_eq!(series.len(), expected, "every process sampled: {:?}", series.keys());
    for (label, s) in series {
        assert!(s.len() >= 20, "{label}: {} samples", s.len());
        let settled = s[s.len() / 5];
        let peak = *s[s.len() / 5..].iter().max().unwrap();
        eprintln!(
            "{label}: VmRSS {settled} kB at a fifth of the run, at most {peak} kB after ({} samples)",
            s.len()
        );
        assert!(
            peak <= settled + GROWTH_LIMIT_KB,
            "{label} grew from {settled} kB to {peak} kB over the hour"
        );
    }
}

fn rotorsim() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_rotorsim"));
    c.stdout(Stdio::null()).stderr(Stdio::null());
    c
}

#[test]
fn an_hour_of_sitl_keeps_every_process_at_flat_memory() {
    let inst = TestInstance::new("soak");
    let world = repo_path("tests/data/soak_hover.toml");
    let child = rotorsim()
        .args(["sitl", world.to_str().unwrap(), "--instance", inst.id()])
        .args(["--estimator", "ground-truth", "--controller", "hold", "--no-record"])
        .spawn()
        .unwrap();
    let id = inst.id().to_string();
    let pids = move || {
        ["world", "estimator", "controller"]
            .iter()
            .flat_map(|role| {
                // The executable and the subcommand: the supervisor's own arguments name
                // `--estimator` and `--controller` too.
                let command = format!("rotorsim {role} ");
                find_processes(&[&command, "--instance", &id])
                    .into_iter()
                    .map(|p| (role.to_string(), p))
            })
            .collect()
    };
    let (series, status) = sample(child, &pids);
    assert!(status.success());
    assert_flat(&series, 3);
}

#[test]
fn an_hour_of_run_keeps_flat_memory() {
    let world = repo_path("tests/data/soak_hover.toml");
    let child = rotorsim()
        .args([
            "run",
            world.to_str().unwrap(),
            "--estimator",
            "ekf",
            "--controller",
            "hold",
            "--no-record",
        ])
        .spawn()
        .unwrap();
    let pid = child.id() as i32;
    let pids = move || vec![("run".to_string(), pid)];
    let (series, status) = sample(child, &pids);
    assert!(status.success());
    assert_flat(&series, 1);
}
