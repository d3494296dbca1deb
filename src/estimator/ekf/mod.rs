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

pub mod align;
pub mod filter;
pub mod validate;

use std::collections::VecDeque;

use nalgebra::{SMatrix, SVector};

use super::Estimator;
use crate::math::so3::skew;
use crate::math::{Quat, Vec3};
use crate::messages::{estimate_source, health_bits, SensorFrame, VehicleStateEstimate};
use crate::sensors::baro::{altitude_from_pressure, P0_PA};
use crate::sensors::geo::Home;
use crate::sensors::SensorConfig;
use align::Alignment;
use filter::{Cov, Filter, Fusion, ImuDelta, Nominal, ProcessNoise, BA, BG, CHI2_9999, N, P, TH, V};

/// Heading uncertainty right after alignment (the field gives it to about a degree), rad.
const YAW_ALIGN_SIGMA: f64 = 0.035;

/// Filter settings, derived from the vehicle's sensor configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct EkfConfig {
    pub noise: ProcessNoise,
    pub gravity_w: Vec3,
    pub home: Home,
    pub mag_field_w: Vec3,
    /// Magnetometer noise per sample, Gauss.
    pub mag_sigma: f64,
    /// Barometer noise per sample, Pa.
    pub baro_sigma_pa: f64,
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
    pub mass_kg: f64,
    /// Body linear drag, x and y, N/(m/s).
    pub linear_xy: [f64; 2],
    /// Rotor drag coefficient of each rotor, N/((rad/s)(m/s)).
    pub rotor_drag: Vec<f64>,
}

impl DragModel {
    pub fn from_model(m: &crate::model::VehicleModel) -> Option<Self> {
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
    fn per_mass(&self, speeds: &[f64]) -> [f64; 2] {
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
    pub fn new(
        cfg: &SensorConfig,
        model: Option<&crate::model::VehicleModel>,
        gravity_w: Vec3,
        imu_period_ns: u64,
    ) -> Self {
        let imu = &cfg.imu;
        let mag_period = 1.0 / cfg.mag.rate_hz;
        EkfConfig {
            noise: ProcessNoise {
                accel_density: imu.accel.noise_density.max(1e-3),
                gyro_density: imu.gyro.noise_density.max(1e-4),
                accel_bias_walk: imu.accel.random_walk.max(1e-4),
                gyro_bias_walk: imu.gyro.random_walk.max(1e-5),
            },
            gravity_w,
            home: cfg.home,
            mag_field_w: Vec3::from(cfg.mag.field_enu_gauss),
            mag_sigma: (cfg.mag.noise.noise_density / mag_period.sqrt()).max(1e-3),
            baro_sigma_pa: cfg.baro.noise_pa.max(0.1),
            gps_enabled: cfg.gps.enabled,
            horizon_ns: if cfg.gps.enabled {
                (cfg.gps.delay_s * 1e9).round() as u64
            } else {
                0
            },
            delayed_fusion: true,
            imu_period_ns,
            align_samples: 10,
            initial_sigma: [
                2e-3,
                0.5,
                imu.gyro.turn_on_bias_sigma.max(2e-3) * 2.0,
                imu.accel.turn_on_bias_sigma.max(2e-2) * 2.0,
            ],
            drag: model.and_then(DragModel::from_model),
        }
    }
}

/// What the filter has done, for health reporting and the run summary.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct EkfCounters {
    pub rejected_samples: u64,
    pub rejected_fusions: u64,
    pub fusions: u64,
    /// Full resets (re-alignment after the covariance stopped being finite).
    pub resets: u64,
    /// Position/velocity or height reset to GPS / barometer after persistent rejections.
    pub state_resets: u64,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Measurement {
    Altitude(f64),
    Field(Vec3),
    Gps {
        p: Vec3,
        v: Vec3,
        sigma_h: f64,
        sigma_v: f64,
        sigma_vel: f64,
    },
    ZeroVelocity,
    /// Mean body x/y specific force over an IMU interval and the drag factors then (1/s).
    Drag {
        force_xy: [f64; 2],
        per_mass: [f64; 2],
    },
}

#[derive(Debug, Clone)]
pub struct Ekf {
    cfg: EkfConfig,
    filter: Option<Filter>,
    alignment: Alignment,
    /// Filter time (end of the last applied IMU interval), ns.
    t_filter_ns: u64,
    /// The state before the last applied interval, and that interval (for mid-interval samples).
    last: Option<(Nominal, ImuDelta)>,
    /// IMU intervals between the fusion horizon and now.
    imu_buffer: VecDeque<ImuDelta>,
    /// Measurements waiting for the horizon, sorted by sample time.
    pending: VecDeque<(u64, Measurement)>,
    position_set: bool,
    counters: EkfCounters,
    /// Gate failures among the last fusions (for the degraded flag).
    recent_rejections: u32,
    gps_rejected_in_a_row: u32,
    baro_rejected_in_a_row: u32,
    reset_flag: bool,
    last_gyro: Vec3,
    output: Option<Nominal>,
    /// The covariance of `output`: the horizon's carried over the buffered intervals.
    output_cov: Option<Cov>,
}

impl Ekf {
    pub fn new(cfg: EkfConfig) -> Self {
        Ekf {
            cfg,
            filter: None,
            alignment: Alignment::default(),
            t_filter_ns: 0,
            last: None,
            imu_buffer: VecDeque::new(),
            pending: VecDeque::new(),
            position_set: false,
            counters: EkfCounters::default(),
            recent_rejections: 0,
            gps_rejected_in_a_row: 0,
            baro_rejected_in_a_row: 0,
            reset_flag: false,
            last_gyro: Vec3::zeros(),
            output: None,
            output_cov: None,
        }
    }

    pub fn counters(&self) -> EkfCounters {
        self.counters
    }

    /// The filter at its fusion horizon: time (ns), nominal state and full covariance.
    pub fn horizon(&self) -> Option<(u64, Nominal, Cov)> {
        self.filter.as_ref().map(|f| (self.t_filter_ns, f.x, f.cov))
    }

    fn start(&mut self, q: Quat, t_ns: u64) {
        let s = self.cfg.initial_sigma;
        let mut cov = Cov::zeros();
        for k in 0..3 {
            cov[(P + k, P + k)] = 100.0;
            cov[(V + k, V + k)] = s[1] * s[1];
            cov[(BG + k, BG + k)] = s[2] * s[2];
            cov[(BA + k, BA + k)] = s[3] * s[3];
        }
        // TRIAD makes the measured specific force exactly "up": a horizontal accelerometer bias b
        // becomes a tilt error δθ = (u × b)/g, u the body up axis (fully correlated). Heading
        // comes from the field, σ_yaw about u.
        let g = self.cfg.gravity_w.norm();
        let u = q.inverse_transform_vector(&Vec3::z());
        let m = skew(&u) / g;
        let p_bb = nalgebra::Matrix3::identity() * (s[3] * s[3]);
        let tilt = m * p_bb * m.transpose()
            + nalgebra::Matrix3::identity() * (s[0] * s[0])
            + u * u.transpose() * YAW_ALIGN_SIGMA.powi(2);
        cov.fixed_view_mut::<3, 3>(TH, TH).copy_from(&tilt);
        let cross = m * p_bb;
        cov.fixed_view_mut::<3, 3>(TH, BA).copy_from(&cross);
        cov.fixed_view_mut::<3, 3>(BA, TH).copy_from(&cross.transpose());
        let z = self.alignment.altitude.unwrap_or(0.0);
        cov[(P + 2, P + 2)] = 1.0;
        let x = Nominal {
            p: Vec3::new(0.0, 0.0, z),
            v: Vec3::zeros(),
            q,
            bg: Vec3::zeros(),
            ba: Vec3::zeros(),
        };
        self.filter = Some(Filter { x, cov });
        self.t_filter_ns = t_ns;
        self.last = None;
        self.imu_buffer.clear();
        self.pending.clear();
        self.position_set = !self.cfg.gps_enabled;
        if !self.cfg.gps_enabled {
            // Without GPS the horizontal position is unobservable: start at the origin, honestly
            // uncertain only in the drift that follows.
            cov_set_xy(self.filter.as_mut().expect("just set"), 0.01);
        }
    }

    fn reset(&mut self) {
        self.filter = None;
        self.alignment = Alignment::default();
        self.output = None;
        self.output_cov = None;
        self.counters.resets += 1;
        self.reset_flag = true;
    }

    fn altitude_of(&self, pressure_pa: f64) -> f64 {
        altitude_from_pressure(pressure_pa) - self.cfg.home.altitude_m
    }

    /// Metres of altitude per pascal at this pressure (from the ISA formula's derivative).
    fn m_per_pa(pressure_pa: f64) -> f64 {
        44_330.0 / (5.255 * P0_PA) * (pressure_pa / P0_PA).powf(1.0 / 5.255 - 1.0)
    }

    fn queue(&mut self, t_ns: u64, m: Measurement) {
        let at = self
            .pending
            .iter()
            .position(|(t, _)| *t > t_ns)
            .unwrap_or(self.pending.len());
        self.pending.insert(at, (t_ns, m));
    }

    /// State at `t_ns` inside the last applied interval (linear in the interval's increments).
    fn state_at(&self, t_ns: u64) -> Nominal {
        let f = self.filter.as_ref().expect("aligned");
        match &self.last {
            Some((before, d)) if t_ns < self.t_filter_ns => {
                let start = d.t_end_ns.saturating_sub((d.dt * 1e9).round() as u64);
                let fraction = ((t_ns.saturating_sub(start)) as f64 / (d.dt * 1e9)).clamp(0.0, 1.0);
                filter::propagate(before, &d.part(fraction), &self.cfg.gravity_w)
            }
            _ => f.x,
        }
    }

    fn fuse(&mut self, t_ns: u64, m: Measurement) {
        let at = self.state_at(t_ns);
        let f = self.filter.as_mut().expect("aligned");
        let outcome = match m {
            Measurement::Altitude(z) if self.baro_rejected_in_a_row >= BARO_RESET_AFTER => {
                reset_height(f, z, self.cfg.baro_sigma_pa / 11.0);
                self.baro_rejected_in_a_row = 0;
                self.reset_flag = true;
                self.counters.state_resets += 1;
                return;
            }
            Measurement::Altitude(z) => {
                let y = SVector::<f64, 1>::new(z - at.p.z);
                let mut h = SMatrix::<f64, 1, N>::zeros();
                h[(0, P + 2)] = 1.0;
                let sigma = self.cfg.baro_sigma_pa
                    * Self::m_per_pa(P0_PA * (1.0 - (at.p.z + self.cfg.home.altitude_m) / 44_330.0).powf(5.255));
                f.update(&y, &h, &SMatrix::<f64, 1, 1>::new(sigma * sigma), CHI2_9999[0])
            }
            Measurement::Field(b) => {
                let predicted = at.q.inverse_transform_vector(&self.cfg.mag_field_w);
                let y = b - predicted;
                let mut h = SMatrix::<f64, 3, N>::zeros();
                h.fixed_view_mut::<3, 3>(0, TH).copy_from(&skew(&predicted));
                let r = SMatrix::<f64, 3, 3>::identity() * self.cfg.mag_sigma.powi(2);
                f.update(&y, &h, &r, CHI2_9999[2])
            }
            Measurement::Gps {
                p,
                v,
                sigma_h,
                sigma_v,
                sigma_vel,
            } => {
                if !self.position_set || self.gps_rejected_in_a_row >= GPS_RESET_AFTER {
                    // The first fix sets the position; a fix the filter keeps refusing means the
                    // filter lost track (e.g. a clipped impact), not that the GPS is wrong.
                    if self.position_set {
                        self.reset_flag = true;
                        self.counters.state_resets += 1;
                    }
                    reset_position_velocity(f, &p, &v, [sigma_h, sigma_h, sigma_v], sigma_vel);
                    self.position_set = true;
                    self.gps_rejected_in_a_row = 0;
                    return;
                }
                let mut y = SVector::<f64, 6>::zeros();
                let mut h = SMatrix::<f64, 6, N>::zeros();
                let mut r = SMatrix::<f64, 6, 6>::zeros();
                for k in 0..3 {
                    y[k] = p[k] - at.p[k];
                    y[3 + k] = v[k] - at.v[k];
                    h[(k, P + k)] = 1.0;
                    h[(3 + k, V + k)] = 1.0;
                    let s = if k < 2 { sigma_h } else { sigma_v };
                    r[(k, k)] = s * s;
                    r[(3 + k, 3 + k)] = sigma_vel * sigma_vel;
                }
                f.update(&y, &h, &r, CHI2_9999[5])
            }
            Measurement::Drag { force_xy, per_mass } => {
                // h = −k ⊙ (Rᵀ v)_xy + b_a,xy
                let v_b = at.q.inverse_transform_vector(&at.v);
                let rt = at.q.to_rotation_matrix().into_inner().transpose();
                let vx = skew(&v_b);
                let mut y = SVector::<f64, 2>::zeros();
                let mut h = SMatrix::<f64, 2, N>::zeros();
                for a in 0..2 {
                    y[a] = force_xy[a] - (-per_mass[a] * v_b[a] + at.ba[a]);
                    for c in 0..3 {
                        h[(a, V + c)] = -per_mass[a] * rt[(a, c)];
                        h[(a, TH + c)] = -per_mass[a] * vx[(a, c)];
                    }
                    h[(a, BA + a)] = 1.0;
                }
                let sigma = 0.05;
                f.update(
                    &y,
                    &h,
                    &(SMatrix::<f64, 2, 2>::identity() * sigma * sigma),
                    CHI2_9999[1],
                )
            }
            Measurement::ZeroVelocity => {
                let y = -at.v;
                let mut h = SMatrix::<f64, 3, N>::zeros();
                h.fixed_view_mut::<3, 3>(0, V).copy_from(&nalgebra::Matrix3::identity());
                f.update(
                    &y,
                    &h,
                    &(SMatrix::<f64, 3, 3>::identity() * 0.03f64.powi(2)),
                    CHI2_9999[2],
                )
            }
        };
        let accepted = matches!(outcome, Fusion::Accepted { .. });
        match m {
            Measurement::Gps { .. } => {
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
            self.recent_rejections = (self.recent_rejections + 5).min(100);
        }
    }

    /// Fuses every pending measurement taken at or before the filter time.
    fn fuse_due(&mut self) {
        while let Some((t, _)) = self.pending.front() {
            if *t > self.t_filter_ns {
                break;
            }
            let (t, m) = self.pending.pop_front().expect("peeked");
            self.fuse(t, m);
        }
    }

    fn advance_to(&mut self, horizon_ns: u64) {
        self.fuse_due();
        while let Some(d) = self.imu_buffer.front() {
            if d.t_end_ns > horizon_ns {
                break;
            }
            let d = self.imu_buffer.pop_front().expect("peeked");
            let f = self.filter.as_mut().expect("aligned");
            self.last = Some((f.x, d));
            f.predict(&d, &self.cfg.gravity_w, &self.cfg.noise);
            self.t_filter_ns = d.t_end_ns;
            self.fuse_due();
        }
    }

    fn ingest(&mut self, frame: &SensorFrame) -> Option<ImuDelta> {
        let now = frame.clock.stamp.time_ns;
        let mut delta = None;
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
                self.counters.rejected_samples += 1;
            }
        }
        let aligned = self.filter.is_some();
        if let Some(b) = &frame.baro {
            if validate::baro_ok(b) {
                let z = self.altitude_of(b.pressure_pa);
                self.alignment.altitude = Some(z);
                if aligned {
                    self.queue(b.timestamp_sample_ns, Measurement::Altitude(z));
                }
            } else {
                self.counters.rejected_samples += 1;
            }
        }
        if let Some(m) = &frame.mag {
            if validate::mag_ok(m) {
                let b = Vec3::from(m.field_gauss);
                self.alignment.add_mag(&b);
                if aligned {
                    self.queue(m.timestamp_sample_ns, Measurement::Field(b));
                }
            } else {
                self.counters.rejected_samples += 1;
            }
        }
        if let Some(g) = &frame.gps {
            if validate::gps_ok(g) && self.cfg.gps_enabled {
                let p = self.cfg.home.to_enu(g.latitude_deg, g.longitude_deg, g.altitude_m);
                let meas = Measurement::Gps {
                    p,
                    v: Vec3::from(g.velocity_enu_m_s),
                    sigma_h: g.eph_m.max(0.01),
                    sigma_v: g.epv_m.max(0.01),
                    sigma_vel: g.speed_accuracy_m_s.max(0.01),
                };
                if aligned {
                    // The naive variant pretends the fix is current.
                    let t = if self.cfg.delayed_fusion {
                        g.timestamp_sample_ns
                    } else {
                        now
                    };
                    self.queue(t, meas);
                }
            } else if !validate::gps_ok(g) {
                self.counters.rejected_samples += 1;
            }
        }
        if let (Some(e), Some(d)) = (&frame.esc, &delta) {
            let speeds = &e.rotor_speed_rad_s[..(e.count as usize).min(e.rotor_speed_rad_s.len())];
            // Landed with motors off: the vehicle cannot move (zero-velocity update).
            let spinning = speeds.iter().any(|w| *w > 50.0);
            let still = (d.dvel.norm() / d.dt - self.cfg.gravity_w.norm()).abs() < 0.5 && d.dtheta.norm() / d.dt < 0.1;
            if !spinning && still && aligned {
                self.queue(d.t_end_ns, Measurement::ZeroVelocity);
            }
            // Without GPS, drag is what observes horizontal velocity (and tilt); only in calm
            // flight, where thrust is along body z and the drag model holds.
            if let (false, true, true, Some(drag)) = (self.cfg.gps_enabled, aligned, spinning, &self.cfg.drag) {
                if d.dtheta.norm() / d.dt < 1.0 {
                    let f = d.dvel / d.dt;
                    self.queue(
                        d.t_end_ns,
                        Measurement::Drag {
                            force_xy: [f.x, f.y],
                            per_mass: drag.per_mass(speeds),
                        },
                    );
                }
            }
        }
        delta
    }

    fn estimate(&mut self, frame: &SensorFrame) -> VehicleStateEstimate {
        let stamp = frame.clock.stamp;
        let mut health = 0;
        if std::mem::take(&mut self.reset_flag) {
            health |= health_bits::RESET;
        }
        let (Some(cov), Some(out)) = (&self.output_cov, &self.output) else {
            return VehicleStateEstimate {
                stamp,
                health,
                source: estimate_source::EKF,
                ..Default::default()
            };
        };
        health |= health_bits::ALIGNED;
        if self.position_set {
            health |= health_bits::VALID;
        }
        if self.cfg.gps_enabled && self.position_set {
            health |= health_bits::POSITION_AIDED;
        }
        if self.recent_rejections > 20 {
            health |= health_bits::DEGRADED;
        }
        let mut variance = [0.0; 15];
        for (i, v) in variance.iter_mut().enumerate() {
            *v = cov[(i, i)];
        }
        VehicleStateEstimate {
            stamp,
            position_m: out.p.into(),
            velocity_m_s: out.v.into(),
            q_wxyz: [out.q.w, out.q.i, out.q.j, out.q.k],
            angular_velocity_rad_s: (self.last_gyro - out.bg).into(),
            gyro_bias_rad_s: out.bg.into(),
            accel_bias_m_s2: out.ba.into(),
            variance,
            health,
            source: estimate_source::EKF,
        }
    }
}

/// GPS fixes refused in a row before the filter's position and velocity are reset to the fix
/// (0.5 s at 10 Hz), and barometer readings before the height is reset (0.5 s at 50 Hz).
const GPS_RESET_AFTER: u32 = 5;
const BARO_RESET_AFTER: u32 = 25;

/// Sets position and velocity to a measurement and forgets their correlations.
fn reset_position_velocity(f: &mut Filter, p: &Vec3, v: &Vec3, sigma_p: [f64; 3], sigma_v: f64) {
    f.x.p = *p;
    f.x.v = *v;
    for i in 0..N {
        for k in 0..6 {
            f.cov[(i, P + k)] = 0.0;
            f.cov[(P + k, i)] = 0.0;
        }
    }
    for (k, s) in sigma_p.iter().enumerate() {
        f.cov[(P + k, P + k)] = s * s;
        f.cov[(V + k, V + k)] = sigma_v * sigma_v;
    }
}

/// Sets the height to a barometric altitude; the vertical velocity becomes uncertain too.
fn reset_height(f: &mut Filter, z: f64, sigma: f64) {
    f.x.p.z = z;
    for i in 0..N {
        for k in [P + 2, V + 2] {
            f.cov[(i, k)] = 0.0;
            f.cov[(k, i)] = 0.0;
        }
    }
    f.cov[(P + 2, P + 2)] = sigma * sigma;
    f.cov[(V + 2, V + 2)] = 0.25;
}

fn cov_set_xy(f: &mut Filter, var: f64) {
    f.cov[(P, P)] = var;
    f.cov[(P + 1, P + 1)] = var;
}

impl Ekf {
    /// The covariance of the published estimate (the horizon's state re-integrated over the
    /// buffered IMU intervals to now): the horizon's covariance carried over those intervals as
    /// one (their composed rotation and summed velocity change, ~1.5 µs instead of one
    /// prediction per interval). Without it the published variance is the horizon's, a fusion
    /// delay old: a clipped impact widened it only 120 ms after the estimate had gone wrong
    /// (published-state NEES in the thousands for those ticks). The intervals up to the last
    /// clipped one are carried apart from the rest, so the velocity lost in the impact also
    /// widens the position for the time after it.
    fn covariance_now(&self, f: &Filter) -> Cov {
        let split = self.imu_buffer.iter().rposition(|d| d.clipped).map_or(0, |i| i + 1);
        let mut carried = f.clone();
        for part in [self.imu_buffer.range(..split), self.imu_buffer.range(split..)] {
            if let Some(window) = filter::compose(part) {
                carried.predict(&window, &self.cfg.gravity_w, &self.cfg.noise);
            }
        }
        carried.cov
    }
}

impl Estimator for Ekf {
    fn update(&mut self, frame: &SensorFrame) -> VehicleStateEstimate {
        let now = frame.clock.stamp.time_ns;
        let delta = self.ingest(frame);
        match (&self.filter, delta) {
            (None, Some(d)) => {
                self.alignment.add_imu(&(d.dvel / d.dt));
                if let Some(q) = self.alignment.attitude(self.cfg.align_samples, &self.cfg.mag_field_w) {
                    self.start(q, d.t_end_ns);
                }
            }
            (Some(_), Some(d)) => self.imu_buffer.push_back(d),
            _ => {}
        }
        if self.filter.is_some() {
            let horizon = if self.cfg.delayed_fusion {
                now.saturating_sub(self.cfg.horizon_ns)
            } else {
                now
            };
            self.advance_to(horizon);
            let f = self.filter.as_ref().expect("aligned");
            if !f.healthy() || !f.x.p.iter().chain(f.x.v.iter()).all(|x| x.is_finite()) {
                self.reset();
            } else {
                let mut out = f.x;
                for d in &self.imu_buffer {
                    out = filter::propagate(&out, d, &self.cfg.gravity_w);
                }
                self.output = Some(out);
                self.output_cov = Some(self.covariance_now(f));
            }
        }
        self.estimate(frame)
    }
}
