//! World files: every bundled world loads and builds, the documented example has the
//! documented keys, and mesh obstacles (OBJ, STL) collide.

mod common;
use common::*;
use rotorsim::sim::Sim;
use rotorsim::world::{WorldFile, WorldModel};

#[test]
fn every_bundled_world_loads_and_builds() {
    let mut n = 0;
    for entry in std::fs::read_dir(repo_path("worlds")).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().and_then(|e| e.to_str()) == Some("toml") {
            let w = WorldModel::load(&path).unwrap_or_else(|e| panic!("{e}"));
            Sim::new(w).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            n += 1;
        }
    }
    assert!(n >= 1);
}

#[test]
fn the_documented_world_example_uses_only_real_keys() {
    let doc = std::fs::read_to_string(repo_path("docs/worlds.md")).unwrap();
    let start = doc.find("```toml\n").expect("a toml block") + 8;
    let end = start + doc[start..].find("```").unwrap();
    let parsed: Result<WorldFile, _> = toml::from_str(&doc[start..end]);
    assert!(parsed.is_ok(), "docs/worlds.md example: {}", parsed.unwrap_err());
}

fn drop_onto_mesh(mesh: &str, x: f64) -> f64 {
    let text = format!(
        r#"
[ground]
enabled = false
[[obstacles]]
name = "mesh"
shape = {{ type = "mesh", file = "tests/data/meshes/{mesh}" }}
position = [{x}, 0.0, 0.0]
[[vehicles]]
name = "quad"
model = "models/x_quad.urdf"
position = [0.0, 0.0, 2.0]
"#
    );
    let w = WorldModel::from_str(&text, &repo_path("inline.toml")).unwrap();
    let mut sim = Sim::new(w).unwrap();
    let mut hit = false;
    for _ in 0..2500 {
        sim.step();
        hit |= sim.contact_events().iter().any(|e| sim.body_name(e.other) == "mesh");
    }
    assert!(hit, "{mesh}: a contact event names the mesh");
    sim.vehicle(0).unwrap().state().position_w.z
}

#[test]
fn a_vehicle_lands_on_an_obj_slab_at_its_top_face() {
    // Top face at 0.5 m, legs 0.12 m below the origin.
    let z = drop_onto_mesh("slab.obj", 0.0);
    assert!((z - 0.62).abs() < 1e-3, "rests at {z}");
}

#[test]
fn an_stl_mesh_stops_a_falling_vehicle() {
    let z = drop_onto_mesh("tetra.stl", 0.0);
    assert!(z > 0.5, "caught by the 1 m tetrahedron: z = {z}");
}

#[test]
fn the_message_reference_matches_the_code() {
    let doc = std::fs::read_to_string(repo_path("docs/messages.md")).unwrap();
    let generated = rotorsim::messages::layout_markdown();
    assert!(
        doc.ends_with(&generated),
        "docs/messages.md is stale: regenerate its Layout section with `rotorsim messages`"
    );
}

#[test]
fn check_says_which_events_come_after_the_scenario_ends() {
    let text = r#"
[scenario]
duration = 2.0

[[vehicles]]
name = "quad"
model = "models/x_quad.urdf"
position = [0.0, 0.0, 1.0]
hover = true

[[events]]
t = 1.0
type = "set_wind"
velocity = [1.0, 0.0, 0.0]

[[events]]
t = 2.0
type = "set_wind"
velocity = [0.0, 0.0, 0.0]
"#;
    let w = WorldModel::from_str(text, &repo_path("late_event.toml")).unwrap_or_else(|e| panic!("{e}"));
    let summary = rotorsim::summary::world_summary(&w);
    let lines: Vec<&str> = summary.lines().filter(|l| l.contains("SetWind")).collect();
    assert_eq!(lines.len(), 2, "{summary}");
    assert!(
        !lines[0].contains("after the scenario ends"),
        "t = 1 s fires: {}",
        lines[0]
    );
    assert!(
        lines[1].contains("after the scenario ends"),
        "t = 2 s is the end: {}",
        lines[1]
    );
    // And so it is: at the end the first event's wind still blows.
    let mut sim = Sim::new(w).unwrap();
    while !sim.finished() {
        sim.step();
    }
    assert_eq!(sim.wind_w(), rotorsim::math::Vec3::new(1.0, 0.0, 0.0));
}
