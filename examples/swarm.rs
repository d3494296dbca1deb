//! A swarm in one world: `worlds/swarm.toml`'s 25 vehicles take off together, fly their squares
//! 3 m apart and land, each on its own EKF and mission controller (run on rayon's threads).
//! Prints the run's real-time factor, how high each got and where it landed, the contacts
//! (vehicle–vehicle contacts are reported like any other), and how much of the physics the
//! free-flight fast path and sleeping at rest carried.
//!
//! `cargo run --release --example swarm`

mod common;
use common::*;
use rotorsim::run::components::{Components, ControllerKind, EstimatorKind};
use rotorsim::run::{run_observed, RecordPaths};
use rotorsim::sim::Body;
use rotorsim::world::WorldModel;

fn main() -> std::process::ExitCode {
    main_with(|| {
        let world = WorldModel::load(&repo("worlds/swarm.toml")).map_err(|e| e.to_string())?;
        let n = world.vehicles().len();
        let starts: Vec<[f64; 3]> = world
            .vehicles()
            .iter()
            .map(|v| {
                let p = v.pose.translation;
                [p.x, p.y, p.z]
            })
            .collect();
        let mut top = vec![f64::NEG_INFINITY; n];
        let mut last = starts.clone();
        let (mut ground, mut between) = (0usize, 0usize);
        let mut fast = (0u64, 0u64);
        let components =
            Components::built_in(&world, EstimatorKind::Ekf, ControllerKind::Mission).map_err(|e| e.to_string())?;
        let summary = run_observed(world, components, &RecordPaths::default(), &mut |t| {
            let s = t
                .runner
                .sim()
                .vehicle(t.vehicle)
                .expect("a vehicle of the world")
                .state();
            top[t.vehicle] = top[t.vehicle].max(s.position_w.z);
            last[t.vehicle] = [s.position_w.x, s.position_w.y, s.position_w.z];
            if t.vehicle == 0 {
                for c in t.runner.contacts() {
                    match c.other {
                        Body::Vehicle(_) => between += 1,
                        _ => ground += 1,
                    }
                }
                fast = (t.runner.sim().fast_path_steps(), t.runner.sim().tick());
            }
        })
        .map_err(|e| e.to_string())?;
        println!(
            "{n} vehicles, {:.1} s simulated in {:.2} s wall: {:.1}x real time (run)",
            summary.sim_time_s, summary.wall_time_s, summary.real_time_factor
        );
        println!(
            "physics steps on the free-flight fast path: {} of {} ({:.0} %)",
            fast.0,
            fast.1,
            100.0 * fast.0 as f64 / fast.1.max(1) as f64
        );
        println!("contacts begun: {ground} with the ground or obstacles, {between} between vehicles");
        let mut worst = 0.0f64;
        for (i, (s, l)) in starts.iter().zip(&last).enumerate() {
            let off = ((l[0] - s[0]).powi(2) + (l[1] - s[1]).powi(2)).sqrt();
            worst = worst.max(off);
            if top[i] < 2.5 || l[2] > s[2] + 0.1 {
                return Err(format!(
                    "vehicle {i}: peak altitude {:.2} m, final altitude {:.2} m: it did not fly its mission and land",
                    top[i], l[2]
                ));
            }
        }
        println!("every vehicle climbed above 2.5 m and landed; farthest landing from its start {worst:.3} m");
        if worst > 0.5 {
            return Err(format!("a vehicle landed {worst:.3} m from its start"));
        }
        Ok(())
    })
}
