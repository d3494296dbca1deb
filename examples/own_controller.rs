//! A controller of your own, written against `rotorsim::prelude` alone, flown twice on the
//! hover world: in one process (`run_in_process`), then as the controller peer of a lockstep
//! SITL run (the `rotorsim world` and `rotorsim estimator` processes, this process serving the
//! controller with `serve_controller`). Both logs are compared byte for byte: lockstep makes the
//! process layout invisible in the results.
//!
//! `cargo build --release && cargo run --release --example own_controller`
//! (the SITL half starts the `rotorsim` binary built next to this example).

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};

use rotorsim::prelude::*;

/// A geometric position controller: a PD law on position gives the desired acceleration, the
/// thrust vector that produces it sets the desired attitude (heading north-east-up fixed), a PD
/// law on the attitude error gives the body torques, and the vehicle's mixer turns thrust and
/// torques into rotor speeds.
struct GeometricHold {
    mixer: Mixer,
    mass_kg: f64,
    inertia_b: Mat3,
    gravity_w: Vec3,
    target_w: Vec3,
    hover_speed_rad_s: f64,
    rotors: usize,
}

impl GeometricHold {
    fn new(vehicle: &VehicleSpec, gravity_w: Vec3, target_w: Vec3) -> Self {
        let m = &vehicle.nominal;
        GeometricHold {
            mixer: Mixer::new(m),
            mass_kg: m.mass_kg,
            inertia_b: m.inertia_b,
            gravity_w,
            target_w,
            hover_speed_rad_s: m.hover_speed(gravity_w.norm()),
            rotors: m.rotors.len(),
        }
    }
}

impl Controller for GeometricHold {
    fn update(&mut self, e: &VehicleStateEstimate) -> ControlOutput {
        // Until the estimator says its estimate is valid, hold hover speed.
        if !e.is_valid() {
            return ActuatorMotors::new(e.stamp, &vec![self.hover_speed_rad_s; self.rotors], true).into();
        }
        let (p, v, q, omega_b) = (e.position_w(), e.velocity_w(), e.q_wb(), e.omega_b());

        // Position loop (natural frequency ~1.2 rad/s, damping ~0.9), tilt limited to ~30°.
        let mut accel_w = (self.target_w - p) * 1.5 - v * 2.2;
        let horizontal = accel_w.xy().norm();
        let max_horizontal = 0.57 * self.gravity_w.norm();
        if horizontal > max_horizontal {
            accel_w.x *= max_horizontal / horizontal;
            accel_w.y *= max_horizontal / horizontal;
        }
        let thrust_w = (accel_w - self.gravity_w) * self.mass_kg;
        let z_desired = thrust_w.normalize();
        let q_desired = Quat::rotation_between(&Vec3::z(), &z_desired).unwrap_or_else(Quat::identity);
        let thrust = thrust_w.dot(&(q * Vec3::z())).max(0.0);

        // Attitude loop (~12 rad/s): the error as a rotation vector in the body frame.
        let error_b = (q.inverse() * q_desired).scaled_axis();
        let alpha_b = error_b * 150.0 - omega_b * 25.0;
        let torque_b = self.inertia_b * alpha_b + omega_b.cross(&(self.inertia_b * omega_b));
        let mix = self.mixer.mix(thrust, &torque_b);
        ActuatorMotors::new(e.stamp, &mix.speeds, true).into()
    }
}

fn repo(relative: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(relative)
}

/// The `rotorsim` binary of the same build as this example (target/<profile>/rotorsim).
fn rotorsim_binary() -> Result<PathBuf, String> {
    let exe = std::env::current_exe().map_err(|e| e.to_string())?;
    let bin = exe
        .parent()
        .and_then(Path::parent)
        .map(|d| d.join("rotorsim"))
        .ok_or("no profile directory")?;
    if bin.exists() {
        Ok(bin)
    } else {
        Err(format!("{} not found: `cargo build --release` first", bin.display()))
    }
}

fn controller_for(world: &WorldModel) -> GeometricHold {
    let v = &world.vehicles()[0];
    GeometricHold::new(v, world.gravity_w(), v.pose.translation)
}

/// Kills a child process when dropped (the SITL half fails part-way).
struct Reap(Child);

impl Drop for Reap {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn fly(dir: &Path) -> Result<(), String> {
    let world_file = repo("worlds/hover.toml");
    let world = WorldModel::load(&world_file).map_err(|e| e.to_string())?;

    // 1. One process.
    let one_log = dir.join("one_process.csv");
    let components = Components::new(&world, |v| {
        Ok((
            make_estimator(EstimatorKind::Ekf, &world, v)?,
            Box::new(controller_for(&world)) as Box<dyn Controller>,
        ))
    })
    .map_err(|e| e.to_string())?;
    let paths = RecordPaths {
        log: Some(one_log.clone()),
        ..Default::default()
    };
    let summary = run_in_process(world.clone(), components, &paths).map_err(|e| e.to_string())?;
    let v = &summary.vehicles[0];
    println!(
        "one process: final position [{:.3}, {:.3}, {:.3}] m, max horizontal excursion {:.3} m",
        v.final_position_m[0], v.final_position_m[1], v.final_position_m[2], v.max_horizontal_excursion_m
    );

    // 2. Lockstep SITL: the world and the EKF as processes, this controller served from here.
    let bin = rotorsim_binary()?;
    let instance = Instance::unique();
    let sitl_log = dir.join("sitl.csv");
    let spawn = |args: &[&str]| {
        Command::new(&bin)
            .args(args)
            .args(["--instance", &instance.id])
            .stdout(Stdio::null())
            .stderr(Stdio::inherit())
            .spawn()
            .map(Reap)
            .map_err(|e| format!("cannot start {}: {e}", bin.display()))
    };
    let world_arg = world_file.to_str().ok_or("world path is not UTF-8")?;
    let log_arg = sitl_log.to_str().ok_or("log path is not UTF-8")?;
    let mut world_process = spawn(&["world", world_arg, "--quiet", "--log", log_arg])?;
    let mut estimator_process = spawn(&["estimator", world_arg])?;
    let ticks = serve_controller(&world, 0, Box::new(controller_for(&world)), &instance).map_err(|e| e.to_string())?;
    for (name, p) in [("world", &mut world_process), ("estimator", &mut estimator_process)] {
        let status = p.0.wait().map_err(|e| e.to_string())?;
        if !status.success() {
            return Err(format!("the {name} process {status}"));
        }
    }
    println!("sitl: served {ticks} ticks as the controller process");

    let a = std::fs::read(&one_log).map_err(|e| format!("{}: {e}", one_log.display()))?;
    let b = std::fs::read(&sitl_log).map_err(|e| format!("{}: {e}", sitl_log.display()))?;
    println!("logs identical: {} ({} bytes, {} bytes)", a == b, a.len(), b.len());
    if a != b {
        return Err("the one-process and SITL logs differ".into());
    }
    if v.max_horizontal_excursion_m > 0.5 {
        return Err(format!("the hold drifted {:.3} m", v.max_horizontal_excursion_m));
    }
    Ok(())
}

fn main() -> std::process::ExitCode {
    let dir = std::env::temp_dir().join(format!("rotorsim-own-controller-{}", std::process::id()));
    let result = std::fs::create_dir_all(&dir)
        .map_err(|e| e.to_string())
        .and_then(|()| fly(&dir));
    let _ = std::fs::remove_dir_all(&dir);
    match result {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            std::process::ExitCode::FAILURE
        }
    }
}
