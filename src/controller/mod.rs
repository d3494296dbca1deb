//! Controllers: turn a [`VehicleStateEstimate`] per control tick into [`ActuatorMotors`].
//! Plain types; the controller process and the in-process runner only move messages.

pub mod cascade;
pub mod clover;
pub mod effectiveness;
pub mod flip;
pub mod hold;
pub mod ilqr;
pub mod ilqr_flip;
pub mod mission;
pub mod mixer;
pub mod model;

use crate::messages::{ActuatorMotors, FlightPhase, VehicleStateEstimate};

pub use hold::PositionHold;

/// What a controller answers to a tick: the motor command and its flight phase.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControlOutput {
    pub motors: ActuatorMotors,
    pub phase: FlightPhase,
}

/// One controller instance per vehicle.
pub trait Controller: Send {
    /// The motor command for the tick of `estimate` (stamped with it).
    fn update(&mut self, estimate: &VehicleStateEstimate) -> ControlOutput;
}
