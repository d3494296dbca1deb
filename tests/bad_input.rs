//! A corpus of malformed URDFs and world files (`tests/data/bad/`): each gives its expected
//! error — naming the file, and the line and field where they are known — and never a panic.
//! Every file in the corpus must be listed here, so none goes untested.

mod common;
#[path = "common/procs.rs"]
mod procs;
use common::repo_path;
use rotorsim::model::load_vehicle;
use rotorsim::sim::Sim;
use rotorsim::world::WorldModel;

/// (file, substrings its error message must contain besides the file name).
const EXPECTED: &[(&str, &[&str])] = &[
    (
        "bad_model.toml",
        &[
            ":7: vehicles[0].model",
            "plugin_negative_motor_constant.urdf:105",
            "motorConstant = \"-1.48e-06\": must be finite and positive",
        ],
    ),
    ("bad_override.toml", &[":12: vehicles[0].overrides.mass = -1"]),
    (
        "box_size_two_numbers.urdf",
        &[
            ":28: <link name=\"base_link\"> collision/geometry/box size",
            "expected 3 numbers",
        ],
    ),
    (
        "dt_not_whole_ns.toml",
        &[":2: physics.dt", "whole number of nanoseconds"],
    ),
    ("duplicate_vehicle_name.toml", &[":12: vehicles[1].name", "unique"]),
    ("event_bad_rotor.toml", &[":15: events[0].rotor = 7", "motors 0..3"]),
    ("event_negative_time.toml", &[":12: events[0].t = -1"]),
    ("event_unknown_type.toml", &[":13:", "unknown variant `earthquake`"]),
    (
        "event_unknown_vehicle.toml",
        &[":14: events[0].vehicle", "no vehicle of that name"],
    ),
    (
        "extension_bad_effect.urdf",
        &[":176: <rotorsim><effects> motor_lag = \"maybe\"", "true or false"],
    ),
    (
        "extension_negative_drag.urdf",
        &[":176: <rotorsim><body_drag> linear", "not negative"],
    ),
    (
        "extension_negative_rotor_inertia.urdf",
        &[":175: <rotorsim><rotor_inertia> value = -1", "not negative"],
    ),
    (
        "extension_unknown_attribute.urdf",
        &[":176: <rotorsim><body_drag> linar", "unknown attribute"],
    ),
    (
        "extension_unknown_element.urdf",
        &[":175: <rotorsim><rotor_inertial>", "unknown element"],
    ),
    (
        "gps_delay_huge.toml",
        &[":11: vehicles[0].sensors.gps.delay = 1000 s", "at most 1 s"],
    ),
    (
        "hover_and_rotor_speeds.toml",
        &[":10: vehicles[0].rotor_speeds", "not both"],
    ),
    (
        "huge_command_timeout.toml",
        &[":2: sitl.command_timeout = 1e300", "at most 3600"],
    ),
    ("huge_duration.toml", &[":2: scenario.duration = 1e9", "at most 86400"]),
    (
        "inertia_not_positive_definite.urdf",
        &[
            ":24: <link name=\"base_link\"> inertial/inertia",
            "not positive definite",
        ],
    ),
    (
        "inertia_triangle_inequality.urdf",
        &[":24:", "triangle inequality", "izz = 0.500000 must be at most"],
    ),
    (
        "joint_unknown_parent.urdf",
        &[
            ":65: <joint name=\"rotor_1_joint\"> parent",
            "\"base\", which does not exist",
        ],
    ),
    (
        "mag_field_vertical.toml",
        &[":11: vehicles[0].sensors.mag.field", "horizontal part"],
    ),
    (
        "mass_not_a_number.urdf",
        &[
            ":23: <link name=\"base_link\"> inertial/mass value = \"heavy\"",
            "not a number",
        ],
    ),
    (
        "missing_collision_mesh.urdf",
        &[
            ":20: <link name=\"base_link\"> collision/geometry/mesh",
            "no_such_body.stl",
        ],
    ),
    (
        "missing_mass_value.urdf",
        &[":23: <link name=\"base_link\"> inertial/mass value: missing"],
    ),
    ("missing_model_file.toml", &[":7: vehicles[0].model", "no such file"]),
    (
        "missing_obstacle_mesh.toml",
        &[":13: obstacles[0].shape.file", "no_such_rock.obj"],
    ),
    (
        "model_is_a_directory.toml",
        &[":10: vehicles[0].model", "a directory without a model.config"],
    ),
    ("nan_gravity.toml", &[":4: physics.gravity", "must be finite"]),
    ("negative_dt.toml", &[":2: physics.dt", "-0.001"]),
    ("negative_duration.toml", &[":2: scenario.duration = -1"]),
    (
        "negative_mass.urdf",
        &[":20: <link name=\"base_link\"> inertial/mass = -0.82"],
    ),
    ("negative_radius.toml", &[":13: obstacles[0].shape", "radius = -1"]),
    ("no_vehicles.toml", &["vehicles", "no vehicle"]),
    ("not_robot.urdf", &[":1: <model>", "root element must be <robot>"]),
    ("not_xml.urdf", &["not well-formed XML", "unexpected end of stream"]),
    ("one_rotor.urdf", &["found 1 motor-model plugin", "at least 2"]),
    (
        "override_inertia_triangle.toml",
        &[":14: vehicles[0].overrides.inertia", "triangle inequality"],
    ),
    (
        "plugin_bad_direction.urdf",
        &[
            ":139: <plugin name=\"rotor_2_motor_model\"> turningDirection = \"clockwise\"",
            "cw or ccw",
        ],
    ),
    (
        "plugin_duplicate_motor_number.urdf",
        &[":165:", "motorNumber = 1 is also used", "rotor_1_joint"],
    ),
    ("plugin_fixed_joint.urdf", &[":99:", "jointName", "must be continuous"]),
    (
        "plugin_link_mismatch.urdf",
        &[":119:", "linkName = \"rotor_2\"", "moves link \"rotor_1\""],
    ),
    (
        "plugin_missing_max_velocity.urdf",
        &[":97: <plugin name=\"rotor_0_motor_model\"> maxRotVelocity: missing"],
    ),
    ("plugin_motor_number_gap.urdf", &["motorNumber", "without gaps"]),
    (
        "plugin_nan_moment_constant.urdf",
        &[":106:", "momentConstant = \"NaN\"", "finite"],
    ),
    (
        "plugin_negative_motor_constant.urdf",
        &[":105:", "motorConstant = \"-1.48e-06\""],
    ),
    (
        "plugin_text_time_constant.urdf",
        &[":102:", "timeConstantUp = \"fast\": not a number"],
    ),
    (
        "plugin_unknown_joint.urdf",
        &[":137:", "jointName = \"rotor_9_joint\": no such joint"],
    ),
    (
        "position_two_numbers.toml",
        &[":8:12: vehicles[0].position: invalid length 2", "length 3"],
    ),
    (
        "rotor_axis_down.urdf",
        &[":53: <joint name=\"rotor_0_joint\"> axis", "upward (+z)"],
    ),
    (
        "rotor_speed_too_fast.toml",
        &[":9: vehicles[0].rotor_speeds = 3000", "[0, 2100]"],
    ),
    (
        "rotor_speeds_count.toml",
        &[":9: vehicles[0].rotor_speeds", "has 2 values", "4 rotors"],
    ),
    (
        "rotors_all_one_direction.urdf",
        &["<robot name=\"x_quad\"> rotors", "yaw", "rank 3 < 4"],
    ),
    ("scenario_name_path.toml", &[":2: scenario.name", "path separator"]),
    ("shape_wrong_field.toml", &[":13:", "unknown field `size`"]),
    (
        "start_below_ground.toml",
        &[":11: vehicles[0].position", "below the ground (height 100)"],
    ),
    (
        "start_inside_obstacle.toml",
        &[
            "vehicle quad: starts",
            "mm inside obstacle \"wall\"",
            "vehicles[0].position",
        ],
    ),
    ("syntax_error.toml", &[":3:"]),
    (
        "tiny_command_timeout.toml",
        &[":2: sitl.command_timeout = 0.000001", "at least 0.05 s"],
    ),
    (
        "tiny_dt.toml",
        &[":2: physics.dt = 0.000000001 s", "at least 0.00001 s"],
    ),
    ("unknown_field.toml", &[":2:1: physics.dtt: unknown field `dtt`"]),
    ("unknown_override.toml", &[":12:", "unknown field `masss`"]),
    ("unknown_shape.toml", &[":13:", "unknown variant `cone`"]),
    ("upward_gravity.toml", &[":4: physics.gravity", "must point down"]),
    ("vehicle_name_with_slash.toml", &[":6: vehicles[0].name", "topic names"]),
    (
        "wrong_type.toml",
        &[":9:9: vehicles[0].hover: invalid type: string \"yes\"", "boolean"],
    ),
    ("zero_box_size.urdf", &[":20:", "size.y = 0"]),
    ("zero_mass.urdf", &[":20:", "has no mass"]),
];

fn load_error(path: &std::path::Path) -> String {
    let result = std::panic::catch_unwind(|| match path.extension().and_then(|e| e.to_str()) {
        Some("urdf") => load_vehicle(path).err().map(|e| e.to_string()),
        // A world that loads must also build (as the CLI's loader checks): some mistakes (a
        // vehicle inside a wall) only show when the shapes are placed.
        Some("toml") => match WorldModel::load(path) {
            Ok(w) => Sim::new(w).err().map(|e| format!("{}: {e}", path.display())),
            Err(e) => Some(e.to_string()),
        },
        other => panic!("unexpected corpus file type {other:?}"),
    });
    match result {
        Ok(Some(message)) => message,
        Ok(None) => panic!("{} loaded without error", path.display()),
        Err(_) => panic!("{} made the loader panic", path.display()),
    }
}

#[test]
fn every_malformed_file_gives_its_expected_error_and_never_a_panic() {
    let dir = repo_path("tests/data/bad");
    let mut files: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    files.sort();
    let listed: Vec<&str> = EXPECTED.iter().map(|e| e.0).collect();
    assert_eq!(
        files, listed,
        "every corpus file has an expectation (and no expectation lacks its file)"
    );
    let mut failures = Vec::new();
    for (file, needles) in EXPECTED {
        let message = load_error(&dir.join(file));
        let missing: Vec<&&str> = std::iter::once(file)
            .chain(needles.iter())
            .filter(|n| !message.contains(**n))
            .collect();
        if !missing.is_empty() {
            failures.push(format!("{file}: message {message:?} lacks {missing:?}"));
        }
        assert!(!message.contains('\n'), "{file}: one-line message, got {message:?}");
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// `rotorsim check FILE`, its output captured.
fn rotorsim_check(file: &std::path::Path) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_rotorsim"))
        .args(["check", file.to_str().unwrap()])
        .output()
        .unwrap()
}

#[test]
fn the_cli_reports_bad_input_in_one_line_with_exit_code_2() {
    let out = rotorsim_check(&repo_path("tests/data/bad/negative_dt.toml"));
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.lines().count(), 1, "one line, no backtrace: {err}");
    assert!(
        err.starts_with("rotorsim: error: ") && err.contains("physics.dt"),
        "{err}"
    );
}

#[test]
fn out_of_range_arguments_are_refused_by_name_before_anything_runs() {
    let world = repo_path("worlds/hover.toml");
    let w = world.to_str().unwrap();
    let flip_world = repo_path("worlds/default.toml");
    let d = flip_world.to_str().unwrap();
    let hexa_world = repo_path("worlds/hexa_plus.toml");
    let hexa = hexa_world.to_str().unwrap();
    let cases: &[(&[&str], &str)] = &[
        (&["sitl", w, "--speed", "0"], "--speed"),
        (&["sitl", w, "--speed=-1"], "--speed"),
        (&["sitl", w, "--speed", "NaN"], "--speed"),
        (
            &["world", w, "--pin-cpu", "4096", "--instance", "bad-args"],
            "--pin-cpu",
        ),
        (&["batch", w, "--runs", "18446744073709551615"], "--runs"),
        (&["ardupilot", w, "--timeout", "1e30"], "--timeout"),
        // A vehicle the autopilot's default motor order cannot take, named by file and field.
        (
            &["ardupilot", hexa, "--duration", "1"],
            "hexa_plus.toml: vehicles[0].autopilot.channels: hexa_plus has 6 rotors",
        ),
        (
            &["px4", hexa, "--duration", "1"],
            "hexa_plus.toml: vehicles[0].autopilot.channels: PX4's quad X motor order",
        ),
        // A batch evaluates flips: a world without one, or only the controller that does none.
        (&["batch", w, "--runs", "2"], "has no [vehicles.mission.flip]"),
        (
            &["batch", "--runs", "2", "--controllers", "hold"],
            "`hold` flies no flip",
        ),
        // Output files that could not be written after the run are refused before it.
        (
            &["run", w, "--no-record", "--summary", "/no/such/dir/summary.json"],
            "--summary /no/such/dir/summary.json",
        ),
        (&["run", w, "--no-record", "--log", "/"], "--log /: is a directory"),
        (
            &["run", w, "--run-dir", "Cargo.toml"],
            "--run-dir Cargo.toml: cannot create the run directory",
        ),
        (
            &["replay", w, "--commands", "c.csv", "--out", "/no/such/dir/o.csv"],
            "--out /no/such/dir/o.csv",
        ),
        // Argument errors are one line too: a negative number is a bad value, not a flag; a
        // typo gets clap's tip; each flag its own message.
        (&["sitl", w, "--speed", "-3"], "invalid value '-3' for '--speed"),
        (
            &["replay", w, "--commands", "c", "--out", "o", "--duration", "-1"],
            "for '--duration",
        ),
        (&["sitl", w, "--sped", "3"], "a similar argument exists: '--speed'"),
        (&["batch", w, "--jobs", "0"], "--jobs"),
        (&["batch", w, "--mismatch", "1.5"], "mismatch half-width"),
        (&["batch", w, "--gust", "-1"], "the gust must be"),
        (
            &["batch", d, "--condition", "gust-5"],
            "not one of default, gust-4, gust-6, mismatch-20",
        ),
        (&["batch", d, "--wind", "1,2"], "--wind"),
        (&["batch", d, "--wind", "1,2,99"], "three speeds in [-30, 30] m/s"),
        (&["batch", d, "--suite", "--gust", "3"], "cannot be used with"),
        (
            &["batch", d, "--vehicle", "/no/such.urdf"],
            "--vehicle /no/such.urdf: no such file",
        ),
        (&["sitl", w, "--estimator", "ekff"], "a similar value exists: 'ekf'"),
        // clap's details folded into the line: which arguments are missing, what is possible.
        (&["replay", w], "not provided: --commands <COMMANDS> --out <OUT>"),
        (
            &["sitl", w, "--estimator", "bogus"],
            "[possible values: ekf, dead-reckoning, ground-truth]",
        ),
    ];
    for (args, name) in cases {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_rotorsim"))
            .args(*args)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(name) && !err.contains("panicked"), "{args:?}: {err}");
        assert!(
            err.starts_with("rotorsim: error: ") && err.lines().count() == 1,
            "{args:?}: one line: {err}"
        );
    }
}

#[test]
fn a_vehicle_that_cannot_hover_is_refused_by_the_controller_in_one_line() {
    let world = repo_path("tests/data/cannot_hover.toml");
    let w = world.to_str().unwrap();
    let instance = format!("cannot-hover-{}", std::process::id());
    // Refused as bad input before anything runs: no process is started, no instance made.
    let cases: &[&[&str]] = &[
        &["run", w, "--no-record", "--controller", "hold"],
        &["run", w, "--no-record", "--controller", "clover"],
        &["sitl", w, "--no-record", "--instance", &instance],
        &["controller", w, "--instance", &instance],
    ];
    for args in cases {
        let mut cmd = std::process::Command::new(env!("CARGO_BIN_EXE_rotorsim"));
        let out = procs::output_within(cmd.args(*args), std::time::Duration::from_secs(120));
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert_eq!(
            err.lines().count(),
            1,
            "{args:?}: one line, no backtrace or peer noise: {err}"
        );
        assert!(
            err.contains("vehicle brick: thrust/weight is 0.000") && err.contains("cannot hover"),
            "{args:?}: {err}"
        );
    }
}

#[test]
fn plot_of_a_log_without_rows_says_there_is_nothing_to_plot() {
    let dir = std::env::temp_dir().join(format!("rotorsim-plot-empty-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("log.csv"), "tick,t,vehicle,px,py,pz\n").unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_rotorsim"))
        .arg("plot")
        .arg(&dir)
        .output()
        .unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("log.csv has no rows, nothing to plot") && err.lines().count() == 1,
        "{err}"
    );
}

#[test]
fn log_and_summary_may_point_into_the_run_directory_the_run_creates() {
    let base = std::env::temp_dir().join(format!("rotorsim-into-run-dir-{}", std::process::id()));
    let dir = base.join("new");
    let (log, summary) = (dir.join("my.csv"), dir.join("my.json"));
    let mut cmd = std::process::Command::new(env!("CARGO_BIN_EXE_rotorsim"));
    cmd.args([
        "run",
        repo_path("worlds/hover.toml").to_str().unwrap(),
        "--no-plots",
        "--quiet",
        "--run-dir",
    ])
    .arg(&dir)
    .arg("--log")
    .arg(&log)
    .arg("--summary")
    .arg(&summary);
    let out = procs::output_within(&mut cmd, std::time::Duration::from_secs(300));
    let ok = out.status.success() && log.is_file() && summary.is_file();
    let _ = std::fs::remove_dir_all(&base);
    assert!(ok, "{:?}: {}", out.status, String::from_utf8_lossy(&out.stderr));
}

/// `check` plans each mission flip as `run` will: a flip the iLQR planner cannot fly (here a
/// hexa: the planner's model is a quad X/+) fails `check` in one line naming the field, as `run`
/// would, and a flip it can fly is reported.
#[test]
fn check_reports_a_flip_the_planner_refuses_and_accepts_one_it_can_fly() {
    let ok = rotorsim_check(&repo_path("worlds/default.toml"));
    let out = String::from_utf8_lossy(&ok.stdout);
    assert!(ok.status.success(), "{out}");
    assert!(
        out.contains("flip: the iLQR planner accepts a ") && out.contains(" s roll (4 rotors)"),
        "{out}"
    );

    let dir = procs::TempDir::new("check-hexa-flip");
    let text = std::fs::read_to_string(repo_path("worlds/hexa_x.toml")).unwrap();
    let model = repo_path("models/hexa_x");
    let text = text.replace(
        "model = \"../models/hexa_x\"",
        &format!("model = {:?}", model.to_str().unwrap()),
    ) + "\n[vehicles.mission.flip]\naltitude = 4.0\nduration = 1.1\n";
    let world = dir.join("hexa_flip.toml");
    std::fs::write(&world, text).unwrap();
    let refused = rotorsim_check(&world);
    assert_eq!(refused.status.code(), Some(2));
    let err = String::from_utf8_lossy(&refused.stderr);
    assert_eq!(err.lines().count(), 1, "one line: {err}");
    assert!(
        err.contains("hexa_flip.toml: vehicles[0].mission.flip:") && err.contains("refuse it too"),
        "{err}"
    );
}
