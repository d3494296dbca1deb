//! The scenario of `benches/peers/` (MuJoCo, pybullet, PyFlyt, RotorPy scripts), in rotorsim:
//! the reference quad at 5 m with rotors at hover, a constant 1180 rad/s command for 10 s at
//! 1 kHz, ground present, g = 9.81. Prints the median µs per step over 5 runs (CPU time of
//! this process) and the final altitude against the closed form, so the figures can be put
//! beside the peers' measured in the same session.
//!
//! Run: `cargo run --release --example bench_peer_scenario`

use rotorsim::math::Vec3;
use rotorsim::model::load_vehicle;
use rotorsim::sim::Sim;
use rotorsim::world::{VehicleSpec, WorldModel};

const G: f64 = 9.81;
const W_CMD: f64 = 1180.0;
const STEPS: u64 = 10_000;

fn main() {
    let model = load_vehicle(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/models/x_quad.urdf"
    )))
    .expect("bundled model");
    let (m, kf, c) = (
        model.mass_kg,
        model.rotors[0].motor_constant,
        model.aero.linear_drag_b.z,
    );
    let mut times = Vec::new();
    let mut final_z = 0.0;
    for _ in 0..5 {
        let mut w = WorldModel::builder("peers", 0.001).unwrap();
        w.gravity_w(Vec3::new(0.0, 0.0, -G));
        w.vehicle(VehicleSpec::new(
            "quad",
            model.clone(),
            Vec3::new(0.0, 0.0, 5.0),
            G,
            true,
        ));
        let mut sim = Sim::new(w.build().unwrap()).unwrap();
        sim.set_motor_commands(0, &[W_CMD; 4]).unwrap();
        let start = cpu_time();
        for _ in 0..STEPS {
            sim.step();
        }
        times.push(cpu_time() - start);
        final_z = sim.vehicle(0).expect("a vehicle of the world").state().position_w.z;
    }
    times.sort_by(f64::total_cmp);
    let median = times[times.len() / 2];
    // Closed form ignoring the 20 ms motor-lag transient (as the peers' common.py does).
    let f_net = 4.0 * kf * W_CMD * W_CMD - m * G;
    let (vt, tau, t) = (f_net / c, m / c, STEPS as f64 * 0.001);
    let expected = 5.0 + vt * (t - tau * (1.0 - (-t / tau).exp()));
    println!(
        "rotorsim  {:.3} us/step CPU median of 5 (min {:.3}, max {:.3}), {:.0} sim s per CPU s; final z {:.4} m (closed form without motor lag {:.4} m)",
        median / STEPS as f64 * 1e6,
        times[0] / STEPS as f64 * 1e6,
        times[times.len() - 1] / STEPS as f64 * 1e6,
        t / median,
        final_z,
        expected
    );
}

/// CPU time of this process, s (the peers report CPU time too).
fn cpu_time() -> f64 {
    let mut ts = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: clock_gettime writes one timespec into the pointer it is given.
    unsafe { libc::clock_gettime(libc::CLOCK_PROCESS_CPUTIME_ID, &mut ts) };
    ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9
}
