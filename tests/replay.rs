//! `rotorsim replay`: open-loop playback from a command CSV into a state CSV with the exact
//! header, one row per physics step, zero-order hold, and the same numbers as the library.

mod common;
use common::*;
use rotorsim::replay::{parse_commands, replay};
use rotorsim::sim::Sim;
use rotorsim::world::WorldModel;

fn temp_dir(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("rotorsim-test-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn replay_cli_writes_one_exact_row_per_step_matching_the_library() {
    let dir = temp_dir("replay");
    let commands = dir.join("cmd.csv");
    std::fs::write(
        &commands,
        "t,w1,w2,w3,w4\n0.0,1200,1200,1200,1200\n0.25,1300,1100,1100,1300\n",
    )
    .unwrap();
    let out = dir.join("out.csv");
    let world = repo_path("worlds/default.toml");
    let status = std::process::Command::new(env!("CARGO_BIN_EXE_rotorsim"))
        .args([
            "replay",
            world.to_str().unwrap(),
            "--commands",
            commands.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--duration",
            "0.5",
        ])
        .output()
        .unwrap();
    assert!(status.status.success(), "{}", String::from_utf8_lossy(&status.stderr));
    let text = std::fs::read_to_string(&out).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next().unwrap(),
        "t,px,py,pz,vx,vy,vz,qw,qx,qy,qz,wx,wy,wz,r1,r2,r3,r4"
    );
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 501, "t = 0 and one row per step");
    assert_eq!(rows[250][0], 0.25);
    // Zero-order hold: the rotor 2 command changes at t = 0.25 s, so it slows only after it.
    assert!(rows[250][15] > rows[249][15] && rows[251][15] < rows[250][15]);

    // The same playback through the library gives the same text, to the last digit.
    let w = WorldModel::load(&world).unwrap();
    let cmd_rows = parse_commands(&std::fs::read_to_string(&commands).unwrap(), "cmd.csv", 4, w.dt_ns()).unwrap();
    let mut sim = Sim::new(w).unwrap();
    let mut buf = Vec::new();
    replay(&mut sim, 0, &cmd_rows, 500, &mut buf).unwrap();
    assert_eq!(String::from_utf8(buf).unwrap(), text);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bad_command_files_name_the_line_and_column() {
    let err = parse_commands("t,w1,w2\n0,1,2\n", "c.csv", 4, 1_000_000)
        .unwrap_err()
        .to_string();
    assert!(err.contains("c.csv:1") && err.contains("t,w1,w2,w3,w4"), "{err}");
    let err = parse_commands("t,w1,w2,w3,w4\n0,1,2,3,4\n0.1,1,x,3,4\n", "c.csv", 4, 1_000_000)
        .unwrap_err()
        .to_string();
    assert!(err.contains("c.csv:3") && err.contains("column w2"), "{err}");
    let err = parse_commands("t,w1,w2,w3,w4\n0.2,1,2,3,4\n0.1,1,2,3,4\n", "c.csv", 4, 1_000_000)
        .unwrap_err()
        .to_string();
    assert!(err.contains("c.csv:3") && err.contains("non-decreasing"), "{err}");
    let err = parse_commands("t,w1,w2,w3,w4\n0.2,1,NaN,3,4\n", "c.csv", 4, 1_000_000)
        .unwrap_err()
        .to_string();
    assert!(err.contains("not finite"), "{err}");
    let err = parse_commands("t,w1,w2,w3,w4\n0,1,2,3,4\n0.2,1,2,-3,4\n", "c.csv", 4, 1_000_000)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("c.csv:3") && err.contains("column w3: -3 rad/s") && err.contains("not negative"),
        "{err}"
    );
}
