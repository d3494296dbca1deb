//! Lockstep software in the loop over iceoryx2: the `world`, `estimator` and `controller`
//! processes ([`processes`]) and the supervisor that spawns and watches them (`rotorsim sitl`).
//! The world side they run is [`crate::run::WorldRunner`], the same as a one-process run's.

mod handoff;
pub mod processes;
mod supervisor;

pub use handoff::Handoff;
pub use supervisor::{check_limits, sitl, SitlError, SitlOptions};
