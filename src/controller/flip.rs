//! The flip as a manoeuvre the mission hands control to: a [`FlipExecutor`] flies it tick by
//! tick from feedback and says when the rotation is complete. Implementations: the iLQR plan
//! tracked by MPC (`ilqr_flip`) and the Clover-style open-loop baseline (`clover`).
//!
//! The adaptive gain of SPEC.md §7 is computed from the cumulative roll
//! ([`crate::math::attitude`]): gain = base + 0.3 tanh(roll_expected − roll), roll_expected = 2π t / T.

use super::cascade::FlightState;

/// One tick of a flip.
#[derive(Debug, Clone, PartialEq)]
pub struct FlipStep {
    /// Rotor speed commands, rad/s.
    pub speeds: Vec<f64>,
    /// A rotor command sits at a limit.
    pub saturated: bool,
    /// The rotation is complete (feedback): the mission moves on to recovery.
    pub rotation_complete: bool,
    /// The executor has nothing more to fly: the cascade takes over.
    pub done: bool,
    /// The adaptive gain ([`adaptive_gain`]) the executor flew with this tick, 0 if it has none
    /// (the mission then reports the nominal one).
    pub adaptive_gain: f64,
    /// Optimiser work this tick: wall time of its solve, µs (0: no solve this tick).
    pub solve_time_us: f64,
    /// Optimiser iterations this tick (0: no solve).
    pub iterations: u32,
}

/// A flip manoeuvre the [`Mission`](super::Mission) hands control to in its flip phase and, while
/// [`FlipStep::done`] is false, in recovery: the iLQR plan tracked by MPC
/// ([`IlqrFlip`](super::IlqrFlip)) or the timed baseline ([`CloverFlip`](super::CloverFlip)).
pub trait FlipExecutor: Send {
    /// What the vehicle needed to hover just before the flip: the mean over the rotors of the
    /// commanded speed squared, (rad/s)², averaged over the steady hold (the cascade's integral
    /// action makes it the real vehicle's, not the model's). Called before [`Self::begin`].
    fn hover_command(&mut self, _mean_speed_sq: f64) {}
    /// The flip starts now (t in s since the mission began).
    fn begin(&mut self, s: &FlightState, t: f64);
    /// One control tick; `rolled` is the unwrapped roll since `begin`, rad.
    fn step(&mut self, s: &FlightState, t: f64, rolled: f64) -> FlipStep;
}

/// SPEC.md §7: gain = base + 0.3 tanh(roll_expected − roll).
pub fn adaptive_gain(base: f64, t_since_start: f64, duration: f64, rolled: f64) -> f64 {
    let expected = 2.0 * std::f64::consts::PI * (t_since_start / duration).clamp(0.0, 1.0);
    base + 0.3 * (expected - rolled).tanh()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn adaptive_gain_pushes_a_lagging_roll() {
        assert_eq!(adaptive_gain(1.0, 0.5, 1.0, std::f64::consts::PI), 1.0);
        assert!(adaptive_gain(1.0, 0.5, 1.0, 1.0) > 1.25);
        assert!(adaptive_gain(1.0, 0.5, 1.0, 5.0) < 0.75);
    }
}
