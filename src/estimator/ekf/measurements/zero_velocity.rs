//! Zero-velocity pseudo-measurement while landed with motors off: h(x) = v, z = 0.

use nalgebra::SMatrix;

use crate::estimator::ekf::filter::{Filter, Fusion, Nominal, CHI2_9999, N, V};

/// How still a landed vehicle is taken to be (ground vibration, settling), m/s.
const ZERO_VELOCITY_SIGMA: f64 = 0.03;

/// Fuses v = 0.
pub fn fuse(f: &mut Filter, at: &Nominal) -> Fusion {
    let y = -at.v;
    let mut h = SMatrix::<f64, 3, N>::zeros();
    h.fixed_view_mut::<3, 3>(0, V).copy_from(&nalgebra::Matrix3::identity());
    f.update(
        &y,
        &h,
        &(SMatrix::<f64, 3, 3>::identity() * ZERO_VELOCITY_SIGMA.powi(2)),
        CHI2_9999[2],
    )
}
