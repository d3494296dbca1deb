//! First-order motor lag dω/dt = (ω_cmd − ω)/τ with separate time constants for speeding up
//! and slowing down (Gazebo's `FirstOrderFilter`), solved exactly for a command held constant
//! over the step: ω(t) = ω_c + (ω₀ − ω_c) e^(−t/τ). Since the response approaches the command
//! monotonically it never crosses it within a step, so one τ applies per step. The integrator
//! samples the profile at the start, middle and end of the step ([`MotorStep`]).

/// Precomputed constants of one motor for a fixed step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MotorLag {
    /// (τ, e^(−dt/2τ), e^(−dt/τ)) for speeding up and for slowing down; τ = 0: no lag.
    up: (f64, f64, f64),
    down: (f64, f64, f64),
}

/// The exact speed profile of one motor over one step: ω and dω/dt at t = 0, dt/2, dt.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MotorStep {
    /// Speed ω at t = 0, dt/2 and dt of the step, rad/s.
    pub speed: [f64; 3],
    /// Angular acceleration dω/dt at the same three instants, rad/s² (zero for a motor without
    /// lag).
    pub accel: [f64; 3],
}

impl MotorStep {
    /// Speed at the end of the step, rad/s.
    pub fn end_speed(&self) -> f64 {
        self.speed[2]
    }
}

impl MotorLag {
    /// The lag of a motor with time constants `tau_up_s` (speeding up) and `tau_down_s` (slowing
    /// down), in seconds, for steps of `dt_s` seconds. A time constant of 0 makes that direction
    /// follow its command at once, as in [`MotorLag::instant`].
    pub fn new(tau_up_s: f64, tau_down_s: f64, dt_s: f64) -> Self {
        let consts = |tau: f64| (tau, (-0.5 * dt_s / tau).exp(), (-dt_s / tau).exp());
        MotorLag {
            up: consts(tau_up_s),
            down: consts(tau_down_s),
        }
    }

    /// A motor that follows its command at once (the `motor_lag` effect switched off): the
    /// speed jumps at the start of the step.
    pub fn instant() -> Self {
        MotorLag {
            up: (0.0, 0.0, 0.0),
            down: (0.0, 0.0, 0.0),
        }
    }

    /// One step from `speed` with command `cmd` (both rad/s).
    pub fn step(&self, speed: f64, cmd: f64) -> MotorStep {
        let (tau, alpha_half, alpha) = if cmd > speed { self.up } else { self.down };
        if tau == 0.0 {
            return MotorStep {
                speed: [cmd; 3],
                accel: [0.0; 3],
            };
        }
        let u = speed - cmd;
        let s = [speed, cmd + u * alpha_half, cmd + u * alpha];
        MotorStep {
            speed: s,
            accel: s.map(|w| (cmd - w) / tau),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_time_constant_reaches_63_percent() {
        let dt = 0.0005;
        let lag = MotorLag::new(0.0125, 0.025, dt);
        let mut w = 0.0;
        for _ in 0..25 {
            w = lag.step(w, 1000.0).end_speed();
        }
        assert!((w - 1000.0 * (1.0 - (-1.0f64).exp())).abs() < 1e-9);
        let mut w = 1000.0;
        for _ in 0..50 {
            w = lag.step(w, 0.0).end_speed();
        }
        assert!((w - 1000.0 * (-1.0f64).exp()).abs() < 1e-9);
    }

    #[test]
    fn profile_samples_lie_on_the_exponential() {
        let (dt, tau, w0, c) = (0.001, 0.02, 300.0, 1900.0);
        let s = MotorLag::new(tau, tau, dt).step(w0, c);
        for (k, t) in [0.0, 0.5 * dt, dt].iter().enumerate() {
            let w = c + (w0 - c) * (-t / tau).exp();
            assert!((s.speed[k] - w).abs() < 1e-9);
            assert!((s.accel[k] - (c - w) / tau).abs() < 1e-6);
        }
    }

    #[test]
    fn instant_lag_follows_command() {
        let s = MotorLag::instant().step(3.0, 700.0);
        assert_eq!(s.speed, [700.0; 3]);
        assert_eq!(s.accel, [0.0; 3]);
    }
}
