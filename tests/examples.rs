//! Every user-facing example runs to success (each checks its own claim and exits non-zero
//! when it fails) and prints the figures it promises. `cargo test` builds the examples next to
//! the test binaries, so they are run from there.

use std::path::PathBuf;
use std::process::Command;

fn example(name: &str) -> PathBuf {
    let deps = std::env::current_exe()
        .expect("test executable")
        .parent()
        .expect("deps dir")
        .to_path_buf();
    let exe = deps.parent().expect("profile dir").join("examples").join(name);
    assert!(exe.exists(), "{} not built (cargo test builds examples)", exe.display());
    exe
}

/// Runs an example and returns its stdout, failing with its output if it did not succeed.
fn run(name: &str, args: &[&str]) -> String {
    let out = Command::new(example(name)).args(args).output().expect("example starts");
    let stdout = String::from_utf8_lossy(&out.stdout).to_string();
    assert!(
        out.status.success(),
        "example {name} failed ({}):\n{stdout}\n{}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    stdout
}

/// The number after `key` in `text`.
fn number_after(text: &str, key: &str) -> f64 {
    let at = text.find(key).unwrap_or_else(|| panic!("`{key}` missing in:\n{text}")) + key.len();
    let s: String = text[at..]
        .trim_start()
        .chars()
        .take_while(|c| c.is_ascii_digit() || "+-.e".contains(*c))
        .collect();
    s.parse().unwrap_or_else(|_| panic!("no number after `{key}`: {s:?}"))
}

#[test]
fn hover_settles_on_the_closed_form_hover_speed() {
    let out = run("hover", &[]);
    let closed = number_after(&out, "closed form");
    let flown = number_after(&out, "flown");
    assert!((flown / closed - 1.0).abs() < 0.005, "{out}");
}

#[test]
fn flip_completes_one_rotation() {
    let out = run("flip", &[]);
    assert!(out.contains("flip (hover to hover): completed in"), "{out}");
    assert!(out.contains("→") && out.contains("recovery"), "phase timeline: {out}");
}

#[test]
fn waypoints_are_reached_and_the_vehicle_lands() {
    let out = run("waypoints", &[]);
    assert_eq!(out.matches("closest approach").count(), 4, "{out}");
    assert!(out.contains("disarmed"), "{out}");
}

#[test]
fn wall_crash_reports_the_contact() {
    let out = run("wall_crash", &[]);
    assert!(out.contains("contact with wall"), "{out}");
}

#[test]
fn wind_gust_is_ridden_out() {
    let out = run("wind_gust", &[]);
    assert!(out.contains("gust 1"), "{out}");
    assert!(number_after(&out, "peak wind speed") > 4.5, "{out}");
}

#[test]
fn motor_failure_ends_on_the_ground() {
    let out = run("motor_failure", &[]);
    assert!(out.contains("ground impact at"), "{out}");
}

#[test]
fn open_loop_replay_matches_the_reference_model() {
    let out = run("open_loop_replay", &[]);
    assert!(
        number_after(&out, "worst altitude difference to the reference model:") < 1e-6,
        "{out}"
    );
}

#[test]
fn world_from_code_flies_its_mission() {
    let out = run("world_from_code", &[]);
    assert!(out.contains("disarmed"), "{out}");
}

#[test]
fn external_subscriber_reads_the_imu_over_shared_memory() {
    let out = run("external_subscriber", &[]);
    let samples = number_after(&out, "read");
    let missed = number_after(&out, "imu (");
    let (first_s, last_s) = (number_after(&out, "sample times from"), number_after(&out, " s to "));
    // 5 s of IMU at 250 Hz, read from before the run starts. The world never waits for this
    // reader, so on a loaded machine it may lose samples (and counts them): the test asks for
    // samples, in order, never more than were published, and not for a share of them.
    assert!(samples >= 2.0, "IMU samples arrive: {out}");
    assert_eq!(
        number_after(&out, "out of order:"),
        0.0,
        "sample timestamps only increase: {out}"
    );
    assert!(
        0.0 < first_s && first_s < last_s && last_s <= 5.0,
        "sample times within the 5 s run: {out}"
    );
    assert!(samples + missed <= 1250.0, "{out}");
    let f = number_after(&out, "|f| =");
    assert!((f - 9.81).abs() < 0.1, "{out}");
}

#[test]
fn ardupilot_client_climbs_and_lands_through_the_json_bridge() {
    let out = run("ardupilot_client", &["--frames", "8000"]);
    assert!(out.contains("8000 frames"), "{out}");
    // The final reply: back at rest on the ground, specific force (0, 0, -g) in FRD.
    let reply = out
        .lines()
        .find(|l| l.starts_with("last reply:"))
        .expect("last reply line");
    assert!(reply.contains("\"timestamp\":8.0,"), "{out}");
    let accel = reply
        .split("\"accel_body\":[")
        .nth(1)
        .and_then(|r| r.split(']').next())
        .expect("accel_body");
    let z: f64 = accel.split(',').nth(2).unwrap().parse().unwrap();
    assert!((z + 9.81).abs() < 0.05, "{out}");
}

#[test]
fn own_controller_flies_in_one_process_and_as_a_sitl_peer_with_identical_logs() {
    let out = run("own_controller", &[]);
    assert!(out.contains("logs identical: true"), "{out}");
    assert!(number_after(&out, "max horizontal excursion") < 0.5, "{out}");
}

#[test]
fn px4_client_climbs_and_lands_through_the_mavlink_bridge() {
    let out = run("px4_client", &["--steps", "2500"]);
    assert!(out.contains("2500 steps"), "{out}");
    assert!(number_after(&out, "altitude range") > 1.0, "{out}");
    assert!(out.contains("0 missed, 0 duplicated"), "{out}");
    // The last HIL_SENSOR: back at rest on the ground, specific force (0, 0, -g) in FRD.
    let line = out
        .lines()
        .find(|l| l.starts_with("last HIL_SENSOR:"))
        .expect("last HIL_SENSOR line");
    let z: f64 = line
        .split("accel FRD [")
        .nth(1)
        .and_then(|r| r.split(']').next())
        .and_then(|v| v.split(", ").nth(2))
        .expect("accel z")
        .parse()
        .unwrap();
    assert!((z + 9.81).abs() < 0.05, "{out}");
}

#[test]
fn swarm_takes_off_flies_and_lands_every_vehicle() {
    let out = run("swarm", &[]);
    assert!(out.contains("25 vehicles"), "{out}");
    assert!(out.contains("every vehicle climbed above 2.5 m and landed"), "{out}");
    assert!(number_after(&out, "fast path:") > 0.0, "{out}");
}

#[test]
fn the_flip_tradeoff_shows_deviation_bought_with_height() {
    let out = run("flip_tradeoff", &[]);
    assert!(
        out.contains("default") && out.contains("drift free") && out.contains("banded"),
        "{out}"
    );
}

#[test]
fn the_flip_tuning_tool_plans_a_setup() {
    let out = run("flip_explore", &["climb=0.6", "flip=1.1", "rec=0.6"]);
    assert!(out.starts_with("plan 0.60+1.10+0.60:") && out.contains("loss"), "{out}");
}
