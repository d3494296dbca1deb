//! Wall crash: a world written inline — a 4 m tall wall 3 m east of the start — and a mission
//! waypoint behind it. The quad flies into the wall; the physics reports each contact (who,
//! where, normal, impulse). The position controller keeps pushing towards the waypoint, so the
//! vehicle stays pressed against the wall's face, still flying.
//!
//! `cargo run --release --example wall_crash`

mod common;
use common::*;
use rotorsim::run::components::{Components, ControllerKind, EstimatorKind};
use rotorsim::run::{run_observed, RecordPaths};
use rotorsim::world::WorldModel;

const WORLD: &str = r#"
[scenario]
name = "wall_crash"
duration = 8.0

[physics]
dt = 0.001
seed = 5

[[obstacles]]
name = "wall"
shape = { type = "box", size = [0.3, 10.0, 4.0] }   # full extents, m
position = [3.15, 0.0, 2.0]      # its west face at x = 3 m
friction = 0.6

[[vehicles]]
name = "quad"
model = "models/x_quad.urdf"
position = [0.0, 0.0, 2.0]
hover = true

[vehicles.sensors]
preset = "thesis"

[vehicles.mission]
waypoints = [[6.0, 0.0, 2.0]]    # behind the wall
"#;

fn main() -> std::process::ExitCode {
    main_with(|| {
        // Relative paths in the text resolve against the repository, as for a file there.
        let world = WorldModel::from_str(WORLD, &repo("wall_crash.toml")).map_err(|e| e.to_string())?;
        let mut contacts = Vec::new();
        let mut speed_at_impact = None;
        let components =
            Components::built_in(&world, EstimatorKind::Ekf, ControllerKind::Mission).map_err(|e| e.to_string())?;
        let summary = run_observed(world, components, &RecordPaths::default(), &mut |t| {
            for c in t.runner.contacts() {
                let other = t.runner.sim().body_name(c.other).to_string();
                if other == "wall" && speed_at_impact.is_none() {
                    let v = t.frame.odometry.velocity_m_s;
                    speed_at_impact = Some((v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt());
                }
                contacts.push((other, *c));
            }
        })
        .map_err(|e| e.to_string())?;
        print!("{summary}");
        for (other, c) in &contacts {
            println!(
                "contact with {} at {:.3} s: point [{:.2}, {:.2}, {:.2}] m, normal [{:.2}, {:.2}, {:.2}], impulse {:.3} N s",
                other,
                (c.tick + 1) as f64 * 1e-3,
                c.point_w[0],
                c.point_w[1],
                c.point_w[2],
                c.normal_w[0],
                c.normal_w[1],
                c.normal_w[2],
                c.impulse
            );
        }
        let (_, wall) = contacts
            .iter()
            .find(|(other, _)| other == "wall")
            .ok_or("the vehicle never touched the wall")?;
        println!(
            "speed just after the wall contact {:.2} m/s",
            speed_at_impact.unwrap_or(0.0)
        );
        if wall.normal_w[0] < 0.5 {
            return Err(format!(
                "the wall's contact normal should point east, got {:?}",
                wall.normal_w
            ));
        }
        let x = summary.vehicles[0].final_position_m[0];
        if x > 3.0 {
            return Err(format!("the vehicle went through the wall (x = {x:.2} m)"));
        }
        Ok(())
    })
}
