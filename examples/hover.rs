//! Hover: the reference quad holds 5 m on the EKF; compares the rotor speeds the controller
//! settles on with the closed-form hover speed ω = √(m g / (n kf)).
//!
//! `cargo run --release --example hover`

mod common;
use common::*;
use rotorsim::run::components::{Components, ControllerKind, EstimatorKind};
use rotorsim::run::{run_observed, RecordPaths};
use rotorsim::world::WorldModel;

fn main() -> std::process::ExitCode {
    main_with(|| {
        let world = WorldModel::load(&repo("worlds/hover.toml")).map_err(|e| e.to_string())?;
        let model = &world.vehicles()[0].model;
        let closed_form = model.hover_speed(world.gravity_w().norm());
        let start = world.vehicles()[0].pose.translation;
        let (mut speed_sum, mut n, mut worst) = (0.0, 0usize, 0.0f64);
        let components =
            Components::built_in(&world, EstimatorKind::Ekf, ControllerKind::Hold).map_err(|e| e.to_string())?;
        let summary = run_observed(world, components, &RecordPaths::default(), &mut |t| {
            // After the first 2 s (the filter converges, the integrators settle).
            if seconds(t.frame) >= 2.0 {
                let speeds = t
                    .runner
                    .sim()
                    .vehicle(t.vehicle)
                    .expect("a vehicle of the world")
                    .rotor_speeds();
                speed_sum += speeds.iter().sum::<f64>() / speeds.len() as f64;
                n += 1;
                let p = rotorsim::math::Vec3::from(t.frame.odometry.position_m);
                worst = worst.max((p - start).norm());
            }
        })
        .map_err(|e| e.to_string())?;
        print!("{summary}");
        let mean = speed_sum / n.max(1) as f64;
        println!(
            "hover speed: closed form {closed_form:.2} rad/s, flown {mean:.2} rad/s ({:+.2} %); worst distance from the hover point after 2 s: {worst:.3} m",
            (mean / closed_form - 1.0) * 100.0
        );
        if worst > 0.3 {
            return Err(format!("the vehicle strayed {worst:.3} m from its hover point"));
        }
        Ok(())
    })
}
