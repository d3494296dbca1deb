//! The world file as written (TOML, serde, unknown keys rejected). Units are in the field
//! docs; `worlds/*.toml` show every section with comments. `compile` turns this into the
//! immutable [`super::WorldModel`].

use serde::Deserialize;

use crate::math::STANDARD_GRAVITY;
use crate::model::ModelOverrides;
use crate::sensors::SensorsSection;

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WorldFile {
    #[serde(default)]
    pub physics: PhysicsSection,
    #[serde(default)]
    pub scenario: ScenarioSection,
    #[serde(default)]
    pub ground: GroundSection,
    #[serde(default)]
    pub wind: WindSection,
    #[serde(default)]
    pub obstacles: Vec<ObstacleSection>,
    #[serde(default)]
    pub vehicles: Vec<VehicleSection>,
    #[serde(default)]
    pub events: Vec<EventSection>,
    #[serde(default)]
    pub sitl: SitlSection,
}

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

#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WindSection {
    /// Constant wind, world ENU, m/s (the velocity of the air). Default 0.
    #[serde(default)]
    pub velocity: [f64; 3],
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObstacleSection {
    /// Unique name; contact events and scripted events refer to it.
    pub name: String,
    pub shape: ShapeSection,
    /// Position of the shape's centre, world ENU, m.
    #[serde(default)]
    pub position: [f64; 3],
    /// Orientation, URDF roll-pitch-yaw, rad.
    #[serde(default)]
    pub rpy: [f64; 3],
    #[serde(default = "default_friction")]
    pub friction: f64,
    #[serde(default)]
    pub restitution: f64,
}

/// Obstacle geometry; cylinders and capsules stand along local z.
#[derive(Debug, Clone, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum ShapeSection {
    /// Full extents x, y, z, m.
    Box {
        size: [f64; 3],
    },
    Sphere {
        radius: f64,
    },
    /// Full length along z, m.
    Cylinder {
        radius: f64,
        length: f64,
    },
    /// Length of the cylindrical part along z, m.
    Capsule {
        radius: f64,
        length: f64,
    },
    /// OBJ or STL file relative to the world file, scaled per axis.
    Mesh {
        file: String,
        #[serde(default = "unit_scale")]
        scale: [f64; 3],
    },
}

fn unit_scale() -> [f64; 3] {
    [1.0; 3]
}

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
    #[serde(default)]
    pub overrides: ModelOverrides,
    /// Differences of the flying vehicle from the model the estimator and controller are given
    /// (model-mismatch studies): applied to the physics only, after `overrides`.
    #[serde(default)]
    pub mismatch: ModelOverrides,
    /// Sensor preset and overrides (see `sensors::config`).
    #[serde(default)]
    pub sensors: SensorsSection,
    /// What the controller's flight modes do (see `world::mission`).
    #[serde(default)]
    pub mission: super::mission::MissionSection,
    /// How an external autopilot drives the rotors (see `world::autopilot`).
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
        t: f64,
        velocity: [f64; 3],
        duration: f64,
        #[serde(default)]
        profile: GustProfile,
    },
    /// Sets the constant wind to `velocity` (m/s, ENU) from `t` on.
    SetWind { t: f64, velocity: [f64; 3] },
    /// External force (N, world ENU) at the vehicle's centre of mass for `duration` s.
    Push {
        t: f64,
        vehicle: String,
        force: [f64; 3],
        duration: f64,
    },
    /// Rotor `rotor` (motor number, 0-based) loses power: its command is forced to 0.
    MotorFailure { t: f64, vehicle: String, rotor: usize },
    /// Moves an obstacle to `position`/`rpy` over `duration` s (0: at once), linearly.
    MoveObstacle {
        t: f64,
        obstacle: String,
        position: [f64; 3],
        #[serde(default)]
        rpy: [f64; 3],
        #[serde(default)]
        duration: f64,
    },
}

#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GustProfile {
    #[default]
    Step,
    OneMinusCosine,
}
