//! PX4 SITL's MAVLink simulator interface (`simulator_mavlink`, PX4's
//! `src/modules/simulation/simulator_mavlink`): rotorsim as PX4's physics, in lockstep over TCP.
//!
//! PX4 is the TCP client: it connects to port 4560 + instance and sends a HEARTBEAT. The bridge
//! then sends `HIL_SENSOR` once per IMU period (PX4's clock follows its `time_usec`), `HIL_GPS`
//! at the GPS rate and `HIL_STATE_QUATERNION` (ground truth), free-running at real time until
//! PX4's first `HIL_ACTUATOR_CONTROLS`, then waiting for PX4's answer to every step.
//!
//! - `controls.rs` ([`ControlMap`]): HIL_ACTUATOR_CONTROLS outputs → rotors (by position and
//!   spin), u → rotor speed;
//! - [`hil`]: the HIL_* messages from rotorsim's sensor models, ENU/FLU → NED/FRD and units;
//! - `link.rs` ([`Link`]): MAVLink 2 over the TCP connection (the `mavlink` crate's common
//!   dialect);
//! - `server.rs` ([`Bridge`]): accepting PX4, the free-run-then-lockstep loop, faults, recording;
//! - [`params`]: the PX4 parameter file for a vehicle (`px4/<vehicle>/px4-rc.params`).
//!
//! See docs/px4.md for the commands that fly PX4 in a rotorsim world.

mod controls;
pub mod hil;
mod link;
pub mod params;
mod server;

pub use controls::{ControlFault, ControlMap, OUTPUTS};
pub use link::{Counted, Link, Received, BRIDGE_COMPONENT_ID, NOT_MAVLINK_AFTER_BYTES};
pub use server::{
    message_name, Bridge, BridgeError, BridgeFailed, BridgeOptions, BridgeOutcome, BridgeReport, DEFAULT_PORT,
    MAX_IMU_RATE_HZ,
};
