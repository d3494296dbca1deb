//! EKF cost per IMU step: one prediction (15-state error covariance) plus one update — a
//! barometer (1-D), a magnetometer (3-D) or a GPS fix (6-D) — and a whole `Ekf::update` of a
//! control tick on real frames. Run: `cargo bench --bench ekf`.

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::{SMatrix, SVector};
use rotorsim::estimator::ekf::filter::{Cov, Filter, ImuDelta, Nominal, ProcessNoise, CHI2_9999, N, P, TH, V};
use rotorsim::estimator::{Ekf, EkfConfig, Estimator};
use rotorsim::math::{Quat, Vec3};

fn filter() -> Filter {
    let x = Nominal {
        p: Vec3::new(0.0, 0.0, 5.0),
        v: Vec3::zeros(),
        q: Quat::identity(),
        bg: Vec3::zeros(),
        ba: Vec3::zeros(),
    };
    Filter {
        x,
        cov: Cov::identity() * 0.01,
    }
}

fn bench(c: &mut Criterion) {
    let g = Vec3::new(0.0, 0.0, -9.80665);
    let noise = ProcessNoise {
        accel_density: 1e-3,
        gyro_density: 1e-4,
        accel_bias_walk: 1e-4,
        gyro_bias_walk: 1e-5,
    };
    let d = ImuDelta {
        t_end_ns: 0,
        dt: 0.004,
        dtheta: Vec3::new(1e-4, -2e-4, 5e-5),
        dvel: Vec3::new(1e-3, 2e-3, 0.0392),
        clipped: false,
    };
    let mut grp = c.benchmark_group("ekf");
    let mut f = filter();
    grp.bench_function("predict", |b| b.iter(|| f.predict(&d, &g, &noise)));
    let mut f = filter();
    let mut h1 = SMatrix::<f64, 1, N>::zeros();
    h1[(0, P + 2)] = 1.0;
    let r1 = SMatrix::<f64, 1, 1>::new(0.005);
    grp.bench_function("predict+baro", |b| {
        b.iter(|| {
            f.predict(&d, &g, &noise);
            f.update(&SVector::<f64, 1>::new(0.01), &h1, &r1, CHI2_9999[0])
        })
    });
    let mut f = filter();
    let mut h3 = SMatrix::<f64, 3, N>::zeros();
    h3.fixed_view_mut::<3, 3>(0, TH)
        .copy_from(&nalgebra::Matrix3::new(0.0, 0.4, 0.2, -0.4, 0.0, 0.0, -0.2, 0.0, 0.0));
    let r3 = SMatrix::<f64, 3, 3>::identity() * 1.6e-5;
    grp.bench_function("predict+mag", |b| {
        b.iter(|| {
            f.predict(&d, &g, &noise);
            f.update(&SVector::<f64, 3>::new(1e-3, -1e-3, 5e-4), &h3, &r3, CHI2_9999[2])
        })
    });
    let mut f = filter();
    let mut h6 = SMatrix::<f64, 6, N>::zeros();
    for k in 0..3 {
        h6[(k, P + k)] = 1.0;
        h6[(3 + k, V + k)] = 1.0;
    }
    let r6 = SMatrix::<f64, 6, 6>::identity() * 0.05;
    grp.bench_function("predict+gps", |b| {
        b.iter(|| {
            f.predict(&d, &g, &noise);
            f.update(
                &SVector::<f64, 6>::new(0.01, -0.02, 0.01, 0.0, 0.01, 0.0),
                &h6,
                &r6,
                CHI2_9999[5],
            )
        })
    });
    // A whole control tick of the estimator process on recorded frames (buffers, horizon,
    // output predictor included).
    let world = rotorsim::world::WorldModel::load(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/worlds/hover.toml"
    )))
    .unwrap();
    let v = &world.vehicles()[0];
    let cfg = EkfConfig::new(&v.sensors, Some(&v.model), world.gravity_w(), world.control_period_ns());
    let mut runner = rotorsim::run::WorldRunner::new(world.clone()).unwrap();
    let mut frames = Vec::new();
    for _ in 0..2500 {
        frames.push(runner.frame(0).unwrap());
        let cmd = rotorsim::messages::ActuatorMotors::new(
            frames.last().unwrap().clock.stamp,
            runner.sim().vehicle(0).expect("a vehicle of the world").rotor_speeds(),
            true,
        );
        runner.apply(0, &cmd).unwrap();
        runner.advance().unwrap();
    }
    let mut ekf = Ekf::new(cfg.clone());
    let mut k = 0;
    grp.bench_function("ekf_tick", |b| {
        b.iter(|| {
            if k == frames.len() {
                ekf = Ekf::new(cfg.clone());
                k = 0;
            }
            let e = ekf.update(&frames[k]);
            k += 1;
            e
        })
    });
    grp.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
