//! The process contract under signals and stalls: a stopped-and-continued process (or the whole
//! group) does not end a run; a stall names the process that stopped answering, and a stalled
//! world is caught by its peers; SIGINT/SIGTERM end `sitl`, `run` and a hand-started `world`
//! with one line, exit 1, complete records and a clean instance; the supervisor's children
//! die with it. Assertions are on exit codes, messages, logs and /dev/shm; wall-time limits
//! only keep a hung child from hanging the suite.

mod common;
#[path = "common/procs.rs"]
mod procs;

use std::io::Read;
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

use common::repo_path;
use procs::{find_processes, TempDir, TestInstance};

fn rotorsim() -> Command {
    Command::new(env!("CARGO_BIN_EXE_rotorsim"))
}

/// worlds/hover.toml in `dir`, `duration` s long, with `command_timeout` s.
fn hover(dir: &TempDir, duration: f64, command_timeout: f64) -> PathBuf {
    let text = std::fs::read_to_string(repo_path("worlds/hover.toml")).unwrap();
    assert!(text.contains("duration = 10.0") && text.contains("command_timeout = 1.0"));
    let text = text
        .replace("duration = 10.0", &format!("duration = {duration:.1}"))
        .replace(
            "command_timeout = 1.0",
            &format!("command_timeout = {command_timeout:.1}"),
        )
        .replace("../models/", &format!("{}/", repo_path("models").display()));
    let path = dir.join("hover.toml");
    std::fs::write(&path, text).unwrap();
    path
}

/// `rotorsim sitl` of `world` paced to real time (unless `extra` sets `--speed`), logging to `log`; `group`: in a process group
/// of its own (to signal the whole group as a terminal's job control does).
fn start_sitl(world: &Path, inst: &TestInstance, log: &Path, extra: &[&str], group: bool) -> Child {
    let mut cmd = rotorsim();
    cmd.args(["sitl", world.to_str().unwrap(), "--instance", inst.id()])
        .args(["--log", log.to_str().unwrap()])
        .args(extra)
        .stdout(Stdio::null())
        .stderr(Stdio::piped());
    if !extra.contains(&"--run-dir") {
        cmd.arg("--no-record");
    }
    if !extra.contains(&"--speed") {
        cmd.args(["--speed", "1"]);
    }
    if group {
        cmd.process_group(0);
    }
    cmd.spawn().unwrap()
}

/// The complete rows of a run log (header first), asserting every flushed row is whole. While
/// the run writes, the file may end inside a row (its buffer is flushed in blocks): only rows
/// ended by a newline count.
fn log_rows(log: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(log).unwrap_or_default();
    let complete = &text[..text.rfind('\n').map_or(0, |i| i + 1)];
    let mut lines = complete.lines();
    let Some(header) = lines.next() else { return Vec::new() };
    let columns = header.split(',').count();
    let rows: Vec<String> = lines.map(str::to_string).collect();
    assert!(
        rows.iter().all(|l| l.split(',').count() == columns),
        "every flushed row of {} is whole",
        log.display()
    );
    rows
}

/// Waits until the run has logged `rows` rows and its process `role` is up; returns its pid.
fn when_under_way(log: &Path, inst: &TestInstance, role: &str, rows: usize) -> i32 {
    let start = Instant::now();
    loop {
        let pids = find_processes(&[role, "--instance", inst.id()]);
        if log_rows(log).len() > rows && pids.len() == 1 {
            return pids[0];
        }
        assert!(start.elapsed() < Duration::from_secs(60), "the run did not start");
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Waits for `child` (at most `limit`), returning its status and what it wrote to stderr.
fn finish(mut child: Child, limit: Duration) -> (ExitStatus, String) {
    let start = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            panic!("still running after {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(10));
    };
    let mut err = String::new();
    child.stderr.take().unwrap().read_to_string(&mut err).unwrap();
    (status, err)
}

fn signal(pid: i32, sig: i32) {
    // SAFETY: signalling a process (or with a negative pid, a process group) of this test.
    assert_eq!(unsafe { libc::kill(pid, sig) }, 0, "kill({pid}, {sig})");
}

/// Nothing of the instance is left: no process, no shared memory.
fn assert_clean(inst: &TestInstance) {
    let start = Instant::now();
    while !find_processes(&["--instance", inst.id()]).is_empty() {
        assert!(
            start.elapsed() < Duration::from_secs(10),
            "processes of the instance survive: {:?}",
            find_processes(&["--instance", inst.id()])
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    assert!(
        inst.shm_files().is_empty(),
        "shared memory left behind: {:?}",
        inst.shm_files()
    );
}

/// Stops `role` for 0.4 s (well under the 2 s command timeout) and continues it: the run
/// completes every tick.
fn stop_and_continue(role: &str, tag: &str) {
    let dir = TempDir::new(tag);
    let inst = TestInstance::new(tag);
    let world = hover(&dir, 4.0, 2.0);
    let log = dir.join("log.csv");
    let sitl = start_sitl(&world, &inst, &log, &[], false);
    let victim = when_under_way(&log, &inst, role, 50);
    signal(victim, libc::SIGSTOP);
    std::thread::sleep(Duration::from_millis(400));
    signal(victim, libc::SIGCONT);
    let (status, err) = finish(sitl, Duration::from_secs(120));
    assert!(status.success(), "the run goes on after {role} continues: {err}");
    assert_eq!(log_rows(&log).len(), 1001, "4 s at 250 Hz plus the final tick");
    assert_clean(&inst);
}

#[test]
fn a_stopped_and_continued_estimator_does_not_end_the_run() {
    stop_and_continue("estimator", "sce");
}

#[test]
fn a_stopped_and_continued_controller_does_not_end_the_run() {
    stop_and_continue("controller", "scc");
}

/// The whole group (supervisor and children, as Ctrl-Z then `fg` does) stopped for longer than
/// the command timeout: time a process spends stopped is not time it waited for the others.
#[test]
fn stopping_and_continuing_the_whole_group_longer_than_the_command_timeout_does_not_end_the_run() {
    let dir = TempDir::new("scg");
    let inst = TestInstance::new("scg");
    let world = hover(&dir, 4.0, 1.0);
    let log = dir.join("log.csv");
    let sitl = start_sitl(&world, &inst, &log, &[], true);
    let group = sitl.id() as i32;
    when_under_way(&log, &inst, "world", 50);
    signal(-group, libc::SIGSTOP);
    std::thread::sleep(Duration::from_millis(2500));
    signal(-group, libc::SIGCONT);
    let (status, err) = finish(sitl, Duration::from_secs(120));
    assert!(status.success(), "the run goes on after the group continues: {err}");
    assert_eq!(log_rows(&log).len(), 1001);
    assert_clean(&inst);
}

/// Stops `role` for good and returns sitl's last line.
fn stall(role: &str, tag: &str, command_timeout: f64) -> String {
    let dir = TempDir::new(tag);
    let inst = TestInstance::new(tag);
    let world = hover(&dir, 120.0, command_timeout);
    let log = dir.join("log.csv");
    // A summary file the user named is theirs: a failed run does not delete it.
    let summary = dir.join("summary.json");
    std::fs::write(&summary, "{}").unwrap();
    let sitl = start_sitl(&world, &inst, &log, &["--summary", summary.to_str().unwrap()], false);
    let victim = when_under_way(&log, &inst, role, 50);
    signal(victim, libc::SIGSTOP);
    let (status, err) = finish(sitl, Duration::from_secs(60));
    assert_eq!(status.code(), Some(1), "{err}");
    assert!(summary.exists(), "the named summary file is kept");
    let last = err.lines().last().unwrap_or("").to_string();
    assert!(
        last.contains(&format!("(pid {victim}, stopped) stopped answering")),
        "names the stopped process by pid: {last:?}"
    );
    assert_clean(&inst);
    eprintln!("{role} stopped: {last}");
    last
}

#[test]
fn a_stopped_estimator_is_named_not_its_controller() {
    let last = stall("estimator", "sse", 2.0);
    assert!(
        last.contains("the estimator of quad")
            && last.contains("no estimate for tick")
            && last.contains("within 2.000 s"),
        "{last:?}"
    );
}

#[test]
fn a_stopped_world_is_named_by_its_peers_after_twice_the_command_timeout() {
    let last = stall("world", "ssw", 2.0);
    assert!(
        last.contains("the world") && last.contains("no clock for tick") && last.contains("within 4.000 s"),
        "{last:?}"
    );
}

#[test]
fn sigterm_to_sitl_stops_every_process_finishes_the_records_and_cleans_up() {
    let dir = TempDir::new("stsitl");
    let inst = TestInstance::new("stsitl");
    let world = hover(&dir, 120.0, 2.0);
    let run_dir = dir.join("run");
    let log = run_dir.join("log.csv");
    let sitl = start_sitl(
        &world,
        &inst,
        &log,
        &["--run-dir", run_dir.to_str().unwrap(), "--no-plots"],
        false,
    );
    when_under_way(&log, &inst, "world", 100);
    signal(sitl.id() as i32, libc::SIGTERM);
    let (status, err) = finish(sitl, Duration::from_secs(60));
    assert_eq!(status.code(), Some(1), "{err}");
    assert_eq!(err.lines().count(), 1, "one line: {err:?}");
    assert!(err.contains("interrupted"), "{err:?}");
    assert_clean(&inst);
    let rows = log_rows(&log);
    assert!(rows.len() > 100);
    // The MCAP file is complete (summary and footer): it reads to the end, every tick of the
    // log recorded in it.
    let messages = rotorsim::record::mcap::read_messages(&run_dir.join("recording.mcap")).unwrap();
    let clocks = messages.iter().filter(|(t, _, _)| t == "/quad/clock").count();
    assert!(
        clocks >= rows.len(),
        "{clocks} clocks recorded, {} rows logged",
        rows.len()
    );
    let bytes = std::fs::read(run_dir.join("recording.mcap")).unwrap();
    assert_eq!(
        &bytes[bytes.len() - 8..],
        b"\x89MCAP0\r\n",
        "the file ends with MCAP's magic"
    );
}

/// SIGKILL of a `sitl` run at `speed` once under way: the children are told by the kernel
/// (SIGTERM), stop and leave nothing behind.
fn kill_the_supervisor(tag: &str, speed: &str) {
    let dir = TempDir::new(tag);
    let inst = TestInstance::new(tag);
    let world = hover(&dir, 3600.0, 2.0);
    let log = dir.join("log.csv");
    let sitl = start_sitl(&world, &inst, &log, &["--speed", speed], false);
    when_under_way(&log, &inst, "world", 50);
    assert_eq!(
        find_processes(&["--instance", inst.id()]).len(),
        4,
        "supervisor and three children"
    );
    signal(sitl.id() as i32, libc::SIGKILL);
    let (status, _) = finish(sitl, Duration::from_secs(10));
    assert!(!status.success());
    assert_clean(&inst);
    assert!(log_rows(&log).len() > 50, "the log written so far stays readable");
}

#[test]
fn killing_the_supervisor_takes_its_children_and_their_shared_memory_with_it() {
    kill_the_supervisor("ksup", "1");
}

/// Unpaced, the processes seldom block: the signal mostly arrives while a process computes or
/// polls for its next message, and must stop it all the same (it was once noticed only by a
/// blocking wait, and such children flew on).
#[test]
fn killing_the_supervisor_of_an_unpaced_run_takes_its_children_with_it() {
    kill_the_supervisor("ksupf", "1000000");
}

/// `run` of a long world, stopped by `sig` once under way.
fn run_stopped_by(sig: i32, tag: &str) {
    let dir = TempDir::new(tag);
    let world = hover(&dir, 3600.0, 1.0);
    let run_dir = dir.join("run");
    let child = rotorsim()
        .args([
            "run",
            world.to_str().unwrap(),
            "--no-plots",
            "--run-dir",
            run_dir.to_str().unwrap(),
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let log = run_dir.join("log.csv");
    let start = Instant::now();
    while log_rows(&log).len() < 200 {
        assert!(start.elapsed() < Duration::from_secs(60), "the run did not start");
        std::thread::sleep(Duration::from_millis(20));
    }
    signal(child.id() as i32, sig);
    let (status, err) = finish(child, Duration::from_secs(60));
    assert_eq!(status.code(), Some(1), "{err}");
    assert_eq!(err.lines().count(), 1, "one line: {err:?}");
    assert!(err.contains("interrupted at t = "), "{err:?}");
    let text = std::fs::read_to_string(&log).unwrap();
    assert!(text.ends_with('\n'), "the stopped run's log ends with a whole row");
    let rows = log_rows(&log);
    let messages = rotorsim::record::mcap::read_messages(&run_dir.join("recording.mcap")).unwrap();
    let clocks = messages.iter().filter(|(t, _, _)| t == "/quad/clock").count();
    assert_eq!(
        clocks,
        rows.len(),
        "the MCAP file holds every logged tick and reads to its end"
    );
}

#[test]
fn run_stops_on_sigint_with_its_records_complete() {
    run_stopped_by(libc::SIGINT, "rsi");
}

#[test]
fn run_stops_on_sigterm_with_its_records_complete() {
    run_stopped_by(libc::SIGTERM, "rst");
}

/// A `world` started by hand, waiting for peers that never come, gets `sig`: it ends at once
/// (long before the 20 s connect timeout) with one line, exit 1, and removes its instance.
/// `ignore_sigint`: started with SIGINT ignored, as a shell starts a background job.
fn hand_started_world_stopped_by(sig: i32, ignore_sigint: bool, tag: &str) {
    let dir = TempDir::new(tag);
    let inst = TestInstance::new(tag);
    let world = hover(&dir, 10.0, 1.0);
    let mut cmd = rotorsim();
    cmd.args(["world", world.to_str().unwrap(), "--instance", inst.id()])
        .stdout(Stdio::null())
        .stderr(Stdio::piped());
    if ignore_sigint {
        // SAFETY: only signal() between fork and exec.
        unsafe {
            cmd.pre_exec(|| {
                libc::signal(libc::SIGINT, libc::SIG_IGN);
                Ok(())
            })
        };
    }
    let child = cmd.spawn().unwrap();
    procs::wait_for_world_node(&inst, Duration::from_secs(30));
    assert!(!inst.shm_files().is_empty(), "the world has made its services");
    signal(child.id() as i32, sig);
    let sent = Instant::now();
    let (status, err) = finish(child, Duration::from_secs(30));
    let after = sent.elapsed();
    assert_eq!(status.code(), Some(1), "{err}");
    assert_eq!(err.lines().count(), 1, "one line: {err:?}");
    assert!(err.contains("world: interrupted by SIG"), "{err:?}");
    assert!(
        after < Duration::from_secs(10),
        "ended {after:?} after the signal, not at the connect timeout"
    );
    assert_clean(&inst);
}

#[test]
fn a_hand_started_world_waiting_for_peers_stops_at_once_on_sigint() {
    hand_started_world_stopped_by(libc::SIGINT, false, "hwi");
}

#[test]
fn a_hand_started_world_waiting_for_peers_stops_at_once_on_sigint_inherited_as_ignored() {
    hand_started_world_stopped_by(libc::SIGINT, true, "hwg");
}

#[test]
fn a_hand_started_world_waiting_for_peers_stops_at_once_on_sigterm() {
    hand_started_world_stopped_by(libc::SIGTERM, false, "hwt");
}
