//! Position hold: keeps the vehicle at a fixed point (its start position by default) with the
//! cascade. The flight modes (takeoff, waypoints, landing, flip) build on the same cascade.

use super::cascade::{Cascade, FlightState, PositionSetpoint};
use super::ControlOutput;
use super::Controller;
use crate::math::Vec3;
use crate::messages::{health_bits, phase_ids, ActuatorMotors, FlightPhase, VehicleStateEstimate};
use crate::model::VehicleModel;

/// The `hold` controller: the cascade held on one position setpoint and yaw for the whole run; it
/// never leaves its hold phase.
#[derive(Debug, Clone)]
pub struct PositionHold {
    cascade: Cascade,
    setpoint: PositionSetpoint,
    hover_speed: f64,
    rotors: usize,
}

/// The estimate as the cascade's state.
pub fn flight_state(e: &VehicleStateEstimate) -> FlightState {
    FlightState {
        position_w: e.position_w(),
        velocity_w: e.velocity_w(),
        q_wb: e.q_wb(),
        omega_b: e.omega_b(),
    }
}

impl PositionHold {
    /// Holds `target_w` (world ENU, m) at heading `yaw` (rad, from +x towards +y) with the cascade
    /// tuned for `model` under `gravity` (m/s²) at a control period of `control_dt` seconds.
    pub fn new(model: &VehicleModel, gravity: f64, control_dt: f64, target_w: Vec3, yaw: f64) -> Self {
        PositionHold {
            cascade: Cascade::new(model, gravity, control_dt),
            setpoint: PositionSetpoint {
                position_w: target_w,
                velocity_ff_w: Vec3::zeros(),
                yaw,
            },
            hover_speed: model.hover_speed(gravity),
            rotors: model.rotors.len(),
        }
    }
}

impl Controller for PositionHold {
    fn update(&mut self, e: &VehicleStateEstimate) -> ControlOutput {
        let phase = FlightPhase {
            stamp: e.stamp,
            target_m: self.setpoint.position_w.into(),
            phase: phase_ids::HOLD,
            ..Default::default()
        };
        if e.health & health_bits::VALID == 0 {
            // No usable estimate: hold hover speed and do not wind up.
            self.cascade.reset();
            return ControlOutput {
                motors: ActuatorMotors::new(e.stamp, &vec![self.hover_speed; self.rotors], true),
                phase: Some(phase),
            };
        }
        let mix = self.cascade.position(&self.setpoint, &flight_state(e));
        ControlOutput {
            motors: ActuatorMotors::new(e.stamp, &mix.speeds, true),
            phase: Some(FlightPhase {
                flags: mix.saturated as u32,
                ..phase
            }),
        }
    }
}
