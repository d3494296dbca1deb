//! World files → the immutable [`WorldModel`]: physics settings, ground, obstacles, vehicles
//! (models loaded, overrides applied) and scripted events converted to step indices.
//! Nothing here changes during a run.

mod autopilot;
mod builder;
mod compile;
mod error;
pub mod file;
mod mission;
mod spans;

pub use autopilot::{AutopilotConfig, AutopilotSection, ThrottleCurve, MAX_SERVO_CHANNELS};
pub use builder::WorldBuilder;
pub use error::{InvalidField, WorldError};
pub use file::WorldFile;
pub use mission::{FlipConfig, FlipSection, MissionConfig, MissionError, MissionSection};
pub use spans::Seg;

use std::path::{Path, PathBuf};

use crate::math::{Quat, Transform, Vec3};
use crate::model::VehicleModel;
use crate::sensors::SensorConfig;
use crate::shape::PlacedShape;
use crate::time::tick_seconds;
use file::GustProfile;

/// The ground plane.
#[derive(Debug, Clone, PartialEq)]
pub struct Ground {
    /// Height of the plane, world z, m.
    pub height: f64,
    /// Coulomb friction coefficient.
    pub friction: f64,
    /// Restitution in [0, 1].
    pub restitution: f64,
}

/// A static (or script-moved) obstacle.
#[derive(Debug, Clone, PartialEq)]
pub struct Obstacle {
    /// Name, shape and pose in the world.
    pub shape: PlacedShape,
    /// Coulomb friction coefficient.
    pub friction: f64,
    /// Restitution in [0, 1].
    pub restitution: f64,
    /// Some scripted event moves it (so the physics makes it kinematic instead of fixed); set
    /// when the world is built, from its events.
    pub movable: bool,
}

/// A vehicle placed in the world.
#[derive(Debug, Clone, PartialEq)]
pub struct VehicleSpec {
    /// Unique name (topics, logs, reports).
    pub name: String,
    /// The vehicle as simulated: the model with this world's overrides and mismatch applied.
    pub model: VehicleModel,
    /// The vehicle as the estimator and controller know it: overrides without the mismatch.
    pub nominal: VehicleModel,
    /// Initial pose of the base link in the world.
    pub pose: Transform,
    /// Initial velocity of the base link origin, world, m/s.
    pub velocity_w: Vec3,
    /// Initial body rates, FLU, rad/s.
    pub omega_b: Vec3,
    /// Initial rotor speeds and commands, motor order, rad/s.
    pub rotor_speeds: Vec<f64>,
    /// Sensor suite (rates, noise, ranges).
    pub sensors: SensorConfig,
    /// What the mission controller flies.
    pub mission: mission::MissionConfig,
    /// How an external autopilot's servo outputs drive the rotors (`rotorsim ardupilot`).
    pub autopilot: autopilot::AutopilotConfig,
}

/// Why a vehicle spec cannot be simulated: the field (below `vehicles[i]`) and why.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{field}: {message}")]
pub struct SpecError {
    /// The field, e.g. `rotor_speeds`.
    pub field: &'static str,
    /// Why it is refused.
    pub message: String,
}

/// A scripted event at a physics step.
#[derive(Debug, Clone, PartialEq)]
pub struct ScheduledEvent {
    /// Physics step at which it happens.
    pub tick: u64,
    /// What happens.
    pub kind: EventKind,
}

/// What a scripted event does. Vehicles, rotors and obstacles are indices into the world's.
#[derive(Debug, Clone, PartialEq)]
pub enum EventKind {
    /// A gust: the wind changes by `delta_w` (m/s, world) following `profile` until `end_tick`.
    Gust {
        /// Peak wind added on top of the constant wind, m/s, world ENU.
        delta_w: Vec3,
        /// Physics step at which the gust is over (exclusive).
        end_tick: u64,
        /// How the added wind varies between the event's tick and `end_tick`.
        profile: GustProfile,
    },
    /// The constant wind becomes `wind_w` (m/s, world).
    SetWind {
        /// The new constant wind, m/s, world ENU.
        wind_w: Vec3,
    },
    /// A force `force_w` (N, world) on a vehicle's centre of mass until `end_tick`.
    Push {
        /// Index of the pushed vehicle in [`WorldModel::vehicles`].
        vehicle: usize,
        /// The force, N, world ENU, constant while the push lasts.
        force_w: Vec3,
        /// Physics step at which the push stops (exclusive).
        end_tick: u64,
    },
    /// A rotor stops for good.
    MotorFailure {
        /// Index of the vehicle in [`WorldModel::vehicles`].
        vehicle: usize,
        /// Index of the rotor in that vehicle's motor order.
        rotor: usize,
    },
    /// An obstacle moves to `target`, arriving at `end_tick`.
    MoveObstacle {
        /// Index of the obstacle in [`WorldModel::obstacles`] (one declared movable).
        obstacle: usize,
        /// Pose it arrives at, world frame; the way there is linear in position and
        /// spherical-linear in attitude from where it is when the event fires.
        target: Transform,
        /// Physics step at which it arrives.
        end_tick: u64,
    },
}

/// SITL settings: the control (lockstep) period and the command timeout.
#[derive(Debug, Clone, PartialEq)]
pub struct SitlSettings {
    /// Physics steps per control tick.
    pub control_steps: u64,
    /// Wall-clock limit for a motor command, s.
    pub command_timeout_s: f64,
}

/// A validated world: built from a file ([`WorldModel::load`]) or in code
/// ([`WorldModel::builder`]), read through accessors, never changed afterwards. To make a
/// variation (another seed, a model mismatch), go back to a builder with
/// [`WorldModel::to_builder`]: it validates again.
#[derive(Debug, Clone, PartialEq)]
pub struct WorldModel {
    source: PathBuf,
    name: String,
    description: String,
    dt_ns: u64,
    dt_s: f64,
    gravity_w: Vec3,
    seed: u64,
    duration_ticks: u64,
    ground: Option<Ground>,
    wind_w: Vec3,
    obstacles: Vec<Obstacle>,
    vehicles: Vec<VehicleSpec>,
    events: Vec<ScheduledEvent>,
    sitl: SitlSettings,
}

impl WorldModel {
    /// Loads and validates a world file; vehicle model paths are relative to it.
    pub fn load(path: &Path) -> Result<WorldModel, WorldError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| WorldError::Io {
            file: file.clone(),
            source,
        })?;
        Self::from_str(&text, path)
    }

    /// Same as [`WorldModel::load`] for text in memory; `path` names it and anchors relative paths.
    pub fn from_str(text: &str, path: &Path) -> Result<WorldModel, WorldError> {
        compile::compile(text, path)
    }

    /// A world built in code, starting from a ground plane and nothing else (see
    /// [`WorldBuilder`]).
    pub fn builder(name: &str, dt_s: f64) -> Result<WorldBuilder, WorldError> {
        WorldBuilder::new(name, dt_s)
    }

    /// A builder holding this world, to make a validated variation of it.
    pub fn to_builder(&self) -> WorldBuilder {
        WorldBuilder::from_world(self.clone())
    }

    /// The file this world came from (`<name>` for a world built in code).
    pub fn source(&self) -> &Path {
        &self.source
    }

    /// Scenario name (names the run directory).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// One line on what happens in the scenario.
    pub fn description(&self) -> &str {
        &self.description
    }

    /// Physics step, ns.
    pub fn dt_ns(&self) -> u64 {
        self.dt_ns
    }

    /// Physics step, s (exactly `dt_ns` · 1e-9).
    pub fn dt_s(&self) -> f64 {
        self.dt_s
    }

    /// Gravity, world ENU, m/s² (points down).
    pub fn gravity_w(&self) -> Vec3 {
        self.gravity_w
    }

    /// Seed of every random process (sensor noise, biases).
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// Scenario length in physics steps.
    pub fn duration_ticks(&self) -> u64 {
        self.duration_ticks
    }

    /// Scenario length, s.
    pub fn duration_s(&self) -> f64 {
        tick_seconds(self.dt_ns, self.duration_ticks)
    }

    /// The ground plane, if the world has one.
    pub fn ground(&self) -> Option<&Ground> {
        self.ground.as_ref()
    }

    /// Constant wind at the start, world ENU, m/s.
    pub fn wind_w(&self) -> Vec3 {
        self.wind_w
    }

    /// Obstacles, in file order (events refer to them by index).
    pub fn obstacles(&self) -> &[Obstacle] {
        &self.obstacles
    }

    /// Vehicles, in file order (everything refers to them by index).
    pub fn vehicles(&self) -> &[VehicleSpec] {
        &self.vehicles
    }

    /// Scripted events, sorted by tick (same-tick events keep file order).
    pub fn events(&self) -> &[ScheduledEvent] {
        &self.events
    }

    /// Lockstep settings.
    pub fn sitl(&self) -> &SitlSettings {
        &self.sitl
    }

    /// Index of the vehicle named `name`.
    pub fn vehicle_index(&self, name: &str) -> Option<usize> {
        self.vehicles.iter().position(|v| v.name == name)
    }

    /// Control period, ns.
    pub fn control_period_ns(&self) -> u64 {
        self.dt_ns * self.sitl.control_steps
    }
}

impl VehicleSpec {
    /// A vehicle at `position` (upright, at rest) with rotors at hover speed when `hover`.
    pub fn new(name: &str, model: VehicleModel, position: Vec3, gravity: f64, hover: bool) -> VehicleSpec {
        let w = if hover { model.hover_speed(gravity) } else { 0.0 };
        VehicleSpec {
            name: name.to_string(),
            rotor_speeds: vec![w; model.rotors.len()],
            nominal: model.clone(),
            model,
            pose: Transform {
                rotation: Quat::identity(),
                translation: position,
            },
            velocity_w: Vec3::zeros(),
            omega_b: Vec3::zeros(),
            sensors: SensorConfig::default(),
            mission: mission::MissionConfig::default(),
            autopilot: autopilot::AutopilotConfig::default(),
        }
    }

    /// Checks that the spec can be simulated: the start rotor speeds match the rotor table and
    /// lie within [0, ω_max], pose and velocities are finite. Returns the field and why.
    pub fn validate(&self) -> Result<(), SpecError> {
        let rotors = self.model.rotors.len();
        if self.rotor_speeds.len() != rotors {
            return Err(SpecError {
                field: "rotor_speeds",
                message: format!("{} values for {rotors} rotors", self.rotor_speeds.len()),
            });
        }
        for (i, (&w, r)) in self.rotor_speeds.iter().zip(&self.model.rotors).enumerate() {
            if !(w.is_finite() && (0.0..=r.max_speed_rad_s).contains(&w)) {
                return Err(SpecError {
                    field: "rotor_speeds",
                    message: format!("rotor {i}: {w} rad/s is not within [0, {}]", r.max_speed_rad_s),
                });
            }
        }
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        if !(finite(self.pose.translation.as_slice()) && finite(self.pose.rotation.coords.as_slice())) {
            return Err(SpecError {
                field: "position",
                message: "must be finite".into(),
            });
        }
        if !finite(self.velocity_w.as_slice()) {
            return Err(SpecError {
                field: "velocity",
                message: "must be finite".into(),
            });
        }
        if !finite(self.omega_b.as_slice()) {
            return Err(SpecError {
                field: "angular_velocity",
                message: "must be finite".into(),
            });
        }
        if self.model.rotors.len() != self.nominal.rotors.len() {
            return Err(SpecError {
                field: "model",
                message: "the simulated and nominal models must have the same rotors".into(),
            });
        }
        if rotors > crate::messages::MAX_ROTORS {
            return Err(SpecError {
                field: "model",
                message: format!(
                    "{rotors} rotors: the messages carry at most {}",
                    crate::messages::MAX_ROTORS
                ),
            });
        }
        Ok(())
    }
}
