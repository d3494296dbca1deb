//! Sensor models against their defining statistics:
//! - the IMU at rest measures +g along body z (specific force), and its white noise has the
//!   configured density: Allan deviation at τ = 1 s equals N/√τ within 10 %;
//! - a bias random walk of density σ_rw has variance σ_rw² T after T seconds (ensemble);
//! - a Gauss–Markov bias is stationary with variance σ_rw² τ_c / 2;
//! - barometric altitude inverts the ISA formula;
//! - GPS fixes arrive exactly `delay` after their measurement;
//! - the same seed gives identical samples; another sensor's presence changes nothing.

mod common;
use common::*;
use rand::SeedableRng;
use rotorsim::math::{Vec3, STANDARD_GRAVITY};
use rotorsim::run::WorldRunner;
use rotorsim::sensors::baro::{altitude_from_pressure, pressure_at};
use rotorsim::sensors::config::ImuConfig;
use rotorsim::sensors::noise::{ChannelNoise, NoisyChannel};
use rotorsim::sensors::Imu;
use rotorsim::sensors::SensorConfig;
use rotorsim::world::WorldModel;

fn resting_world(extra: &str) -> WorldModel {
    resting_world_seeded(5, extra)
}

fn resting_world_seeded(seed: u64, extra: &str) -> WorldModel {
    let text = format!(
        r#"
[scenario]
duration = 3.0
[physics]
seed = {seed}
[[vehicles]]
name = "quad"
model = "models/x_quad.urdf"
position = [0.0, 0.0, 0.12]
[vehicles.sensors]
preset = "thesis"
{extra}
"#
    );
    WorldModel::from_str(&text, &repo_path("inline.toml")).unwrap()
}

/// Allan deviation of a sample sequence at cluster length m samples (non-overlapping).
fn allan_deviation(x: &[f64], m: usize) -> f64 {
    let means: Vec<f64> = x.chunks_exact(m).map(|c| c.iter().sum::<f64>() / m as f64).collect();
    let n = means.len() - 1;
    let s: f64 = means.windows(2).map(|w| (w[1] - w[0]).powi(2)).sum();
    (s / (2.0 * n as f64)).sqrt()
}

#[test]
fn imu_at_rest_measures_plus_g_up() {
    let mut runner = WorldRunner::new(resting_world("")).unwrap();
    for _ in 0..500 {
        runner.frame(0).unwrap();
        runner.advance().unwrap();
    }
    let imu = runner
        .frame(0)
        .unwrap()
        .imu
        .expect("an IMU message every tick at 250 Hz");
    let dt = imu.integral_dt_ns as f64 * 1e-9;
    assert_eq!(imu.samples, 4);
    let f = Vec3::from(imu.delta_velocity_m_s) / dt;
    assert!((f.z - STANDARD_GRAVITY).abs() < 0.05, "specific force z = {}", f.z);
    assert!(
        f.xy().norm() < 0.05 && Vec3::from(imu.delta_angle_rad).norm() / dt < 0.02,
        "{imu:?}"
    );
}

#[test]
fn white_noise_allan_deviation_at_1_s_matches_the_density() {
    let density = 0.004; // m/s²/√Hz
    let dt = 0.001;
    let cfg = ImuConfig {
        rate_hz: 250.0,
        accel: ChannelNoise {
            noise_density: density,
            random_walk: 0.0,
            bias_correlation_time: f64::INFINITY,
            turn_on_bias_sigma: 0.0,
        },
        gyro: ChannelNoise::NONE,
        accel_range: 1e9,
        gyro_range: 1e9,
    };
    let mut imu = Imu::new(&cfg, dt, rand_chacha::ChaCha8Rng::seed_from_u64(3));
    let samples = 400_000; // 400 s at 1 kHz
    let mut xs = Vec::with_capacity(samples);
    for _ in 0..samples {
        imu.sample(&Vec3::zeros(), &Vec3::zeros());
        let m = imu.take(Default::default(), 0, 1_000_000);
        xs.push(m.accel_m_s2[0]);
    }
    let adev = allan_deviation(&xs, 1000);
    assert!(
        (adev - density).abs() < 0.1 * density,
        "ADEV(1 s) = {adev}, N = {density}"
    );
}

#[test]
fn bias_random_walk_and_gauss_markov_statistics_match() {
    let dt = 0.01;
    let rw = ChannelNoise {
        noise_density: 0.0,
        random_walk: 0.002,
        bias_correlation_time: f64::INFINITY,
        turn_on_bias_sigma: 0.0,
    };
    let gm = ChannelNoise {
        noise_density: 0.0,
        random_walk: 0.002,
        bias_correlation_time: 5.0,
        turn_on_bias_sigma: 0.0,
    };
    let (runs, steps) = (400, 3000); // 30 s each
    let (mut var_rw, mut var_gm) = (0.0, 0.0);
    for seed in 0..runs {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let mut a = NoisyChannel::new(&rw, dt, &mut rng);
        let mut b = NoisyChannel::new(&gm, dt, &mut rng);
        for _ in 0..steps {
            a.sample(&Vec3::zeros(), &mut rng);
            b.sample(&Vec3::zeros(), &mut rng);
        }
        var_rw += a.bias.norm_squared() / 3.0;
        var_gm += b.bias.norm_squared() / 3.0;
    }
    var_rw /= runs as f64;
    var_gm /= runs as f64;
    let t = steps as f64 * dt;
    let want_rw = 0.002f64.powi(2) * t;
    // After 6 correlation times the Gauss–Markov bias is stationary.
    let want_gm = 0.002f64.powi(2) * 5.0 / 2.0 * (1.0 - (-2.0 * t / 5.0f64).exp());
    assert!(
        (var_rw / want_rw - 1.0).abs() < 0.12,
        "random walk variance {var_rw} vs {want_rw}"
    );
    assert!(
        (var_gm / want_gm - 1.0).abs() < 0.12,
        "Gauss-Markov variance {var_gm} vs {want_gm}"
    );
}

/// ISA (troposphere) pressure at geopotential altitude h: 101325 (1 − 2.25577e-5 h)^5.25588 Pa,
/// (h m, p Pa), from the standard atmosphere tables.
const ISA_PRESSURES: [(f64, f64); 4] = [
    (0.0, 101_325.0),
    (1000.0, 89_874.6),
    (5000.0, 54_019.9),
    (11_000.0, 22_632.0),
];
/// The SPEC.md §5 formula rounds ISA's 44330.77 m and 5.25588 to 44330 m and 5.255, which puts
/// it 1.6 Pa above the table at 1000 m and 5.1 Pa at 5000 m (0.7 m of altitude); an exponent off
/// by 0.1 % moves it 10 Pa at 1000 m and 32 Pa at 5000 m.
const ISA_TOL_PA: f64 = 6.0;

#[test]
fn baro_altitude_inverts_the_isa_formula() {
    for (h, p) in ISA_PRESSURES {
        let got = pressure_at(h);
        assert!(
            (got - p).abs() < ISA_TOL_PA,
            "ISA pressure at {h} m: {got} Pa, the standard atmosphere has {p} Pa"
        );
    }
    let mut runner = WorldRunner::new(resting_world("baro.noise = 0.0")).unwrap();
    let home = SensorConfig::default().home.altitude_m;
    for _ in 0..30 {
        runner.advance().unwrap();
        if let Some(b) = runner.frame(0).unwrap().baro {
            let z = runner.frame(0).unwrap().odometry.position_m[2];
            assert!((altitude_from_pressure(b.pressure_pa) - home - z).abs() < 1e-6);
            return;
        }
    }
    panic!("no baro message in 30 ticks");
}

#[test]
fn gps_fixes_arrive_exactly_the_configured_delay_after_measurement() {
    for delay in [0.12, 0.2] {
        let mut runner = WorldRunner::new(resting_world(&format!("gps.delay = {delay}\ngps.rate = 10.0"))).unwrap();
        let mut seen = 0;
        while !runner.finished() {
            let f = runner.frame(0).unwrap();
            if let Some(g) = f.gps {
                assert_eq!(f.clock.stamp.time_ns - g.timestamp_sample_ns, (delay * 1e9) as u64);
                seen += 1;
            }
            runner.advance().unwrap();
        }
        assert!(seen >= 25, "10 Hz fixes over 3 s: {seen}");
    }
}

fn imu_trace(extra: &str) -> Vec<[f64; 3]> {
    imu_trace_of(resting_world(extra))
}

fn imu_trace_of(world: WorldModel) -> Vec<[f64; 3]> {
    let mut runner = WorldRunner::new(world).unwrap();
    (0..200)
        .map(|_| {
            runner.advance().unwrap();
            runner.frame(0).unwrap().imu.unwrap().delta_velocity_m_s
        })
        .collect()
}

#[test]
fn the_same_seed_gives_identical_samples_and_sensors_do_not_share_streams() {
    let a = imu_trace("");
    assert_eq!(a, imu_trace(""));
    // Changing the GPS and switching off the rangefinder leaves the IMU's samples untouched.
    assert_eq!(a, imu_trace("gps.horizontal_noise = 3.0\nrangefinder.enabled = false"));
    // The same scene with another world seed: other noise, every sample of it (the physics is
    // the same, so only the noise can differ).
    let other = imu_trace_of(resting_world_seeded(6, ""));
    assert!(
        a.iter().zip(&other).all(|(x, y)| x != y),
        "a sample kept its value under another seed"
    );
}

#[test]
fn the_rangefinder_measures_height_above_the_ground() {
    let mut w = resting_world("rangefinder.noise = 0.0").to_builder();
    let v = &mut w.vehicles_mut()[0];
    v.pose.translation.z = 3.0;
    v.rotor_speeds = vec![v.model.hover_speed(STANDARD_GRAVITY); 4];
    let mut runner = WorldRunner::new(w.build().unwrap()).unwrap();
    for _ in 0..5 {
        runner.advance().unwrap();
        if let Some(r) = runner.frame(0).unwrap().range {
            assert_eq!(r.signal_quality, 100);
            assert!((r.distance_m - 3.0).abs() < 1e-6, "{r:?}");
            return;
        }
    }
    panic!("no rangefinder message");
}
