//! ESC telemetry: the actual rotor speeds, optionally with noise.

use rand_chacha::ChaCha8Rng;

use super::config::EscConfig;
use super::noise::gaussian;
use crate::messages::{EscStatus, Stamp, MAX_ROTORS};

/// ESC telemetry of every rotor of a vehicle.
#[derive(Debug, Clone)]
pub struct Esc {
    noise_rad_s: f64,
    rng: ChaCha8Rng,
}

impl Esc {
    /// Telemetry as configured, drawing noise from `rng`.
    pub fn new(cfg: &EscConfig, rng: ChaCha8Rng) -> Self {
        Esc {
            noise_rad_s: cfg.noise_rad_s,
            rng,
        }
    }

    /// A report of the rotor speeds (rad/s, motor order; noisy, never negative) and failed rotors.
    pub fn sample(&mut self, stamp: Stamp, speeds: &[f64], failed: &[bool]) -> EscStatus {
        let mut rotor_speed_rad_s = [0.0; MAX_ROTORS];
        let mut failed_bits = 0;
        for (i, (&w, &f)) in speeds.iter().zip(failed).enumerate().take(MAX_ROTORS) {
            rotor_speed_rad_s[i] = (w + gaussian(&mut self.rng) * self.noise_rad_s).max(0.0);
            if f {
                failed_bits |= 1 << i;
            }
        }
        EscStatus {
            stamp,
            rotor_speed_rad_s,
            count: speeds.len().min(MAX_ROTORS) as u32,
            failed: failed_bits,
        }
    }
}
