//! PX4's `HIL_ACTUATOR_CONTROLS` → rotor speed commands: which output drives which rotor, and
//! the control value u ∈ [0, 1] → rotor speed curve.
//!
//! PX4's SITL output module (`pwm_out_sim`) sends each non-reversible motor as u ∈ [0, 1]
//! (0 = stopped, also when disarmed; 1 = full) in `controls[output − 1]`. Outputs are matched
//! to rotors like the ArduPilot bridge's servos: by the world's `[vehicles.autopilot] channels`
//! (1-based output per rotor) or, by default, by position and spin to PX4's quad X motor order,
//! which is ArduCopter's (output 1 front-right CCW, 2 rear-left CCW, 3 front-left CW, 4
//! rear-right CW; PX4's `PWM_MAIN_FUNCn = 100 + n`).
//!
//! The curve is the vehicle's `autopilot.curve`:
//! - `linear_speed` (default): ω = u·ω_max, so thrust = kf ω_max² u², which PX4's thrust model
//!   matches exactly with `THR_MDL_FAC = 1` (thrust ∝ f u² + (1 − f) u);
//! - `linear_thrust`: ω = √u·ω_max, thrust ∝ u, `THR_MDL_FAC = 0`.
//!
//! A value that is not a number, or outside [0, 1], is a fault of the sender: the rotor gets the
//! nearest valid command (0 for NaN) and the fault is reported (see [`ControlFault`]).

use std::fmt;

use crate::bridge::ardupilot::mapping::{describe_position, quad_x_channels, MappingError};
use crate::model::VehicleModel;
use crate::world::{AutopilotConfig, ThrottleCurve};

/// Outputs a `HIL_ACTUATOR_CONTROLS` message carries.
pub const OUTPUTS: usize = 16;

/// The output → rotor assignment and control curve of one vehicle.
#[derive(Debug, Clone, PartialEq)]
pub struct ControlMap {
    /// Per rotor in motor order: the 1-based PX4 output driving it.
    pub output_of_rotor: Vec<usize>,
    /// Control value → rotor speed curve (the vehicle's `autopilot.curve`).
    pub curve: ThrottleCurve,
    /// Per rotor: its speed limit ω_max, rad/s.
    max_speed_rad_s: Vec<f64>,
}

/// A control value PX4 should never send to a motor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ControlFault {
    /// NaN or infinite: the rotor is commanded to stop.
    NotFinite {
        /// The 1-based PX4 output.
        output: usize,
        /// The value received.
        value: f32,
    },
    /// Outside [0, 1]: clamped.
    OutOfRange {
        /// The 1-based PX4 output.
        output: usize,
        /// The value received.
        value: f32,
    },
}

impl fmt::Display for ControlFault {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            ControlFault::NotFinite { output, value } => {
                write!(
                    f,
                    "output {output} = {value}: not a number; the rotor is commanded to stop"
                )
            }
            ControlFault::OutOfRange { output, value } => {
                write!(
                    f,
                    "output {output} = {value}: outside 0..1; clamped to {}",
                    value.clamp(0.0, 1.0)
                )
            }
        }
    }
}

impl ControlMap {
    /// The map of a vehicle from its world-file settings (outputs derived when not given).
    pub fn new(model: &VehicleModel, cfg: &AutopilotConfig) -> Result<ControlMap, MappingError> {
        let output_of_rotor = match &cfg.channels {
            Some(c) => c.clone(),
            None => quad_x_channels(model).map_err(|e| MappingError::Px4QuadX(Box::new(e)))?,
        };
        if let Some(&c) = output_of_rotor.iter().find(|&&c| c > OUTPUTS) {
            return Err(MappingError::Px4Output {
                output: c,
                outputs: OUTPUTS,
            });
        }
        Ok(ControlMap {
            output_of_rotor,
            curve: cfg.curve,
            max_speed_rad_s: model.rotors.iter().map(|r| r.max_speed_rad_s).collect(),
        })
    }

    /// Fraction of ω_max for a control value in [0, 1].
    pub fn speed_fraction(&self, u: f64) -> f64 {
        match self.curve {
            ThrottleCurve::LinearSpeed => u,
            ThrottleCurve::LinearThrust => u.sqrt(),
        }
    }

    /// Control value for a fraction of ω_max (inverse of [`ControlMap::speed_fraction`]).
    pub fn control_for_speed_fraction(&self, fraction: f64) -> f64 {
        match self.curve {
            ThrottleCurve::LinearSpeed => fraction,
            ThrottleCurve::LinearThrust => fraction * fraction,
        }
    }

    /// PX4's `THR_MDL_FAC` for this curve: thrust/thrust_max = f u² + (1 − f) u exactly.
    pub fn thrust_model_factor(&self) -> f64 {
        match self.curve {
            ThrottleCurve::LinearSpeed => 1.0,
            ThrottleCurve::LinearThrust => 0.0,
        }
    }

    /// Rotor speed commands (rad/s, motor order) from the message's controls, and the faults of
    /// the outputs this vehicle uses (unused outputs are not looked at).
    pub fn rotor_commands(&self, controls: &[f32]) -> (Vec<f64>, Vec<ControlFault>) {
        let mut faults = Vec::new();
        let commands = self
            .output_of_rotor
            .iter()
            .zip(&self.max_speed_rad_s)
            .map(|(&output, &w_max)| {
                let value = controls.get(output - 1).copied().unwrap_or(0.0);
                let u = if !value.is_finite() {
                    faults.push(ControlFault::NotFinite { output, value });
                    0.0
                } else if !(0.0..=1.0).contains(&value) {
                    faults.push(ControlFault::OutOfRange { output, value });
                    value.clamp(0.0, 1.0) as f64
                } else {
                    value as f64
                };
                self.speed_fraction(u) * w_max
            })
            .collect();
        (commands, faults)
    }

    /// One line per rotor for the start-up report.
    pub fn describe(&self, model: &VehicleModel) -> Vec<String> {
        self.output_of_rotor
            .iter()
            .enumerate()
            .map(|(i, o)| {
                format!(
                    "output {o} -> rotor {i} ({}, {})",
                    model.rotors[i].joint,
                    describe_position(model, i)
                )
            })
            .collect()
    }
}
