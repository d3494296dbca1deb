//! The debugging estimator: passes the world's ground truth through as the estimate
//! (`rotorsim estimator --source ground-truth`). Useful to separate control problems from
//! estimation problems; never a substitute for an estimator.

use super::Estimator;
use crate::messages::{estimate_source, health_bits, SensorFrame, VehicleStateEstimate};

/// The `ground-truth` estimator: the world's odometry (true state) returned as the estimate, with
/// zero biases and variances, flagged valid, aligned and position-aided. Carries no state.
#[derive(Debug, Default, Clone)]
pub struct GroundTruth;

impl Estimator for GroundTruth {
    fn update(&mut self, frame: &SensorFrame) -> VehicleStateEstimate {
        let o = &frame.odometry;
        VehicleStateEstimate {
            stamp: frame.clock.stamp,
            position_m: o.position_m,
            velocity_m_s: o.velocity_m_s,
            q_wxyz: o.q_wxyz,
            angular_velocity_rad_s: o.angular_velocity_rad_s,
            gyro_bias_rad_s: [0.0; 3],
            accel_bias_m_s2: [0.0; 3],
            variance: [0.0; 15],
            health: health_bits::VALID | health_bits::ALIGNED | health_bits::POSITION_AIDED,
            source: estimate_source::GROUND_TRUTH,
        }
    }
}
