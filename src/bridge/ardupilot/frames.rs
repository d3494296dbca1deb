//! rotorsim's frames (world ENU, body FLU) to ArduPilot's (earth NED, body FRD). This file is the
//! only place in rotorsim where the conversion happens (SPEC.md §2).
//!
//! Both changes of axes are rotations by π: ENU → NED about (x + y)/√2 (swap x and y, negate z),
//! FLU → FRD about x (negate y and z). Each is its own inverse.

/// A world ENU vector in NED components.
pub fn enu_to_ned(v: [f64; 3]) -> [f64; 3] {
    [v[1], v[0], -v[2]]
}

/// A NED vector in world ENU components.
pub fn ned_to_enu(v: [f64; 3]) -> [f64; 3] {
    enu_to_ned(v)
}

/// A body FLU vector in FRD components.
pub fn flu_to_frd(v: [f64; 3]) -> [f64; 3] {
    [v[0], -v[1], -v[2]]
}

/// A body FRD vector in FLU components.
pub fn frd_to_flu(v: [f64; 3]) -> [f64; 3] {
    flu_to_frd(v)
}

/// The attitude q_enu←flu (body FLU → world ENU, w x y z) as ArduPilot's attitude quaternion
/// q_ned←frd (w x y z; its rotation matrix takes body FRD vectors to NED, as `Quaternion::
/// rotation_matrix` in ArduPilot reads it). Returned with w ≥ 0.
///
/// q_ned←frd = q_ned←enu ⊗ q_enu←flu ⊗ q_flu←frd with q_ned←enu = (0, ½√2, ½√2, 0) and
/// q_flu←frd = (0, 1, 0, 0); multiplied out: ½√2 (w + z, x + y, x − y, w − z).
pub fn attitude_to_ned_frd(q_enu_flu: [f64; 4]) -> [f64; 4] {
    let [w, x, y, z] = q_enu_flu;
    let s = std::f64::consts::FRAC_1_SQRT_2;
    let q = [s * (w + z), s * (x + y), s * (x - y), s * (w - z)];
    if q[0] < 0.0 {
        q.map(|c| -c)
    } else {
        q
    }
}

/// Roll, pitch, yaw (rad, ZYX Euler angles as ArduPilot reports them) of a q_ned←frd quaternion.
pub fn euler_ned_frd(q: [f64; 4]) -> [f64; 3] {
    let [w, x, y, z] = q;
    let roll = (2.0 * (w * x + y * z)).atan2(1.0 - 2.0 * (x * x + y * y));
    let pitch = (2.0 * (w * y - z * x)).clamp(-1.0, 1.0).asin();
    let yaw = (2.0 * (w * z + x * y)).atan2(1.0 - 2.0 * (y * y + z * z));
    [roll, pitch, yaw]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::{Quat, Vec3};
    use nalgebra::{Matrix3, UnitQuaternion};

    fn matrix(q: [f64; 4]) -> Matrix3<f64> {
        UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q[0], q[1], q[2], q[3]))
            .to_rotation_matrix()
            .into_inner()
    }

    /// The closed form agrees with the change of basis written as matrices: R_ned←frd =
    /// T_ned←enu R_enu←flu T_flu←frd.
    #[test]
    fn attitude_matches_the_matrix_change_of_basis() {
        let t_ned_enu = Matrix3::new(0.0, 1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, -1.0);
        let t_flu_frd = Matrix3::from_diagonal(&Vec3::new(1.0, -1.0, -1.0));
        for (r, p, y) in [(0.0, 0.0, 0.0), (0.3, -0.2, 1.1), (-2.0, 0.7, -2.9), (3.0, 1.4, 0.2)] {
            let q: Quat = UnitQuaternion::from_euler_angles(r, p, y);
            let expected = t_ned_enu * q.to_rotation_matrix().into_inner() * t_flu_frd;
            let got = matrix(attitude_to_ned_frd([q.w, q.i, q.j, q.k]));
            assert!((got - expected).norm() < 1e-12, "rpy {r} {p} {y}: {got} vs {expected}");
        }
    }

    #[test]
    fn facing_east_is_ned_yaw_90_degrees() {
        let [roll, pitch, yaw] = euler_ned_frd(attitude_to_ned_frd([1.0, 0.0, 0.0, 0.0]));
        assert!(roll.abs() < 1e-12 && pitch.abs() < 1e-12);
        assert!((yaw.to_degrees() - 90.0).abs() < 1e-9, "{}", yaw.to_degrees());
        // ENU yaw is counter-clockwise from east, NED yaw clockwise from north: ψ_ned = 90° − ψ_enu.
        let q: Quat = UnitQuaternion::from_euler_angles(0.0, 0.0, 30f64.to_radians());
        let yaw = euler_ned_frd(attitude_to_ned_frd([q.w, q.i, q.j, q.k]))[2];
        assert!((yaw.to_degrees() - 60.0).abs() < 1e-9);
    }

    #[test]
    fn vectors() {
        assert_eq!(enu_to_ned([1.0, 2.0, 3.0]), [2.0, 1.0, -3.0]);
        assert_eq!(ned_to_enu(enu_to_ned([1.0, 2.0, 3.0])), [1.0, 2.0, 3.0]);
        // At rest the accelerometer's specific force points up: +g in FLU z is −g in FRD z.
        assert_eq!(flu_to_frd([0.0, 0.0, 9.8]), [0.0, -0.0, -9.8]);
        assert_eq!(frd_to_flu(flu_to_frd([1.0, 2.0, 3.0])), [1.0, 2.0, 3.0]);
    }
}
