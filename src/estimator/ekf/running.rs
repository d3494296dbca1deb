//! The aligned filter: the state at the delayed fusion horizon, the IMU intervals and the
//! measurements between the horizon and now, and the output predictor that carries the
//! horizon's state to now for the published estimate.

use std::collections::VecDeque;

use super::filter::{self, Cov, Filter, Fusion, ImuDelta, Nominal, BA, BG, N, P, TH, V};
use super::measurements::Measurement;
use super::{EkfConfig, Health};
use crate::math::so3::skew;
use crate::math::{Mat3, Quat, Vec3};

/// Heading uncertainty right after alignment (the field gives it to about a degree), rad.
const YAW_ALIGN_SIGMA: f64 = 0.035;
/// Horizontal position variance at alignment before the first GPS fix sets it, m².
const UNKNOWN_POSITION_VAR_M2: f64 = 100.0;
/// Height variance at alignment (the barometer's altitude is the start), m².
const ALIGN_HEIGHT_VAR_M2: f64 = 1.0;
/// Horizontal position variance at alignment without GPS (the origin, by definition), m².
const DEAD_RECKONING_START_VAR_M2: f64 = 0.01;
/// GPS fixes refused in a row before the filter's position and velocity are reset to the fix
/// (0.5 s at 10 Hz), and barometer readings before the height is reset (0.5 s at 50 Hz).
const GPS_RESET_AFTER: u32 = 5;
const BARO_RESET_AFTER: u32 = 25;
/// Pressure change per metre near sea level used to turn the barometer noise into the height
/// uncertainty after a height reset, Pa/m.
const BARO_RESET_PA_PER_M: f64 = 11.0;
/// Vertical velocity variance after a height reset, (m/s)².
const HEIGHT_RESET_VELOCITY_VAR: f64 = 0.25;

/// The published estimate: the horizon's state carried to now, with its covariance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Output {
    pub x: Nominal,
    pub cov: Cov,
    /// The horizontal position is known (a GPS fix set it, or there is no GPS).
    pub position_set: bool,
}

/// An aligned filter.
#[derive(Debug, Clone)]
pub(super) struct Running {
    pub filter: Filter,
    /// Filter time (end of the last applied IMU interval), ns.
    pub t_filter_ns: u64,
    /// The state before the last applied interval, and that interval (for mid-interval samples).
    last: Option<(Nominal, ImuDelta)>,
    /// IMU intervals between the fusion horizon and now.
    pub imu_buffer: VecDeque<ImuDelta>,
    /// Measurements waiting for the horizon, sorted by sample time.
    pending: VecDeque<(u64, Measurement)>,
    position_set: bool,
}

impl Running {
    /// The filter right after alignment to attitude `q` at `t_ns`, at altitude `altitude_m`
    /// (the barometer's, if it has spoken).
    pub fn start(cfg: &EkfConfig, q: Quat, t_ns: u64, altitude_m: Option<f64>) -> Self {
        let s = cfg.initial_sigma;
        let mut cov = Cov::zeros();
        for k in 0..3 {
            cov[(P + k, P + k)] = UNKNOWN_POSITION_VAR_M2;
            cov[(V + k, V + k)] = s[1] * s[1];
            cov[(BG + k, BG + k)] = s[2] * s[2];
            cov[(BA + k, BA + k)] = s[3] * s[3];
        }
        // TRIAD makes the measured specific force exactly "up": a horizontal accelerometer bias b
        // becomes a tilt error δθ = (u × b)/g, u the body up axis (fully correlated). Heading
        // comes from the field, σ_yaw about u.
        let g = cfg.gravity_w.norm();
        let u = q.inverse_transform_vector(&Vec3::z());
        let m = skew(&u) / g;
        let p_bb = Mat3::identity() * (s[3] * s[3]);
        let tilt =
            m * p_bb * m.transpose() + Mat3::identity() * (s[0] * s[0]) + u * u.transpose() * YAW_ALIGN_SIGMA.powi(2);
        cov.fixed_view_mut::<3, 3>(TH, TH).copy_from(&tilt);
        let cross = m * p_bb;
        cov.fixed_view_mut::<3, 3>(TH, BA).copy_from(&cross);
        cov.fixed_view_mut::<3, 3>(BA, TH).copy_from(&cross.transpose());
        let z = altitude_m.unwrap_or(0.0);
        cov[(P + 2, P + 2)] = ALIGN_HEIGHT_VAR_M2;
        let x = Nominal {
            p: Vec3::new(0.0, 0.0, z),
            v: Vec3::zeros(),
            q,
            bg: Vec3::zeros(),
            ba: Vec3::zeros(),
        };
        let mut filter = Filter { x, cov };
        if !cfg.gps_enabled {
            // Without GPS the horizontal position is unobservable: start at the origin, honestly
            // uncertain only in the drift that follows.
            set_horizontal_variance(&mut filter, DEAD_RECKONING_START_VAR_M2);
        }
        Running {
            filter,
            t_filter_ns: t_ns,
            last: None,
            imu_buffer: VecDeque::new(),
            pending: VecDeque::new(),
            position_set: !cfg.gps_enabled,
        }
    }

    /// Queues a measurement taken at `t_ns` for the horizon.
    pub fn queue(&mut self, t_ns: u64, m: Measurement) {
        let at = self
            .pending
            .iter()
            .position(|(t, _)| *t > t_ns)
            .unwrap_or(self.pending.len());
        self.pending.insert(at, (t_ns, m));
    }

    /// State at `t_ns` inside the last applied interval (linear in the interval's increments).
    fn state_at(&self, t_ns: u64, cfg: &EkfConfig) -> Nominal {
        match &self.last {
            Some((before, d)) if t_ns < self.t_filter_ns => {
                let start = d.t_end_ns.saturating_sub((d.dt * 1e9).round() as u64);
                let fraction = ((t_ns.saturating_sub(start)) as f64 / (d.dt * 1e9)).clamp(0.0, 1.0);
                filter::propagate(before, &d.part(fraction), &cfg.gravity_w)
            }
            _ => self.filter.x,
        }
    }

    /// Fuses `m` taken at `t_ns`, or resets the states it measures when the filter has refused
    /// that sensor for too long (or, for GPS, never had a position).
    fn fuse(&mut self, t_ns: u64, m: Measurement, cfg: &EkfConfig, health: &mut Health) {
        let at = self.state_at(t_ns, cfg);
        let f = &mut self.filter;
        match m {
            Measurement::Altitude(z) if health.baro_rejected_in_a_row >= BARO_RESET_AFTER => {
                reset_height(f, z, cfg.baro_sigma_pa / BARO_RESET_PA_PER_M);
                health.baro_rejected_in_a_row = 0;
                health.reset_flag = true;
                health.counters.state_resets += 1;
                return;
            }
            Measurement::Gps(fix) if !self.position_set || health.gps_rejected_in_a_row >= GPS_RESET_AFTER => {
                // The first fix sets the position; a fix the filter keeps refusing means the
                // filter lost track (e.g. a clipped impact), not that the GPS is wrong.
                if self.position_set {
                    health.reset_flag = true;
                    health.counters.state_resets += 1;
                }
                reset_position_velocity(
                    f,
                    &fix.p_w,
                    &fix.v_w,
                    [fix.sigma_h_m, fix.sigma_h_m, fix.sigma_v_m],
                    fix.sigma_vel_m_s,
                );
                self.position_set = true;
                health.gps_rejected_in_a_row = 0;
                return;
            }
            _ => {}
        }
        let outcome = m.fuse(f, &at, cfg);
        health.record(&m, matches!(outcome, Fusion::Accepted { .. }));
    }

    /// Fuses every pending measurement taken at or before the filter time.
    fn fuse_due(&mut self, cfg: &EkfConfig, health: &mut Health) {
        while let Some(&(t, m)) = self.pending.front() {
            if t > self.t_filter_ns {
                break;
            }
            self.pending.pop_front();
            self.fuse(t, m, cfg, health);
        }
    }

    /// Applies the buffered IMU intervals up to `horizon_ns`, fusing each measurement at its
    /// sample time.
    pub fn advance_to(&mut self, horizon_ns: u64, cfg: &EkfConfig, health: &mut Health) {
        self.fuse_due(cfg, health);
        while let Some(&d) = self.imu_buffer.front() {
            if d.t_end_ns > horizon_ns {
                break;
            }
            self.imu_buffer.pop_front();
            self.last = Some((self.filter.x, d));
            self.filter.predict(&d, &cfg.gravity_w, &cfg.noise);
            self.t_filter_ns = d.t_end_ns;
            self.fuse_due(cfg, health);
        }
    }

    /// The horizon's covariance is finite and sane and its position and velocity finite.
    pub fn healthy(&self) -> bool {
        let f = &self.filter;
        f.healthy() && f.x.p.iter().chain(f.x.v.iter()).all(|x| x.is_finite())
    }

    /// The published estimate: the horizon's state re-integrated over the buffered intervals.
    pub fn output(&self, cfg: &EkfConfig) -> Output {
        let mut x = self.filter.x;
        for d in &self.imu_buffer {
            x = filter::propagate(&x, d, &cfg.gravity_w);
        }
        Output {
            x,
            cov: self.covariance_now(cfg),
            position_set: self.position_set,
        }
    }

    /// The covariance of the published estimate (the horizon's state re-integrated over the
    /// buffered IMU intervals to now): the horizon's covariance carried over those intervals as
    /// one (their composed rotation and summed velocity change, ~1.5 µs instead of one
    /// prediction per interval). Without it the published variance is the horizon's, a fusion
    /// delay old: a clipped impact widened it only 120 ms after the estimate had gone wrong
    /// (published-state NEES in the thousands for those ticks). The intervals up to the last
    /// clipped one are carried apart from the rest, so the velocity lost in the impact also
    /// widens the position for the time after it.
    fn covariance_now(&self, cfg: &EkfConfig) -> Cov {
        let split = self.imu_buffer.iter().rposition(|d| d.clipped).map_or(0, |i| i + 1);
        let mut carried = self.filter.clone();
        for part in [self.imu_buffer.range(..split), self.imu_buffer.range(split..)] {
            if let Some(window) = filter::compose(part) {
                carried.predict(&window, &cfg.gravity_w, &cfg.noise);
            }
        }
        carried.cov
    }
}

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
    f.cov[(V + 2, V + 2)] = HEIGHT_RESET_VELOCITY_VAR;
}

fn set_horizontal_variance(f: &mut Filter, var: f64) {
    f.cov[(P, P)] = var;
    f.cov[(P + 1, P + 1)] = var;
}
