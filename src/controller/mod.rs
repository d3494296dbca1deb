//! Controllers: turn a [`VehicleStateEstimate`] per control tick into [`ActuatorMotors`].
//! Plain types; the controller process and the in-process runner only move messages.

mod cascade;
mod clover;
mod effectiveness;
mod flip;
mod hold;
pub mod ilqr;
mod ilqr_flip;
pub mod margin;
mod mission;
mod mixer;
pub mod model;

use crate::messages::{ActuatorMotors, FlightPhase, VehicleStateEstimate};

pub use cascade::{Cascade, CascadeGains, FlightState, PositionSetpoint};
pub use clover::{peak_roll_acceleration, CloverFlip};
pub use effectiveness::RollEffectiveness;
pub use flip::{adaptive_gain, FlipExecutor, FlipStep};
pub use hold::{flight_state, PositionHold};
pub use ilqr_flip::{IlqrFlip, NOMINAL_LIMITS, REPLAN_AFTER_S};
pub use mission::Mission;
pub use mixer::{Mix, Mixer};

/// What a controller answers to a tick: the motor command and, if the controller has them,
/// its flight phase and internals (rotorsim's mission controllers do; yours need not: return
/// `ActuatorMotors::new(..).into()`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControlOutput {
    /// Rotor speed commands, stamped with the estimate's tick.
    pub motors: ActuatorMotors,
    /// Published on the `flight_phase` topic and logged; `None` logs an idle phase.
    pub phase: Option<FlightPhase>,
}

impl From<ActuatorMotors> for ControlOutput {
    fn from(motors: ActuatorMotors) -> Self {
        ControlOutput { motors, phase: None }
    }
}

impl ControlOutput {
    /// The flight phase to record for this output: the controller's, or an idle phase with
    /// the command's stamp.
    pub fn phase_or_idle(&self) -> FlightPhase {
        self.phase.unwrap_or(FlightPhase {
            stamp: self.motors.stamp,
            ..Default::default()
        })
    }
}

/// One controller instance per vehicle.
pub trait Controller: Send {
    /// The motor command for the tick of `estimate` (stamped with it).
    fn update(&mut self, estimate: &VehicleStateEstimate) -> ControlOutput;
}
