//! Estimator evaluation against ground truth: RMS and maximum errors of position (m),
//! velocity (m/s), attitude (deg) and IMU biases, and the average NEES from the published
//! variances (diagonal: the message carries only the covariance diagonal). Counts only ticks
//! where the estimate is valid.

use serde::{Deserialize, Serialize};

use crate::math::{Quat, Vec3};
use crate::messages::{health_bits, VehicleOdometry, VehicleStateEstimate};

/// RMS and maximum of one error quantity.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct ErrorStats {
    /// Root mean square over the valid ticks, in the quantity's unit (0 with no valid tick).
    pub rms: f64,
    /// Largest absolute value over the valid ticks.
    pub max: f64,
}

/// One vehicle's estimator against ground truth over a run (the `estimator` section of
/// `summary.json`). Errors are magnitudes of truth − estimate, over valid ticks only.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EstimatorReport {
    /// The vehicle's name.
    pub vehicle: String,
    /// Which estimator: `ekf`, `dead-reckoning`, `ground-truth` or `custom`.
    pub estimator: String,
    /// Ticks with a valid estimate ([`health_bits::VALID`]).
    pub valid_ticks: u64,
    /// All ticks observed.
    pub ticks: u64,
    /// 3-D position error, m, world.
    pub position_m: ErrorStats,
    /// Horizontal position error at the end of the run, m (drift without GPS).
    pub final_horizontal_error_m: f64,
    /// Vertical position error, m (its RMS and largest magnitude).
    pub altitude_m: ErrorStats,
    /// Velocity error magnitude, m/s, world.
    pub velocity_m_s: ErrorStats,
    /// Attitude error: the angle of the rotation from estimate to truth, deg.
    pub attitude_deg: ErrorStats,
    /// Gyro bias error magnitude, rad/s, against the IMU model's true bias.
    pub gyro_bias_rad_s: ErrorStats,
    /// Accelerometer bias error magnitude, m/s², against the IMU model's true bias.
    pub accel_bias_m_s2: ErrorStats,
    /// Mean normalised estimation error squared over the 15 error states (diagonal covariance);
    /// 15 for a consistent filter; NaN (`null` in JSON) for an estimator without a covariance.
    #[serde(deserialize_with = "nan_if_null")]
    pub average_nees: f64,
}

/// JSON has no NaN: serde_json writes it as `null`, read back here as NaN.
fn nan_if_null<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

#[derive(Debug, Clone, Default)]
struct Acc {
    sum_sq: f64,
    max: f64,
    n: u64,
}

impl Acc {
    fn add(&mut self, e: f64) {
        self.sum_sq += e * e;
        self.max = self.max.max(e.abs());
        self.n += 1;
    }

    fn stats(&self) -> ErrorStats {
        if self.n == 0 {
            return ErrorStats::default();
        }
        ErrorStats {
            rms: (self.sum_sq / self.n as f64).sqrt(),
            max: self.max,
        }
    }
}

/// Accumulates one vehicle's estimation errors tick by tick into an [`EstimatorReport`], in
/// constant memory.
#[derive(Debug, Clone)]
pub struct Evaluator {
    vehicle: String,
    estimator: String,
    ticks: u64,
    pos: Acc,
    alt: Acc,
    vel: Acc,
    att: Acc,
    bg: Acc,
    ba: Acc,
    nees_sum: f64,
    nees_n: u64,
    final_xy: f64,
}

fn quat(wxyz: &[f64; 4]) -> Quat {
    crate::math::quat_from_wxyz(*wxyz)
}

/// Error state (estimate ⊖ truth) in the filter's coordinates: position, velocity (world),
/// attitude (body rotation vector from estimate to truth), gyro bias, accel bias.
pub fn error_state(truth: &VehicleOdometry, est: &VehicleStateEstimate, true_bias: (Vec3, Vec3)) -> [f64; 15] {
    let mut e = [0.0; 15];
    let dq = (quat(&est.q_wxyz).inverse() * quat(&truth.q_wxyz)).scaled_axis();
    for k in 0..3 {
        e[k] = truth.position_m[k] - est.position_m[k];
        e[3 + k] = truth.velocity_m_s[k] - est.velocity_m_s[k];
        e[6 + k] = dq[k];
        e[9 + k] = true_bias.1[k] - est.gyro_bias_rad_s[k];
        e[12 + k] = true_bias.0[k] - est.accel_bias_m_s2[k];
    }
    e
}

impl Evaluator {
    /// An evaluator of `estimator` (its name for the report) on `vehicle`, with nothing observed.
    pub fn new(vehicle: &str, estimator: &str) -> Self {
        Evaluator {
            vehicle: vehicle.into(),
            estimator: estimator.into(),
            ticks: 0,
            pos: Acc::default(),
            alt: Acc::default(),
            vel: Acc::default(),
            att: Acc::default(),
            bg: Acc::default(),
            ba: Acc::default(),
            nees_sum: 0.0,
            nees_n: 0,
            final_xy: 0.0,
        }
    }

    /// One tick: truth, estimate, and the true IMU biases (accelerometer, gyroscope).
    pub fn observe(&mut self, truth: &VehicleOdometry, est: &VehicleStateEstimate, true_bias: (Vec3, Vec3)) {
        self.ticks += 1;
        if est.health & health_bits::VALID == 0 {
            return;
        }
        let e = error_state(truth, est, true_bias);
        let norm = |i: usize| (e[i] * e[i] + e[i + 1] * e[i + 1] + e[i + 2] * e[i + 2]).sqrt();
        self.pos.add(norm(0));
        self.alt.add(e[2]);
        self.vel.add(norm(3));
        self.att.add(norm(6).to_degrees());
        self.bg.add(norm(9));
        self.ba.add(norm(12));
        self.final_xy = (e[0] * e[0] + e[1] * e[1]).sqrt();
        if est.variance.iter().all(|v| *v > 0.0) {
            self.nees_sum += e.iter().zip(est.variance.iter()).map(|(x, v)| x * x / v).sum::<f64>();
            self.nees_n += 1;
        }
    }

    /// The figures so far (NEES NaN if no valid tick had all 15 variances positive).
    pub fn report(&self) -> EstimatorReport {
        EstimatorReport {
            vehicle: self.vehicle.clone(),
            estimator: self.estimator.clone(),
            valid_ticks: self.pos.n,
            ticks: self.ticks,
            position_m: self.pos.stats(),
            final_horizontal_error_m: self.final_xy,
            altitude_m: self.alt.stats(),
            velocity_m_s: self.vel.stats(),
            attitude_deg: self.att.stats(),
            gyro_bias_rad_s: self.bg.stats(),
            accel_bias_m_s2: self.ba.stats(),
            average_nees: if self.nees_n > 0 {
                self.nees_sum / self.nees_n as f64
            } else {
                f64::NAN
            },
        }
    }
}
