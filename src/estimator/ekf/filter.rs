//! The error-state (multiplicative) Kalman filter core, after Solà, "Quaternion kinematics for
//! the error-state Kalman filter" (2017), §5–6, with a local (body-frame) attitude error:
//! q_true = q ⊗ Exp(δθ).
//!
//! Nominal state: p, v (world ENU), q (body → world), b_g, b_a (body). Error state
//! δx = [δp, δv, δθ, δb_g, δb_a] (15) with covariance P. Prediction uses IMU delta angle Δθ and
//! delta velocity Δv over dt; updates are generic linearised measurements with a χ² gate and
//! the Joseph-form covariance update.

use nalgebra::{SMatrix, SVector};

use crate::math::so3::{right_jacobian, skew};
use crate::math::{Mat3, Quat, Vec3};

/// Dimension of the error state δx = [δp, δv, δθ, δb_g, δb_a].
pub const N: usize = 15;
/// Offset of δp (world ENU, m) in the error state.
pub const P: usize = 0;
/// Offset of δv (world ENU, m/s) in the error state.
pub const V: usize = 3;
/// Offset of δθ (local attitude error, body, rad) in the error state.
pub const TH: usize = 6;
/// Offset of δb_g (gyro bias, body, rad/s) in the error state.
pub const BG: usize = 9;
/// Offset of δb_a (accelerometer bias, body, m/s²) in the error state.
pub const BA: usize = 12;

/// Error-state covariance P (N × N), in the units of the error-state blocks.
pub type Cov = SMatrix<f64, N, N>;

/// The nominal state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Nominal {
    /// Position, world ENU, m.
    pub p: Vec3,
    /// Velocity, world ENU, m/s.
    pub v: Vec3,
    /// Attitude, body → world.
    pub q: Quat,
    /// Gyroscope bias, body, rad/s.
    pub bg: Vec3,
    /// Accelerometer bias, body, m/s².
    pub ba: Vec3,
}

/// One IMU interval: integrals over `dt` ending at `t_end_ns`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImuDelta {
    /// Simulation time at the end of the interval, ns.
    pub t_end_ns: u64,
    /// Length of the interval, s.
    pub dt: f64,
    /// Delta angle (integrated angular rate) over the interval, body, rad.
    pub dtheta: Vec3,
    /// Delta velocity (integrated specific force) over the interval, body, m/s.
    pub dvel: Vec3,
    /// An axis saturated during the interval: the increments are not to be trusted fully.
    pub clipped: bool,
}

impl ImuDelta {
    /// The first `fraction` (0..1) of this interval, assuming constant rates over it.
    pub fn part(&self, fraction: f64) -> ImuDelta {
        ImuDelta {
            t_end_ns: self.t_end_ns,
            dt: self.dt * fraction,
            dtheta: self.dtheta * fraction,
            dvel: self.dvel * fraction,
            ..*self
        }
    }
}

/// Continuous noise of the IMU as the filter models it (densities, per √s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProcessNoise {
    /// Accelerometer white-noise density, m/s²/√Hz (drives δv).
    pub accel_density: f64,
    /// Gyroscope white-noise density, rad/s/√Hz (drives δθ).
    pub gyro_density: f64,
    /// Accelerometer bias random walk, m/s³/√Hz.
    pub accel_bias_walk: f64,
    /// Gyroscope bias random walk, rad/s²/√Hz.
    pub gyro_bias_walk: f64,
}

fn block3(m: &mut Cov, r: usize, c: usize, b: &Mat3) {
    m.fixed_view_mut::<3, 3>(r, c).copy_from(b);
}

/// Mean-attitude rotation of an interval and the bias-corrected increments.
fn corrected(x: &Nominal, d: &ImuDelta) -> (Vec3, Vec3, Quat) {
    let dth = d.dtheta - x.bg * d.dt;
    let dv_b = d.dvel - x.ba * d.dt;
    let q_mid = x.q * Quat::from_scaled_axis(dth * 0.5);
    (dth, dv_b, q_mid)
}

/// Nominal state after one IMU interval (midpoint attitude for the velocity increment).
pub fn propagate(x: &Nominal, d: &ImuDelta, gravity_w: &Vec3) -> Nominal {
    let (dth, dv_b, q_mid) = corrected(x, d);
    let dv_w = q_mid * dv_b + gravity_w * d.dt;
    Nominal {
        p: x.p + x.v * d.dt + dv_w * (0.5 * d.dt),
        v: x.v + dv_w,
        q: x.q * Quat::from_scaled_axis(dth),
        bg: x.bg,
        ba: x.ba,
    }
}

/// Error-state transition of one interval (Solà §5.4, exact in the midpoint attitude and the
/// bias Jacobians; position terms to second order in dt).
pub fn transition(x: &Nominal, d: &ImuDelta) -> Cov {
    let (dth, dv_b, q_mid) = corrected(x, d);
    let r_mid = q_mid.to_rotation_matrix().into_inner();
    let half = Quat::from_scaled_axis(dth * 0.5).to_rotation_matrix().into_inner();
    let dt = d.dt;
    let mut f = Cov::identity();
    let v_th = -r_mid * skew(&dv_b) * half.transpose();
    let v_ba = -r_mid * dt;
    // R_mid = R Exp(½(Δθ − b_g dt)): a gyro bias error turns the mid attitude too.
    let v_bg = r_mid * skew(&dv_b) * right_jacobian(&(dth * 0.5)) * (0.5 * dt);
    block3(&mut f, P, V, &(Mat3::identity() * dt));
    block3(&mut f, P, TH, &(v_th * (0.5 * dt)));
    block3(&mut f, P, BA, &(v_ba * (0.5 * dt)));
    block3(&mut f, P, BG, &(v_bg * (0.5 * dt)));
    block3(&mut f, V, TH, &v_th);
    block3(&mut f, V, BA, &v_ba);
    block3(&mut f, V, BG, &v_bg);
    block3(
        &mut f,
        TH,
        TH,
        &Quat::from_scaled_axis(dth)
            .to_rotation_matrix()
            .into_inner()
            .transpose(),
    );
    block3(&mut f, TH, BG, &(-right_jacobian(&dth) * dt));
    f
}

/// Consecutive intervals as one: durations and velocity changes summed (the velocity changes
/// in the first interval's body frame), rotations composed, clipped if any was; None if there
/// are none.
pub fn compose<'a>(intervals: impl IntoIterator<Item = &'a ImuDelta>) -> Option<ImuDelta> {
    let mut window: Option<ImuDelta> = None;
    let mut turned = Quat::identity();
    for d in intervals {
        let w = window.get_or_insert(ImuDelta {
            dt: 0.0,
            dtheta: Vec3::zeros(),
            dvel: Vec3::zeros(),
            clipped: false,
            ..*d
        });
        w.t_end_ns = d.t_end_ns;
        w.dt += d.dt;
        w.dvel += turned * d.dvel;
        w.clipped |= d.clipped;
        turned *= Quat::from_scaled_axis(d.dtheta);
    }
    window.map(|w| ImuDelta {
        dtheta: turned.scaled_axis(),
        ..w
    })
}

/// Process noise of one interval.
pub fn process_noise(noise: &ProcessNoise, dt: f64) -> Cov {
    let mut q = Cov::zeros();
    let qv = noise.accel_density.powi(2) * dt;
    let qth = noise.gyro_density.powi(2) * dt;
    let qbg = noise.gyro_bias_walk.powi(2) * dt;
    let qba = noise.accel_bias_walk.powi(2) * dt;
    for k in 0..3 {
        q[(V + k, V + k)] = qv;
        q[(P + k, P + k)] = 0.25 * dt * dt * qv;
        q[(P + k, V + k)] = 0.5 * dt * qv;
        q[(V + k, P + k)] = 0.5 * dt * qv;
        q[(TH + k, TH + k)] = qth;
        q[(BG + k, BG + k)] = qbg;
        q[(BA + k, BA + k)] = qba;
    }
    q
}

/// Velocity variance added for an IMU interval with a saturated axis, (m/s)².
pub const CLIPPED_VELOCITY_VAR: f64 = 0.25;

/// Outcome of a measurement update.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Fusion {
    /// The measurement passed the gate and was fused.
    Accepted {
        /// Normalised innovation squared yᵀ S⁻¹ y.
        nis: f64,
    },
    /// The measurement failed the gate (or S was singular: `nis` infinite) and was not fused.
    Rejected {
        /// Normalised innovation squared yᵀ S⁻¹ y.
        nis: f64,
    },
}

/// The filter: nominal state and error covariance.
#[derive(Debug, Clone, PartialEq)]
pub struct Filter {
    /// Nominal state.
    pub x: Nominal,
    /// Covariance of the error state about `x`.
    pub cov: Cov,
}

impl Filter {
    /// Propagates state and covariance over one IMU interval (Solà §5.4); a clipped interval widens the velocity variance.
    pub fn predict(&mut self, d: &ImuDelta, gravity_w: &Vec3, noise: &ProcessNoise) {
        let f = transition(&self.x, d);
        self.x = propagate(&self.x, d, gravity_w);
        self.cov = f * self.cov * f.transpose() + process_noise(noise, d.dt);
        if d.clipped {
            // A saturated accelerometer lost part of a real velocity change (a hard landing, a
            // crash): widen the velocity uncertainty so the aiding sensors can pull it back. An
            // impact can take the whole speed, so the variance is at least the speed squared.
            let floor = CLIPPED_VELOCITY_VAR + self.x.v.norm_squared();
            for k in 0..3 {
                let var = &mut self.cov[(V + k, V + k)];
                *var = (*var + CLIPPED_VELOCITY_VAR).max(floor);
            }
        }
        self.cov = (self.cov + self.cov.transpose()) * 0.5;
    }

    /// Fuses innovation `y` = z − h(x) with Jacobian `h` (∂h/∂δx) and noise `r`, if its
    /// normalised innovation squared passes `gate` (a χ² quantile for M degrees of freedom).
    pub fn update<const M: usize>(
        &mut self,
        y: &SVector<f64, M>,
        h: &SMatrix<f64, M, N>,
        r: &SMatrix<f64, M, M>,
        gate: f64,
    ) -> Fusion {
        let ph = self.cov * h.transpose();
        let s = h * ph + r;
        let Some(s_inv) = s.try_inverse() else {
            return Fusion::Rejected { nis: f64::INFINITY };
        };
        let nis = (y.transpose() * s_inv * y)[(0, 0)];
        if !(nis.is_finite() && nis <= gate) {
            return Fusion::Rejected { nis };
        }
        let k = ph * s_inv;
        let dx = k * y;
        let ikh = Cov::identity() - k * h;
        self.cov = ikh * self.cov * ikh.transpose() + k * r * k.transpose();
        self.cov = (self.cov + self.cov.transpose()) * 0.5;
        self.inject(&dx);
        Fusion::Accepted { nis }
    }

    /// Adds an error-state correction to the nominal state (the error is then reset to 0; the
    /// reset Jacobian ≈ I for small δθ).
    pub fn inject(&mut self, dx: &SVector<f64, N>) {
        let part = |i: usize| Vec3::new(dx[i], dx[i + 1], dx[i + 2]);
        self.x.p += part(P);
        self.x.v += part(V);
        self.x.q *= Quat::from_scaled_axis(part(TH));
        self.x.bg += part(BG);
        self.x.ba += part(BA);
    }

    /// Covariance is finite, symmetric enough and not absurd.
    pub fn healthy(&self) -> bool {
        (0..N).all(|i| {
            let d = self.cov[(i, i)];
            (0.0..1e8).contains(&d)
        })
    }
}

/// χ² quantiles at 99.99 % for 1..=6 degrees of freedom (gates of the updates).
pub const CHI2_9999: [f64; 6] = [15.137, 18.421, 21.108, 23.513, 25.745, 27.856];

#[cfg(test)]
mod tests {
    use super::*;

    fn nominal() -> Nominal {
        Nominal {
            p: Vec3::new(1.0, 2.0, 3.0),
            v: Vec3::new(0.5, -0.2, 0.1),
            q: Quat::from_euler_angles(0.3, -0.2, 1.0),
            bg: Vec3::new(0.01, -0.02, 0.005),
            ba: Vec3::new(0.05, 0.02, -0.03),
        }
    }

    /// Error-state difference b ⊖ a.
    fn minus(b: &Nominal, a: &Nominal) -> SVector<f64, N> {
        let mut d = SVector::<f64, N>::zeros();
        let dq = (a.q.inverse() * b.q).scaled_axis();
        for k in 0..3 {
            d[P + k] = b.p[k] - a.p[k];
            d[V + k] = b.v[k] - a.v[k];
            d[TH + k] = dq[k];
            d[BG + k] = b.bg[k] - a.bg[k];
            d[BA + k] = b.ba[k] - a.ba[k];
        }
        d
    }

    #[test]
    fn transition_matches_finite_differences_of_the_propagation() {
        let x = nominal();
        let d = ImuDelta {
            t_end_ns: 0,
            dt: 0.004,
            dtheta: Vec3::new(0.08, -0.05, 0.02),
            dvel: Vec3::new(0.01, 0.02, 0.04),
            clipped: false,
        };
        let g = Vec3::new(0.0, 0.0, -9.80665);
        let f = transition(&x, &d);
        let x1 = propagate(&x, &d, &g);
        let eps = 1e-6;
        for j in 0..N {
            let mut e = SVector::<f64, N>::zeros();
            e[j] = eps;
            let mut fp = Filter { x, cov: Cov::zeros() };
            fp.inject(&e);
            let mut fm = Filter { x, cov: Cov::zeros() };
            fm.inject(&(-e));
            let col = (minus(&propagate(&fp.x, &d, &g), &x1) - minus(&propagate(&fm.x, &d, &g), &x1)) / (2.0 * eps);
            for i in 0..N {
                assert!(
                    (col[i] - f[(i, j)]).abs() < 2e-6,
                    "F[{i},{j}] = {} vs {}",
                    f[(i, j)],
                    col[i]
                );
            }
        }
    }
}
