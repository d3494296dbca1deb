//! rotorsim: a deterministic multirotor simulator.
//!
//! Layout (one module per concern):
//! - [`model`]: URDF + Gazebo motor plugins → immutable [`model::VehicleModel`];
//! - [`world`]: world files → immutable [`world::WorldModel`] (obstacles, vehicles, events);
//! - [`actuators`] and [`aero`]: the rotor, motor-lag and drag models as pure functions;
//! - [`sim`]: the mutable simulation ([`sim::Sim`]): stage-ordered step, state, snapshots;
//!   its `physics` module (src/sim/physics/) is the only code that touches rapier.

#![warn(missing_docs)]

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

/// What a user of the library needs, in one import: `use rotorsim::prelude::*;`.
///
/// - worlds and vehicles: [`WorldModel`](crate::world::WorldModel) (from a file or built in
///   code), [`VehicleSpec`](crate::world::VehicleSpec), [`load_vehicle`](crate::model::load_vehicle);
/// - the simulation: [`Sim`](crate::sim::Sim) and its step outcome, state and contact events;
/// - your own components: the [`Estimator`](crate::estimator::Estimator) and
///   [`Controller`](crate::controller::Controller) traits, the messages they exchange, the
///   [`Mixer`](crate::controller::Mixer) that turns thrust and torque into rotor speeds;
/// - running them: in one process ([`run_in_process`](crate::run::run_in_process) with
///   [`Components`](crate::run::components::Components)) or as SITL peers in processes of
///   your own ([`serve_estimator`](crate::sitl::processes::serve_estimator),
///   [`serve_controller`](crate::sitl::processes::serve_controller)).
pub mod prelude {
    pub use crate::controller::{ControlOutput, Controller, Mix, Mixer};
    pub use crate::estimator::Estimator;
    pub use crate::math::{Mat3, Quat, Transform, Vec3, STANDARD_GRAVITY};
    pub use crate::messages::{
        ActuatorMotors, Clock, EscStatus, FlightPhase, SensorBaro, SensorFrame, SensorGps, SensorMag, SensorRange,
        Stamp, VehicleImu, VehicleOdometry, VehicleStateEstimate,
    };
    pub use crate::model::{load_vehicle, VehicleModel};
    pub use crate::record::RunSummary;
    pub use crate::run::components::{make_controller, make_estimator, Components, ControllerKind, EstimatorKind};
    pub use crate::run::RecordPaths;
    pub use crate::run::{run_in_process, run_observed, RunError, TickView, WorldRunner};
    pub use crate::sim::{ContactEvent, RigidState, Sim, SimError, StepOutcome};
    pub use crate::sitl::processes::{serve_controller, serve_estimator};
    pub use crate::transport::Instance;
    pub use crate::world::{VehicleSpec, WorldModel};
}
