//! Frame conventions and the small amount of geometry shared by every module.
//!
//! World frame: ENU (x east, y north, z up). Body frame: FLU (x forward, y left, z up), as URDF
//! and ROS REP 103 use. Quaternions rotate body vectors into the world (`q_wb`) and are written
//! w, x, y, z wherever they leave the program. SI units everywhere; rotor speeds in rad/s.
//!
//! rotorsim's own linear algebra is nalgebra in f64; the physics engine's glam types appear only
//! inside `sim::physics`.

pub mod attitude;
pub mod so3;

use nalgebra::{Matrix3, UnitQuaternion, Vector3};

/// A 3-vector in whichever frame its name says (`_w` world ENU, `_b` body FLU).
pub type Vec3 = Vector3<f64>;
/// A 3×3 matrix (inertia tensors, rotation matrices).
pub type Mat3 = Matrix3<f64>;
/// A unit quaternion; `q_wb` rotates body-frame vectors into the world frame.
pub type Quat = UnitQuaternion<f64>;

/// Standard gravity, m/s² (SPEC.md §2).
pub const STANDARD_GRAVITY: f64 = 9.80665;

/// Rotation from URDF/ROS roll-pitch-yaw: fixed-axis X, then Y, then Z (R = Rz(yaw) Ry(pitch) Rx(roll)).
pub fn quat_from_rpy(rpy: [f64; 3]) -> Quat {
    UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2])
}

/// Quaternion components in the file/wire order w, x, y, z.
pub fn quat_wxyz(q: &Quat) -> [f64; 4] {
    [q.w, q.i, q.j, q.k]
}

/// The unit quaternion of components in the file/wire order w, x, y, z (normalised: wire
/// values are only as unit as their rounding).
pub fn quat_from_wxyz(wxyz: [f64; 4]) -> Quat {
    Quat::new_normalize(nalgebra::Quaternion::new(wxyz[0], wxyz[1], wxyz[2], wxyz[3]))
}

/// Rigid transform (rotation then translation) used while walking the URDF tree.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transform {
    /// Rotation from the child frame to the parent frame.
    pub rotation: Quat,
    /// Origin of the child frame in the parent frame, m.
    pub translation: Vec3,
}

impl Transform {
    /// No rotation, no translation.
    pub const IDENTITY: Transform = Transform {
        rotation: UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(1.0, 0.0, 0.0, 0.0)),
        translation: Vector3::new(0.0, 0.0, 0.0),
    };

    /// The URDF `<origin xyz="…" rpy="…"/>`: translation `xyz` (m) and fixed-axis roll, pitch, yaw
    /// `rpy` (rad, applied about x, then y, then z).
    pub fn from_xyz_rpy(xyz: [f64; 3], rpy: [f64; 3]) -> Self {
        Transform {
            rotation: quat_from_rpy(rpy),
            translation: Vec3::from(xyz),
        }
    }

    /// `self ∘ child`: first `child`, then `self` (frames compose parent → child).
    pub fn compose(&self, child: &Transform) -> Transform {
        Transform {
            rotation: self.rotation * child.rotation,
            translation: self.translation + self.rotation * child.translation,
        }
    }

    /// The point `p` given in the child frame, expressed in the parent frame (rotated, then
    /// translated).
    pub fn apply_point(&self, p: &Vec3) -> Vec3 {
        self.translation + self.rotation * p
    }

    /// The inverse transform: `t.inverse().compose(&t)` is the identity.
    pub fn inverse(&self) -> Transform {
        let rotation = self.rotation.inverse();
        Transform {
            rotation,
            translation: -(rotation * self.translation),
        }
    }
}

/// True when every component is finite.
pub fn all_finite(v: &[f64]) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// Smallest rotation angle (rad) between two attitudes, insensitive to the q / −q sign.
pub fn attitude_error_angle(a: &Quat, b: &Quat) -> f64 {
    a.angle_to(b)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rpy_matches_urdf_fixed_axis_convention() {
        // A pure yaw of 90° turns body x (forward) into world y (north).
        let q = quat_from_rpy([0.0, 0.0, std::f64::consts::FRAC_PI_2]);
        let v = q * Vec3::x();
        assert!((v - Vec3::y()).norm() < 1e-12);
        // Roll then pitch: R = Ry(p) Rx(r) applied to body z.
        let (r, p) = (0.3, -0.2);
        let q = quat_from_rpy([r, p, 0.0]);
        let expected =
            UnitQuaternion::from_axis_angle(&Vec3::y_axis(), p) * UnitQuaternion::from_axis_angle(&Vec3::x_axis(), r);
        assert!(q.angle_to(&expected) < 1e-12);
    }

    #[test]
    fn transform_composition_is_parent_then_child() {
        let parent = Transform::from_xyz_rpy([1.0, 0.0, 0.0], [0.0, 0.0, std::f64::consts::FRAC_PI_2]);
        let child = Transform::from_xyz_rpy([1.0, 0.0, 0.0], [0.0, 0.0, 0.0]);
        let p = parent.compose(&child).apply_point(&Vec3::zeros());
        assert!((p - Vec3::new(1.0, 1.0, 0.0)).norm() < 1e-12);
    }
}
