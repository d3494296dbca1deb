//! Sensor configuration per vehicle: a preset plus field overrides from the world file
//! (`[vehicles.sensors]`). Rates in Hz, noise as densities (unit/√Hz) or standard deviations.
//!
//! Presets:
//! - `thesis`: SPEC.md §5 — accel white-noise variance 1e-4 m²/s⁴ and gyro 1e-5 rad²/s² per
//!   1 kHz sample, turn-on bias variance 1e-5, small bias random walks; GPS and baro from the
//!   thesis EKF's R (position 0.05 m², velocity 0.005 m²/s², baro 0.005 m²).
//! - `px4-iris-classic`: PX4 gazebo-classic / RotorS IMU plugin defaults (gyro 3.394e-4 rad/s/√Hz,
//!   random walk 3.8785e-5, τ 1000 s, turn-on 0.0087; accel 4e-3 m/s²/√Hz, 6e-3, τ 300 s,
//!   turn-on 0.196), GPS at 5 Hz with 120 ms delay.
//! - `px4-x500`: PX4 gz x500 model IMU (gyro σ 1.8665e-4 rad/s and accel σ 1.86e-3 m/s² per
//!   250 Hz sample, dynamic bias σ 3.8785e-5 / 6e-3 with τ 1000 / 300 s), baro σ 0.01 Pa.

use serde::{Deserialize, Serialize};

use super::geo::Home;
use super::noise::ChannelNoise;

/// Accelerometer and gyroscope: publication rate, noise and range.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ImuConfig {
    /// Publication (integration) rate, Hz; the IMU samples at the physics rate.
    pub rate_hz: f64,
    /// Accelerometer noise and bias, m/s² (density m/s²/√Hz, random walk m/s³/√Hz).
    pub accel: ChannelNoise,
    /// Gyroscope noise and bias, rad/s (density rad/s/√Hz, random walk rad/s²/√Hz).
    pub gyro: ChannelNoise,
    /// Measurement range, m/s² (per axis).
    pub accel_range: f64,
    /// Measurement range, rad/s (per axis).
    pub gyro_range: f64,
}

/// Barometer: rate, white noise and drift of the ISA pressure reading.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BaroConfig {
    /// Sample and publication rate, Hz.
    pub rate_hz: f64,
    /// White noise, Pa (1σ per sample).
    pub noise_pa: f64,
    /// Random-walk drift, Pa/√s.
    pub drift_pa_per_sqrt_s: f64,
}

/// Magnetometer: rate, Earth field and noise.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MagConfig {
    /// Sample and publication rate, Hz.
    pub rate_hz: f64,
    /// Earth field at home, world ENU, Gauss.
    pub field_enu_gauss: [f64; 3],
    /// Noise (density Gauss/√Hz) and bias of the three axes.
    pub noise: ChannelNoise,
}

/// GNSS receiver: rate, delivery delay and white noise of position and velocity.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GpsConfig {
    /// A receiver is fitted (false: no GPS messages at all).
    pub enabled: bool,
    /// Measurement rate, Hz.
    pub rate_hz: f64,
    /// Time from measurement to publication, s (a whole number of physics steps).
    pub delay_s: f64,
    /// Position white noise (1σ), m.
    pub horizontal_noise_m: f64,
    /// Altitude white noise (1σ), m.
    pub vertical_noise_m: f64,
    /// Velocity white noise (1σ), m/s.
    pub velocity_noise_m_s: f64,
}

/// Rangefinder: rate, valid range, noise and the body-fixed ray.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RangefinderConfig {
    /// A rangefinder is fitted (false: no range messages).
    pub enabled: bool,
    /// Sample and publication rate, Hz.
    pub rate_hz: f64,
    /// Shortest valid distance, m; nearer hits read as no return.
    pub min_distance_m: f64,
    /// Longest valid distance, m; the ray is cast this far.
    pub max_distance_m: f64,
    /// White noise (1σ), m.
    pub noise_m: f64,
    /// Ray origin in the body frame, m.
    pub position_b: [f64; 3],
    /// Ray direction in the body frame (normalised on load); default straight down.
    pub direction_b: [f64; 3],
}

/// ESC telemetry: rate and noise of the reported rotor speeds.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EscConfig {
    /// Publication rate, Hz.
    pub rate_hz: f64,
    /// Rotor speed noise (1σ), rad/s.
    pub noise_rad_s: f64,
}

/// All sensors of one vehicle.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SensorConfig {
    /// Name of the preset the settings started from (one of [`SensorConfig::PRESETS`]).
    pub preset: String,
    /// Geodetic position of the world origin (GPS and barometer altitude refer to it).
    pub home: Home,
    /// Accelerometer and gyroscope.
    pub imu: ImuConfig,
    /// Barometer.
    pub baro: BaroConfig,
    /// Magnetometer.
    pub mag: MagConfig,
    /// GNSS receiver.
    pub gps: GpsConfig,
    /// Downward (by default) rangefinder.
    pub rangefinder: RangefinderConfig,
    /// ESC rotor-speed telemetry.
    pub esc: EscConfig,
}

/// Earth field at PX4's default home (Zürich), ENU, Gauss (declination ≈ 2°, inclination ≈ 63°).
const ZURICH_FIELD_ENU_GAUSS: [f64; 3] = [0.0075, 0.2152, -0.4253];

impl SensorConfig {
    /// Names accepted by [`SensorConfig::preset`] (and `preset` in the world file).
    pub const PRESETS: [&'static str; 3] = ["thesis", "px4-iris-classic", "px4-x500"];

    /// The named preset's settings (see the module docs); `None` for an unknown name.
    pub fn preset(name: &str) -> Option<SensorConfig> {
        let common_rangefinder = RangefinderConfig {
            enabled: true,
            rate_hz: 50.0,
            min_distance_m: 0.05,
            max_distance_m: 20.0,
            noise_m: 0.01,
            position_b: [0.0, 0.0, 0.0],
            direction_b: [0.0, 0.0, -1.0],
        };
        let mag = |density: f64| MagConfig {
            rate_hz: 100.0,
            field_enu_gauss: ZURICH_FIELD_ENU_GAUSS,
            noise: ChannelNoise {
                noise_density: density,
                random_walk: 6.4e-6,
                bias_correlation_time: 600.0,
                turn_on_bias_sigma: 0.0,
            },
        };
        let sample_sigma_to_density = |sigma: f64, rate: f64| sigma / rate.sqrt();
        Some(match name {
            "thesis" => SensorConfig {
                preset: name.into(),
                home: Home::PX4_DEFAULT,
                imu: ImuConfig {
                    rate_hz: 250.0,
                    accel: ChannelNoise {
                        noise_density: sample_sigma_to_density(1e-4f64.sqrt(), 1000.0),
                        random_walk: 1e-4,
                        bias_correlation_time: f64::INFINITY,
                        turn_on_bias_sigma: 1e-5f64.sqrt(),
                    },
                    gyro: ChannelNoise {
                        noise_density: sample_sigma_to_density(1e-5f64.sqrt(), 1000.0),
                        random_walk: 1e-5,
                        bias_correlation_time: f64::INFINITY,
                        turn_on_bias_sigma: 1e-5f64.sqrt(),
                    },
                    accel_range: 16.0 * 9.80665,
                    gyro_range: 2000f64.to_radians(),
                },
                // σ_h = √0.005 m ≈ 0.071 m ≈ 0.84 Pa near the ground.
                baro: BaroConfig {
                    rate_hz: 50.0,
                    noise_pa: 0.84,
                    drift_pa_per_sqrt_s: 0.0,
                },
                mag: mag(4e-4),
                gps: GpsConfig {
                    enabled: true,
                    rate_hz: 10.0,
                    delay_s: 0.12,
                    horizontal_noise_m: 0.05f64.sqrt(),
                    vertical_noise_m: 0.05f64.sqrt(),
                    velocity_noise_m_s: 0.005f64.sqrt(),
                },
                rangefinder: common_rangefinder,
                esc: EscConfig {
                    rate_hz: 250.0,
                    noise_rad_s: 0.0,
                },
            },
            "px4-iris-classic" => SensorConfig {
                preset: name.into(),
                home: Home::PX4_DEFAULT,
                imu: ImuConfig {
                    rate_hz: 250.0,
                    accel: ChannelNoise {
                        noise_density: 4e-3,
                        random_walk: 6e-3,
                        bias_correlation_time: 300.0,
                        turn_on_bias_sigma: 0.196,
                    },
                    gyro: ChannelNoise {
                        noise_density: 3.394e-4,
                        random_walk: 3.8785e-5,
                        bias_correlation_time: 1000.0,
                        turn_on_bias_sigma: 8.7e-3,
                    },
                    accel_range: 16.0 * 9.80665,
                    gyro_range: 2000f64.to_radians(),
                },
                baro: BaroConfig {
                    rate_hz: 50.0,
                    noise_pa: 1.2,
                    drift_pa_per_sqrt_s: 0.0,
                },
                mag: mag(4e-4),
                gps: GpsConfig {
                    enabled: true,
                    rate_hz: 5.0,
                    delay_s: 0.12,
                    horizontal_noise_m: 0.5,
                    vertical_noise_m: 0.8,
                    velocity_noise_m_s: 0.1,
                },
                rangefinder: common_rangefinder,
                esc: EscConfig {
                    rate_hz: 250.0,
                    noise_rad_s: 0.0,
                },
            },
            "px4-x500" => SensorConfig {
                preset: name.into(),
                home: Home::PX4_DEFAULT,
                imu: ImuConfig {
                    rate_hz: 250.0,
                    // gz noise σ is per 250 Hz sample; the dynamic bias σ is the stationary σ:
                    // random walk = σ_b √(2/τ).
                    accel: ChannelNoise {
                        noise_density: sample_sigma_to_density(1.86e-3, 250.0),
                        random_walk: 6e-3 * (2.0f64 / 300.0).sqrt(),
                        bias_correlation_time: 300.0,
                        turn_on_bias_sigma: 0.0,
                    },
                    gyro: ChannelNoise {
                        noise_density: sample_sigma_to_density(1.8665e-4, 250.0),
                        random_walk: 3.8785e-5 * (2.0f64 / 1000.0).sqrt(),
                        bias_correlation_time: 1000.0,
                        turn_on_bias_sigma: 0.0,
                    },
                    accel_range: 16.0 * 9.80665,
                    gyro_range: 2000f64.to_radians(),
                },
                baro: BaroConfig {
                    rate_hz: 50.0,
                    noise_pa: 0.01,
                    drift_pa_per_sqrt_s: 0.0,
                },
                mag: mag(4e-4),
                gps: GpsConfig {
                    enabled: true,
                    rate_hz: 10.0,
                    delay_s: 0.12,
                    horizontal_noise_m: 0.3,
                    vertical_noise_m: 0.5,
                    velocity_noise_m_s: 0.05,
                },
                rangefinder: common_rangefinder,
                esc: EscConfig {
                    rate_hz: 250.0,
                    noise_rad_s: 0.0,
                },
            },
            _ => return None,
        })
    }
}

impl Default for SensorConfig {
    fn default() -> Self {
        SensorConfig::preset("thesis").expect("built-in preset")
    }
}

/// `[vehicles.sensors]` as written: a preset and per-field overrides.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorsSection {
    /// `thesis` (default), `px4-iris-classic` or `px4-x500`.
    pub preset: Option<String>,
    /// Latitude, longitude (deg) and altitude AMSL (m) of the world origin.
    pub home: Option<[f64; 3]>,
    /// `[vehicles.sensors.imu]` overrides.
    #[serde(default)]
    pub imu: ImuSection,
    /// `[vehicles.sensors.baro]` overrides.
    #[serde(default)]
    pub baro: BaroSection,
    /// `[vehicles.sensors.mag]` overrides.
    #[serde(default)]
    pub mag: MagSection,
    /// `[vehicles.sensors.gps]` overrides.
    #[serde(default)]
    pub gps: GpsSection,
    /// `[vehicles.sensors.rangefinder]` overrides.
    #[serde(default)]
    pub rangefinder: RangefinderSection,
    /// `[vehicles.sensors.esc]` overrides.
    #[serde(default)]
    pub esc: EscSection,
}

/// `[vehicles.sensors.imu]`: overrides of [`ImuConfig`] (`None`: keep the preset's).
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ImuSection {
    /// Publication rate, Hz.
    pub rate: Option<f64>,
    /// Accelerometer white-noise density, m/s²/√Hz.
    pub accel_noise_density: Option<f64>,
    /// Accelerometer bias random walk, m/s³/√Hz.
    pub accel_random_walk: Option<f64>,
    /// Accelerometer bias correlation time, s (inf: pure random walk).
    pub accel_bias_correlation_time: Option<f64>,
    /// Accelerometer turn-on bias (1σ), m/s².
    pub accel_turn_on_bias_sigma: Option<f64>,
    /// Accelerometer range per axis, m/s².
    pub accel_range: Option<f64>,
    /// Gyroscope white-noise density, rad/s/√Hz.
    pub gyro_noise_density: Option<f64>,
    /// Gyroscope bias random walk, rad/s²/√Hz.
    pub gyro_random_walk: Option<f64>,
    /// Gyroscope bias correlation time, s (inf: pure random walk).
    pub gyro_bias_correlation_time: Option<f64>,
    /// Gyroscope turn-on bias (1σ), rad/s.
    pub gyro_turn_on_bias_sigma: Option<f64>,
    /// Gyroscope range per axis, rad/s.
    pub gyro_range: Option<f64>,
}

/// `[vehicles.sensors.baro]`: overrides of [`BaroConfig`].
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BaroSection {
    /// Rate, Hz.
    pub rate: Option<f64>,
    /// White noise (1σ), Pa.
    pub noise: Option<f64>,
    /// Random-walk drift, Pa/√s.
    pub drift: Option<f64>,
}

/// `[vehicles.sensors.mag]`: overrides of [`MagConfig`].
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MagSection {
    /// Rate, Hz.
    pub rate: Option<f64>,
    /// Earth field, world ENU, Gauss.
    pub field: Option<[f64; 3]>,
    /// White-noise density, Gauss/√Hz.
    pub noise_density: Option<f64>,
    /// Bias random walk, Gauss/s/√Hz.
    pub random_walk: Option<f64>,
    /// Bias correlation time, s (inf: pure random walk).
    pub bias_correlation_time: Option<f64>,
    /// Turn-on bias (1σ), Gauss.
    pub turn_on_bias_sigma: Option<f64>,
}

/// `[vehicles.sensors.gps]`: overrides of [`GpsConfig`].
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GpsSection {
    /// A receiver is fitted.
    pub enabled: Option<bool>,
    /// Rate, Hz.
    pub rate: Option<f64>,
    /// Measurement-to-delivery delay, s (at most 1 s).
    pub delay: Option<f64>,
    /// Horizontal position noise (1σ), m.
    pub horizontal_noise: Option<f64>,
    /// Vertical position noise (1σ), m.
    pub vertical_noise: Option<f64>,
    /// Velocity noise (1σ), m/s.
    pub velocity_noise: Option<f64>,
}

/// `[vehicles.sensors.rangefinder]`: overrides of [`RangefinderConfig`].
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RangefinderSection {
    /// A rangefinder is fitted.
    pub enabled: Option<bool>,
    /// Rate, Hz.
    pub rate: Option<f64>,
    /// Shortest valid distance, m.
    pub min_distance: Option<f64>,
    /// Longest valid distance, m.
    pub max_distance: Option<f64>,
    /// White noise (1σ), m.
    pub noise: Option<f64>,
    /// Ray origin, body frame, m.
    pub position: Option<[f64; 3]>,
    /// Ray direction, body frame (any non-zero length).
    pub direction: Option<[f64; 3]>,
}

/// `[vehicles.sensors.esc]`: overrides of [`EscConfig`].
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EscSection {
    /// Rate, Hz.
    pub rate: Option<f64>,
    /// Rotor speed noise (1σ), rad/s.
    pub noise: Option<f64>,
}

/// A rejected sensor setting: the field path below `sensors` (e.g. `["imu", "rate"]`) and why.
#[derive(Debug, Clone, PartialEq)]
pub struct SensorConfigError {
    /// Keys from `sensors` down to the field.
    pub path: Vec<String>,
    /// Why the value is refused.
    pub message: String,
}

impl SensorConfigError {
    /// An error at the dotted field path `field` (`imu.rate`).
    pub fn at(field: &str, message: String) -> Self {
        SensorConfigError {
            path: field.split('.').map(str::to_string).collect(),
            message,
        }
    }

    /// The field path, dotted.
    pub fn field(&self) -> String {
        self.path.join(".")
    }
}

impl std::fmt::Display for SensorConfigError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "sensors.{}: {}", self.field(), self.message)
    }
}

fn set<T: Copy>(slot: &mut T, value: Option<T>) {
    if let Some(v) = value {
        *slot = v;
    }
}

impl SensorsSection {
    /// The preset with the overrides applied and validated.
    pub fn resolve(&self) -> Result<SensorConfig, SensorConfigError> {
        let name = self.preset.as_deref().unwrap_or("thesis");
        let mut c = SensorConfig::preset(name).ok_or_else(|| {
            SensorConfigError::at(
                "preset",
                format!("{name:?}: expected one of {}", SensorConfig::PRESETS.join(", ")),
            )
        })?;
        if let Some([lat, lon, alt]) = self.home {
            c.home = Home {
                latitude_deg: lat,
                longitude_deg: lon,
                altitude_m: alt,
            };
        }
        let i = &self.imu;
        set(&mut c.imu.rate_hz, i.rate);
        set(&mut c.imu.accel.noise_density, i.accel_noise_density);
        set(&mut c.imu.accel.random_walk, i.accel_random_walk);
        set(&mut c.imu.accel.bias_correlation_time, i.accel_bias_correlation_time);
        set(&mut c.imu.accel.turn_on_bias_sigma, i.accel_turn_on_bias_sigma);
        set(&mut c.imu.accel_range, i.accel_range);
        set(&mut c.imu.gyro.noise_density, i.gyro_noise_density);
        set(&mut c.imu.gyro.random_walk, i.gyro_random_walk);
        set(&mut c.imu.gyro.bias_correlation_time, i.gyro_bias_correlation_time);
        set(&mut c.imu.gyro.turn_on_bias_sigma, i.gyro_turn_on_bias_sigma);
        set(&mut c.imu.gyro_range, i.gyro_range);
        set(&mut c.baro.rate_hz, self.baro.rate);
        set(&mut c.baro.noise_pa, self.baro.noise);
        set(&mut c.baro.drift_pa_per_sqrt_s, self.baro.drift);
        let m = &self.mag;
        set(&mut c.mag.rate_hz, m.rate);
        set(&mut c.mag.field_enu_gauss, m.field);
        set(&mut c.mag.noise.noise_density, m.noise_density);
        set(&mut c.mag.noise.random_walk, m.random_walk);
        set(&mut c.mag.noise.bias_correlation_time, m.bias_correlation_time);
        set(&mut c.mag.noise.turn_on_bias_sigma, m.turn_on_bias_sigma);
        let g = &self.gps;
        set(&mut c.gps.enabled, g.enabled);
        set(&mut c.gps.rate_hz, g.rate);
        set(&mut c.gps.delay_s, g.delay);
        set(&mut c.gps.horizontal_noise_m, g.horizontal_noise);
        set(&mut c.gps.vertical_noise_m, g.vertical_noise);
        set(&mut c.gps.velocity_noise_m_s, g.velocity_noise);
        let r = &self.rangefinder;
        set(&mut c.rangefinder.enabled, r.enabled);
        set(&mut c.rangefinder.rate_hz, r.rate);
        set(&mut c.rangefinder.min_distance_m, r.min_distance);
        set(&mut c.rangefinder.max_distance_m, r.max_distance);
        set(&mut c.rangefinder.noise_m, r.noise);
        set(&mut c.rangefinder.position_b, r.position);
        set(&mut c.rangefinder.direction_b, r.direction);
        set(&mut c.esc.rate_hz, self.esc.rate);
        set(&mut c.esc.noise_rad_s, self.esc.noise);
        c.validate()?;
        Ok(c)
    }
}

/// Weakest horizontal Earth field the estimators take a heading from, Gauss (Earth's is
/// 0.05–0.4 G outside the magnetic poles).
const MIN_HORIZONTAL_FIELD_GAUSS: f64 = 0.01;
/// Longest GPS delay: the EKF fuses on a horizon this far behind now (receivers: 0.1–0.3 s).
const MAX_GPS_DELAY_S: f64 = 1.0;

impl SensorConfig {
    fn validate(&self) -> Result<(), SensorConfigError> {
        let err = |field: &str, message: String| Err(SensorConfigError::at(field, message));
        let positive = [
            ("imu.rate", self.imu.rate_hz),
            ("imu.accel_range", self.imu.accel_range),
            ("imu.gyro_range", self.imu.gyro_range),
            ("baro.rate", self.baro.rate_hz),
            ("mag.rate", self.mag.rate_hz),
            ("gps.rate", self.gps.rate_hz),
            ("rangefinder.rate", self.rangefinder.rate_hz),
            ("rangefinder.max_distance", self.rangefinder.max_distance_m),
            ("esc.rate", self.esc.rate_hz),
        ];
        for (field, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return err(field, format!("= {v}: must be finite and positive"));
            }
        }
        let non_negative = [
            ("imu.accel_noise_density", self.imu.accel.noise_density),
            ("imu.accel_random_walk", self.imu.accel.random_walk),
            ("imu.accel_turn_on_bias_sigma", self.imu.accel.turn_on_bias_sigma),
            ("imu.gyro_noise_density", self.imu.gyro.noise_density),
            ("imu.gyro_random_walk", self.imu.gyro.random_walk),
            ("imu.gyro_turn_on_bias_sigma", self.imu.gyro.turn_on_bias_sigma),
            ("baro.noise", self.baro.noise_pa),
            ("baro.drift", self.baro.drift_pa_per_sqrt_s),
            ("mag.noise_density", self.mag.noise.noise_density),
            ("mag.random_walk", self.mag.noise.random_walk),
            ("mag.turn_on_bias_sigma", self.mag.noise.turn_on_bias_sigma),
            ("gps.delay", self.gps.delay_s),
            ("gps.horizontal_noise", self.gps.horizontal_noise_m),
            ("gps.vertical_noise", self.gps.vertical_noise_m),
            ("gps.velocity_noise", self.gps.velocity_noise_m_s),
            ("rangefinder.min_distance", self.rangefinder.min_distance_m),
            ("rangefinder.noise", self.rangefinder.noise_m),
            ("esc.noise", self.esc.noise_rad_s),
        ];
        for (field, v) in non_negative {
            if !(v.is_finite() && v >= 0.0) {
                return err(field, format!("= {v}: must be finite and not negative"));
            }
        }
        for (field, t) in [
            ("imu.accel_bias_correlation_time", self.imu.accel.bias_correlation_time),
            ("imu.gyro_bias_correlation_time", self.imu.gyro.bias_correlation_time),
            ("mag.bias_correlation_time", self.mag.noise.bias_correlation_time),
        ] {
            if t.is_nan() || t <= 0.0 {
                return err(
                    field,
                    format!("= {t}: must be positive (s; inf for a pure random walk)"),
                );
            }
        }
        if self.rangefinder.min_distance_m >= self.rangefinder.max_distance_m {
            return err("rangefinder.min_distance", "must be below max_distance".into());
        }
        let d = self.rangefinder.direction_b;
        if !d.iter().all(|c| c.is_finite()) || d.iter().map(|c| c * c).sum::<f64>() < 1e-12 {
            return err(
                "rangefinder.direction",
                format!("= {d:?}: must be a finite non-zero vector"),
            );
        }
        let h = self.home;
        if !(h.latitude_deg.abs() < 89.0 && h.longitude_deg.abs() <= 180.0 && h.altitude_m.is_finite()) {
            return err(
                "home",
                format!(
                    "= [{}, {}, {}]: latitude within ±89°, longitude ±180°",
                    h.latitude_deg, h.longitude_deg, h.altitude_m
                ),
            );
        }
        let f = self.mag.field_enu_gauss;
        if !f.iter().all(|c| c.is_finite()) {
            return err("mag.field", "must be finite".into());
        }
        if f[0].hypot(f[1]) < MIN_HORIZONTAL_FIELD_GAUSS {
            return err(
                "mag.field",
                format!("= {f:?}: needs a horizontal part of at least {MIN_HORIZONTAL_FIELD_GAUSS} G (heading comes from it)"),
            );
        }
        if self.gps.delay_s > MAX_GPS_DELAY_S {
            return err(
                "gps.delay",
                format!("= {} s: at most {MAX_GPS_DELAY_S} s", self.gps.delay_s),
            );
        }
        Ok(())
    }
}
