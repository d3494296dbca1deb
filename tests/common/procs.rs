//! Process helpers for the SITL tests: unique instance ids, cleanup guards, finding children.
#![allow(dead_code)]

use std::path::PathBuf;

use rotorsim::transport::ipc::{instance_shm_files, remove_instance};
use rotorsim::transport::Instance;

/// A test's own instance, removed from shared memory when the test ends (even by panic).
pub struct TestInstance(pub Instance);

impl TestInstance {
    pub fn new(tag: &str) -> Self {
        TestInstance(Instance::new(&format!("t{tag}{}", std::process::id())).unwrap())
    }

    pub fn id(&self) -> &str {
        &self.0.id
    }

    pub fn shm_files(&self) -> Vec<String> {
        instance_shm_files(&self.0)
    }
}

impl Drop for TestInstance {
    /// Kills what a failed test left running of the instance, then removes its files.
    fn drop(&mut self) {
        let needle = format!("--instance {} ", self.id());
        for pid in find_processes(&[&needle]) {
            // SAFETY: signalling a process of this test's own instance.
            unsafe { libc::kill(pid, libc::SIGKILL) };
        }
        remove_instance(&self.0);
    }
}

/// A scratch directory of the test, removed at the end.
pub struct TempDir(pub PathBuf);

impl TempDir {
    pub fn new(tag: &str) -> Self {
        let d = std::env::temp_dir().join(format!("rotorsim-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        TempDir(d)
    }

    pub fn join(&self, name: &str) -> PathBuf {
        self.0.join(name)
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// Pids of processes whose command line contains every one of `needles`.
pub fn find_processes(needles: &[&str]) -> Vec<i32> {
    let mut out = Vec::new();
    for entry in std::fs::read_dir("/proc").into_iter().flatten().flatten() {
        let Ok(pid) = entry.file_name().to_string_lossy().parse::<i32>() else {
            continue;
        };
        let Ok(cmd) = std::fs::read(entry.path().join("cmdline")) else {
            continue;
        };
        let cmd = String::from_utf8_lossy(&cmd).replace('\0', " ");
        if needles.iter().all(|n| cmd.contains(n)) {
            out.push(pid);
        }
    }
    out
}

/// A copy of a bundled world in `dir` with absolute model paths and a generous command
/// timeout: on a loaded shared machine a healthy controller can be descheduled for over a
/// second, and these tests are about data, not speed.
pub fn patient_world(world: &str, dir: &TempDir) -> PathBuf {
    let text = std::fs::read_to_string(crate::common::repo_path(world)).unwrap();
    let text = text.replace("command_timeout = 1.0", "command_timeout = 60.0");
    let text = text.replace(
        "../models/",
        &format!("{}/", crate::common::repo_path("models").display()),
    );
    let copy = dir.join(&format!("patient-{}", world.replace('/', "-")));
    std::fs::write(&copy, text).unwrap();
    copy
}

/// Runs `cmd` to completion like `Command::output`, but kills it and fails the test after
/// `limit` (a hung child must not hang the suite).
pub fn output_within(cmd: &mut std::process::Command, limit: std::time::Duration) -> std::process::Output {
    use std::io::Read;
    use std::process::Stdio;
    let mut child = cmd.stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().unwrap();
    let read = |mut r: Box<dyn Read + Send>| {
        std::thread::spawn(move || {
            let mut v = Vec::new();
            let _ = r.read_to_end(&mut v);
            v
        })
    };
    let out = read(Box::new(child.stdout.take().unwrap()));
    let err = read(Box::new(child.stderr.take().unwrap()));
    let start = std::time::Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            panic!("{cmd:?} still running after {limit:?}");
        }
        std::thread::sleep(std::time::Duration::from_millis(10));
    };
    std::process::Output {
        status,
        stdout: out.join().unwrap(),
        stderr: err.join().unwrap(),
    }
}

/// Waits until the instance's world process has joined (its node is alive), failing after `limit`.
pub fn wait_for_world_node(inst: &TestInstance, limit: std::time::Duration) {
    let start = std::time::Instant::now();
    while !rotorsim::transport::ipc::alive_nodes_of(&inst.0)
        .iter()
        .any(|n| n == "world")
    {
        assert!(
            start.elapsed() < limit,
            "the world process did not join within {limit:?}"
        );
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
}

/// Waits until a node named `name` of the instance is alive, failing after `limit`.
pub fn wait_for_node(inst: &TestInstance, name: &str, limit: std::time::Duration) {
    let start = std::time::Instant::now();
    while !rotorsim::transport::ipc::alive_nodes_of(&inst.0)
        .iter()
        .any(|n| n == name)
    {
        assert!(start.elapsed() < limit, "{name} did not join within {limit:?}");
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
}
