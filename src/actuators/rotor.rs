//! Forces and moments of one rotor, after the Gazebo multicopter motor model (RotorS /
//! PX4 `gazebo_motor_model.cpp`), in the vehicle body frame:
//!
//! - thrust T = kf ω² along the rotor axis a, optionally × clamp(1 − |v∥|/v₀, 0, 1) (Gazebo's
//!   axial-inflow loss, v₀ = 25 m/s there);
//! - reaction (drag) torque −d m kf ω² a, d = +1 for counter-clockwise (computed from the
//!   unreduced thrust, as Gazebo does);
//! - rotor drag F = −|ω| c_rd v⊥ (blade flapping / induced drag, Martin & Salaün 2010);
//! - rolling moment M = −d |ω| c_rm v⊥ (sign convention of PX4's sitl_gazebo; RotorS and
//!   gz-sim omit d);
//!
//! where v is the air-relative velocity of the rotor hub and v⊥ its part perpendicular to a.
//! The rotors' gyroscopic effects act on the whole body and are in [`rotor_angular_momentum_b`].

use crate::math::Vec3;
use crate::model::{Effects, Rotor};

/// Force applied at the rotor hub and pure moment, body frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RotorWrench {
    /// Force applied at the rotor hub (thrust plus rotor drag), N, body frame.
    pub force_b: Vec3,
    /// Pure moment (reaction torque plus rolling moment), N m, body frame.
    pub moment_b: Vec3,
}

/// Wrench of one rotor spinning at `speed` (rad/s, ≥ 0) with hub air velocity `v_air_b` (m/s).
#[inline]
pub fn rotor_wrench(rotor: &Rotor, effects: &Effects, speed: f64, v_air_b: &Vec3) -> RotorWrench {
    let a = rotor.axis_b;
    let d = rotor.spin.sign();
    let v_axial = a.dot(v_air_b);
    let v_perp = v_air_b - a * v_axial;
    let thrust = rotor.motor_constant * speed * speed;
    let loss = match effects.axial_thrust_loss_speed {
        Some(v0) => (1.0 - v_axial.abs() / v0).clamp(0.0, 1.0),
        None => 1.0,
    };
    let mut force_b = a * (thrust * loss);
    let mut moment_b = a * (-d * rotor.moment_constant * thrust);
    if effects.rotor_drag {
        force_b -= v_perp * (speed.abs() * rotor.rotor_drag_coefficient);
    }
    if effects.rolling_moment {
        moment_b -= v_perp * (d * speed.abs() * rotor.rolling_moment_coefficient);
    }
    RotorWrench { force_b, moment_b }
}

/// Angular momentum of all spinning rotors relative to the body, h = Σ J_r d_i ω_i a_i (kg m²/s,
/// body frame). Its gyroscopic torque on the body is −ω × h and the reaction to rotor
/// acceleration is −dh/dt (SPEC.md §4).
#[inline]
pub fn rotor_angular_momentum_b(rotors: &[Rotor], speeds: impl Iterator<Item = f64>) -> Vec3 {
    rotors
        .iter()
        .zip(speeds)
        .map(|(r, w)| r.axis_b * (r.inertia_kg_m2 * r.spin.sign() * w))
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Spin;

    fn rotor(spin: Spin) -> Rotor {
        Rotor {
            joint: "j".into(),
            link: "l".into(),
            motor_number: 0,
            position_b: Vec3::new(0.1, 0.1, 0.0),
            axis_b: Vec3::z(),
            spin,
            motor_constant: 1.5e-6,
            moment_constant: 0.06,
            time_constant_up_s: 0.02,
            time_constant_down_s: 0.02,
            max_speed_rad_s: 2000.0,
            rotor_drag_coefficient: 1e-4,
            rolling_moment_coefficient: 1e-6,
            inertia_kg_m2: 1e-5,
        }
    }

    #[test]
    fn still_air_thrust_and_reaction_torque() {
        let w = rotor_wrench(&rotor(Spin::Ccw), &Effects::default(), 1000.0, &Vec3::zeros());
        assert!((w.force_b - Vec3::new(0.0, 0.0, 1.5)).norm() < 1e-12);
        // Counter-clockwise rotor pushes the body clockwise (−z).
        assert!((w.moment_b - Vec3::new(0.0, 0.0, -0.09)).norm() < 1e-12);
        let w = rotor_wrench(&rotor(Spin::Cw), &Effects::default(), 1000.0, &Vec3::zeros());
        assert!((w.moment_b.z - 0.09).abs() < 1e-12);
    }

    #[test]
    fn rotor_drag_opposes_edgewise_air_and_ignores_axial_air() {
        let fx = Effects::default();
        let w = rotor_wrench(&rotor(Spin::Ccw), &fx, 1000.0, &Vec3::new(2.0, 0.0, 3.0));
        assert!((w.force_b.x - (-1000.0 * 1e-4 * 2.0)).abs() < 1e-12);
        assert!(
            (w.force_b.z - 1.5).abs() < 1e-12,
            "axial air changes nothing without the loss effect"
        );
        assert!((w.moment_b.x - (-1000.0 * 1e-6 * 2.0)).abs() < 1e-15);
    }

    #[test]
    fn axial_inflow_loss_follows_gazebo() {
        let fx = Effects {
            axial_thrust_loss_speed: Some(25.0),
            ..Effects::default()
        };
        let w = rotor_wrench(&rotor(Spin::Ccw), &fx, 1000.0, &Vec3::new(0.0, 0.0, 5.0));
        assert!((w.force_b.z - 1.5 * 0.8).abs() < 1e-12);
        assert!(
            (w.moment_b.z + 0.09).abs() < 1e-12,
            "reaction torque uses unreduced thrust"
        );
    }
}
