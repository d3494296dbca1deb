//! rotorsim: a deterministic multirotor simulator.
//!
//! Layout (one module per concern):
//! - [`model`]: URDF + Gazebo motor plugins → immutable [`model::VehicleModel`];
//! - [`world`]: world files → immutable [`world::WorldModel`] (obstacles, vehicles, events);
//! - [`actuators`] and [`aero`]: the rotor, motor-lag and drag models as pure functions;
//! - [`sim`]: the mutable simulation ([`sim::Sim`]): stage-ordered step, state, snapshots;
//!   `sim::physics` is the only file that touches rapier.

pub mod actuators;
pub mod aero;
#[cfg(feature = "ardupilot")]
pub mod bridge;
pub mod controller;
pub mod estimator;
pub mod math;
pub mod messages;
pub mod model;
pub mod record;
pub mod replay;
pub mod run;
pub mod sensors;
pub mod shape;
pub mod sim;
pub mod sitl;
pub mod summary;
pub mod time;
pub mod transport;
pub mod world;
