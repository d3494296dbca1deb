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
    let inst = TestInstance::new(tag);
    let log = dir.join(&format!("{tag}.csv"));
    let world = patient_world(world, dir);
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
    assert!(out.status.success(), "sitl failed: {}", String::from_utf8_lossy(&out.stderr));
    assert!(inst.shm_files().is_empty(), "shared memory left behind: {:?}", inst.shm_files());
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
    let out = rotorsim().args(["run", world.to_str().unwrap(), "--log", run_log.to_str().unwrap()]).output().unwrap();
    assert!(out.status.success());
    assert!(std::fs::read_to_string(run_log).unwrap() == first, "run and sitl differ");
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
    std::fs::write(&world, text.replace("../models/", &format!("{}/", repo_path("models").display()))).unwrap();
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
        assert!(killed_at.elapsed() < Duration::from_secs(30), "sitl did not stop after {role} was killed");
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
    eprintln!("{role} killed: sitl stopped {:.0} ms later: {last}", reaction.as_secs_f64() * 1e3);
    assert!(inst.shm_files().is_empty(), "shared memory left behind: {:?}", inst.shm_files());
    assert!(find_processes(&["--instance", inst.id()]).is_empty(), "no process of the instance survives");
    // The log written so far is readable: a header and complete rows.
    let text = std::fs::read_to_string(&log).unwrap();
    let columns = text.lines().next().unwrap().split(',').count();
    let complete: Vec<&str> = text.lines().skip(1).filter(|l| l.split(',').count() == columns).collect();
    assert!(complete.len() > 30, "log rows survive: {}", complete.len());
    assert!(text.lines().skip(1).all(|l| l.split(',').count() == columns), "every flushed row is whole");
}

#[test]
fn killing_the_controller_stops_sitl_naming_it_and_leaves_nothing_behind() {
    kill_one("controller", "kc");
}

#[test]
fn killing_the_estimator_stops_sitl_naming_it_and_leaves_nothing_behind() {
    kill_one("estimator", "ke");
}

#[test]
fn two_instances_at_once_do_not_interfere() {
    let dir = TempDir::new("sitl-two");
    let a = std::thread::spawn(|| {
        let d = TempDir::new("sitl-two-a");
        sitl_log("worlds/hover.toml", "twa", &d)
    });
    let b = std::thread::spawn(|| {
        let d = TempDir::new("sitl-two-b");
        sitl_log("worlds/hover.toml", "twb", &d)
    });
    let (a, b) = (a.join().unwrap(), b.join().unwrap());
    let alone = sitl_log("worlds/hover.toml", "twc", &dir);
    assert!(a == alone && b == alone, "concurrent runs give the same logs as a run alone");
}

#[test]
fn a_stalled_controller_is_reported_late_by_the_world_after_the_command_timeout() {
    let inst = TestInstance::new("st");
    let dir = TempDir::new("sitl-stall");
    let world = dir.join("long.toml");
    let text =
        std::fs::read_to_string(repo_path("worlds/hover.toml")).unwrap().replace("duration = 10.0", "duration = 120.0");
    std::fs::write(&world, text.replace("../models/", &format!("{}/", repo_path("models").display()))).unwrap();
    let mut sitl = rotorsim()
        .args(["sitl", world.to_str().unwrap(), "--instance", inst.id(), "--speed", "1", "--no-record"])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    let victim = loop {
        let pids = find_processes(&["controller", "--instance", inst.id()]);
        if pids.len() == 1 && start.elapsed() > Duration::from_millis(300) {
            break pids[0];
        }
        assert!(start.elapsed() < Duration::from_secs(60));
        std::thread::sleep(Duration::from_millis(20));
    };
    // SAFETY: signalling a process of our own test run.
    unsafe { libc::kill(victim, libc::SIGSTOP) };
    let status = sitl.wait().unwrap();
    let mut err = String::new();
    use std::io::Read;
    sitl.stderr.take().unwrap().read_to_string(&mut err).unwrap();
    assert!(!status.success());
    let last = err.lines().last().unwrap_or("");
    assert!(
        last.contains("world") && last.contains("no motor command for tick") && last.contains("controller of quad"),
        "{last:?}"
    );
    assert!(find_processes(&["--instance", inst.id()]).is_empty(), "the stopped controller was killed too");
    assert!(inst.shm_files().is_empty());
}

#[test]
fn a_stale_instance_left_by_a_killed_run_is_cleaned_at_the_next_start() {
    let inst = TestInstance::new("ss");
    let dir = TempDir::new("stale");
    // A patient world: on a loaded machine the second run must not fail for a slow peer.
    let world_file = patient_world("worlds/hover.toml", &dir);
    let mut world = rotorsim()
        .args(["world", world_file.to_str().unwrap(), "--instance", inst.id(), "--quiet"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while inst.shm_files().is_empty() {
        assert!(start.elapsed() < Duration::from_secs(30));
        std::thread::sleep(Duration::from_millis(10));
    }
    world.kill().unwrap();
    world.wait().unwrap();
    assert!(!inst.shm_files().is_empty(), "the killed world left its segments");
    let out = rotorsim()
        .args(["sitl", world_file.to_str().unwrap(), "--instance", inst.id(), "--quiet", "--no-record"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(inst.shm_files().is_empty(), "{:?}", inst.shm_files());
}
