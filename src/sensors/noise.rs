//! Noise models shared by the sensors, each exactly discretised for the sampling interval:
//!
//! - white noise given as a density N (unit/√Hz): σ = N / √dt per sample;
//! - bias as a first-order Gauss–Markov process ḃ = −b/τ + w, w of density σ_rw
//!   (unit/s/√Hz, the "random walk"): b⁺ = φ b + ξ, φ = e^(−dt/τ),
//!   var ξ = σ_rw² τ/2 (1 − φ²); τ = ∞ gives the pure random walk, var ξ = σ_rw² dt;
//! - a turn-on bias drawn once, σ_turn_on.
//!
//! Every sensor owns one seeded ChaCha stream ([`stream`]), so adding or removing a sensor never
//! changes another's samples.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

use crate::math::Vec3;

/// The random stream of one sensor of one vehicle: seeded by the world seed and the vehicle
/// name, with the sensor kind as ChaCha's stream number.
pub fn stream(world_seed: u64, vehicle: &str, sensor: SensorKind) -> ChaCha8Rng {
    // FNV-1a of the name: stable across platforms and Rust versions.
    let mut h: u64 = 0xcbf29ce484222325;
    for b in vehicle.bytes() {
        h ^= b as u64;
        h = h.wrapping_mul(0x100000001b3);
    }
    let mut rng = ChaCha8Rng::seed_from_u64(world_seed ^ h);
    rng.set_stream(sensor as u64);
    rng
}

/// Stream numbers of the sensor kinds (never renumber: it would change every run).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SensorKind {
    /// Accelerometer and gyroscope.
    Imu = 1,
    /// Barometer.
    Baro = 2,
    /// Magnetometer.
    Mag = 3,
    /// GNSS receiver.
    Gps = 4,
    /// Rangefinder.
    Rangefinder = 5,
    /// ESC telemetry.
    Esc = 6,
}

/// One standard normal draw.
pub fn gaussian(rng: &mut ChaCha8Rng) -> f64 {
    StandardNormal.sample(rng)
}

/// Three independent standard normal draws (x, y, z in that order).
pub fn gaussian3(rng: &mut ChaCha8Rng) -> Vec3 {
    Vec3::new(gaussian(rng), gaussian(rng), gaussian(rng))
}

/// Noise parameters of one three-axis channel (accelerometer, gyroscope, magnetometer).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ChannelNoise {
    /// White noise density, unit/√Hz.
    pub noise_density: f64,
    /// Bias random walk density, unit/s/√Hz.
    pub random_walk: f64,
    /// Bias correlation time, s (infinite: pure random walk).
    pub bias_correlation_time: f64,
    /// Standard deviation of the bias at switch-on, unit.
    pub turn_on_bias_sigma: f64,
}

impl ChannelNoise {
    /// A noiseless, bias-free channel.
    pub const NONE: ChannelNoise = ChannelNoise {
        noise_density: 0.0,
        random_walk: 0.0,
        bias_correlation_time: f64::INFINITY,
        turn_on_bias_sigma: 0.0,
    };
}

/// A three-axis channel's evolving bias and its per-sample constants.
#[derive(Debug, Clone, PartialEq)]
pub struct NoisyChannel {
    /// Current bias, per axis, in the channel's unit.
    pub bias: Vec3,
    sigma_white: f64,
    phi: f64,
    sigma_bias_step: f64,
}

impl NoisyChannel {
    /// A channel sampled every `dt` s; draws the turn-on bias from `rng`.
    pub fn new(p: &ChannelNoise, dt: f64, rng: &mut ChaCha8Rng) -> Self {
        let (phi, var) = if p.bias_correlation_time.is_finite() {
            let phi = (-dt / p.bias_correlation_time).exp();
            (
                phi,
                p.random_walk.powi(2) * p.bias_correlation_time / 2.0 * (1.0 - phi * phi),
            )
        } else {
            (1.0, p.random_walk.powi(2) * dt)
        };
        NoisyChannel {
            bias: gaussian3(rng) * p.turn_on_bias_sigma,
            sigma_white: p.noise_density / dt.sqrt(),
            phi,
            sigma_bias_step: var.sqrt(),
        }
    }

    /// One sample of `truth`: truth + bias + white noise; then the bias moves on.
    pub fn sample(&mut self, truth: &Vec3, rng: &mut ChaCha8Rng) -> Vec3 {
        let out = truth + self.bias + gaussian3(rng) * self.sigma_white;
        self.bias = self.bias * self.phi + gaussian3(rng) * self.sigma_bias_step;
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streams_differ_by_sensor_and_vehicle_and_repeat_by_seed() {
        let a = gaussian(&mut stream(1, "quad", SensorKind::Imu));
        assert_eq!(a, gaussian(&mut stream(1, "quad", SensorKind::Imu)));
        assert_ne!(a, gaussian(&mut stream(1, "quad", SensorKind::Baro)));
        assert_ne!(a, gaussian(&mut stream(1, "quad2", SensorKind::Imu)));
        assert_ne!(a, gaussian(&mut stream(2, "quad", SensorKind::Imu)));
    }
}
