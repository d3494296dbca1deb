//! Lockstep SITL across processes: it flies, it is deterministic (two runs and the in-process
//! `run` give byte-identical logs), a killed process is named and cleaned up after, and
//! parallel instances do not interfere. Assertions are on data; wall-time limits are generous.

mod common;
#[path = "common/procs.rs"]
mod procs;

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use common::repo_path;
use procs::{find_processes, patient_world, TempDir, TestInstance};

fn rotorsim() -> Command {
    Command::new(env!("CARGO_BIN_EXE_rotorsim"))
}

/// Altitudes (z) of every row of a run log.
fn altitudes(log: &str) -> Vec<f64> {
    let mut lines = log.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let z = header.iter().position(|h| *h == "pz").unwrap();
    lines.map(|l| l.split(',').nth(z).unwrap().parse().unwrap()).collect()
}

fn sitl_log(world: &str, tag: &str, dir: &TempDir) -> String {
    sitl_log_of(&patient_world(world, dir), tag, dir)
}

/// The log of a SITL run of the world file at `world`.
fn sitl_log_of(world: &std::path::Path, tag: &str, dir: &TempDir) -> String {
    let inst = TestInstance::new(tag);
    let log = dir.join(&format!("{tag}.csv"));
    let out = rotorsim()
        .args([
            "sitl",
            world.to_str().unwrap(),
            "--instance",
            inst.id(),
            "--quiet",
            "--no-record",
            "--log",
            log.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "sitl failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        inst.shm_files().is_empty(),
        "shared memory left behind: {:?}",
        inst.shm_files()
    );
    std::fs::read_to_string(log).unwrap()
}

#[test]
fn sitl_hover_holds_5_m_and_is_byte_identical_across_runs_and_with_run() {
    let dir = TempDir::new("sitl-hover");
    let first = sitl_log("worlds/hover.toml", "hov1", &dir);
    let z = altitudes(&first);
    assert_eq!(z.len(), 2501, "10 s at 250 Hz plus the final tick");
    let worst = z.iter().map(|z| (z - 5.0).abs()).fold(0.0, f64::max);
    assert!(worst < 0.1, "altitude error up to {worst} m");
    let second = sitl_log("worlds/hover.toml", "hov2", &dir);
    assert!(first == second, "two SITL runs differ");
    let run_log = dir.join("run.csv");
    let world = patient_world("worlds/hover.toml", &dir);
    let out = rotorsim()
        .args(["run", world.to_str().unwrap(), "--log", run_log.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(out.status.success());
    assert!(
        std::fs::read_to_string(run_log).unwrap() == first,
        "run and sitl differ"
    );
}

/// Starts a long paced run, SIGKILLs one of its processes, and checks how sitl ends.
fn kill_one(role: &str, tag: &str) {
    let inst = TestInstance::new(tag);
    let dir = TempDir::new(tag);
    let log = dir.join("log.csv");
    let world = dir.join("long.toml");
    // A generous command timeout: the death must be detected as a death, not as a stall.
    let text = std::fs::read_to_string(repo_path("worlds/hover.toml"))
        .unwrap()
        .replace("duration = 10.0", "duration = 120.0")
        .replace("command_timeout = 1.0", "command_timeout = 60.0");
    std::fs::write(
        &world,
        text.replace("../models/", &format!("{}/", repo_path("models").display())),
    )
    .unwrap();
    let mut sitl = rotorsim()
        .args([
            "sitl",
            world.to_str().unwrap(),
            "--instance",
            inst.id(),
            "--speed",
            "1",
            "--no-record",
            "--log",
            log.to_str().unwrap(),
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Wait until the run is under way (log rows appear), then kill the process.
    let start = Instant::now();
    let victim = loop {
        let rows = std::fs::read_to_string(&log).map(|s| s.lines().count()).unwrap_or(0);
        let pids = find_processes(&[role, "--instance", inst.id()]);
        if rows > 30 && pids.len() == 1 {
            break pids[0];
        }
        assert!(start.elapsed() < Duration::from_secs(60), "the run did not start");
        std::thread::sleep(Duration::from_millis(20));
    };
    // SAFETY: signalling a process of our own test run.
    unsafe { libc::kill(victim, libc::SIGKILL) };
    let killed_at = Instant::now();
    let status = loop {
        if let Some(s) = sitl.try_wait().unwrap() {
            break s;
        }
        assert!(
            killed_at.elapsed() < Duration::from_secs(30),
            "sitl did not stop after {role} was killed"
        );
        std::thread::sleep(Duration::from_millis(5));
    };
    let reaction = killed_at.elapsed();
    let mut err = String::new();
    use std::io::Read;
    sitl.stderr.take().unwrap().read_to_string(&mut err).unwrap();
    assert!(!status.success(), "sitl must fail");
    let last = err.lines().last().unwrap_or("");
    assert!(
        last.contains(&format!("{role}:quad")) && last.contains(&victim.to_string()) && last.contains("SIGKILL"),
        "names the process: {last:?}"
    );
    eprintln!(
        "{role} killed: sitl stopped {:.0} ms later: {last}",
        reaction.as_secs_f64() * 1e3
    );
    assert!(
        inst.shm_files().is_empty(),
        "shared memory left behind: {:?}",
        inst.shm_files()
    );
    assert!(
        find_processes(&["--instance", inst.id()]).is_empty(),
        "no process of the instance survives"
    );
    // The log written so far is readable: a header and complete rows.
    let text = std::fs::read_to_string(&log).unwrap();
    let columns = text.lines().next().unwrap().split(',').count();
    let complete: Vec<&str> = text
        .lines()
        .skip(1)
        .filter(|l| l.split(',').count() == columns)
        .collect();
    assert!(complete.len() > 30, "log rows survive: {}", complete.len());
    assert!(
        text.lines().skip(1).all(|l| l.split(',').count() == columns),
        "every flushed row is whole"
    );
}

#[test]
fn killing_the_controller_stops_sitl_naming_it_and_leaves_nothing_behind() {
    kill_one("controller", "kc");
}

#[test]
fn killing_the_estimator_stops_sitl_naming_it_and_leaves_nothing_behind() {
    kill_one("estimator", "ke");
}

/// The patient hover world with its physics seed set to `seed`, written in `dir`.
fn hover_with_seed(seed: u64, dir: &TempDir) -> std::path::PathBuf {
    let world = patient_world("worlds/hover.toml", dir);
    let text = std::fs::read_to_string(&world).unwrap();
    assert!(text.contains("seed = 7\n"), "worlds/hover.toml sets seed = 7");
    let seeded = dir.join(&format!("hover-seed-{seed}.toml"));
    std::fs::write(&seeded, text.replace("seed = 7\n", &format!("seed = {seed}\n"))).unwrap();
    seeded
}

/// Two instances with different seeds run at once: each gives the log it gives alone, and the
/// two logs differ, so one instance reading the other's messages would show.
#[test]
fn two_instances_at_once_do_not_interfere() {
    let (seed_a, seed_b) = (7, 8);
    let a = std::thread::spawn(move || {
        let d = TempDir::new("sitl-two-a");
        sitl_log_of(&hover_with_seed(seed_a, &d), "twa", &d)
    });
    let b = std::thread::spawn(move || {
        let d = TempDir::new("sitl-two-b");
        sitl_log_of(&hover_with_seed(seed_b, &d), "twb", &d)
    });
    let (a, b) = (a.join().unwrap(), b.join().unwrap());
    let dir = TempDir::new("sitl-two");
    let alone_a = sitl_log_of(&hover_with_seed(seed_a, &dir), "twc", &dir);
    let alone_b = sitl_log_of(&hover_with_seed(seed_b, &dir), "twd", &dir);
    assert!(
        alone_a != alone_b,
        "seeds {seed_a} and {seed_b} give different logs, or cross-talk could not show"
    );
    assert_eq!(
        altitudes(&alone_a).len(),
        2501,
        "the solo run of seed {seed_a} ran to the end"
    );
    assert_eq!(
        altitudes(&alone_b).len(),
        2501,
        "the solo run of seed {seed_b} ran to the end"
    );
    assert!(
        a == alone_a,
        "the concurrent run of seed {seed_a} gives the log it gives alone"
    );
    assert!(
        b == alone_b,
        "the concurrent run of seed {seed_b} gives the log it gives alone"
    );
}

/// The tick column of the complete rows of a run log (none if it is not there yet).
fn logged_ticks(log: &std::path::Path) -> Vec<u64> {
    let text = std::fs::read_to_string(log).unwrap_or_default();
    let mut lines = text.lines();
    let Some(header) = lines.next() else {
        return Vec::new();
    };
    let columns = header.split(',').count();
    assert_eq!(
        header.split(',').next(),
        Some("tick"),
        "the log's first column is the tick: {header}"
    );
    let complete = lines.filter(|l| l.split(',').count() == columns);
    complete
        .map(|l| l.split(',').next().unwrap().parse().unwrap())
        .collect()
}

/// The command timeout of the stall test, s: long enough that a healthy controller descheduled
/// on a loaded machine does not trip it, short enough to wait for.
const STALL_TIMEOUT_S: f64 = 4.0;

#[test]
fn a_stalled_controller_is_reported_late_by_the_world_after_the_command_timeout() {
    let inst = TestInstance::new("st");
    let dir = TempDir::new("sitl-stall");
    let world = dir.join("long.toml");
    let log = dir.join("log.csv");
    let text = std::fs::read_to_string(repo_path("worlds/hover.toml")).unwrap();
    assert!(
        text.contains("command_timeout = 1.0"),
        "worlds/hover.toml sets sitl.command_timeout = 1.0"
    );
    let text = text.replace("duration = 10.0", "duration = 120.0").replace(
        "command_timeout = 1.0",
        &format!("command_timeout = {STALL_TIMEOUT_S:.1}"),
    );
    std::fs::write(
        &world,
        text.replace("../models/", &format!("{}/", repo_path("models").display())),
    )
    .unwrap();
    let mut sitl = rotorsim()
        .args([
            "sitl",
            world.to_str().unwrap(),
            "--instance",
            inst.id(),
            "--speed",
            "1",
            "--no-record",
        ])
        .args(["--log", log.to_str().unwrap()])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Wait until the run is under way (log rows appear), then stop the controller.
    let start = Instant::now();
    let (victim, tick_before_stop) = loop {
        let ticks = logged_ticks(&log);
        let pids = find_processes(&["controller", "--instance", inst.id()]);
        if ticks.len() > 30 && pids.len() == 1 {
            break (pids[0], *ticks.last().unwrap());
        }
        assert!(start.elapsed() < Duration::from_secs(60), "the run did not start");
        std::thread::sleep(Duration::from_millis(20));
    };
    // SAFETY: signalling a process of our own test run.
    unsafe { libc::kill(victim, libc::SIGSTOP) };
    let stopped_at = Instant::now();
    let status = sitl.wait().unwrap();
    let reaction = stopped_at.elapsed();
    let mut err = String::new();
    use std::io::Read;
    sitl.stderr.take().unwrap().read_to_string(&mut err).unwrap();
    assert!(!status.success());
    let last = err.lines().last().unwrap_or("");
    assert!(
        last.contains("world")
            && last.contains("no motor command for tick")
            && last.contains("controller of quad")
            && last.contains(&format!("within {STALL_TIMEOUT_S:.3} s")),
        "{last:?}"
    );
    // The tick reported is one the controller never answered: later than any logged before the
    // stop, and the one after the last tick the world completed (the log is flushed on close).
    let reported: u64 = last
        .split("no motor command for tick ")
        .nth(1)
        .and_then(|r| r.split_whitespace().next())
        .and_then(|t| t.parse().ok())
        .unwrap_or_else(|| panic!("a tick number in {last:?}"));
    let ticks = logged_ticks(&log);
    let step = ticks[1] - ticks[0];
    let last_logged = *ticks.last().unwrap();
    assert!(
        reported > tick_before_stop,
        "tick {reported} reported, tick {tick_before_stop} was logged before the stop"
    );
    assert_eq!(
        reported,
        last_logged + step,
        "the reported tick follows the last one completed ({last_logged})"
    );
    // Reported late: no sooner than the timeout after the stop (less the one control period the
    // world may already have been waiting for).
    assert!(
        reaction.as_secs_f64() > STALL_TIMEOUT_S - 0.1,
        "reported {:.2} s after the stop, the timeout is {STALL_TIMEOUT_S} s",
        reaction.as_secs_f64()
    );
    eprintln!(
        "controller stopped at tick >= {tick_before_stop}: tick {reported} reported {:.2} s later: {last}",
        reaction.as_secs_f64()
    );
    assert!(
        find_processes(&["--instance", inst.id()]).is_empty(),
        "the stopped controller was killed too"
    );
    assert!(inst.shm_files().is_empty());
}
