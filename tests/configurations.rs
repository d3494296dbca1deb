//! Every vehicle configuration the project ships flies the default mission controller on the
//! EKF: quad "+", hexa X and "+", octo X and "+" (URDF RotorS-style and SDF PX4-style models),
//! each from its world in worlds/: takes off, holds 3 m, flies a 3 m square, lands and disarms.

mod common;
use common::*;
use rotorsim::math::Vec3;
use rotorsim::messages::phase_ids;
use rotorsim::run::components::{Components, ControllerKind, EstimatorKind};
use rotorsim::run::{run_observed, RecordPaths};
use rotorsim::world::WorldModel;

/// What one flight did, from ground truth.
#[derive(Debug, Default)]
struct Flight {
    /// Largest distance from the hold point while holding after takeoff, m (after 1 s settling).
    hold_error_m: f64,
    held_s: f64,
    closest_m: Vec<f64>,
    disarmed: bool,
    final_z_m: f64,
    max_z_m: f64,
}

fn fly(world_file: &str) -> Flight {
    fly_world(WorldModel::load(&repo_path(world_file)).unwrap_or_else(|e| panic!("{e}")))
}

fn fly_world(world: WorldModel) -> Flight {
    let start = world.vehicles()[0].pose.translation;
    let hold_point = start
        + Vec3::new(
            0.0,
            0.0,
            world.vehicles()[0]
                .mission
                .takeoff_altitude
                .expect("the world takes off"),
        );
    let waypoints: Vec<Vec3> = world.vehicles()[0]
        .mission
        .waypoints
        .iter()
        .map(|w| Vec3::from(*w))
        .collect();
    let mut f = Flight {
        closest_m: vec![f64::INFINITY; waypoints.len()],
        ..Default::default()
    };
    let mut hold_since: Option<f64> = None;
    let mut seen_waypoint = false;
    let components = Components::built_in(&world, EstimatorKind::Ekf, ControllerKind::Mission).expect("components");
    run_observed(world, components, &RecordPaths::default(), &mut |t| {
        let time = t.frame.clock.stamp.time_ns as f64 * 1e-9;
        let p = Vec3::from(t.frame.odometry.position_m);
        let phase = t.output.phase_or_idle().phase;
        f.max_z_m = f.max_z_m.max(p.z);
        f.final_z_m = p.z;
        if phase == phase_ids::WAYPOINT {
            seen_waypoint = true;
        }
        if phase == phase_ids::HOLD && !seen_waypoint {
            let since = *hold_since.get_or_insert(time);
            if time - since > 1.0 {
                f.hold_error_m = f.hold_error_m.max((p - hold_point).norm());
                f.held_s = time - since;
            }
        }
        for (c, w) in f.closest_m.iter_mut().zip(&waypoints) {
            *c = c.min((p - w).norm());
        }
        if phase == phase_ids::DISARMED {
            f.disarmed = true;
        }
    })
    .expect("the run completes");
    f
}

fn check(world_file: &str) {
    check_flight(world_file, fly(world_file));
}

fn check_flight(world_file: &str, f: Flight) {
    println!("{world_file}: {f:?}");
    assert!(f.max_z_m > 2.8, "{world_file}: never climbed to 3 m ({f:?})");
    assert!(f.held_s > 0.5, "{world_file}: no steady hold after takeoff ({f:?})");
    assert!(
        f.hold_error_m < 0.25,
        "{world_file}: hold error {:.3} m",
        f.hold_error_m
    );
    for (i, c) in f.closest_m.iter().enumerate() {
        assert!(*c < 0.3, "{world_file}: waypoint {i} missed by {c:.3} m");
    }
    assert!(f.disarmed, "{world_file}: did not land and disarm ({f:?})");
    assert!(f.final_z_m < 0.2, "{world_file}: ended at z = {:.3} m", f.final_z_m);
}

/// A vehicle placed a few centimetres above its feet falls onto them at t = 0 (as a user's world
/// or a third-party file easily does): the EKF must align once it is at rest, not on the free
/// fall (which left it up to 180° wrong and the vehicle flipped over on take-off).
#[test]
fn a_vehicle_dropped_onto_its_feet_at_the_start_still_flies_the_mission_on_the_ekf() {
    for (file, rest_z, drop_m) in [
        ("worlds/quad_plus.toml", 0.05, 0.03),
        ("worlds/hexa_x.toml", 0.04, 0.015),
    ] {
        let text = std::fs::read_to_string(repo_path(file)).unwrap();
        let resting = format!("position = [0.0, 0.0, {rest_z:.2}]");
        assert!(text.contains(&resting), "{file}: {resting}");
        let raised = text.replace(&resting, &format!("position = [0.0, 0.0, {:.3}]", rest_z + drop_m));
        let world = WorldModel::from_str(&raised, &repo_path(file)).unwrap_or_else(|e| panic!("{e}"));
        check_flight(&format!("{file} raised {drop_m} m"), fly_world(world));
    }
}

#[test]
fn a_quad_plus_rotors_style_urdf_takes_off_holds_flies_and_lands() {
    check("worlds/quad_plus.toml");
}

#[test]
fn a_hexa_x_gazebo_model_directory_takes_off_holds_flies_and_lands() {
    check("worlds/hexa_x.toml");
}

#[test]
fn a_hexa_plus_rotors_style_urdf_takes_off_holds_flies_and_lands() {
    check("worlds/hexa_plus.toml");
}

#[test]
fn an_octo_x_classic_sdf_takes_off_holds_flies_and_lands() {
    check("worlds/octo_x.toml");
}

#[test]
fn an_octo_plus_rotors_style_urdf_takes_off_holds_flies_and_lands() {
    check("worlds/octo_plus.toml");
}

#[test]
fn a_px4_style_quad_sdf_takes_off_holds_flies_and_lands() {
    check("tests/data/compat/fly_px4_quad.toml");
}

#[test]
fn a_px4_style_classic_hexa_sdf_takes_off_holds_flies_and_lands() {
    check("tests/data/compat/fly_px4_hexa_classic.toml");
}

#[test]
fn a_rotors_style_hexa_urdf_takes_off_holds_flies_and_lands() {
    check("tests/data/compat/fly_rotors_hexa.toml");
}

#[test]
fn a_heavy_rotor_pelican_like_quad_holds_hover_and_flies() {
    // J_r 1.5e-4 kg m²: the rate loop's yaw bandwidth is lowered to keep its phase margin.
    check("tests/data/compat/fly_rotors_pelican_heavy.toml");
}

#[test]
fn an_invalid_file_inertia_is_replaced_by_the_world_override_and_flies() {
    check("tests/data/compat/fly_rotors_hexa_bad_inertia.toml");
}
