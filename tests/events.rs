//! Scripted events from world files, each against its closed form.

mod common;
use common::*;
use rotorsim::sim::Sim;
use rotorsim::world::WorldModel;

fn world_from(extra: &str) -> Sim {
    let text = format!(
        r#"
[physics]
dt = 0.001
[ground]
enabled = false
[[vehicles]]
name = "quad"
model = "models/x_quad.urdf"
position = [0.0, 0.0, 10.0]
hover = true
[vehicles.overrides.effects]
body_drag = false
angular_drag = false
{extra}
"#
    );
    let w = WorldModel::from_str(&text, &repo_path("inline.toml")).expect("valid world");
    Sim::new(w).unwrap()
}

#[test]
fn a_push_changes_velocity_by_force_times_duration_over_mass() {
    let mut sim = world_from(
        r#"
[[events]]
t = 0.5
type = "push"
vehicle = "quad"
force = [2.0, -1.0, 0.0]
duration = 0.25
"#,
    );
    run(&mut sim, 1000);
    let v = sim.vehicle(0).unwrap().state().velocity_w;
    let m = 0.82;
    assert!((v.x - 2.0 * 0.25 / m).abs() < 1e-9, "vx = {}", v.x);
    assert!((v.y + 1.0 * 0.25 / m).abs() < 1e-9, "vy = {}", v.y);
    assert!(v.z.abs() < 1e-9);
}

#[test]
fn a_motor_failure_spins_the_rotor_down_with_the_lag_and_the_vehicle_falls_and_yaws() {
    let mut sim = world_from(
        r#"
[[events]]
t = 0.1
type = "motor_failure"
vehicle = "quad"
rotor = 2
"#,
    );
    run(&mut sim, 100);
    let w0 = sim.vehicle(0).unwrap().rotor_speeds()[2];
    run(&mut sim, 20);
    assert!(
        (sim.vehicle(0).unwrap().rotor_speeds()[2] - w0 * (-1.0f64).exp()).abs() < 1e-6,
        "τ = 0.02 s spin-down"
    );
    assert_eq!(sim.vehicle(0).unwrap().rotor_failed(), &[false, false, true, false]);
    run(&mut sim, 200);
    let s = sim.vehicle(0).unwrap().state();
    assert!(s.velocity_w.z < -0.1, "falls: {:?}", s.velocity_w);
    // Rotor 2 is front-left CW: losing it leaves the CCW reaction (−z yaw) and lifts the
    // front-left corner less (roll right: −x, pitch nose down: +y).
    assert!(
        s.omega_b.z < 0.0 && s.omega_b.x < 0.0 && s.omega_b.y > 0.0,
        "{:?}",
        s.omega_b
    );
}

#[test]
fn a_gust_pushes_a_hovering_vehicle_downwind_through_body_drag() {
    let text = format!(
        r#"
[physics]
dt = 0.001
[ground]
enabled = false
[[vehicles]]
name = "quad"
model = "{}"
position = [0.0, 0.0, 10.0]
hover = true
[[events]]
t = 0.2
type = "gust"
velocity = [4.0, 0.0, 0.0]
duration = 0.5
"#,
        repo_path("models/x_quad.urdf").display()
    );
    let mut sim = Sim::new(WorldModel::from_str(&text, &repo_path("inline.toml")).unwrap()).unwrap();
    run(&mut sim, 200);
    assert_eq!(sim.vehicle(0).unwrap().state().velocity_w.x, 0.0);
    run(&mut sim, 1);
    assert_eq!(sim.wind_w().x, 4.0);
    // Just after the gust starts: a = c (w − v) / m with c = 0.1 N/(m/s).
    let a = sim.vehicle(0).unwrap().last_step_accel_w().x;
    assert!((a - 0.1 * 4.0 / 0.82).abs() < 1e-3, "a = {a}");
    run(&mut sim, 600);
    assert_eq!(sim.wind_w().x, 0.0, "the gust ended");
    assert!(sim.vehicle(0).unwrap().state().velocity_w.x > 0.1);
}

#[test]
fn an_obstacle_moves_linearly_to_its_target() {
    let mut sim = world_from(
        r#"
[[obstacles]]
name = "door"
shape = { type = "box", size = [0.1, 1.0, 2.0] }
position = [5.0, 0.0, 1.0]

[[events]]
t = 1.0
type = "move_obstacle"
obstacle = "door"
position = [5.0, 2.0, 1.0]
duration = 1.0
"#,
    );
    run(&mut sim, 1500);
    let p = sim.obstacle_pose(0).unwrap().translation;
    assert!((p.y - 1.0).abs() < 1e-9, "half way at t = 1.5 s: {p:?}");
    run(&mut sim, 1000);
    assert!((sim.obstacle_pose(0).unwrap().translation.y - 2.0).abs() < 1e-12);
}
