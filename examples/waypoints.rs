//! Waypoints: take off, fly a 4 m square at 3 m, return and land — on the EKF, with the phase
//! timeline and how close the vehicle came to each waypoint.
//!
//! `cargo run --release --example waypoints`

mod common;
use common::*;
use rotorsim::math::Vec3;
use rotorsim::messages::phase_ids;
use rotorsim::run::components::{Components, ControllerKind, EstimatorKind};
use rotorsim::run::{run_observed, RecordPaths};
use rotorsim::world::WorldModel;

fn main() -> std::process::ExitCode {
    main_with(|| {
        let world = WorldModel::load(&repo("worlds/waypoints.toml")).map_err(|e| e.to_string())?;
        let waypoints: Vec<Vec3> = world.vehicles()[0]
            .mission
            .waypoints
            .iter()
            .map(|w| Vec3::from(*w))
            .collect();
        let mut closest = vec![f64::INFINITY; waypoints.len()];
        let mut timeline = Timeline::default();
        let components =
            Components::built_in(&world, EstimatorKind::Ekf, ControllerKind::Mission).map_err(|e| e.to_string())?;
        let summary = run_observed(world, components, &RecordPaths::default(), &mut |t| {
            timeline.observe(
                seconds(t.frame),
                t.output.phase_or_idle().phase,
                t.output.phase_or_idle().waypoint,
            );
            let p = Vec3::from(t.frame.odometry.position_m);
            for (c, w) in closest.iter_mut().zip(&waypoints) {
                *c = c.min((p - w).norm());
            }
        })
        .map_err(|e| e.to_string())?;
        print!("{summary}");
        timeline.print();
        for (i, (w, c)) in waypoints.iter().zip(&closest).enumerate() {
            println!(
                "waypoint {i} [{:.1}, {:.1}, {:.1}] m: closest approach {c:.3} m",
                w.x, w.y, w.z
            );
        }
        if closest.iter().any(|c| *c > 0.3) {
            return Err("a waypoint was missed by more than 0.3 m".into());
        }
        if timeline.reached(phase_ids::DISARMED).is_none() {
            return Err("the vehicle did not land and disarm".into());
        }
        Ok(())
    })
}
