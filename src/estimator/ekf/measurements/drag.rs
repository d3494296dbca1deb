//! Multirotor drag (PX4 EKF2's drag fusion, zero wind): the body x/y specific force is
//! h(x) = −k ⊙ (Rᵀ v)_xy + b_a,xy, which observes horizontal velocity (and tilt) without GPS.

use nalgebra::{SMatrix, SVector};

use crate::estimator::ekf::filter::{Filter, Fusion, Nominal, BA, CHI2_9999, N, TH, V};
use crate::math::so3::skew;

/// Specific-force noise of the drag model (unmodelled aerodynamics, vibration), m/s².
const DRAG_FORCE_SIGMA: f64 = 0.05;

/// Fuses the mean body x/y specific force `force_xy` (m/s²) with drag factors `per_mass` (1/s).
pub fn fuse(f: &mut Filter, at: &Nominal, force_xy: &[f64; 2], per_mass: &[f64; 2]) -> Fusion {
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
    let sigma = DRAG_FORCE_SIGMA;
    f.update(
        &y,
        &h,
        &(SMatrix::<f64, 2, 2>::identity() * sigma * sigma),
        CHI2_9999[1],
    )
}
