//! Flip: the default world's mission — take off, hold, a 360° roll planned and tracked with
//! iLQR under the feedback-driven phase machine, recover, land — flown in one process on the
//! EKF (`cargo run --release` flies the same world as separate processes).
//!
//! `cargo run --release --example flip`

mod common;
use common::*;
use rotorsim::run::components::{Components, ControllerKind, EstimatorKind};
use rotorsim::run::{run_observed, RecordPaths};
use rotorsim::world::WorldModel;

fn main() -> std::process::ExitCode {
    main_with(|| {
        let world = WorldModel::load(&repo("worlds/default.toml")).map_err(|e| e.to_string())?;
        let mut timeline = Timeline::default();
        let mut peak_roll_rate = 0.0f64;
        let components =
            Components::built_in(&world, EstimatorKind::Ekf, ControllerKind::Mission).map_err(|e| e.to_string())?;
        let summary = run_observed(world, components, &RecordPaths::default(), &mut |t| {
            timeline.observe(
                seconds(t.frame),
                t.output.phase_or_idle().phase,
                t.output.phase_or_idle().waypoint,
            );
            peak_roll_rate = peak_roll_rate.max(t.frame.odometry.angular_velocity_rad_s[0].abs());
        })
        .map_err(|e| e.to_string())?;
        print!("{summary}");
        timeline.print();
        println!("peak body roll rate {peak_roll_rate:.1} rad/s");
        match summary.flip.first() {
            Some(f) if f.completed => Ok(()),
            Some(f) => Err(format!("the flip failed: {}", f.failure.map_or("?", |x| x.describe()))),
            None => Err("no flip was flown".into()),
        }
    })
}
