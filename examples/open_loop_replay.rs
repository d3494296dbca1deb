//! Open-loop replay: rotor speed commands from a CSV (here built in memory; `rotorsim replay`
//! does the same from files) drive the vehicle with no controller — the input for system
//! identification and for comparing simulators. The commands hold hover, then step all four
//! rotors up 5 %; the replayed altitude is checked against a separately written 1-D model of
//! the same physics (thrust n·kf·ω², exact first-order motor lag, linear body drag), integrated
//! with RK4.
//!
//! `cargo run --release --example open_loop_replay`

mod common;
use common::*;
use rotorsim::replay::{parse_commands, replay};
use rotorsim::sim::Sim;
use rotorsim::world::WorldModel;

const WORLD: &str = r#"
[scenario]
name = "open_loop"
duration = 3.0
[physics]
dt = 0.001
[[vehicles]]
name = "quad"
model = "models/x_quad.urdf"
position = [0.0, 0.0, 10.0]
hover = true
"#;

/// Altitude at time `t` of the 1-D reference: from hover at z0, the command steps from `w0` to
/// `w1` at `t_step`.
fn reference_altitude(
    m: &rotorsim::model::VehicleModel,
    g: f64,
    z0: f64,
    w0: f64,
    w1: f64,
    t_step: f64,
    t: f64,
) -> f64 {
    let kf_sum: f64 = m.rotors.iter().map(|r| r.motor_constant).sum();
    let tau = m.rotors[0].time_constant_up_s;
    let c = m.aero.linear_drag_b.z;
    let omega = |s: f64| {
        if s < t_step {
            w0
        } else {
            w1 + (w0 - w1) * (-(s - t_step) / tau).exp()
        }
    };
    let accel = |s: f64, v: f64| (kf_sum * omega(s).powi(2) - c * v) / m.mass_kg - g;
    let (mut z, mut v, mut s) = (z0, 0.0, 0.0);
    let h: f64 = 1e-4;
    while s < t - 1e-12 {
        let h = h.min(t - s);
        let (k1v, k1z) = (accel(s, v), v);
        let (k2v, k2z) = (accel(s + h / 2.0, v + h / 2.0 * k1v), v + h / 2.0 * k1v);
        let (k3v, k3z) = (accel(s + h / 2.0, v + h / 2.0 * k2v), v + h / 2.0 * k2v);
        let (k4v, k4z) = (accel(s + h, v + h * k3v), v + h * k3v);
        v += h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
        z += h / 6.0 * (k1z + 2.0 * k2z + 2.0 * k3z + k4z);
        s += h;
    }
    z
}

fn main() -> std::process::ExitCode {
    main_with(|| {
        let world = WorldModel::from_str(WORLD, &repo("open_loop.toml")).map_err(|e| e.to_string())?;
        let model = world.vehicles()[0].model.clone();
        let g = world.gravity_w().norm();
        let z0 = world.vehicles()[0].pose.translation.z;
        let w0 = model.hover_speed(g);
        let w1 = 1.05 * w0;
        let t_step = 1.0;
        let csv = format!("t,w1,w2,w3,w4\n0,{w0},{w0},{w0},{w0}\n{t_step},{w1},{w1},{w1},{w1}\n");
        let rows = parse_commands(&csv, "commands.csv", 4, world.dt_ns()).map_err(|e| e.to_string())?;
        let steps = world.duration_ticks();
        let mut sim = Sim::new(world).map_err(|e| e.to_string())?;
        let mut out = Vec::new();
        let written = replay(&mut sim, 0, &rows, steps, &mut out).map_err(|e| e.to_string())?;
        let text = String::from_utf8(out).map_err(|e| e.to_string())?;
        println!(
            "replayed {} physics steps, {written} state rows (t,px,py,pz,...,r1..r4)",
            steps
        );
        println!(
            "{:>6} {:>12} {:>12} {:>10} {:>10}",
            "t (s)", "z replay (m)", "z ref (m)", "diff (m)", "r1 (rad/s)"
        );
        let mut worst = 0.0f64;
        for line in text.lines().skip(1) {
            let f: Vec<f64> = line.split(',').map(|x| x.parse().unwrap_or(f64::NAN)).collect();
            let (t, z, r1) = (f[0], f[3], f[14]);
            let z_ref = reference_altitude(&model, g, z0, w0, w1, t_step, t);
            worst = worst.max((z - z_ref).abs());
            let ms = (t * 1000.0).round() as u64;
            if ms.is_multiple_of(250) {
                println!("{t:>6.2} {z:>12.6} {z_ref:>12.6} {:>10.2e} {r1:>10.2}", z - z_ref);
            }
        }
        println!("worst altitude difference to the reference model: {worst:.2e} m");
        if worst > 1e-6 {
            return Err(format!("replay and reference disagree by {worst:.2e} m"));
        }
        Ok(())
    })
}
