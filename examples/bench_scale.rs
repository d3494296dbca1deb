//! Many vehicles in one world: 1, 10 and 100 reference quads hovering 3 m apart at 5 m, 1 kHz
//! physics, 250 Hz control. Prints, for each count, the real-time factor and the cost per
//! vehicle of (a) the world step alone, (b) the closed loop of `rotorsim run` with the
//! ground-truth estimator and the hold controller, (c) the same with the EKF (sensors, EKF and
//! controller per vehicle run on rayon's threads). CPU figures are this process's CPU time
//! (all threads); wall figures what a user waits. Medians of 3 runs.
//!
//! Run: `cargo run --release --example bench_scale` (`-- 1 10` for some counts only)

use rotorsim::math::{Vec3, STANDARD_GRAVITY};
use rotorsim::model::load_vehicle;
use rotorsim::run::components::{Components, ControllerKind, EstimatorKind};
use rotorsim::run::run_in_process;
use rotorsim::run::RecordPaths;
use rotorsim::sim::Sim;
use rotorsim::world::{VehicleSpec, WorldModel};

const SIM_S: f64 = 2.0;

fn grid(n: usize) -> WorldModel {
    let model = load_vehicle(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/models/x_quad.urdf"
    )))
    .expect("bundled model");
    let mut w = WorldModel::builder("scale", 0.001).expect("dt");
    w.duration_s(SIM_S).control_rate_hz(250.0);
    let side = (n as f64).sqrt().ceil() as usize;
    for k in 0..n {
        let (i, j) = ((k % side) as f64, (k / side) as f64);
        w.vehicle(VehicleSpec::new(
            &format!("quad{k}"),
            model.clone(),
            Vec3::new(3.0 * i, 3.0 * j, 5.0),
            STANDARD_GRAVITY,
            true,
        ));
    }
    w.build().expect("a valid world")
}

/// (wall s, CPU s) of `f`.
fn timed(f: impl FnOnce()) -> (f64, f64) {
    let (w0, c0) = (std::time::Instant::now(), cpu_time());
    f();
    (w0.elapsed().as_secs_f64(), cpu_time() - c0)
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn report(label: &str, n: usize, runs: &[(f64, f64)]) {
    let wall = median(runs.iter().map(|r| r.0).collect());
    let cpu = median(runs.iter().map(|r| r.1).collect());
    println!(
        "{n:>4} vehicles  {label:<34} {:>7.1}x real time (wall), {:>7.1}x per CPU; {:>6.2} us CPU per vehicle per physics step",
        SIM_S / wall,
        SIM_S / cpu,
        cpu / (SIM_S * 1000.0) / n as f64 * 1e6
    );
}

fn main() {
    let counts: Vec<usize> = std::env::args()
        .skip(1)
        .map(|a| a.parse().expect("vehicle counts"))
        .collect();
    let counts = if counts.is_empty() { vec![1, 10, 100] } else { counts };
    let no_record = RecordPaths::default();
    for n in counts {
        let world = grid(n);
        let steps = world.duration_ticks();
        let runs: Vec<(f64, f64)> = (0..3)
            .map(|_| {
                let mut sim = Sim::new(world.clone()).expect("sim");
                timed(|| {
                    for _ in 0..steps {
                        sim.step();
                    }
                })
            })
            .collect();
        report("world step only", n, &runs);
        for (label, estimator) in [
            ("run: ground truth + hold", EstimatorKind::GroundTruth),
            ("run: EKF + hold", EstimatorKind::Ekf),
        ] {
            let runs: Vec<(f64, f64)> = (0..3)
                .map(|_| {
                    let components = Components::built_in(&world, estimator, ControllerKind::Hold).expect("components");
                    let w = world.clone();
                    timed(|| {
                        run_in_process(w, components, &no_record).expect("the run");
                    })
                })
                .collect();
            report(label, n, &runs);
        }
    }
}

/// CPU time of this process (all threads), s.
fn cpu_time() -> f64 {
    let mut ts = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: clock_gettime writes one timespec into the pointer it is given.
    unsafe { libc::clock_gettime(libc::CLOCK_PROCESS_CPUTIME_ID, &mut ts) };
    ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9
}
