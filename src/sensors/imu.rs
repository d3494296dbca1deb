//! IMU: accelerometer (specific force) and gyroscope in the body frame, sampled every physics
//! step, integrated into delta angle / delta velocity over the publication interval (PX4's
//! `vehicle_imu`), with white noise, Gauss–Markov bias, turn-on bias and range saturation.
//!
//! The true specific force of a step is f = Rᵀ(ā − g), with ā the mean acceleration of the
//! centre of mass over the step (contact impulses included) and R the attitude at mid-step; the
//! true rate is the mean body rate that turns q⁻ into q⁺, log(q⁻⁻¹ q⁺)/dt.

use rand_chacha::ChaCha8Rng;

use super::config::ImuConfig;
use super::noise::NoisyChannel;
use crate::math::{Quat, Vec3};
use crate::messages::{Stamp, VehicleImu};

/// Accelerometer and gyroscope with their noise, bias and the running integrals.
#[derive(Debug, Clone)]
pub struct Imu {
    accel: NoisyChannel,
    gyro: NoisyChannel,
    accel_range: f64,
    gyro_range: f64,
    dt_s: f64,
    rng: ChaCha8Rng,
    delta_angle: Vec3,
    delta_velocity: Vec3,
    samples: u32,
    clipping: u32,
    last_gyro: Vec3,
    last_accel: Vec3,
}

/// The true motion of one physics step.
#[derive(Debug, Clone, Copy)]
pub struct StepMotion {
    /// Attitude at the start of the step, body → world.
    pub q_before: Quat,
    /// Attitude at the end of the step, body → world.
    pub q_after: Quat,
    /// Mean acceleration of the centre of mass over the step, world, m/s².
    pub accel_w: Vec3,
    /// Gravity, world ENU, m/s².
    pub gravity_w: Vec3,
}

impl StepMotion {
    /// True specific force, body frame, m/s².
    pub fn specific_force_b(&self) -> Vec3 {
        let mid = self.q_before.slerp(&self.q_after, 0.5);
        mid.inverse_transform_vector(&(self.accel_w - self.gravity_w))
    }

    /// Mean body rate over the step, rad/s.
    pub fn mean_rate_b(&self, dt_s: f64) -> Vec3 {
        (self.q_before.inverse() * self.q_after).scaled_axis() / dt_s
    }
}

fn saturate(v: &Vec3, range: f64, bit0: u32, clipping: &mut u32) -> Vec3 {
    let mut out = *v;
    for k in 0..3 {
        if out[k].abs() > range {
            out[k] = out[k].signum() * range;
            *clipping |= 1 << (bit0 + k as u32);
        }
    }
    out
}

impl Imu {
    /// An IMU sampled every `dt_s` s (the physics step); draws the turn-on biases from `rng`.
    pub fn new(cfg: &ImuConfig, dt_s: f64, mut rng: ChaCha8Rng) -> Self {
        Imu {
            accel: NoisyChannel::new(&cfg.accel, dt_s, &mut rng),
            gyro: NoisyChannel::new(&cfg.gyro, dt_s, &mut rng),
            accel_range: cfg.accel_range,
            gyro_range: cfg.gyro_range,
            dt_s,
            rng,
            delta_angle: Vec3::zeros(),
            delta_velocity: Vec3::zeros(),
            samples: 0,
            clipping: 0,
            last_gyro: Vec3::zeros(),
            last_accel: Vec3::zeros(),
        }
    }

    /// One raw sample of true specific force and rate (both body frame), integrated.
    pub fn sample(&mut self, specific_force_b: &Vec3, rate_b: &Vec3) {
        let a = self.accel.sample(specific_force_b, &mut self.rng);
        let w = self.gyro.sample(rate_b, &mut self.rng);
        self.last_accel = saturate(&a, self.accel_range, 0, &mut self.clipping);
        self.last_gyro = saturate(&w, self.gyro_range, 3, &mut self.clipping);
        self.delta_velocity += self.last_accel * self.dt_s;
        self.delta_angle += self.last_gyro * self.dt_s;
        self.samples += 1;
    }

    /// Current biases (accelerometer, gyroscope), for ground truth in estimator tests.
    pub fn biases(&self) -> (Vec3, Vec3) {
        (self.accel.bias, self.gyro.bias)
    }

    /// The integrals since the last message, and a fresh start.
    pub fn take(&mut self, stamp: Stamp, timestamp_sample_ns: u64, dt_ns: u64) -> VehicleImu {
        let msg = VehicleImu {
            stamp,
            timestamp_sample_ns,
            integral_dt_ns: dt_ns * self.samples as u64,
            delta_angle_rad: self.delta_angle.into(),
            delta_velocity_m_s: self.delta_velocity.into(),
            gyro_rad_s: self.last_gyro.into(),
            accel_m_s2: self.last_accel.into(),
            samples: self.samples,
            clipping: self.clipping,
        };
        self.delta_angle = Vec3::zeros();
        self.delta_velocity = Vec3::zeros();
        self.samples = 0;
        self.clipping = 0;
        msg
    }
}
