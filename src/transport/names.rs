//! Names of everything on the bus, in one place.
//!
//! Service names are `rotorsim/<instance>/<vehicle>/<topic>`. An instance is one run; its id
//! comes from `--instance` or `ROTORSIM_INSTANCE` (sitl generates one), and it also selects the
//! iceoryx2 prefix and root directory, so parallel runs and tests never see each other.

/// Environment variable that sets the instance id when `--instance` is not given.
pub const INSTANCE_ENV: &str = "ROTORSIM_INSTANCE";

/// The scope (in place of a vehicle name) of the world's own services: `wake_world`, which
/// every controller notifies, and `observer_ack`.
pub const WORLD_SCOPE: &str = "_world";

/// Topics of one vehicle (pub/sub services).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Topic {
    /// `clock`: the world's [`Clock`](crate::messages::Clock), the tick a lockstep step is at.
    Clock,
    /// `vehicle_imu`: the IMU interval ([`VehicleImu`](crate::messages::VehicleImu)), world →
    /// estimator.
    Imu,
    /// `sensor_baro`: barometer ([`SensorBaro`](crate::messages::SensorBaro)), world → estimator.
    Baro,
    /// `sensor_mag`: magnetometer ([`SensorMag`](crate::messages::SensorMag)), world → estimator.
    Mag,
    /// `sensor_gps`: GPS fix ([`SensorGps`](crate::messages::SensorGps)), world → estimator.
    Gps,
    /// `distance_sensor`: rangefinder ([`SensorRange`](crate::messages::SensorRange)), world →
    /// estimator.
    Range,
    /// `esc_status`: measured rotor speeds ([`EscStatus`](crate::messages::EscStatus)), world →
    /// estimator.
    Esc,
    /// `vehicle_odometry`: ground truth ([`VehicleOdometry`](crate::messages::VehicleOdometry)),
    /// world → estimator (for the ground-truth estimator) and observers.
    Odometry,
    /// `vehicle_state_estimate`: the estimate
    /// ([`VehicleStateEstimate`](crate::messages::VehicleStateEstimate)), estimator → controller
    /// and world (which records it).
    Estimate,
    /// `actuator_motors`: rotor speed commands
    /// ([`ActuatorMotors`](crate::messages::ActuatorMotors)), controller → world.
    Motors,
    /// `flight_phase`: the controller's phase ([`FlightPhase`](crate::messages::FlightPhase)),
    /// controller → world (for the log).
    Phase,
    /// Lossless observers' acknowledgements (world scope: `_world/observer_ack`).
    ObserverAck,
}

impl Topic {
    /// The leaf of the service name, `rotorsim/<instance>/<vehicle>/<leaf>`; also the MCAP topic.
    pub fn name(self) -> &'static str {
        match self {
            Topic::Clock => "clock",
            Topic::Imu => "vehicle_imu",
            Topic::Baro => "sensor_baro",
            Topic::Mag => "sensor_mag",
            Topic::Gps => "sensor_gps",
            Topic::Range => "distance_sensor",
            Topic::Esc => "esc_status",
            Topic::Odometry => "vehicle_odometry",
            Topic::Estimate => "vehicle_state_estimate",
            Topic::Motors => "actuator_motors",
            Topic::Phase => "flight_phase",
            Topic::ObserverAck => "observer_ack",
        }
    }
}

/// Wake-up events of the lockstep chain world → estimator → controller → world.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Wake {
    /// The world has published a tick's sensors.
    Estimator,
    /// The estimator has published a tick's estimate.
    Controller,
    /// A controller has published a tick's command.
    World,
}

impl Wake {
    /// The leaf of the event service's name, `rotorsim/<instance>/<vehicle>/<leaf>`.
    pub fn name(self) -> &'static str {
        match self {
            Wake::Estimator => "wake_estimator",
            Wake::Controller => "wake_controller",
            Wake::World => "wake_world",
        }
    }
}

/// An instance id that cannot name a run.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("instance id {0:?}: use 1–24 letters, digits, '-' or '_'")]
pub struct InstanceIdError(pub String);

/// Which run a process belongs to.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Instance {
    /// The id: 1–24 ASCII letters, digits, '-' or '_' (checked by [`Instance::new`]).
    pub id: String,
}

impl Instance {
    /// An instance id: letters, digits, '-' and '_', at most 24 characters.
    pub fn new(id: &str) -> Result<Instance, InstanceIdError> {
        if id.is_empty() || id.len() > 24 || !id.chars().all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_') {
            return Err(InstanceIdError(id.to_string()));
        }
        Ok(Instance { id: id.to_string() })
    }

    /// From `--instance`, else `ROTORSIM_INSTANCE`, else "default".
    pub fn from_arg_or_env(arg: Option<&str>) -> Result<Instance, InstanceIdError> {
        match arg {
            Some(a) => Instance::new(a),
            None => Instance::new(&std::env::var(INSTANCE_ENV).unwrap_or_else(|_| "default".into())),
        }
    }

    /// A fresh id for a run of this process.
    pub fn unique() -> Instance {
        let nanos = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.subsec_nanos())
            .unwrap_or(0);
        Instance {
            id: format!("r{}x{:x}", std::process::id(), nanos & 0xffff),
        }
    }

    /// The full service name `rotorsim/<instance>/<vehicle>/<leaf>` (`vehicle` may be
    /// [`WORLD_SCOPE`]).
    pub fn service(&self, vehicle: &str, leaf: &str) -> String {
        format!("rotorsim/{}/{}/{}", self.id, vehicle, leaf)
    }

    /// iceoryx2 file prefix of this instance (short: segment names must fit 255 bytes).
    pub fn prefix(&self) -> String {
        format!("rs_{}_", self.id)
    }

    /// iceoryx2 root directory of this instance (absolute).
    pub fn root(&self) -> std::path::PathBuf {
        std::env::temp_dir().join("rotorsim-iox2").join(&self.id)
    }

    /// The iceoryx2 node name of a process: `role` (`world`, `estimator`, `controller`, …),
    /// followed by `-<vehicle>` for a per-vehicle process. A stalled peer's pid is looked up by
    /// it and a dead one is reported under it.
    pub fn node_name(role: &str, vehicle: Option<&str>) -> String {
        match vehicle {
            Some(v) => format!("{role}-{v}"),
            None => role.to_string(),
        }
    }
}
