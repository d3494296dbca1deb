//! The filter's settings, derived from the vehicle's sensor configuration (and, for drag
//! fusion, its aerodynamic model).

use super::filter::ProcessNoise;
use crate::math::Vec3;
use crate::model::VehicleModel;
use crate::sensors::Home;
use crate::sensors::SensorConfig;

/// Floors of the noise the filter assumes: it must also cover what the sensor model does not
/// (discretisation, unmodelled dynamics), so a perfect simulated sensor is not trusted blindly.
/// Accelerometer noise density, m/s²/√Hz.
const ACCEL_DENSITY_FLOOR: f64 = 1e-3;
/// Gyro noise density, rad/s/√Hz.
const GYRO_DENSITY_FLOOR: f64 = 1e-4;
/// Accelerometer bias random walk, m/s³/√Hz.
const ACCEL_BIAS_WALK_FLOOR: f64 = 1e-4;
/// Gyro bias random walk, rad/s²/√Hz.
const GYRO_BIAS_WALK_FLOOR: f64 = 1e-5;
/// Magnetometer noise per sample, Gauss.
const MAG_SIGMA_FLOOR: f64 = 1e-3;
/// Barometer noise per sample, Pa.
const BARO_SIGMA_FLOOR_PA: f64 = 0.1;
/// IMU intervals averaged before the TRIAD alignment.
const ALIGN_SAMPLES: usize = 10;
/// Initial tilt uncertainty beyond what the accelerometer bias explains, rad.
const INITIAL_TILT_SIGMA: f64 = 2e-3;
/// Initial velocity uncertainty, m/s.
const INITIAL_VELOCITY_SIGMA: f64 = 0.5;
/// Initial bias uncertainties are twice the sensor's turn-on bias, at least these (rad/s, m/s²).
const INITIAL_GYRO_BIAS_SIGMA_FLOOR: f64 = 2e-3;
const INITIAL_ACCEL_BIAS_SIGMA_FLOOR: f64 = 2e-2;

/// Filter settings, derived from the vehicle's sensor configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct EkfConfig {
    /// IMU noise as the filter models it.
    pub noise: ProcessNoise,
    /// Gravity, world ENU, m/s².
    pub gravity_w: Vec3,
    /// Geodetic origin of the world frame (GPS fixes are converted to ENU about it).
    pub home: Home,
    /// Earth's field, world ENU, Gauss (alignment heading and magnetometer fusion).
    pub mag_field_w: Vec3,
    /// Magnetometer noise per sample, Gauss.
    pub mag_sigma: f64,
    /// Barometer noise per sample, Pa.
    pub baro_sigma_pa: f64,
    /// GPS fixes are fused (otherwise the horizontal position is dead-reckoned).
    pub gps_enabled: bool,
    /// Fusion horizon behind now, ns (the GPS delay; 0 without GPS or with `delayed_fusion` off).
    pub horizon_ns: u64,
    /// Fuse GPS at its measurement time (true) or as if it were current (the naive variant).
    pub delayed_fusion: bool,
    /// IMU interval, ns.
    pub imu_period_ns: u64,
    /// IMU intervals averaged for alignment.
    pub align_samples: usize,
    /// Initial standard deviations: tilt beyond what the accelerometer bias explains (rad),
    /// velocity (m/s), gyro bias (rad/s), accel bias (m/s²).
    pub initial_sigma: [f64; 4],
    /// The vehicle's drag, for drag fusion when nothing else observes horizontal velocity.
    pub drag: Option<DragModel>,
}

/// What makes a multirotor's accelerometer see its airspeed: with thrust along body z, the
/// body x/y specific force is the drag, f_xy = −(c_body + Σ c_rd |ω_i|) v_xy / m (PX4 EKF2's
/// multirotor drag fusion, zero wind assumed).
#[derive(Debug, Clone, PartialEq)]
pub struct DragModel {
    /// Vehicle mass, kg.
    pub mass_kg: f64,
    /// Body linear drag, x and y, N/(m/s).
    pub linear_xy: [f64; 2],
    /// Rotor drag coefficient of each rotor, N/((rad/s)(m/s)).
    pub rotor_drag: Vec<f64>,
}

impl DragModel {
    /// The drag the vehicle's enabled effects produce; `None` when it has none (then drag
    /// cannot observe anything).
    pub fn from_model(m: &VehicleModel) -> Option<Self> {
        let linear_xy = if m.effects.body_drag {
            [m.aero.linear_drag_b.x, m.aero.linear_drag_b.y]
        } else {
            [0.0; 2]
        };
        let rotor_drag: Vec<f64> = m
            .rotors
            .iter()
            .map(|r| {
                if m.effects.rotor_drag {
                    r.rotor_drag_coefficient
                } else {
                    0.0
                }
            })
            .collect();
        let any = linear_xy.iter().chain(&rotor_drag).any(|c| *c > 0.0);
        any.then_some(DragModel {
            mass_kg: m.mass_kg,
            linear_xy,
            rotor_drag,
        })
    }

    /// Drag per unit body velocity, x and y, at these rotor speeds, 1/s (divided by mass).
    pub(super) fn per_mass(&self, speeds: &[f64]) -> [f64; 2] {
        let rotor: f64 = self.rotor_drag.iter().zip(speeds).map(|(c, w)| c * w.abs()).sum();
        [
            (self.linear_xy[0] + rotor) / self.mass_kg,
            (self.linear_xy[1] + rotor) / self.mass_kg,
        ]
    }
}

impl EkfConfig {
    /// Settings for a vehicle with sensors `cfg` in gravity `gravity_w`, with control (and IMU
    /// publication) period `imu_period_ns`. Noise densities are floored: the filter must also
    /// cover what the sensor model does not (discretisation, unmodelled dynamics).
    pub fn from_sensors(cfg: &SensorConfig, gravity_w: Vec3, imu_period_ns: u64) -> Self {
        Self::new(cfg, None, gravity_w, imu_period_ns)
    }

    /// As [`EkfConfig::from_sensors`], plus the vehicle model for drag fusion.
    pub fn new(cfg: &SensorConfig, model: Option<&VehicleModel>, gravity_w: Vec3, imu_period_ns: u64) -> Self {
        let imu = &cfg.imu;
        let mag_period = 1.0 / cfg.mag.rate_hz;
        EkfConfig {
            noise: ProcessNoise {
                accel_density: imu.accel.noise_density.max(ACCEL_DENSITY_FLOOR),
                gyro_density: imu.gyro.noise_density.max(GYRO_DENSITY_FLOOR),
                accel_bias_walk: imu.accel.random_walk.max(ACCEL_BIAS_WALK_FLOOR),
                gyro_bias_walk: imu.gyro.random_walk.max(GYRO_BIAS_WALK_FLOOR),
            },
            gravity_w,
            home: cfg.home,
            mag_field_w: Vec3::from(cfg.mag.field_enu_gauss),
            mag_sigma: (cfg.mag.noise.noise_density / mag_period.sqrt()).max(MAG_SIGMA_FLOOR),
            baro_sigma_pa: cfg.baro.noise_pa.max(BARO_SIGMA_FLOOR_PA),
            gps_enabled: cfg.gps.enabled,
            horizon_ns: if cfg.gps.enabled {
                (cfg.gps.delay_s * 1e9).round() as u64
            } else {
                0
            },
            delayed_fusion: true,
            imu_period_ns,
            align_samples: ALIGN_SAMPLES,
            initial_sigma: [
                INITIAL_TILT_SIGMA,
                INITIAL_VELOCITY_SIGMA,
                imu.gyro.turn_on_bias_sigma.max(INITIAL_GYRO_BIAS_SIGMA_FLOOR) * 2.0,
                imu.accel.turn_on_bias_sigma.max(INITIAL_ACCEL_BIAS_SIGMA_FLOOR) * 2.0,
            ],
            drag: model.and_then(DragModel::from_model),
        }
    }
}
