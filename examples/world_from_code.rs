//! A world built through the API instead of a file: the vehicle from its URDF, a pillar
//! obstacle, a crosswind, a mission — then flown on the EKF with the mission controller.
//!
//! `cargo run --release --example world_from_code`

mod common;
use common::*;
use rotorsim::math::{Quat, Transform, Vec3};
use rotorsim::messages::phase_ids;
use rotorsim::model::load_vehicle;
use rotorsim::run::components::{Components, ControllerKind, EstimatorKind};
use rotorsim::run::{run_observed, RecordPaths};
use rotorsim::sensors::SensorConfig;
use rotorsim::shape::{Geometry, PlacedShape};
use rotorsim::world::{Obstacle, VehicleSpec, WorldModel};

fn main() -> std::process::ExitCode {
    main_with(|| {
        let mut builder = WorldModel::builder("from_code", 0.001).map_err(|e| e.to_string())?;
        builder.seed(42).duration_s(40.0).wind_w(Vec3::new(0.0, 1.5, 0.0)); // a 1.5 m/s northerly drift of the air
        builder.obstacle(Obstacle {
            shape: PlacedShape {
                name: "pillar".into(),
                pose: Transform {
                    rotation: Quat::identity(),
                    translation: Vec3::new(2.0, 2.0, 1.5),
                },
                geometry: Geometry::Cylinder {
                    radius: 0.3,
                    half_length: 1.5,
                },
            },
            friction: 0.8,
            restitution: 0.0,
            movable: false,
        });
        let model = load_vehicle(&repo("models/x_quad.urdf")).map_err(|e| e.to_string())?;
        let g = rotorsim::math::STANDARD_GRAVITY;
        let mut quad = VehicleSpec::new("quad", model, Vec3::new(0.0, 0.0, 0.12), g, false);
        quad.sensors = SensorConfig::preset("thesis").ok_or("no sensor preset `thesis`")?;
        quad.mission.takeoff_altitude = Some(2.0);
        quad.mission.waypoints = vec![[4.0, 0.0, 2.0], [4.0, 4.0, 2.0], [0.0, 4.0, 2.0], [0.0, 0.0, 2.0]]; // around the pillar
        quad.mission.land = true;
        builder.vehicle(quad);
        let world = builder.build().map_err(|e| e.to_string())?;

        println!("{}", rotorsim::summary::world_summary(&world));
        let mut timeline = Timeline::default();
        let components =
            Components::built_in(&world, EstimatorKind::Ekf, ControllerKind::Mission).map_err(|e| e.to_string())?;
        let summary = run_observed(world, components, &RecordPaths::default(), &mut |t| {
            timeline.observe(
                seconds(t.frame),
                t.output.phase_or_idle().phase,
                t.output.phase_or_idle().waypoint,
            )
        })
        .map_err(|e| e.to_string())?;
        print!("{summary}");
        timeline.print();
        let v = &summary.vehicles[0];
        if v.max_altitude_m < 1.8 || v.max_horizontal_excursion_m < 5.0 {
            return Err("the mission was not flown".into());
        }
        if timeline.reached(phase_ids::DISARMED).is_none() {
            return Err("the vehicle did not land and disarm".into());
        }
        Ok(())
    })
}
