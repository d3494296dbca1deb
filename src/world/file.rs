//! The world file as written (TOML, serde, unknown keys rejected). Units are in the field
//! docs; `worlds/*.toml` show every section with comments. `compile` turns this into the
//! immutable [`super::WorldModel`].

use serde::Deserialize;

use crate::math::STANDARD_GRAVITY;
use crate::model::ModelOverrides;
use crate::sensors::SensorsSection;

/// A world file as parsed, before validation: every section, each defaulted when absent.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WorldFile {
    /// `[physics]`: step, gravity and seed.
    #[serde(default)]
    pub physics: PhysicsSection,
    /// `[scenario]`: name, description and duration.
    #[serde(default)]
    pub scenario: ScenarioSection,
    /// `[ground]`: the flat ground.
    #[serde(default)]
    pub ground: GroundSection,
    /// `[wind]`: the constant wind.
    #[serde(default)]
    pub wind: WindSection,
    /// `[[obstacles]]`: fixed (or scripted-moving) colliders.
    #[serde(default)]
    pub obstacles: Vec<ObstacleSection>,
    /// `[[vehicles]]`: the simulated multirotors.
    #[serde(default)]
    pub vehicles: Vec<VehicleSection>,
    /// `[[events]]`: scripted disturbances.
    #[serde(default)]
    pub events: Vec<EventSection>,
    /// `[sitl]`: lockstep rate and command timeout.
    #[serde(default)]
    pub sitl: SitlSection,
}

/// `[sitl]`: how the world steps the estimator and controller in lockstep.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SitlSection {
    /// Control (lockstep) rate, Hz; divides the physics rate. Default 250.
    #[serde(default = "default_control_rate")]
    pub control_rate: f64,
    /// Wall time the world waits for a motor command before it declares the controller late
    /// or dead, s. Default 1.
    #[serde(default = "default_command_timeout")]
    pub command_timeout: f64,
}

impl Default for SitlSection {
    fn default() -> Self {
        SitlSection {
            control_rate: default_control_rate(),
            command_timeout: default_command_timeout(),
        }
    }
}

fn default_control_rate() -> f64 {
    250.0
}
fn default_command_timeout() -> f64 {
    1.0
}

/// `[physics]`: physics step, gravity and master seed.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PhysicsSection {
    /// Physics step, s; must be a whole number of nanoseconds. Default 0.001.
    #[serde(default = "default_dt")]
    pub dt: f64,
    /// Gravity, world ENU, m/s². Default [0, 0, −9.80665].
    #[serde(default = "default_gravity")]
    pub gravity: [f64; 3],
    /// Master seed of every random stream. Default 0.
    #[serde(default)]
    pub seed: u64,
}

impl Default for PhysicsSection {
    fn default() -> Self {
        PhysicsSection {
            dt: default_dt(),
            gravity: default_gravity(),
            seed: 0,
        }
    }
}

fn default_dt() -> f64 {
    0.001
}
fn default_gravity() -> [f64; 3] {
    [0.0, 0.0, -STANDARD_GRAVITY]
}

/// `[scenario]`: what the run is called and how long it lasts.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioSection {
    /// Short name used for run directories. Default: the file stem.
    pub name: Option<String>,
    /// What the scenario shows (free text).
    pub description: Option<String>,
    /// Simulated time, s. Default 10.
    pub duration: Option<f64>,
}

/// `[ground]`: the flat ground half-space.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GroundSection {
    /// A ground half-space exists. Default true.
    #[serde(default = "yes")]
    pub enabled: bool,
    /// Ground height, m (world z). Default 0.
    #[serde(default)]
    pub height: f64,
    /// Coulomb friction coefficient. Default 0.8.
    #[serde(default = "default_friction")]
    pub friction: f64,
    /// Restitution 0..1. Default 0.
    #[serde(default)]
    pub restitution: f64,
}

impl Default for GroundSection {
    fn default() -> Self {
        GroundSection {
            enabled: true,
            height: 0.0,
            friction: default_friction(),
            restitution: 0.0,
        }
    }
}

fn yes() -> bool {
    true
}
fn default_friction() -> f64 {
    0.8
}

/// `[wind]`: the constant wind before any scripted event.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WindSection {
    /// Constant wind, world ENU, m/s (the velocity of the air). Default 0.
    #[serde(default)]
    pub velocity: [f64; 3],
}

/// One `[[obstacles]]` entry: a fixed collider with a shape, pose and contact material.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObstacleSection {
    /// Unique name; contact events and scripted events refer to it.
    pub name: String,
    /// Geometry of the collider.
    pub shape: ShapeSection,
    /// Position of the shape's centre, world ENU, m.
    #[serde(default)]
    pub position: [f64; 3],
    /// Orientation, URDF roll-pitch-yaw, rad.
    #[serde(default)]
    pub rpy: [f64; 3],
    /// Coulomb friction coefficient. Default 0.8.
    #[serde(default = "default_friction")]
    pub friction: f64,
    /// Restitution 0..1. Default 0.
    #[serde(default)]
    pub restitution: f64,
}

/// Obstacle geometry; cylinders and capsules stand along local z.
#[derive(Debug, Clone, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum ShapeSection {
    /// Full extents x, y, z, m.
    Box {
        /// Full extents along x, y, z, m.
        size: [f64; 3],
    },
    /// A sphere about the obstacle's position.
    Sphere {
        /// Radius, m.
        radius: f64,
    },
    /// Full length along z, m.
    Cylinder {
        /// Radius, m.
        radius: f64,
        /// Full length along z, m.
        length: f64,
    },
    /// Length of the cylindrical part along z, m.
    Capsule {
        /// Radius of the cylinder and its hemispherical caps, m.
        radius: f64,
        /// Length of the cylindrical part along z, m (the caps add a radius at each end).
        length: f64,
    },
    /// OBJ or STL file relative to the world file, scaled per axis.
    Mesh {
        /// Mesh file (`.obj` or `.stl`), relative to the world file.
        file: String,
        /// Scale per axis applied to the vertices. Default [1, 1, 1].
        #[serde(default = "unit_scale")]
        scale: [f64; 3],
    },
}

fn unit_scale() -> [f64; 3] {
    [1.0; 3]
}

/// One `[[vehicles]]` entry: the model file, initial state, overrides, sensors, mission and autopilot.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VehicleSection {
    /// Unique name; topics and events refer to it.
    pub name: String,
    /// URDF file relative to the world file.
    pub model: String,
    /// Base link origin at start, world ENU, m.
    #[serde(default)]
    pub position: [f64; 3],
    /// Initial orientation, roll-pitch-yaw, rad (yaw 0 faces east).
    #[serde(default)]
    pub rpy: [f64; 3],
    /// Initial velocity of the base link origin, world ENU, m/s.
    #[serde(default)]
    pub velocity: [f64; 3],
    /// Initial body rates, FLU, rad/s.
    #[serde(default)]
    pub angular_velocity: [f64; 3],
    /// Start with every rotor at the hover speed (and commanded to it). Default false.
    #[serde(default)]
    pub hover: bool,
    /// Initial rotor speeds in motor order, rad/s (instead of `hover`).
    pub rotor_speeds: Option<Vec<f64>>,
    /// Replacements of the URDF's values for this world (`[vehicles.overrides]`).
    #[serde(default)]
    pub overrides: ModelOverrides,
    /// Differences of the flying vehicle from the model the estimator and controller are given
    /// (model-mismatch studies): applied to the physics only, after `overrides`.
    #[serde(default)]
    pub mismatch: ModelOverrides,
    /// Sensor preset and overrides (see `sensors::config`).
    #[serde(default)]
    pub sensors: SensorsSection,
    /// What the controller's flight modes do (see [`MissionSection`](super::MissionSection)).
    #[serde(default)]
    pub mission: super::mission::MissionSection,
    /// How an external autopilot drives the rotors (see [`AutopilotSection`](super::AutopilotSection)).
    #[serde(default)]
    pub autopilot: super::autopilot::AutopilotSection,
}

/// Scripted events at given times (s). Each applies at the first physics step at or after `t`.
#[derive(Debug, Clone, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum EventSection {
    /// Adds `velocity` (m/s, ENU) to the wind for `duration` s; `profile` "step" (default) or
    /// "one_minus_cosine" (v/2 (1 − cos 2πτ/T), the standard discrete gust).
    Gust {
        /// Start time, s.
        t: f64,
        /// Added wind velocity (peak, for "one_minus_cosine"), world ENU, m/s.
        velocity: [f64; 3],
        /// Duration, s.
        duration: f64,
        /// Shape of the gust in time.
        #[serde(default)]
        profile: GustProfile,
    },
    /// Sets the constant wind to `velocity` (m/s, ENU) from `t` on.
    SetWind {
        /// Start time, s.
        t: f64,
        /// New constant wind, world ENU, m/s.
        velocity: [f64; 3],
    },
    /// External force (N, world ENU) at the vehicle's centre of mass for `duration` s.
    Push {
        /// Start time, s.
        t: f64,
        /// Name of the vehicle pushed.
        vehicle: String,
        /// Force, world ENU, N.
        force: [f64; 3],
        /// Duration, s.
        duration: f64,
    },
    /// Rotor `rotor` (motor number, 0-based) loses power: its command is forced to 0.
    MotorFailure {
        /// Time of the failure, s.
        t: f64,
        /// Name of the vehicle.
        vehicle: String,
        /// Motor number of the failed rotor.
        rotor: usize,
    },
    /// Moves an obstacle to `position`/`rpy` over `duration` s (0: at once), linearly.
    MoveObstacle {
        /// Start time, s.
        t: f64,
        /// Name of the obstacle.
        obstacle: String,
        /// Target position of the shape's centre, world ENU, m.
        position: [f64; 3],
        /// Target orientation, URDF roll-pitch-yaw, rad (slerped on the way).
        #[serde(default)]
        rpy: [f64; 3],
        /// Time to get there, s (0: at once).
        #[serde(default)]
        duration: f64,
    },
}

/// Time profile of a gust event.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GustProfile {
    /// The full velocity for the whole duration (the default).
    #[default]
    Step,
    /// v/2 (1 − cos 2πτ/T): rises from 0 to v at mid-duration and back to 0.
    OneMinusCosine,
}
