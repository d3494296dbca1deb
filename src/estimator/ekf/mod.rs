//! The flip-safe estimator: an error-state EKF over IMU, barometer, magnetometer and GPS.
//!
//! - Prediction from IMU delta angle / delta velocity at the IMU rate (`filter`); quaternion
//!   attitude throughout, no Euler angles inside.
//! - Updates: barometric altitude, 3-axis magnetometer, GPS position and velocity, and a
//!   zero-velocity pseudo-measurement while landed with motors off; each behind a χ² gate.
//! - Delays as PX4 EKF2 handles them: the filter runs on a *delayed fusion horizon* (now minus
//!   the GPS delay), so every measurement is fused at the time it was taken, from a state
//!   history of buffered IMU intervals; an *output predictor* re-integrates the buffered IMU
//!   intervals from the horizon to now for the published estimate.
//! - Alignment from accelerometer + magnetometer (TRIAD) over the first samples, at rest or in
//!   steady hover; with GPS the estimate is valid once the first fix has set the position.
//! - Health, not crashes: bad samples are rejected and counted; repeated gate failures mark the
//!   estimate degraded; a covariance that stops being finite resets (re-aligns) the filter.

mod align;
mod config;
pub mod filter;
mod measurements;
mod running;
mod validate;

use super::Estimator;
use crate::math::Vec3;
use crate::messages::{estimate_source, health_bits, SensorFrame, VehicleStateEstimate};
use crate::sensors::baro::altitude_from_pressure;
use filter::{Cov, ImuDelta, Nominal};
use measurements::{GpsFix, Measurement};
use running::{Output, Running};

pub use align::{triad, Alignment, ALIGN_FORCE_BAND_G};
pub use config::{DragModel, EkfConfig};

/// Rotor speed below which a rotor counts as stopped (zero-velocity updates on the ground), rad/s.
const ROTOR_STOPPED_RAD_S: f64 = 50.0;
/// At rest: the specific force within this of gravity (m/s²) and the rate below this (rad/s).
const AT_REST_FORCE_TOLERANCE: f64 = 0.5;
const AT_REST_RATE_RAD_S: f64 = 0.1;
/// Drag fusion only in calm flight (thrust along body z, the drag model holds), rad/s.
const DRAG_FUSION_MAX_RATE_RAD_S: f64 = 1.0;
/// Gate-failure score: +5 per rejection, −1 per acceptance, capped; above the threshold the
/// estimate is flagged degraded.
const REJECTION_SCORE_STEP: u32 = 5;
const REJECTION_SCORE_CAP: u32 = 100;
const DEGRADED_ABOVE: u32 = 20;

/// What the filter has done, for health reporting and the run summary.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct EkfCounters {
    /// Sensor samples refused before fusion (NaN, impossible values).
    pub rejected_samples: u64,
    /// Measurements refused by their χ² gate.
    pub rejected_fusions: u64,
    /// Measurements fused.
    pub fusions: u64,
    /// Full resets (re-alignment after the covariance stopped being finite).
    pub resets: u64,
    /// Position/velocity or height reset to GPS / barometer after persistent rejections.
    pub state_resets: u64,
}

/// Health bookkeeping that survives a reset of the filter.
#[derive(Debug, Clone, Default)]
struct Health {
    counters: EkfCounters,
    /// Gate failures among the last fusions (for the degraded flag).
    recent_rejections: u32,
    gps_rejected_in_a_row: u32,
    baro_rejected_in_a_row: u32,
    /// A reset happened since the last published estimate.
    reset_flag: bool,
}

impl Health {
    /// Counts a fusion's outcome.
    fn record(&mut self, m: &Measurement, accepted: bool) {
        match m {
            Measurement::Gps(_) => {
                self.gps_rejected_in_a_row = if accepted { 0 } else { self.gps_rejected_in_a_row + 1 }
            }
            Measurement::Altitude(_) => {
                self.baro_rejected_in_a_row = if accepted { 0 } else { self.baro_rejected_in_a_row + 1 }
            }
            _ => {}
        }
        if accepted {
            self.counters.fusions += 1;
            self.recent_rejections = self.recent_rejections.saturating_sub(1);
        } else {
            self.counters.rejected_fusions += 1;
            self.recent_rejections = (self.recent_rejections + REJECTION_SCORE_STEP).min(REJECTION_SCORE_CAP);
        }
    }
}

/// Where the filter is: waiting for an attitude, or filtering.
#[derive(Debug, Clone)]
enum Stage {
    /// Averaging specific force and field until TRIAD gives an attitude.
    Aligning(Alignment),
    /// Aligned.
    Running(Box<Running>),
}

/// The error-state EKF (module docs).
#[derive(Debug, Clone)]
pub struct Ekf {
    cfg: EkfConfig,
    stage: Stage,
    health: Health,
    last_gyro: Vec3,
}

impl Ekf {
    /// A filter waiting to align.
    pub fn new(cfg: EkfConfig) -> Self {
        Ekf {
            cfg,
            stage: Stage::Aligning(Alignment::default()),
            health: Health::default(),
            last_gyro: Vec3::zeros(),
        }
    }

    /// What the filter has done so far.
    pub fn counters(&self) -> EkfCounters {
        self.health.counters
    }

    /// The filter at its fusion horizon: time (ns), nominal state and full covariance; `None`
    /// before alignment.
    pub fn horizon(&self) -> Option<(u64, Nominal, Cov)> {
        match &self.stage {
            Stage::Running(r) => Some((r.t_filter_ns, r.filter.x, r.filter.cov)),
            Stage::Aligning(_) => None,
        }
    }

    /// Back to alignment (the covariance stopped being sane).
    fn reset(&mut self) {
        self.stage = Stage::Aligning(Alignment::default());
        self.health.counters.resets += 1;
        self.health.reset_flag = true;
    }

    /// Validates the frame's samples; feeds the alignment or queues measurements; returns the
    /// IMU interval, if the frame has a usable one.
    fn ingest(&mut self, frame: &SensorFrame) -> Option<ImuDelta> {
        let now = frame.clock.stamp.time_ns;
        let mut delta = None;
        let rejected = &mut self.health.counters.rejected_samples;
        if let Some(m) = &frame.imu {
            if validate::imu_ok(m, self.cfg.imu_period_ns) {
                let dt = m.integral_dt_ns as f64 * 1e-9;
                delta = Some(ImuDelta {
                    t_end_ns: m.timestamp_sample_ns,
                    dt,
                    dtheta: Vec3::from(m.delta_angle_rad),
                    dvel: Vec3::from(m.delta_velocity_m_s),
                    clipped: m.clipping & 0b111 != 0,
                });
                self.last_gyro = Vec3::from(m.gyro_rad_s);
            } else {
                *rejected += 1;
            }
        }
        let mut queued: Vec<(u64, Measurement)> = Vec::new();
        if let Some(b) = &frame.baro {
            if validate::baro_ok(b) {
                let z = altitude_from_pressure(b.pressure_pa) - self.cfg.home.altitude_m;
                match &mut self.stage {
                    Stage::Aligning(a) => a.altitude = Some(z),
                    Stage::Running(_) => queued.push((b.timestamp_sample_ns, Measurement::Altitude(z))),
                }
            } else {
                *rejected += 1;
            }
        }
        if let Some(m) = &frame.mag {
            if validate::mag_ok(m) {
                let b = Vec3::from(m.field_gauss);
                match &mut self.stage {
                    Stage::Aligning(a) => a.add_mag(&b),
                    Stage::Running(_) => queued.push((m.timestamp_sample_ns, Measurement::Field(b))),
                }
            } else {
                *rejected += 1;
            }
        }
        let aligned = matches!(self.stage, Stage::Running(_));
        if let Some(g) = &frame.gps {
            if validate::gps_ok(g) && self.cfg.gps_enabled {
                let fix = GpsFix {
                    p_w: self.cfg.home.to_enu(g.latitude_deg, g.longitude_deg, g.altitude_m),
                    v_w: Vec3::from(g.velocity_enu_m_s),
                    sigma_h_m: g.eph_m.max(0.01),
                    sigma_v_m: g.epv_m.max(0.01),
                    sigma_vel_m_s: g.speed_accuracy_m_s.max(0.01),
                };
                if aligned {
                    // The naive variant pretends the fix is current.
                    let t = if self.cfg.delayed_fusion {
                        g.timestamp_sample_ns
                    } else {
                        now
                    };
                    queued.push((t, Measurement::Gps(fix)));
                }
            } else if !validate::gps_ok(g) {
                *rejected += 1;
            }
        }
        if let (Some(e), Some(d)) = (&frame.esc, &delta) {
            let speeds = &e.rotor_speed_rad_s[..(e.count as usize).min(e.rotor_speed_rad_s.len())];
            // Landed with motors off: the vehicle cannot move (zero-velocity update).
            let spinning = speeds.iter().any(|w| *w > ROTOR_STOPPED_RAD_S);
            let still = (d.dvel.norm() / d.dt - self.cfg.gravity_w.norm()).abs() < AT_REST_FORCE_TOLERANCE
                && d.dtheta.norm() / d.dt < AT_REST_RATE_RAD_S;
            if !spinning && still && aligned {
                queued.push((d.t_end_ns, Measurement::ZeroVelocity));
            }
            // Without GPS, drag is what observes horizontal velocity (and tilt); only in calm
            // flight, where thrust is along body z and the drag model holds.
            if let (false, true, true, Some(drag)) = (self.cfg.gps_enabled, aligned, spinning, &self.cfg.drag) {
                if d.dtheta.norm() / d.dt < DRAG_FUSION_MAX_RATE_RAD_S {
                    let f = d.dvel / d.dt;
                    queued.push((
                        d.t_end_ns,
                        Measurement::Drag {
                            force_xy: [f.x, f.y],
                            per_mass: drag.per_mass(speeds),
                        },
                    ));
                }
            }
        }
        if let Stage::Running(r) = &mut self.stage {
            for (t, m) in queued {
                r.queue(t, m);
            }
        }
        delta
    }

    fn estimate(&self, frame: &SensorFrame, output: Option<Output>) -> VehicleStateEstimate {
        let stamp = frame.clock.stamp;
        let mut health = 0;
        if self.health.reset_flag {
            health |= health_bits::RESET;
        }
        let Some(out) = output else {
            return VehicleStateEstimate {
                stamp,
                health,
                source: estimate_source::EKF,
                ..Default::default()
            };
        };
        health |= health_bits::ALIGNED;
        if out.position_set {
            health |= health_bits::VALID;
        }
        if self.cfg.gps_enabled && out.position_set {
            health |= health_bits::POSITION_AIDED;
        }
        if self.health.recent_rejections > DEGRADED_ABOVE {
            health |= health_bits::DEGRADED;
        }
        let mut variance = [0.0; 15];
        for (i, v) in variance.iter_mut().enumerate() {
            *v = out.cov[(i, i)];
        }
        let x = out.x;
        VehicleStateEstimate {
            stamp,
            position_m: x.p.into(),
            velocity_m_s: x.v.into(),
            q_wxyz: [x.q.w, x.q.i, x.q.j, x.q.k],
            angular_velocity_rad_s: (self.last_gyro - x.bg).into(),
            gyro_bias_rad_s: x.bg.into(),
            accel_bias_m_s2: x.ba.into(),
            variance,
            health,
            source: estimate_source::EKF,
        }
    }
}

impl Estimator for Ekf {
    fn update(&mut self, frame: &SensorFrame) -> VehicleStateEstimate {
        let now = frame.clock.stamp.time_ns;
        let delta = self.ingest(frame);
        if let Some(d) = delta {
            match &mut self.stage {
                Stage::Aligning(a) => {
                    a.add_imu(&(d.dvel / d.dt), self.cfg.gravity_w.norm());
                    if let Some(q) = a.attitude(self.cfg.align_samples, &self.cfg.mag_field_w) {
                        let running = Running::start(&self.cfg, q, d.t_end_ns, a.altitude);
                        self.stage = Stage::Running(Box::new(running));
                    }
                }
                Stage::Running(r) => r.imu_buffer.push_back(d),
            }
        }
        let mut output = None;
        if let Stage::Running(r) = &mut self.stage {
            let horizon = if self.cfg.delayed_fusion {
                now.saturating_sub(self.cfg.horizon_ns)
            } else {
                now
            };
            r.advance_to(horizon, &self.cfg, &mut self.health);
            if r.healthy() {
                output = Some(r.output(&self.cfg));
            } else {
                self.reset();
            }
        }
        let estimate = self.estimate(frame, output);
        self.health.reset_flag = false;
        estimate
    }
}
