//! Body aerodynamics (SPEC.md §4): linear drag on the air-relative velocity of the centre of
//! mass, F = −c ⊙ v_air, and quadratic angular damping M = −c_ω ⊙ ‖ω‖ ω, both in body axes
//! with per-axis coefficients from the model.

use crate::math::Vec3;
use crate::model::BodyAero;

/// Drag force, body frame, N, for air-relative velocity `v_air_b` (m/s, body frame).
#[inline]
pub fn body_drag_b(aero: &BodyAero, v_air_b: &Vec3) -> Vec3 {
    -aero.linear_drag_b.component_mul(v_air_b)
}

/// Angular damping moment, body frame, N m, for body rates `omega_b` (rad/s).
#[inline]
pub fn angular_drag_b(aero: &BodyAero, omega_b: &Vec3) -> Vec3 {
    -aero.angular_drag_b.component_mul(omega_b) * omega_b.norm()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn drag_opposes_motion_and_scales_as_documented() {
        let aero = BodyAero {
            linear_drag_b: Vec3::new(0.1, 0.2, 0.3),
            angular_drag_b: Vec3::repeat(0.003),
        };
        assert_eq!(
            body_drag_b(&aero, &Vec3::new(1.0, 1.0, -1.0)),
            Vec3::new(-0.1, -0.2, 0.3)
        );
        let m = angular_drag_b(&aero, &Vec3::new(3.0, 4.0, 0.0));
        assert!((m - Vec3::new(-0.003 * 5.0 * 3.0, -0.003 * 5.0 * 4.0, 0.0)).norm() < 1e-15);
    }
}
