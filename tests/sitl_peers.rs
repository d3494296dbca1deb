//! Your own peer in a SITL run: any `Controller` served from your own process takes part in
//! the lockstep like the bundled one — and when it misbehaves (a NaN motor command) the world
//! stops with an error naming the vehicle, rotor and value, and the log written so far stays
//! readable.

mod common;
#[path = "common/procs.rs"]
mod procs;

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use procs::{patient_world, TempDir, TestInstance};
use rotorsim::controller::{ControlOutput, Controller};
use rotorsim::messages::VehicleStateEstimate;
use rotorsim::run::components::{make_controller, ControllerKind};
use rotorsim::sitl::processes::serve_controller;
use rotorsim::world::WorldModel;

/// The bundled hold controller until `bad_tick`, then a NaN on rotor 1.
struct NanAt {
    inner: Box<dyn Controller>,
    bad_tick: u64,
}

impl Controller for NanAt {
    fn update(&mut self, e: &VehicleStateEstimate) -> ControlOutput {
        let mut out = self.inner.update(e);
        if e.stamp.tick >= self.bad_tick {
            out.motors.control_rad_s[1] = f64::NAN;
        }
        out
    }
}

fn wait_with_limit(child: &mut std::process::Child, limit: Duration) -> std::process::ExitStatus {
    let start = Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            return status;
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            panic!("process still running after {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[test]
fn a_nan_command_from_your_own_controller_stops_the_world_with_a_clear_error_and_a_readable_log() {
    let inst = TestInstance::new("nan");
    let dir = TempDir::new("sitl-nan");
    let world_file = patient_world("worlds/hover.toml", &dir);
    let log = dir.join("log.csv");
    let bin = env!("CARGO_BIN_EXE_rotorsim");
    let mut world = Command::new(bin)
        .args([
            "world",
            world_file.to_str().unwrap(),
            "--instance",
            inst.id(),
            "--quiet",
            "--log",
        ])
        .arg(&log)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut estimator = Command::new(bin)
        .args(["estimator", world_file.to_str().unwrap(), "--instance", inst.id()])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();

    let model = WorldModel::load(&world_file).unwrap();
    let controller = NanAt {
        inner: make_controller(ControllerKind::Hold, &model, 0).unwrap(),
        bad_tick: 200,
    };
    let served = serve_controller(&model, 0, Box::new(controller), &inst.0);
    assert!(served.is_err(), "the world goes away after refusing the command");

    let status = wait_with_limit(&mut world, Duration::from_secs(60));
    let mut err = String::new();
    use std::io::Read;
    world.stderr.take().unwrap().read_to_string(&mut err).unwrap();
    assert_eq!(status.code(), Some(1), "a failed run, not a crash: {err}");
    let line = err.lines().last().unwrap_or("");
    assert!(
        line.contains("quad") && line.contains("rotor 1") && line.contains("NaN"),
        "{line:?}"
    );
    assert!(!err.contains("panicked") && !err.contains("RUST_BACKTRACE"), "{err}");
    let _ = wait_with_limit(&mut estimator, Duration::from_secs(60));

    // The log holds every tick before the bad one, each row complete.
    let text = std::fs::read_to_string(&log).unwrap();
    let mut lines = text.lines();
    let columns = lines.next().unwrap().split(',').count();
    let rows: Vec<&str> = lines.collect();
    assert!(rows.len() >= 200, "{} rows", rows.len());
    for r in &rows {
        assert_eq!(r.split(',').count(), columns, "a torn row: {r}");
    }
    let ticks: Vec<u64> = rows
        .iter()
        .map(|r| r.split(',').next().unwrap().parse().unwrap())
        .collect();
    assert_eq!(ticks[..200], (0..200).collect::<Vec<u64>>()[..]);
}

#[test]
fn processes_started_by_hand_need_the_world_first_and_the_last_one_out_leaves_nothing_behind() {
    let bin = env!("CARGO_BIN_EXE_rotorsim");
    let dir = TempDir::new("sitl-by-hand");
    let world_file = patient_world("worlds/hover.toml", &dir);
    let w = world_file.to_str().unwrap();

    // An estimator with no world to join says so, rather than that the world went away.
    let lonely = TestInstance::new("lonely");
    let out = procs::output_within(
        Command::new(bin).args(["estimator", w, "--instance", lonely.id()]),
        Duration::from_secs(120),
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains("no world process in this instance") && err.contains("rotorsim world"),
        "{err}"
    );
    assert!(
        lonely.shm_files().is_empty() && !lonely.0.root().exists(),
        "{:?}",
        lonely.shm_files()
    );

    // World first, then its peers, each a process of its own: all finish, nothing stays.
    let inst = TestInstance::new("by-hand");
    let spawn = |args: &[&str]| {
        Command::new(bin)
            .args(args)
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap()
    };
    let mut world = spawn(&["world", w, "--instance", inst.id(), "--quiet"]);
    procs::wait_for_world_node(&inst, Duration::from_secs(60));
    let mut estimator = spawn(&["estimator", w, "--instance", inst.id()]);
    let mut controller = spawn(&["controller", w, "--instance", inst.id(), "--controller", "hold"]);
    for (name, child) in [
        ("world", &mut world),
        ("estimator", &mut estimator),
        ("controller", &mut controller),
    ] {
        let status = wait_with_limit(child, Duration::from_secs(120));
        let mut err = String::new();
        use std::io::Read;
        child.stderr.take().unwrap().read_to_string(&mut err).unwrap();
        assert!(status.success(), "{name}: {status:?}: {err}");
    }
    assert!(inst.shm_files().is_empty(), "left in /dev/shm: {:?}", inst.shm_files());
    assert!(!inst.0.root().exists(), "left: {}", inst.0.root().display());
}

#[test]
fn sitl_refuses_an_instance_id_that_running_processes_use() {
    let bin = env!("CARGO_BIN_EXE_rotorsim");
    let dir = TempDir::new("sitl-in-use");
    let world_file = patient_world("worlds/hover.toml", &dir);
    let w = world_file.to_str().unwrap();
    let inst = TestInstance::new("in-use");
    // A world started by hand, waiting for peers that never come.
    let mut world = Command::new(bin)
        .args(["world", w, "--instance", inst.id(), "--quiet"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    procs::wait_for_world_node(&inst, Duration::from_secs(60));
    let out = procs::output_within(
        Command::new(bin).args(["sitl", w, "--instance", inst.id(), "--no-record"]),
        Duration::from_secs(120),
    );
    let _ = world.kill();
    let _ = world.wait();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains(&format!(
            "--instance {}: in use by running processes (world)",
            inst.id()
        )),
        "{err}"
    );
}
