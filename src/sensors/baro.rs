//! Barometer: International Standard Atmosphere pressure at the vehicle's altitude above mean
//! sea level (home altitude + world z), with white noise and an optional random-walk drift.
//!
//! p = p₀ (1 − h/44330)^5.255, T = 15 − 0.0065 h (°C): the SPEC.md §5 formula
//! h = 44330 (1 − (p/p₀)^(1/5.255)) inverts it exactly ([`altitude_from_pressure`]).

use rand_chacha::ChaCha8Rng;

use super::config::BaroConfig;
use super::noise::gaussian;
use crate::messages::{SensorBaro, Stamp};

/// Sea-level standard pressure, Pa.
pub const P0_PA: f64 = 101_325.0;
const H_SCALE_M: f64 = 44_330.0;
const EXPONENT: f64 = 5.255;

/// ISA pressure at altitude `h` m above mean sea level, Pa.
pub fn pressure_at(h_m: f64) -> f64 {
    P0_PA * (1.0 - h_m / H_SCALE_M).powf(EXPONENT)
}

/// Metres of altitude per pascal at ISA pressure `p` (the magnitude of the derivative of
/// [`altitude_from_pressure`]), m/Pa: converts a pressure noise into an altitude noise.
pub fn altitude_per_pascal(p_pa: f64) -> f64 {
    H_SCALE_M / (EXPONENT * P0_PA) * (p_pa / P0_PA).powf(1.0 / EXPONENT - 1.0)
}

/// Altitude above mean sea level of ISA pressure `p`, m (SPEC.md §5).
pub fn altitude_from_pressure(p_pa: f64) -> f64 {
    H_SCALE_M * (1.0 - (p_pa / P0_PA).powf(1.0 / EXPONENT))
}

/// Barometer with white noise and random-walk drift.
#[derive(Debug, Clone)]
pub struct Baro {
    noise_pa: f64,
    drift_step_pa: f64,
    drift_pa: f64,
    rng: ChaCha8Rng,
}

impl Baro {
    /// A barometer sampled every `period_s`.
    pub fn new(cfg: &BaroConfig, period_s: f64, rng: ChaCha8Rng) -> Self {
        Baro {
            noise_pa: cfg.noise_pa,
            drift_step_pa: cfg.drift_pa_per_sqrt_s * period_s.sqrt(),
            drift_pa: 0.0,
            rng,
        }
    }

    /// A reading (pressure, Pa; ISA temperature, °C) at `altitude_amsl_m` m above mean sea level.
    pub fn sample(&mut self, stamp: Stamp, timestamp_sample_ns: u64, altitude_amsl_m: f64) -> SensorBaro {
        let p = pressure_at(altitude_amsl_m) + self.drift_pa + gaussian(&mut self.rng) * self.noise_pa;
        self.drift_pa += gaussian(&mut self.rng) * self.drift_step_pa;
        SensorBaro {
            stamp,
            timestamp_sample_ns,
            pressure_pa: p,
            temperature_c: 15.0 - 0.0065 * altitude_amsl_m,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn isa_pressure_inverts_exactly() {
        for h in [0.0, 488.0, 1000.0, 5000.0] {
            assert!((altitude_from_pressure(pressure_at(h)) - h).abs() < 1e-8);
        }
        assert!((pressure_at(0.0) - P0_PA).abs() < 1e-9);
        // About 12 Pa per metre near sea level.
        assert!(((pressure_at(0.0) - pressure_at(1.0)) - 12.0).abs() < 0.2);
    }
}
