//! Magnetometer: h(x) = Rᵀ m_w, the Earth's field in the body; ∂h/∂δθ = \[h\]×.

use nalgebra::SMatrix;

use crate::estimator::ekf::filter::{Filter, Fusion, Nominal, CHI2_9999, N, TH};
use crate::estimator::ekf::EkfConfig;
use crate::math::so3::skew;
use crate::math::Vec3;

/// Fuses the field `b` measured in the body, Gauss.
pub fn fuse(f: &mut Filter, at: &Nominal, b: &Vec3, cfg: &EkfConfig) -> Fusion {
    let predicted = at.q.inverse_transform_vector(&cfg.mag_field_w);
    let y = b - predicted;
    let mut h = SMatrix::<f64, 3, N>::zeros();
    h.fixed_view_mut::<3, 3>(0, TH).copy_from(&skew(&predicted));
    let r = SMatrix::<f64, 3, 3>::identity() * cfg.mag_sigma.powi(2);
    f.update(&y, &h, &r, CHI2_9999[2])
}
