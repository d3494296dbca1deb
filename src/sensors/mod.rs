//! Sensor models (one file per sensor) and the per-vehicle [`SensorSuite`] that samples them.
//!
//! Timing: the IMU samples every physics step and publishes its integrals every IMU period;
//! barometer, magnetometer, GPS and rangefinder sample at their own rates (whole numbers of
//! physics steps) and are delivered in the next control frame, stamped with the control tick
//! and carrying their own sample time; the GPS adds its delay. Every rate must divide the
//! physics rate and be at most the control rate, so a frame holds at most one of each.
//! Each sensor draws from its own seeded stream (`noise::stream`).

pub mod baro;
pub mod config;
mod esc;
mod geo;
mod gps;
mod imu;
mod mag;
pub mod noise;
mod rangefinder;

pub use config::{SensorConfig, SensorConfigError, SensorsSection};
pub use esc::Esc;
pub use geo::Home;
pub use gps::Gps;
pub use imu::{Imu, StepMotion};
pub use mag::Mag;
pub use rangefinder::Rangefinder;

use crate::math::{Quat, Vec3};
use crate::messages::{Clock, SensorFrame, Stamp, VehicleOdometry};
use crate::time::steps_per_period;
use noise::{stream, SensorKind};

/// What the sensors need to know about a vehicle after a physics step.
#[derive(Debug, Clone, Copy)]
pub struct VehicleTruth<'a> {
    /// Base link origin, world ENU, m.
    pub position_w: Vec3,
    /// Velocity of the base link origin, world ENU, m/s.
    pub velocity_w: Vec3,
    /// Attitude, body (FLU) → world (ENU).
    pub q_wb: Quat,
    /// Body rates, body FLU, rad/s.
    pub omega_b: Vec3,
    /// Mean acceleration of the centre of mass over the last step, world, m/s².
    pub accel_w: Vec3,
    /// Actual rotor speeds in motor order, rad/s.
    pub rotor_speeds: &'a [f64],
    /// Per rotor in motor order: failed by a `motor_failure` event.
    pub failed: &'a [bool],
}

impl VehicleTruth<'_> {
    /// The ground-truth odometry message of this state, stamped `stamp`.
    pub fn odometry(&self, stamp: Stamp) -> VehicleOdometry {
        let q = self.q_wb;
        VehicleOdometry {
            stamp,
            position_m: self.position_w.into(),
            velocity_m_s: self.velocity_w.into(),
            q_wxyz: [q.w, q.i, q.j, q.k],
            angular_velocity_rad_s: self.omega_b.into(),
            acceleration_m_s2: self.accel_w.into(),
        }
    }
}

/// Sampling periods in physics steps.
#[derive(Debug, Clone, Copy)]
struct Periods {
    imu: u64,
    baro: u64,
    mag: u64,
    gps: u64,
    range: u64,
    esc: u64,
}

/// Every sensor of one vehicle with its sampling schedule and the readings waiting for the
/// next control frame.
#[derive(Debug, Clone)]
pub struct SensorSuite {
    dt_ns: u64,
    periods: Periods,
    gravity_w: Vec3,
    home_altitude_m: f64,
    imu: imu::Imu,
    baro: baro::Baro,
    mag: mag::Mag,
    gps: gps::Gps,
    range: Option<rangefinder::Rangefinder>,
    esc: esc::Esc,
    pending_baro: Option<crate::messages::SensorBaro>,
    pending_mag: Option<crate::messages::SensorMag>,
    pending_range: Option<crate::messages::SensorRange>,
    q_prev: Quat,
    control_steps: u64,
    gps_enabled: bool,
}

/// Checks that every sensor rate divides the physics rate and is at most the control rate, and
/// that the GPS delay is a whole number of steps.
pub fn check_timing(cfg: &SensorConfig, dt_ns: u64, control_steps: u64) -> Result<(), SensorConfigError> {
    timing(cfg, dt_ns, control_steps).map(|_| ())
}

fn timing(cfg: &SensorConfig, dt_ns: u64, control_steps: u64) -> Result<(Periods, u64), SensorConfigError> {
    let period = |field: &str, rate: f64| -> Result<u64, SensorConfigError> {
        let steps = steps_per_period(dt_ns, rate)
            .map_err(|e| SensorConfigError::at(&format!("{field}.rate"), e.to_string()))?;
        if steps < control_steps {
            let control_hz = 1e9 / (dt_ns * control_steps) as f64;
            return Err(SensorConfigError::at(
                &format!("{field}.rate"),
                format!("= {rate} Hz exceeds the control rate {control_hz} Hz (at most one message per control tick)"),
            ));
        }
        Ok(steps)
    };
    let periods = Periods {
        imu: period("imu", cfg.imu.rate_hz)?,
        baro: period("baro", cfg.baro.rate_hz)?,
        mag: period("mag", cfg.mag.rate_hz)?,
        gps: period("gps", cfg.gps.rate_hz)?,
        range: period("rangefinder", cfg.rangefinder.rate_hz)?,
        esc: period("esc", cfg.esc.rate_hz)?,
    };
    let delay_steps = (cfg.gps.delay_s * 1e9 / dt_ns as f64).round();
    if (delay_steps * dt_ns as f64 - cfg.gps.delay_s * 1e9).abs() > 1.0 {
        return Err(SensorConfigError::at(
            "gps.delay",
            format!("= {} s is not a whole number of physics steps", cfg.gps.delay_s),
        ));
    }
    Ok((periods, delay_steps as u64))
}

/// A function casting a ray (origin, unit direction, max distance) into the world.
pub type RayCast<'a> = &'a dyn Fn(&Vec3, &Vec3, f64) -> Option<f64>;

impl SensorSuite {
    /// Sensors for vehicle `vehicle` (its name seeds the streams) with physics step `dt_ns` and a
    /// control period of `control_steps` steps; `q0` is the initial attitude.
    pub fn new(
        cfg: &SensorConfig,
        world_seed: u64,
        vehicle: &str,
        dt_ns: u64,
        control_steps: u64,
        gravity_w: Vec3,
        q0: Quat,
    ) -> Result<SensorSuite, SensorConfigError> {
        let (periods, delay_steps) = timing(cfg, dt_ns, control_steps)?;
        let dt_s = dt_ns as f64 * 1e-9;
        let rng = |k| stream(world_seed, vehicle, k);
        Ok(SensorSuite {
            dt_ns,
            periods,
            gravity_w,
            home_altitude_m: cfg.home.altitude_m,
            imu: imu::Imu::new(&cfg.imu, dt_s, rng(SensorKind::Imu)),
            baro: baro::Baro::new(&cfg.baro, periods.baro as f64 * dt_s, rng(SensorKind::Baro)),
            mag: mag::Mag::new(&cfg.mag, periods.mag as f64 * dt_s, rng(SensorKind::Mag)),
            gps: gps::Gps::new(&cfg.gps, cfg.home, delay_steps * dt_ns, rng(SensorKind::Gps)),
            range: cfg
                .rangefinder
                .enabled
                .then(|| rangefinder::Rangefinder::new(&cfg.rangefinder, rng(SensorKind::Rangefinder))),
            esc: esc::Esc::new(&cfg.esc, rng(SensorKind::Esc)),
            pending_baro: None,
            pending_mag: None,
            pending_range: None,
            q_prev: q0,
            control_steps,
            gps_enabled: cfg.gps.enabled,
        })
    }

    /// Samples the sensors due at physics step boundary `step` (time = step · dt); call with
    /// step 0 before the first physics step and with n after step n.
    pub fn sample(&mut self, step: u64, truth: &VehicleTruth, cast: RayCast) {
        let t_ns = step * self.dt_ns;
        if step > 0 {
            let motion = StepMotion {
                q_before: self.q_prev,
                q_after: truth.q_wb,
                accel_w: truth.accel_w,
                gravity_w: self.gravity_w,
            };
            let dt_s = self.dt_ns as f64 * 1e-9;
            self.imu.sample(&motion.specific_force_b(), &motion.mean_rate_b(dt_s));
        }
        self.q_prev = truth.q_wb;
        let stamp = Stamp::default();
        if step.is_multiple_of(self.periods.baro) {
            self.pending_baro = Some(self.baro.sample(stamp, t_ns, self.home_altitude_m + truth.position_w.z));
        }
        if step.is_multiple_of(self.periods.mag) {
            self.pending_mag = Some(self.mag.sample(stamp, t_ns, &truth.q_wb));
        }
        if self.gps_enabled && step.is_multiple_of(self.periods.gps) {
            self.gps.measure(t_ns, &truth.position_w, &truth.velocity_w);
        }
        if step.is_multiple_of(self.periods.range) {
            if let Some(r) = self.range.as_mut() {
                let (origin, dir) = r.ray(&truth.position_w, &truth.q_wb);
                let hit = cast(&origin, &dir, r.max_distance());
                self.pending_range = Some(r.sample(stamp, t_ns, hit));
            }
        }
    }

    /// The frame of control tick `tick` (at physics step `tick · control_steps`).
    pub fn frame(&mut self, tick: u64, truth: &VehicleTruth) -> SensorFrame {
        let step = tick * self.control_steps;
        let time_ns = step * self.dt_ns;
        let stamp = Stamp { tick, time_ns };
        let restamp = |s: &mut Stamp| *s = stamp;
        let imu =
            (step > 0 && step.is_multiple_of(self.periods.imu)).then(|| self.imu.take(stamp, time_ns, self.dt_ns));
        let mut baro = self.pending_baro.take();
        let mut mag = self.pending_mag.take();
        let mut range = self.pending_range.take();
        baro.iter_mut().for_each(|m| restamp(&mut m.stamp));
        mag.iter_mut().for_each(|m| restamp(&mut m.stamp));
        range.iter_mut().for_each(|m| restamp(&mut m.stamp));
        let esc = step
            .is_multiple_of(self.periods.esc)
            .then(|| self.esc.sample(stamp, truth.rotor_speeds, truth.failed));
        let mut frame = SensorFrame {
            clock: Clock {
                stamp,
                physics_dt_ns: self.dt_ns,
                control_period_ns: self.dt_ns * self.control_steps,
                sensors: 0,
                flags: 0,
            },
            imu,
            baro,
            mag,
            gps: self.gps.deliver(stamp, time_ns),
            range,
            esc,
            odometry: truth.odometry(stamp),
        };
        frame.clock.sensors = frame.mask();
        frame
    }

    /// True IMU biases (accelerometer, gyroscope) now, for estimator evaluation.
    pub fn imu_biases(&self) -> (Vec3, Vec3) {
        self.imu.biases()
    }
}
