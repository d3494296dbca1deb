//! Wind gust: the quad takes off into a steady 3 m/s easterly, holds 5 m and rides out a
//! 4 m/s 1-cosine gust and a 2 m/s step gust; prints the wind it felt and how far each gust
//! pushed it off its hold point.
//!
//! `cargo run --release --example wind_gust`

mod common;
use common::*;
use rotorsim::math::Vec3;
use rotorsim::run::components::{Components, ControllerKind, EstimatorKind};
use rotorsim::run::{run_observed, RecordPaths};
use rotorsim::world::{EventKind, WorldModel};

fn main() -> std::process::ExitCode {
    main_with(|| {
        let world = WorldModel::load(&repo("worlds/windy.toml")).map_err(|e| e.to_string())?;
        let dt = world.dt_s();
        // Each gust's window, from its start to 3 s after its end (the recovery).
        let gusts: Vec<(f64, f64)> = world
            .events()
            .iter()
            .filter_map(|e| match e.kind {
                EventKind::Gust { end_tick, .. } => Some((e.tick as f64 * dt, end_tick as f64 * dt + 3.0)),
                _ => None,
            })
            .collect();
        let mut pushed = vec![0.0f64; gusts.len()];
        let mut peak_wind = 0.0f64;
        let components =
            Components::built_in(&world, EstimatorKind::Ekf, ControllerKind::Mission).map_err(|e| e.to_string())?;
        let summary = run_observed(world, components, &RecordPaths::default(), &mut |t| {
            let time = seconds(t.frame);
            let p = Vec3::from(t.frame.odometry.position_m);
            let target = Vec3::from(t.output.phase_or_idle().target_m);
            peak_wind = peak_wind.max(t.runner.sim().wind_w().norm());
            for (k, (a, b)) in gusts.iter().enumerate() {
                if (*a..*b).contains(&time) {
                    pushed[k] = pushed[k].max((p - target).norm());
                }
            }
        })
        .map_err(|e| e.to_string())?;
        print!("{summary}");
        println!("peak wind speed {peak_wind:.2} m/s");
        for (k, ((a, b), d)) in gusts.iter().zip(&pushed).enumerate() {
            println!("gust {k} ({a:.1}–{b:.1} s): pushed {d:.3} m off the hold point at most");
        }
        if pushed.iter().any(|d| *d > 1.0) {
            return Err("a gust pushed the vehicle more than 1 m off its hold point".into());
        }
        Ok(())
    })
}
