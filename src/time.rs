//! Simulation time as integer ticks of a fixed physics step (no float accumulator, so time is
//! exact and identical in every process), and checks that other rates divide the physics rate.

use thiserror::Error;

/// Nanoseconds per second.
pub const NS_PER_S: u64 = 1_000_000_000;

/// Why a step length or a rate does not fit the integer physics clock.
#[derive(Debug, Error, PartialEq)]
pub enum TimeError {
    /// A physics step that is not a positive whole number of nanoseconds.
    #[error("step {dt_s} s is not a positive whole number of nanoseconds")]
    BadStep {
        /// The step as given, s.
        dt_s: f64,
    },
    /// A rate whose period is not a whole number (at least 1) of physics steps.
    #[error("rate {rate_hz} Hz does not divide the physics rate {physics_hz} Hz into whole steps")]
    NotADivisor {
        /// The rate as given, Hz.
        rate_hz: f64,
        /// The physics rate, Hz.
        physics_hz: f64,
    },
}

/// Converts a step length in seconds into whole nanoseconds, refusing steps that are not.
pub fn step_ns(dt_s: f64) -> Result<u64, TimeError> {
    if !(dt_s.is_finite() && dt_s > 0.0) {
        return Err(TimeError::BadStep { dt_s });
    }
    let ns = (dt_s * NS_PER_S as f64).round();
    if ns < 1.0 || (ns - dt_s * NS_PER_S as f64).abs() > 1e-3 {
        return Err(TimeError::BadStep { dt_s });
    }
    Ok(ns as u64)
}

/// Number of physics steps per period of `rate_hz`, which must be an integer.
pub fn steps_per_period(dt_ns: u64, rate_hz: f64) -> Result<u64, TimeError> {
    let physics_hz = NS_PER_S as f64 / dt_ns as f64;
    let ratio = physics_hz / rate_hz;
    let n = ratio.round();
    if !(rate_hz.is_finite() && rate_hz > 0.0) || n < 1.0 || (ratio - n).abs() > 1e-9 * ratio {
        return Err(TimeError::NotADivisor { rate_hz, physics_hz });
    }
    Ok(n as u64)
}

/// Index of the first step whose start time is at or after `t_s`.
pub fn step_at_or_after(dt_ns: u64, t_s: f64) -> u64 {
    let ns = (t_s * NS_PER_S as f64).round().max(0.0) as u64;
    ns.div_ceil(dt_ns)
}

/// Seconds at the start of step `tick`.
pub fn tick_seconds(dt_ns: u64, tick: u64) -> f64 {
    (tick as f64 * dt_ns as f64) / NS_PER_S as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn millisecond_step_is_exact() {
        assert_eq!(step_ns(0.001), Ok(1_000_000));
        assert!(step_ns(-0.001).is_err());
        assert!(step_ns(f64::NAN).is_err());
        assert!(step_ns(1e-10).is_err());
    }

    #[test]
    fn divisor_rates() {
        assert_eq!(steps_per_period(1_000_000, 250.0), Ok(4));
        assert_eq!(steps_per_period(1_000_000, 1000.0), Ok(1));
        assert!(steps_per_period(1_000_000, 300.0).is_err());
        assert!(steps_per_period(1_000_000, 2000.0).is_err());
    }

    #[test]
    fn event_times_round_up_to_steps() {
        assert_eq!(step_at_or_after(1_000_000, 2.0), 2000);
        assert_eq!(step_at_or_after(1_000_000, 2.0004), 2001);
        assert_eq!(tick_seconds(1_000_000, 1500), 1.5);
    }
}
