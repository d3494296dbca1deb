//! The rotation group SO(3) on unit quaternions: exponential and logarithm of rotation vectors,
//! right Jacobians, the cross-product matrix. The one home of this math: the controller's model,
//! the iLQR cost and the EKF all use these.
//!
//! Small-angle branches use series that are exact to double precision below their thresholds
//! (the closed forms lose digits there to cancellation, e.g. (1 − cos θ)/θ² at θ = 1e-5).

use super::{Mat3, Quat, Vec3};
use nalgebra::Quaternion;

/// \[v\]×, the cross-product matrix: \[v\]× w = v × w.
#[inline]
pub fn skew(v: &Vec3) -> Mat3 {
    Mat3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// Exp: rotation vector (axis × angle, rad) → unit quaternion (cos ½θ, sin ½θ n).
#[inline]
pub fn exp(phi: &Vec3) -> Quat {
    let t2 = phi.norm_squared();
    let t = t2.sqrt();
    let (c, s) = if t < 1e-6 {
        (1.0 - t2 / 8.0, 0.5 - t2 / 48.0)
    } else {
        ((0.5 * t).cos(), (0.5 * t).sin() / t)
    };
    Quat::new_unchecked(Quaternion::new(c, s * phi.x, s * phi.y, s * phi.z))
}

/// Log: unit quaternion → rotation vector with angle in [0, π]; q and −q give the same
/// result (the attitude, not the double-cover sign, is what counts).
#[inline]
pub fn log(q: &Quat) -> Vec3 {
    let (w, v) = if q.w < 0.0 { (-q.w, -q.imag()) } else { (q.w, q.imag()) };
    let n = v.norm();
    if n < 1e-9 {
        // θ ≈ 2n/w: φ = 2 v / w (1 − n²/(3 w²)).
        return v * (2.0 / w) * (1.0 - n * n / (3.0 * w * w));
    }
    v * (2.0 * n.atan2(w) / n)
}

/// Right Jacobian of SO(3): Exp(φ + δ) ≈ Exp(φ) Exp(J_r(φ) δ).
/// J_r = I − (1 − cos θ)/θ² \[φ\]× + (θ − sin θ)/θ³ \[φ\]×².
#[inline]
pub fn right_jacobian(phi: &Vec3) -> Mat3 {
    let t2 = phi.norm_squared();
    let (a, b) = if t2 < 1e-8 {
        (0.5 - t2 / 24.0, 1.0 / 6.0 - t2 / 120.0)
    } else {
        let t = t2.sqrt();
        ((1.0 - t.cos()) / t2, (t - t.sin()) / (t2 * t))
    };
    let k = skew(phi);
    Mat3::identity() - k * a + k * k * b
}

/// Inverse right Jacobian: Log(Exp(φ) Exp(δ)) ≈ φ + J_r⁻¹(φ) δ, valid for θ = |φ| < 2π.
/// J_r⁻¹ = I + ½ \[φ\]× + (1/θ² − cot(θ/2)/(2θ)) \[φ\]×².
#[inline]
pub fn right_jacobian_inv(phi: &Vec3) -> Mat3 {
    let t2 = phi.norm_squared();
    let c = if t2 < 1e-6 {
        1.0 / 12.0 + t2 / 720.0
    } else {
        let t = t2.sqrt();
        1.0 / t2 - (0.5 * t).cos() / (0.5 * t).sin() / (2.0 * t)
    };
    let k = skew(phi);
    Mat3::identity() + k * 0.5 + k * k * c
}

/// Rotation matrix of a unit quaternion.
#[inline]
pub fn matrix(q: &Quat) -> Mat3 {
    let (w, x, y, z) = (q.w, q.i, q.j, q.k);
    let (xx, yy, zz) = (x * x, y * y, z * z);
    let (xy, xz, yz, wx, wy, wz) = (x * y, x * z, y * z, w * x, w * y, w * z);
    Mat3::new(
        1.0 - 2.0 * (yy + zz),
        2.0 * (xy - wz),
        2.0 * (xz + wy),
        2.0 * (xy + wz),
        1.0 - 2.0 * (xx + zz),
        2.0 * (yz - wx),
        2.0 * (xz - wy),
        2.0 * (yz + wx),
        1.0 - 2.0 * (xx + yy),
    )
}
