//! Building the per-vehicle estimator and controller from the world file and the command line,
//! the same way in every process.

use super::runner::ComponentError;
use super::RunError;
use crate::controller::CloverFlip;
use crate::controller::Mission;
use crate::controller::{Controller, PositionHold};
use crate::estimator::{DeadReckoning, Ekf, EkfConfig, Estimator, GroundTruth};
use crate::math::STANDARD_GRAVITY;
use crate::sim::SimError;
use crate::world::{VehicleSpec, WorldModel};

/// Which estimator a run uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum EstimatorKind {
    /// The error-state EKF over IMU, baro, mag and GPS.
    Ekf,
    /// The thesis's baseline: integrated IMU plus barometric altitude (drifts).
    DeadReckoning,
    /// Debugging only: the world's ground truth passed through.
    GroundTruth,
}

/// Which controller a run uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum ControllerKind {
    /// The world file's mission (takeoff, waypoints, flip, landing) with the iLQR flip.
    Mission,
    /// The same mission with the Clover-style open-loop flip (the baseline).
    Clover,
    /// Hold the start position with the cascaded controller.
    Hold,
}

/// The built-in estimator `kind` for vehicle `vehicle` (an index into `world`'s vehicles; one
/// it does not have is [`SimError::NoVehicle`]), configured from its sensors and nominal model:
/// what `rotorsim estimator --estimator KIND` runs.
pub fn make_estimator(kind: EstimatorKind, world: &WorldModel, vehicle: usize) -> Result<Box<dyn Estimator>, RunError> {
    let v = vehicle_spec(world, vehicle)?;
    Ok(match kind {
        EstimatorKind::Ekf => Box::new(Ekf::new(EkfConfig::new(
            &v.sensors,
            Some(&v.nominal),
            world.gravity_w(),
            imu_period_ns(world, vehicle),
        ))),
        EstimatorKind::DeadReckoning => Box::new(DeadReckoning::new(&v.sensors, world.gravity_w())),
        EstimatorKind::GroundTruth => Box::new(GroundTruth),
    })
}

/// Vehicle `vehicle` of `world`, or [`SimError::NoVehicle`].
pub(crate) fn vehicle_spec(world: &WorldModel, vehicle: usize) -> Result<&VehicleSpec, RunError> {
    world
        .vehicles()
        .get(vehicle)
        .ok_or(RunError::Sim(SimError::NoVehicle(vehicle)))
}

/// The period of a vehicle's IMU messages, ns: the EKF checks every IMU interval against it. At
/// most one IMU message comes per control tick, so it is the control period when the IMU runs
/// at the control rate and a multiple of it when the control rate is higher (the world file's
/// compiler has checked that the rates divide the physics rate).
fn imu_period_ns(world: &WorldModel, vehicle: usize) -> u64 {
    let rate_hz = world.vehicles()[vehicle].sensors.imu.rate_hz;
    crate::time::steps_per_period(world.dt_ns(), rate_hz)
        .map(|steps| steps * world.dt_ns())
        .unwrap_or(0)
        .max(world.control_period_ns())
}

/// A name given for a component kind that does not exist.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown {what} {given:?} (expected one of: {})", .expected.join(", "))]
pub struct UnknownKind {
    /// "estimator" or "controller".
    pub what: &'static str,
    /// The name given.
    pub given: String,
    /// The names that exist.
    pub expected: Vec<&'static str>,
}

/// Names, descriptions and parsing of a component kind, shared by the command line, the
/// processes `sitl` spawns (which get the kind by name) and the reports.
macro_rules! named_kinds {
    ($kind:ident, $what:literal, $($variant:ident => $name:literal, $help:literal;)+) => {
        impl $kind {
            /// Every kind, in the order the help lists them.
            pub const ALL: &'static [$kind] = &[$($kind::$variant),+];

            /// The kind's name on the command line and in reports (kebab-case).
            pub fn name(self) -> &'static str {
                match self {
                    $($kind::$variant => $name),+
                }
            }

            /// One line on what the kind does.
            pub fn description(self) -> &'static str {
                match self {
                    $($kind::$variant => $help),+
                }
            }
        }

        impl std::fmt::Display for $kind {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str(self.name())
            }
        }

        impl std::str::FromStr for $kind {
            type Err = UnknownKind;
            fn from_str(s: &str) -> Result<Self, UnknownKind> {
                $kind::ALL.iter().copied().find(|k| k.name() == s).ok_or_else(|| UnknownKind {
                    what: $what,
                    given: s.to_string(),
                    expected: $kind::ALL.iter().map(|k| k.name()).collect(),
                })
            }
        }
    };
}

named_kinds!(EstimatorKind, "estimator",
    Ekf => "ekf", "The error-state EKF over IMU, baro, mag and GPS";
    DeadReckoning => "dead-reckoning", "The thesis's baseline: integrated IMU plus barometric altitude (drifts)";
    GroundTruth => "ground-truth", "Debugging only: the world's ground truth passed through";
);

named_kinds!(ControllerKind, "controller",
    Mission => "mission", "The world file's mission (takeoff, waypoints, flip, landing) with the iLQR flip";
    Clover => "clover", "The same mission with the Clover-style open-loop flip (the baseline)";
    Hold => "hold", "Hold the start position with the cascaded controller";
);

/// Whether controller `kind` can fly `vehicle` of `world`, checked before anything starts (the
/// CLI reports a refusal as bad input). Every controller here flies: with no thrust to spare
/// over the weight its gains and hover feed-forward would only saturate (or overflow to NaN for
/// absurd models).
pub fn check_controller(kind: ControllerKind, world: &WorldModel, vehicle: usize) -> Result<(), RunError> {
    let v = vehicle_spec(world, vehicle)?;
    let thrust_to_weight = v.nominal.thrust_to_weight() * STANDARD_GRAVITY / world.gravity_w().norm();
    if thrust_to_weight.is_nan() || thrust_to_weight <= 1.0 {
        return Err(RunError::Component {
            vehicle: v.name.clone(),
            source: ComponentError::CannotHover {
                controller: kind.name(),
                thrust_to_weight,
            },
        });
    }
    Ok(())
}

/// The built-in controller `kind` for vehicle `vehicle` (an index into `world`'s vehicles; one
/// it does not have is [`SimError::NoVehicle`]), tuned from its nominal model at the world's
/// control period, flying its mission from its start pose: what `rotorsim controller
/// --controller KIND` runs. Fails with [`check_controller`]'s error, or if the iLQR flip cannot
/// be planned for the vehicle.
pub fn make_controller(
    kind: ControllerKind,
    world: &WorldModel,
    vehicle: usize,
) -> Result<Box<dyn Controller>, RunError> {
    check_controller(kind, world, vehicle)?;
    let v = vehicle_spec(world, vehicle)?;
    let g = world.gravity_w().norm();
    let dt = world.control_period_ns() as f64 * 1e-9;
    let yaw = v.pose.rotation.euler_angles().2;
    Ok(match kind {
        ControllerKind::Hold => Box::new(PositionHold::new(&v.nominal, g, dt, v.pose.translation, yaw)),
        ControllerKind::Mission => {
            let flip: Option<Box<dyn crate::controller::FlipExecutor>> = match &v.mission.flip {
                Some(f) => Some(Box::new(
                    crate::controller::IlqrFlip::new(&v.nominal, g, dt, f.duration_s)
                        .map_err(|e| RunError::Component {
                            vehicle: v.name.clone(),
                            source: e.into(),
                        })?
                        .with_clock(std::sync::Arc::new(monotonic_ns)),
                )),
                None => None,
            };
            Box::new(Mission::new(
                &v.nominal,
                g,
                dt,
                &v.mission,
                v.pose.translation,
                yaw,
                flip,
            ))
        }
        ControllerKind::Clover => {
            let flip: Box<dyn crate::controller::FlipExecutor> = Box::new(CloverFlip::new(&v.nominal, g, dt));
            Box::new(Mission::new(
                &v.nominal,
                g,
                dt,
                &v.mission,
                v.pose.translation,
                yaw,
                Some(flip),
            ))
        }
    })
}

/// Monotonic nanoseconds for the optimiser's solve-time statistics (the adapter's clock: the
/// algorithms never read one themselves, and no result depends on it).
fn monotonic_ns() -> u64 {
    static START: std::sync::OnceLock<std::time::Instant> = std::sync::OnceLock::new();
    START.get_or_init(std::time::Instant::now).elapsed().as_nanos() as u64
}

/// The estimator and controller of every vehicle of a run, in the world's vehicle order: the
/// built-in kinds ([`Components::built_in`]) or any of your own ([`Components::new`]).
pub struct Components {
    estimators: Vec<Box<dyn Estimator>>,
    controllers: Vec<Box<dyn Controller>>,
}

impl Components {
    /// The built-in estimator and controller kinds for every vehicle of `world`.
    pub fn built_in(
        world: &WorldModel,
        estimator: EstimatorKind,
        controller: ControllerKind,
    ) -> Result<Components, RunError> {
        Components::new(world, |v| {
            Ok((
                make_estimator(estimator, world, v)?,
                make_controller(controller, world, v)?,
            ))
        })
    }

    /// Components from `make`, called once per vehicle index of `world`.
    pub fn new(
        world: &WorldModel,
        mut make: impl FnMut(usize) -> Result<(Box<dyn Estimator>, Box<dyn Controller>), RunError>,
    ) -> Result<Components, RunError> {
        let mut estimators = Vec::new();
        let mut controllers = Vec::new();
        for v in 0..world.vehicles().len() {
            let (e, c) = make(v)?;
            estimators.push(e);
            controllers.push(c);
        }
        Ok(Components {
            estimators,
            controllers,
        })
    }

    /// Vehicles these components fly.
    pub fn len(&self) -> usize {
        self.estimators.len()
    }

    /// True for a world without vehicles.
    pub fn is_empty(&self) -> bool {
        self.estimators.is_empty()
    }

    /// Every vehicle's estimator and controller, in vehicle order.
    pub fn pairs_mut(&mut self) -> impl Iterator<Item = (&mut Box<dyn Estimator>, &mut Box<dyn Controller>)> {
        self.estimators.iter_mut().zip(self.controllers.iter_mut())
    }

    /// The estimator and controller of `vehicle`.
    pub fn get_mut(&mut self, vehicle: usize) -> Option<(&mut dyn Estimator, &mut dyn Controller)> {
        let e = self.estimators.get_mut(vehicle)?;
        let c = self.controllers.get_mut(vehicle)?;
        Some((e.as_mut(), c.as_mut()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_vehicle_index_the_world_does_not_have_is_an_error_not_a_panic() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        let world = WorldModel::load(&root.join("worlds/hover.toml")).unwrap();
        let n = world.vehicles().len();
        let no_vehicle = RunError::Sim(SimError::NoVehicle(n));
        assert_eq!(
            make_estimator(EstimatorKind::Ekf, &world, n)
                .err()
                .map(|e| e.to_string()),
            Some(no_vehicle.to_string())
        );
        assert_eq!(
            make_controller(ControllerKind::Mission, &world, n)
                .err()
                .map(|e| e.to_string()),
            Some(no_vehicle.to_string())
        );
        let mut runner = crate::run::WorldRunner::new(world.clone()).unwrap();
        assert!(runner.frame(n).is_none() && runner.true_imu_biases(n).is_none());
        let cmd = crate::messages::ActuatorMotors::new(crate::messages::Stamp::default(), &[0.0; 4], true);
        assert_eq!(
            runner.apply(n, &cmd).err().map(|e| e.to_string()),
            Some(no_vehicle.to_string())
        );
        assert!(runner.frame(n - 1).is_some() && runner.apply(n - 1, &cmd).is_ok());
        assert!(make_estimator(EstimatorKind::Ekf, &world, n - 1).is_ok());
        assert!(make_controller(ControllerKind::Mission, &world, n - 1).is_ok());
    }
}
