//! GPS position and velocity: h(x) = (p, v), with the receiver's own accuracy estimates as
//! noise.

use nalgebra::{SMatrix, SVector};

use crate::estimator::ekf::filter::{Filter, Fusion, Nominal, CHI2_9999, N, P, V};
use crate::math::Vec3;

/// A fix converted to the world frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GpsFix {
    /// Position, world ENU, m.
    pub p_w: Vec3,
    /// Velocity, world ENU, m/s.
    pub v_w: Vec3,
    /// Horizontal position accuracy (1σ), m.
    pub sigma_h_m: f64,
    /// Vertical position accuracy (1σ), m.
    pub sigma_v_m: f64,
    /// Velocity accuracy (1σ), m/s.
    pub sigma_vel_m_s: f64,
}

/// Fuses a fix.
pub fn fuse(f: &mut Filter, at: &Nominal, fix: &GpsFix) -> Fusion {
    let mut y = SVector::<f64, 6>::zeros();
    let mut h = SMatrix::<f64, 6, N>::zeros();
    let mut r = SMatrix::<f64, 6, 6>::zeros();
    for k in 0..3 {
        y[k] = fix.p_w[k] - at.p[k];
        y[3 + k] = fix.v_w[k] - at.v[k];
        h[(k, P + k)] = 1.0;
        h[(3 + k, V + k)] = 1.0;
        let s = if k < 2 { fix.sigma_h_m } else { fix.sigma_v_m };
        r[(k, k)] = s * s;
        r[(3 + k, 3 + k)] = fix.sigma_vel_m_s * fix.sigma_vel_m_s;
    }
    f.update(&y, &h, &r, CHI2_9999[5])
}
