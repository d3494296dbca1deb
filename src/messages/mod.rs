//! Every message that crosses a process boundary, in one file. All are `#[repr(C)]`, fixed
//! size, without pointers, and start with a [`Stamp`] (control tick and simulation time), so a
//! process written in C, C++ or Python (iceoryx2's bindings) can use them; `docs/messages.md`
//! lists each field with type, unit and frame. Names follow PX4 uORB where one fits.
//!
//! Fields are ordered by size (8-byte fields first, 4-byte fields in pairs) so there is no
//! hidden padding. Frames: world ENU, body FLU; quaternions w, x, y, z (body → world).

mod contract;
mod layout;

pub use layout::layout_markdown;

use iceoryx2::prelude::ZeroCopySend;
use serde::Serialize;

/// Rotor slots in the motor messages (vehicles have 2..=8 rotors).
pub const MAX_ROTORS: usize = 8;

/// Control tick and simulation time of a message.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, ZeroCopySend, Serialize)]
#[repr(C)]
pub struct Stamp {
    /// Control tick k (time = k · control period).
    pub tick: u64,
    /// Simulation time, ns.
    pub time_ns: u64,
}

/// Bits of [`Clock::sensors`]: which sensor messages were published for this tick.
pub mod sensor_bits {
    /// A [`VehicleImu`](super::VehicleImu) was published.
    pub const IMU: u32 = 1;
    /// A [`SensorBaro`](super::SensorBaro) was published.
    pub const BARO: u32 = 2;
    /// A [`SensorMag`](super::SensorMag) was published.
    pub const MAG: u32 = 4;
    /// A [`SensorGps`](super::SensorGps) was published (a fix became due after its delay).
    pub const GPS: u32 = 8;
    /// A [`SensorRange`](super::SensorRange) was published.
    pub const RANGE: u32 = 16;
    /// An [`EscStatus`](super::EscStatus) was published.
    pub const ESC: u32 = 32;
    /// The [`VehicleOdometry`](super::VehicleOdometry) (ground truth) was published: every tick.
    pub const ODOMETRY: u32 = 64;
}

/// Bits of [`Clock::flags`].
pub mod clock_flags {
    /// The scenario is over: processes finish their last message and exit.
    pub const END: u32 = 1;
}

/// Lockstep clock: the world has published every sensor message of the interval ending at
/// this tick and waits for the motor command stamped with it.
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend, Serialize)]
#[type_name("rotorsim::Clock")]
#[repr(C)]
pub struct Clock {
    /// The tick now published: every other message of this tick carries the same stamp.
    pub stamp: Stamp,
    /// Physics step, ns.
    pub physics_dt_ns: u64,
    /// Control period, ns.
    pub control_period_ns: u64,
    /// [`sensor_bits`] of the messages published for this tick.
    pub sensors: u32,
    /// [`clock_flags`].
    pub flags: u32,
}

/// IMU integrals over the control interval, like PX4's `vehicle_imu`, plus the last raw sample.
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend, Serialize)]
#[type_name("rotorsim::VehicleImu")]
#[repr(C)]
pub struct VehicleImu {
    /// The control tick whose interval these integrals cover (ending at its time).
    pub stamp: Stamp,
    /// Time of the last sample integrated, ns.
    pub timestamp_sample_ns: u64,
    /// Length of the integration interval, ns.
    pub integral_dt_ns: u64,
    /// ∫ gyro dt over the interval, body FLU, rad.
    pub delta_angle_rad: [f64; 3],
    /// ∫ specific force dt over the interval, body FLU, m/s.
    pub delta_velocity_m_s: [f64; 3],
    /// Last gyro sample, body FLU, rad/s.
    pub gyro_rad_s: [f64; 3],
    /// Last accelerometer sample (specific force: +9.81 up at rest), body FLU, m/s².
    pub accel_m_s2: [f64; 3],
    /// Samples integrated.
    pub samples: u32,
    /// Axes that hit the range limit during the interval: bits 0–2 accel x y z, 3–5 gyro x y z.
    pub clipping: u32,
}

/// Barometer, like PX4's `sensor_baro`.
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend, Serialize)]
#[type_name("rotorsim::SensorBaro")]
#[repr(C)]
pub struct SensorBaro {
    /// The control tick at which it was published.
    pub stamp: Stamp,
    /// When the pressure was sampled, simulation time, ns.
    pub timestamp_sample_ns: u64,
    /// Static pressure, Pa.
    pub pressure_pa: f64,
    /// Air temperature, °C.
    pub temperature_c: f64,
}

/// Magnetometer, like PX4's `sensor_mag` (Gauss, body FLU).
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend, Serialize)]
#[type_name("rotorsim::SensorMag")]
#[repr(C)]
pub struct SensorMag {
    /// The control tick at which it was published.
    pub stamp: Stamp,
    /// When the field was sampled, simulation time, ns.
    pub timestamp_sample_ns: u64,
    /// Magnetic field, body FLU, Gauss.
    pub field_gauss: [f64; 3],
}

/// GNSS fix, like PX4's `sensor_gps` (velocity in ENU here).
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend, Serialize)]
#[type_name("rotorsim::SensorGps")]
#[repr(C)]
pub struct SensorGps {
    /// The control tick at which it was published (its delay after `timestamp_sample_ns`).
    pub stamp: Stamp,
    /// When the fix was measured (the message arrives `delay` later), ns.
    pub timestamp_sample_ns: u64,
    /// WGS84 latitude, deg.
    pub latitude_deg: f64,
    /// WGS84 longitude, deg.
    pub longitude_deg: f64,
    /// Altitude above mean sea level, m.
    pub altitude_m: f64,
    /// Velocity, world ENU, m/s.
    pub velocity_enu_m_s: [f64; 3],
    /// Horizontal position accuracy (1σ), m.
    pub eph_m: f64,
    /// Vertical position accuracy (1σ), m.
    pub epv_m: f64,
    /// Speed accuracy (1σ), m/s.
    pub speed_accuracy_m_s: f64,
    /// 3 = 3D fix.
    pub fix_type: u32,
    /// Satellites used in the fix (reported, not modelled: estimators should gate on the
    /// accuracies).
    pub satellites_used: u32,
}

/// Distance sensor (rangefinder), like PX4's `distance_sensor`.
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend, Serialize)]
#[type_name("rotorsim::SensorRange")]
#[repr(C)]
pub struct SensorRange {
    /// The control tick at which it was published.
    pub stamp: Stamp,
    /// When the distance was measured, simulation time, ns.
    pub timestamp_sample_ns: u64,
    /// Measured distance along the sensor's ray, m (meaningful when `signal_quality` > 0).
    pub distance_m: f64,
    /// Shortest distance the sensor reports, m.
    pub min_distance_m: f64,
    /// Longest distance the sensor reports, m; beyond it `signal_quality` is 0.
    pub max_distance_m: f64,
    /// 0: nothing within range; 100: valid.
    pub signal_quality: i32,
    /// Padding to a multiple of 8 bytes, always 0.
    pub _reserved: u32,
}

/// Rotor speeds as the ESCs report them, like PX4's `esc_status`.
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend, Serialize)]
#[type_name("rotorsim::EscStatus")]
#[repr(C)]
pub struct EscStatus {
    /// The control tick at which the speeds were read.
    pub stamp: Stamp,
    /// Rotor speeds, rad/s, motor order; slots past `count` are 0.
    pub rotor_speed_rad_s: [f64; MAX_ROTORS],
    /// Rotors of the vehicle (valid slots of `rotor_speed_rad_s`).
    pub count: u32,
    /// Bit i: rotor i has failed.
    pub failed: u32,
}

/// Ground truth of the vehicle (like PX4's `vehicle_odometry`, but ENU/FLU and exact).
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend, Serialize)]
#[type_name("rotorsim::VehicleOdometry")]
#[repr(C)]
pub struct VehicleOdometry {
    /// The control tick whose state this is (the true state at its time).
    pub stamp: Stamp,
    /// Base link origin, world ENU, m.
    pub position_m: [f64; 3],
    /// Velocity of the base link origin, world ENU, m/s.
    pub velocity_m_s: [f64; 3],
    /// Attitude body → world, w x y z.
    pub q_wxyz: [f64; 4],
    /// Body rates, FLU, rad/s.
    pub angular_velocity_rad_s: [f64; 3],
    /// Mean acceleration of the centre of mass over the last physics step, world ENU, m/s².
    pub acceleration_m_s2: [f64; 3],
}

/// Bits of [`VehicleStateEstimate::health`].
pub mod health_bits {
    /// The estimate is usable for control.
    pub const VALID: u32 = 1;
    /// Attitude aligned (initialised from accelerometer and magnetometer).
    pub const ALIGNED: u32 = 2;
    /// Innovations failed their gates recently; the estimate is degraded.
    pub const DEGRADED: u32 = 4;
    /// The filter was reset since the last message.
    pub const RESET: u32 = 8;
    /// Horizontal position is observed (GPS fused recently).
    pub const POSITION_AIDED: u32 = 16;
}

/// Which estimator produced a [`VehicleStateEstimate`].
pub mod estimate_source {
    /// The world's ground truth passed through (`--estimator ground-truth`).
    pub const GROUND_TRUTH: u32 = 0;
    /// rotorsim's error-state EKF (`--estimator ekf`).
    pub const EKF: u32 = 1;
    /// The IMU + barometer dead-reckoning baseline (`--estimator dead-reckoning`).
    pub const DEAD_RECKONING: u32 = 2;
    /// Any other value: an estimator of your own (evaluated against ground truth as "custom").
    pub const CUSTOM: u32 = 3;
}

/// The estimator's output, which the controller flies on.
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend, Serialize)]
#[type_name("rotorsim::VehicleStateEstimate")]
#[repr(C)]
pub struct VehicleStateEstimate {
    /// The tick of the sensor frame this estimate answers.
    pub stamp: Stamp,
    /// Base link origin, world ENU, m.
    pub position_m: [f64; 3],
    /// World ENU, m/s.
    pub velocity_m_s: [f64; 3],
    /// Attitude body → world, w x y z.
    pub q_wxyz: [f64; 4],
    /// Bias-corrected body rates, FLU, rad/s.
    pub angular_velocity_rad_s: [f64; 3],
    /// Estimated gyro bias (already removed from `angular_velocity_rad_s`), body FLU, rad/s.
    pub gyro_bias_rad_s: [f64; 3],
    /// Estimated accelerometer bias, body FLU, m/s².
    pub accel_bias_m_s2: [f64; 3],
    /// Error-state variances: position (3), velocity (3), attitude (3, rad²), gyro bias (3),
    /// accel bias (3).
    pub variance: [f64; 15],
    /// [`health_bits`].
    pub health: u32,
    /// [`estimate_source`].
    pub source: u32,
}

/// Bits of [`ActuatorMotors::flags`].
pub mod motor_flags {
    /// The motors are armed; without it the world commands every rotor to zero, whatever the
    /// commands say.
    pub const ARMED: u32 = 1;
}

/// Rotor speed commands, the controller's answer to a tick.
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend, Serialize)]
#[type_name("rotorsim::ActuatorMotors")]
#[repr(C)]
pub struct ActuatorMotors {
    /// The tick this command answers (the world waits for exactly this stamp).
    pub stamp: Stamp,
    /// Rotor speed commands, rad/s, motor order; slots past `count` are ignored.
    pub control_rad_s: [f64; MAX_ROTORS],
    /// Rotors commanded (valid slots of `control_rad_s`).
    pub count: u32,
    /// [`motor_flags`].
    pub flags: u32,
}

/// Phases of [`FlightPhase::phase`].
pub mod phase_ids {
    /// No rotorsim flight phase: a controller without phases, or an autopilot on a bridge.
    pub const IDLE: u32 = 0;
    /// Climbing to the mission's first altitude.
    pub const TAKEOFF: u32 = 1;
    /// Holding a position until settled (or, for `--controller hold`, for the whole run).
    pub const HOLD: u32 = 2;
    /// Flying to a waypoint ([`FlightPhase::waypoint`](super::FlightPhase::waypoint) says which).
    pub const WAYPOINT: u32 = 3;
    /// Holding upright and still for 0.5 s before a flip begins.
    pub const FLIP_PREPARE: u32 = 4;
    /// Rotating through the 360° roll.
    pub const FLIP: u32 = 5;
    /// After the rotation, until the vehicle is upright and holding again.
    pub const RECOVERY: u32 = 6;
    /// Descending to touchdown.
    pub const LAND: u32 = 7;
    /// On the ground with the motors off, for the rest of the run.
    pub const DISARMED: u32 = 8;

    /// The phase's name as the log and summary write it (`flip-prepare`, …; `unknown` for an id
    /// not listed here).
    pub fn name(id: u32) -> &'static str {
        match id {
            IDLE => "idle",
            TAKEOFF => "takeoff",
            HOLD => "hold",
            WAYPOINT => "waypoint",
            FLIP_PREPARE => "flip-prepare",
            FLIP => "flip",
            RECOVERY => "recovery",
            LAND => "land",
            DISARMED => "disarmed",
            _ => "unknown",
        }
    }
}

/// The controller's flight phase and its internals for a tick, published with the command.
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend, Serialize)]
#[type_name("rotorsim::FlightPhase")]
#[repr(C)]
pub struct FlightPhase {
    /// The tick of the command it accompanies.
    pub stamp: Stamp,
    /// Unwrapped roll accumulated since the flip began (estimate), rad.
    pub cumulative_roll_rad: f64,
    /// Adaptive gain of the flip (SPEC.md §7), 0 outside it.
    pub adaptive_gain: f64,
    /// Wall time of the trajectory optimiser's solve this tick, µs (0: none).
    pub solve_time_us: f64,
    /// Current position target, world ENU, m.
    pub target_m: [f64; 3],
    /// [`phase_ids`].
    pub phase: u32,
    /// Waypoint index while flying a mission.
    pub waypoint: u32,
    /// Optimiser iterations this tick.
    pub iterations: u32,
    /// Bit 0: a rotor command hit its limit.
    pub flags: u32,
}

/// A lossless observer's acknowledgement of a tick (`sitl --observers N --lossless`): it has
/// read everything of the tick it wants, and the world may publish the next one.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, ZeroCopySend, Serialize)]
#[type_name("rotorsim::ObserverAck")]
#[repr(C)]
pub struct ObserverAck {
    /// The tick acknowledged.
    pub stamp: Stamp,
    /// The observer's process id: the world counts each observer once per tick.
    pub pid: u32,
    /// Padding to a multiple of 8 bytes, always 0.
    pub _reserved: u32,
}

/// Everything the world publishes for one vehicle at one tick (at most one of each sensor).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct SensorFrame {
    /// The tick's clock ([`Clock::sensors`] says which of the options below are present).
    pub clock: Clock,
    /// The IMU interval ending at this tick, if the IMU published.
    pub imu: Option<VehicleImu>,
    /// A barometer sample, if one was due this tick.
    pub baro: Option<SensorBaro>,
    /// A magnetometer sample, if one was due this tick.
    pub mag: Option<SensorMag>,
    /// A GPS fix, if one arrived this tick (measured its delay earlier).
    pub gps: Option<SensorGps>,
    /// A rangefinder sample, if one was due this tick.
    pub range: Option<SensorRange>,
    /// The ESCs' rotor speeds, if reported this tick.
    pub esc: Option<EscStatus>,
    /// Ground truth at this tick (always present; estimators other than ground-truth must not
    /// use it).
    pub odometry: VehicleOdometry,
}

impl SensorFrame {
    /// [`sensor_bits`] of the sensors present.
    pub fn mask(&self) -> u32 {
        use sensor_bits::*;
        let mut m = ODOMETRY;
        for (present, bit) in [
            (self.imu.is_some(), IMU),
            (self.baro.is_some(), BARO),
            (self.mag.is_some(), MAG),
            (self.gps.is_some(), GPS),
            (self.range.is_some(), RANGE),
            (self.esc.is_some(), ESC),
        ] {
            if present {
                m |= bit;
            }
        }
        m
    }
}

impl VehicleOdometry {
    /// Base link origin, world ENU, m.
    pub fn position_w(&self) -> crate::math::Vec3 {
        self.position_m.into()
    }

    /// Velocity of the base link origin, world ENU, m/s.
    pub fn velocity_w(&self) -> crate::math::Vec3 {
        self.velocity_m_s.into()
    }

    /// Attitude, body → world.
    pub fn q_wb(&self) -> crate::math::Quat {
        crate::math::quat_from_wxyz(self.q_wxyz)
    }

    /// Body rates, FLU, rad/s.
    pub fn omega_b(&self) -> crate::math::Vec3 {
        self.angular_velocity_rad_s.into()
    }
}

impl VehicleStateEstimate {
    /// The estimate is usable for control ([`health_bits::VALID`]).
    pub fn is_valid(&self) -> bool {
        self.health & health_bits::VALID != 0
    }

    /// Base link origin, world ENU, m.
    pub fn position_w(&self) -> crate::math::Vec3 {
        self.position_m.into()
    }

    /// Velocity, world ENU, m/s.
    pub fn velocity_w(&self) -> crate::math::Vec3 {
        self.velocity_m_s.into()
    }

    /// Attitude, body → world.
    pub fn q_wb(&self) -> crate::math::Quat {
        crate::math::quat_from_wxyz(self.q_wxyz)
    }

    /// Bias-corrected body rates, FLU, rad/s.
    pub fn omega_b(&self) -> crate::math::Vec3 {
        self.angular_velocity_rad_s.into()
    }
}

impl ActuatorMotors {
    /// The commands as a slice of `count` values.
    pub fn commands(&self) -> &[f64] {
        &self.control_rad_s[..(self.count as usize).min(MAX_ROTORS)]
    }

    /// The command for tick `stamp`: `commands` (rad/s, motor order, at most [`MAX_ROTORS`];
    /// panics on more) with the [`motor_flags::ARMED`] bit set if `armed`.
    pub fn new(stamp: Stamp, commands: &[f64], armed: bool) -> Self {
        let mut control_rad_s = [0.0; MAX_ROTORS];
        control_rad_s[..commands.len()].copy_from_slice(commands);
        ActuatorMotors {
            stamp,
            control_rad_s,
            count: commands.len() as u32,
            flags: if armed { motor_flags::ARMED } else { 0 },
        }
    }
}
