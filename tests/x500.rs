//! The second bundled vehicle, PX4's x500 (heavier, slower motors, different geometry), flies
//! the same flight modes with gains the controller derives from its model — no per-vehicle
//! tuning: take off, hold, two waypoints, land, on the EKF with PX4 x500 sensor noise.

mod common;

use common::repo_path;
use rotorsim::math::Vec3;
use rotorsim::messages::phase_ids;
use rotorsim::run::components::{Components, ControllerKind, EstimatorKind};
use rotorsim::run::{run_observed, RecordPaths};
use rotorsim::world::WorldModel;

#[test]
fn the_x500_takes_off_holds_flies_its_waypoints_and_lands() {
    let world = WorldModel::load(&repo_path("worlds/x500.toml")).unwrap();
    let spec = &world.vehicles()[0];
    assert!(spec.model.mass_kg > 1.5, "this is the x500, not the reference quad");
    let start = spec.pose.translation;
    let takeoff_z = start.z + spec.mission.takeoff_altitude.unwrap();
    let waypoints: Vec<Vec3> = spec.mission.waypoints.iter().map(|w| Vec3::from(*w)).collect();
    let mut closest = vec![f64::INFINITY; waypoints.len()];
    let mut phases = Vec::new();
    let mut hold_error = 0.0f64;
    let mut max_z = f64::NEG_INFINITY;
    let components = Components::built_in(&world, EstimatorKind::Ekf, ControllerKind::Mission).unwrap();
    let summary = run_observed(world, components, &RecordPaths::default(), &mut |t| {
        let phase = t.output.phase_or_idle().phase;
        if phases.last() != Some(&phase) {
            phases.push(phase);
        }
        let p = Vec3::from(t.frame.odometry.position_m);
        max_z = max_z.max(p.z);
        for (c, w) in closest.iter_mut().zip(&waypoints) {
            *c = c.min((p - w).norm());
        }
        // The hold after takeoff (before the first waypoint): at the takeoff point.
        if phase == phase_ids::HOLD && !phases.contains(&phase_ids::WAYPOINT) {
            hold_error = hold_error.max((p - Vec3::new(start.x, start.y, takeoff_z)).norm());
        }
    })
    .unwrap();
    for want in [
        phase_ids::TAKEOFF,
        phase_ids::HOLD,
        phase_ids::WAYPOINT,
        phase_ids::LAND,
        phase_ids::DISARMED,
    ] {
        assert!(
            phases.contains(&want),
            "phase {} never reached: {phases:?}",
            phase_ids::name(want)
        );
    }
    assert!(hold_error < 0.3, "hold after takeoff off by {hold_error} m");
    assert!(closest.iter().all(|c| *c < 0.3), "waypoint approaches {closest:?}");
    let top = waypoints.iter().map(|w| w.z).fold(takeoff_z, f64::max);
    assert!(
        max_z < top + 0.3,
        "overshoot: {max_z} m against a highest target of {top} m"
    );
    let v = &summary.vehicles[0];
    let last = waypoints.last().unwrap();
    let speed = Vec3::from(v.final_velocity_m_s).norm();
    assert!(
        (v.final_position_m[2] - start.z).abs() < 0.05 && speed < 0.05,
        "not landed: {v:?}"
    );
    assert!(
        (Vec3::from(v.final_position_m).xy() - last.xy()).norm() < 0.3,
        "landed away from the last waypoint: {v:?}"
    );
}
