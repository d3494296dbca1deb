//! Actuator models as pure functions: motor lag and per-rotor forces and moments. No physics
//! engine and no state here; `sim` owns the state and calls these every step.

mod motor;
mod rotor;

pub use motor::{MotorLag, MotorStep};
pub use rotor::{rotor_angular_momentum_b, rotor_wrench, RotorWrench};
