//! The thesis's baseline (SPEC.md §6): IMU delta velocities integrated in the world frame with
//! the gyro-integrated attitude (no bias estimation, so it drifts), and barometric altitude
//! replacing the integrated height. Selectable as `--estimator dead-reckoning` so the drift
//! can be seen beside the EKF's errors; aligned like the EKF (accelerometer + magnetometer).

use super::ekf::filter::{propagate, ImuDelta, Nominal};
use super::ekf::Alignment;
use super::Estimator;
use crate::math::Vec3;
use crate::messages::{estimate_source, health_bits, SensorFrame, VehicleStateEstimate};
use crate::sensors::baro::altitude_from_pressure;
use crate::sensors::SensorConfig;

/// The dead-reckoning estimator of one vehicle (module docs).
#[derive(Debug, Clone)]
pub struct DeadReckoning {
    gravity_w: Vec3,
    mag_w: Vec3,
    home_altitude_m: f64,
    alignment: Alignment,
    state: Option<Nominal>,
    last_gyro: Vec3,
}

impl DeadReckoning {
    /// An estimator for a vehicle with sensors `cfg` (home altitude, Earth field) under gravity
    /// `gravity_w` (world ENU, m/s²), waiting to align.
    pub fn new(cfg: &SensorConfig, gravity_w: Vec3) -> Self {
        DeadReckoning {
            gravity_w,
            mag_w: Vec3::from(cfg.mag.field_enu_gauss),
            home_altitude_m: cfg.home.altitude_m,
            alignment: Alignment::default(),
            state: None,
            last_gyro: Vec3::zeros(),
        }
    }
}

impl Estimator for DeadReckoning {
    fn update(&mut self, frame: &SensorFrame) -> VehicleStateEstimate {
        let baro_z = frame
            .baro
            .filter(|b| b.pressure_pa.is_finite())
            .map(|b| altitude_from_pressure(b.pressure_pa) - self.home_altitude_m);
        if let Some(z) = baro_z {
            self.alignment.altitude = Some(z);
        }
        if let Some(m) = frame.mag.filter(|m| m.field_gauss.iter().all(|x| x.is_finite())) {
            self.alignment.add_mag(&Vec3::from(m.field_gauss));
        }
        if let Some(imu) = frame.imu.filter(|m| {
            m.samples > 0
                && m.delta_velocity_m_s
                    .iter()
                    .chain(&m.delta_angle_rad)
                    .all(|x| x.is_finite())
        }) {
            let d = ImuDelta {
                t_end_ns: imu.timestamp_sample_ns,
                dt: imu.integral_dt_ns as f64 * 1e-9,
                dtheta: Vec3::from(imu.delta_angle_rad),
                dvel: Vec3::from(imu.delta_velocity_m_s),
                clipped: imu.clipping != 0,
            };
            self.last_gyro = Vec3::from(imu.gyro_rad_s);
            match &mut self.state {
                None => {
                    self.alignment.add_imu(&(d.dvel / d.dt), self.gravity_w.norm());
                    if let Some(q) = self.alignment.attitude(10, &self.mag_w) {
                        let z = self.alignment.altitude.unwrap_or(0.0);
                        self.state = Some(Nominal {
                            p: Vec3::new(0.0, 0.0, z),
                            v: Vec3::zeros(),
                            q,
                            bg: Vec3::zeros(),
                            ba: Vec3::zeros(),
                        });
                    }
                }
                Some(x) => *x = propagate(x, &d, &self.gravity_w),
            }
        }
        let stamp = frame.clock.stamp;
        let Some(x) = self.state.as_mut() else {
            return VehicleStateEstimate {
                stamp,
                source: estimate_source::DEAD_RECKONING,
                ..Default::default()
            };
        };
        if let Some(z) = baro_z {
            x.p.z = z;
        }
        VehicleStateEstimate {
            stamp,
            position_m: x.p.into(),
            velocity_m_s: x.v.into(),
            q_wxyz: [x.q.w, x.q.i, x.q.j, x.q.k],
            angular_velocity_rad_s: self.last_gyro.into(),
            gyro_bias_rad_s: [0.0; 3],
            accel_bias_m_s2: [0.0; 3],
            variance: [0.0; 15],
            health: health_bits::VALID | health_bits::ALIGNED,
            source: estimate_source::DEAD_RECKONING,
        }
    }
}
