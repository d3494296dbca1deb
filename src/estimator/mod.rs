//! Estimators: turn a [`SensorFrame`] per control tick into a [`VehicleStateEstimate`].
//! Plain types with plain methods; the estimator process and the in-process runner only move
//! messages in and out.

mod dead_reckoning;
pub mod ekf;
mod evaluate;
mod ground_truth;

use crate::messages::{SensorFrame, VehicleStateEstimate};

pub use dead_reckoning::DeadReckoning;
pub use ekf::{Ekf, EkfConfig};
pub use evaluate::{error_state, ErrorStats, EstimatorReport, Evaluator};
pub use ground_truth::GroundTruth;

/// One estimator instance per vehicle.
pub trait Estimator: Send {
    /// Consumes the frame of one control tick; returns the estimate stamped with that tick.
    fn update(&mut self, frame: &SensorFrame) -> VehicleStateEstimate;
}
