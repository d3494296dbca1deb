//! Messages and their transport between the world, estimator and controller processes.
//! The wire format is [`crate::messages`]; here `ipc` is the typed iceoryx2 layer and `names`
//! every service name.

pub mod ipc;
mod names;
pub mod signals;

pub use ipc::{Bus, Pub, Sub, TransportError, Waiter, Woke};
pub use names::{Instance, InstanceIdError, Topic, Wake, INSTANCE_ENV, WORLD_SCOPE};
