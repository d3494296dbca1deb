//! ArduPilot SITL's JSON physics interface (`arducopter --model JSON:127.0.0.1`, ArduPilot's
//! `libraries/SITL/SIM_JSON.cpp`): rotorsim as ArduPilot's physics backend, in lockstep over UDP.
//!
//! - [`packet`]: the servo packet ArduPilot sends (magic, frame rate, frame count, PWM);
//! - [`mapping`]: servo outputs → rotors (by position and spin) and PWM → rotor speed;
//! - [`frames`]: ENU/FLU → NED/FRD, the only place rotorsim converts frames;
//! - `reply.rs` ([`Reply`]): the JSON line ArduPilot's `strstr`/`sscanf` reader accepts;
//! - `server.rs` ([`Bridge`]): the lockstep loop, lost/duplicated/garbage packet handling, recording;
//! - [`params`]: ArduCopter parameters estimated from the model (`ardupilot/*.parm`).
//!
//! See docs/ardupilot.md for the commands that fly ArduCopter in a rotorsim world.

pub mod frames;
pub mod mapping;
pub mod packet;
pub mod params;
mod reply;
mod server;

pub use mapping::MotorMap;
pub use params::ArduCopterParams;
pub use reply::Reply;
pub use server::{steps_per_frame, Bridge, BridgeError, BridgeOptions, BridgeOutcome, BridgeReport, DEFAULT_BIND};
