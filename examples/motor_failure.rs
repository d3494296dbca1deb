//! Motor failure: rotor 2 loses power in hover at 3 s. With one rotor gone the remaining three
//! cannot hold yaw and attitude together under this controller: the vehicle spins up and falls.
//! Prints the failure, the spin-up and the ground impact the physics reports.
//!
//! `cargo run --release --example motor_failure`

mod common;
use common::*;
use rotorsim::run::components::{Components, ControllerKind, EstimatorKind};
use rotorsim::run::{run_observed, RecordPaths};
use rotorsim::world::{EventKind, WorldModel};

fn main() -> std::process::ExitCode {
    main_with(|| {
        let world = WorldModel::load(&repo("worlds/motor_failure.toml")).map_err(|e| e.to_string())?;
        let failure_t = world
            .events()
            .iter()
            .find(|e| matches!(e.kind, EventKind::MotorFailure { .. }))
            .map(|e| e.tick as f64 * world.dt_s())
            .ok_or("the world has no motor_failure event")?;
        let mut peak_yaw_rate = 0.0f64;
        let mut impact = None;
        let components =
            Components::built_in(&world, EstimatorKind::Ekf, ControllerKind::Hold).map_err(|e| e.to_string())?;
        let summary = run_observed(world, components, &RecordPaths::default(), &mut |t| {
            peak_yaw_rate = peak_yaw_rate.max(t.frame.odometry.angular_velocity_rad_s[2].abs());
            // Contacts that began during the last control period.
            for c in t.runner.contacts() {
                if impact.is_none() && c.other == rotorsim::sim::Body::Ground {
                    impact = Some(((c.tick + 1) as f64 * t.runner.world().dt_s(), c.impulse, c.point_w));
                }
            }
        })
        .map_err(|e| e.to_string())?;
        print!("{summary}");
        println!("rotor failed at {failure_t:.2} s; peak yaw rate afterwards {peak_yaw_rate:.1} rad/s");
        let (t, impulse, p) = impact.ok_or("the vehicle never hit the ground")?;
        println!(
            "ground impact at {t:.3} s ({:.2} s after the failure), impulse {impulse:.2} N s, at [{:.2}, {:.2}, {:.2}] m",
            t - failure_t,
            p[0],
            p[1],
            p[2]
        );
        Ok(())
    })
}
