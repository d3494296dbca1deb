//! Rangefinder: distance along a body-fixed ray (default straight down) to the first collider
//! of the world (the vehicle's own excluded), within [min, max] and with white noise.

use rand_chacha::ChaCha8Rng;

use super::config::RangefinderConfig;
use super::noise::gaussian;
use crate::math::{Quat, Vec3};
use crate::messages::{SensorRange, Stamp};

/// A single-ray rangefinder with white noise.
#[derive(Debug, Clone)]
pub struct Rangefinder {
    cfg: RangefinderConfig,
    direction_b: Vec3,
    rng: ChaCha8Rng,
}

impl Rangefinder {
    /// A rangefinder as configured (direction normalised), drawing noise from `rng`.
    pub fn new(cfg: &RangefinderConfig, rng: ChaCha8Rng) -> Self {
        Rangefinder {
            cfg: cfg.clone(),
            direction_b: Vec3::from(cfg.direction_b).normalize(),
            rng,
        }
    }

    /// Ray origin and direction in the world for a vehicle at `position_w`, `q_wb`.
    pub fn ray(&self, position_w: &Vec3, q_wb: &Quat) -> (Vec3, Vec3) {
        (
            position_w + q_wb * Vec3::from(self.cfg.position_b),
            q_wb * self.direction_b,
        )
    }

    /// Longest valid distance, m: how far the ray is cast.
    pub fn max_distance(&self) -> f64 {
        self.cfg.max_distance_m
    }

    /// A reading from the true hit distance (None: nothing within max range).
    pub fn sample(&mut self, stamp: Stamp, timestamp_sample_ns: u64, hit: Option<f64>) -> SensorRange {
        let noise = gaussian(&mut self.rng) * self.cfg.noise_m;
        let (distance_m, signal_quality) = match hit {
            Some(d) if d >= self.cfg.min_distance_m && d <= self.cfg.max_distance_m => (d + noise, 100),
            _ => (0.0, 0),
        };
        SensorRange {
            stamp,
            timestamp_sample_ns,
            distance_m,
            min_distance_m: self.cfg.min_distance_m,
            max_distance_m: self.cfg.max_distance_m,
            signal_quality,
            _reserved: 0,
        }
    }
}
