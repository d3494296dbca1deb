//! The continuous-time model of SPEC.md §4 for one vehicle: given its state, rotor speeds and
//! the air around it, the derivatives of the rigid-body state. Pure: no engine, no state.
//!
//! m a = R Σ F_i + m g + F_drag + F_ext
//! I ω̇ = Σ (r_i − c) × F_i + M_i + M_drag − ω × (I ω + h) − dh/dt,   h = Σ J_r d_i ω_i a_i
//!
//! and the integrators of one free-flight step (RK4) and of one step in contact (symplectic
//! Euler, for rapier's contact solve).

use nalgebra::Quaternion;

use crate::actuators::{rotor_angular_momentum_b, rotor_wrench, MotorStep};
use crate::aero::{angular_drag_b, body_drag_b};
use crate::math::{Mat3, Quat, Vec3};
use crate::model::VehicleModel;

/// Accelerations at one instant.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Accel {
    /// Acceleration of the centre of mass, world, m/s².
    pub linear_w: Vec3,
    /// Angular acceleration, body frame, rad/s².
    pub angular_b: Vec3,
}

/// Everything the model needs besides the vehicle's own state.
#[derive(Debug, Clone, Copy)]
pub struct Surroundings {
    /// Gravity, world ENU, m/s².
    pub gravity_w: Vec3,
    /// Wind (velocity of the air), world ENU, m/s.
    pub wind_w: Vec3,
    /// External force at the centre of mass (scripted pushes), world, N.
    pub external_force_w: Vec3,
}

/// Rigid-body state of the centre of mass.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyState {
    /// Centre-of-mass position, world ENU, m.
    pub p_com_w: Vec3,
    /// Centre-of-mass velocity, world ENU, m/s.
    pub v_com_w: Vec3,
    /// Attitude, body (FLU) → world (ENU).
    pub q_wb: Quat,
    /// Body rates, body FLU, rad/s.
    pub omega_b: Vec3,
}

/// Accelerations of `model` at attitude `q_wb`, centre-of-mass velocity `v_com_w`, body rates
/// `omega_b`, rotor speeds `speed(i)` and rotor accelerations `speed_rate(i)` (rad/s, rad/s²,
/// motor order; the rates give the reaction −dh/dt, pass zeros to leave it out).
#[allow(clippy::too_many_arguments)]
pub fn accelerations(
    model: &VehicleModel,
    inertia_inv_b: &Mat3,
    q_wb: &Quat,
    v_com_w: &Vec3,
    omega_b: &Vec3,
    speed: impl Fn(usize) -> f64,
    speed_rate: impl Fn(usize) -> f64,
    env: &Surroundings,
) -> Accel {
    let fx = &model.effects;
    let v_air_b = q_wb.inverse_transform_vector(&(v_com_w - env.wind_w));
    let mut force_b = Vec3::zeros();
    let mut torque_b = Vec3::zeros();
    let mut h = Vec3::zeros();
    let mut h_rate = Vec3::zeros();
    for (i, rotor) in model.rotors.iter().enumerate() {
        let w = speed(i);
        let arm = rotor.position_b - model.com_b;
        let v_hub_b = v_air_b + omega_b.cross(&arm);
        let rw = rotor_wrench(rotor, fx, w, &v_hub_b);
        force_b += rw.force_b;
        torque_b += arm.cross(&rw.force_b) + rw.moment_b;
        if fx.rotor_gyroscopic {
            let j = rotor.axis_b * (rotor.inertia_kg_m2 * rotor.spin.sign());
            h += j * w;
            h_rate += j * speed_rate(i);
        }
    }
    if fx.body_drag {
        force_b += body_drag_b(&model.aero, &v_air_b);
    }
    if fx.angular_drag {
        torque_b += angular_drag_b(&model.aero, omega_b);
    }
    torque_b -= omega_b.cross(&(model.inertia_b * omega_b + h)) + h_rate;
    Accel {
        linear_w: q_wb * force_b / model.mass_kg + env.gravity_w + env.external_force_w / model.mass_kg,
        angular_b: inertia_inv_b * torque_b,
    }
}

/// Change of body rates over a step in which rotor speeds go from `before` to `after`: the
/// reaction to rotor acceleration, −I⁻¹ Σ J_r d_i (ω_i⁺ − ω_i) a_i, exact for any speed
/// profile within the step because it depends only on the end points.
pub fn rotor_reaction_impulse_b(model: &VehicleModel, inertia_inv_b: &Mat3, motors: &[MotorStep]) -> Vec3 {
    if !model.effects.rotor_gyroscopic {
        return Vec3::zeros();
    }
    let dh = rotor_angular_momentum_b(&model.rotors, motors.iter().map(|m| m.speed[2] - m.speed[0]));
    -(inertia_inv_b * dh)
}

/// One free-flight step of length `h` with classical RK4 (rotor speeds sampled exactly from
/// their lag profile at the start, middle and end of the step; the quaternion renormalised).
pub fn rk4_step(
    model: &VehicleModel,
    inertia_inv_b: &Mat3,
    y: &BodyState,
    motors: &[MotorStep],
    env: &Surroundings,
    h: f64,
) -> BodyState {
    let eval = |s: &BodyState, k: usize| -> (Vec3, Accel, Quaternion<f64>) {
        let a = accelerations(
            model,
            inertia_inv_b,
            &s.q_wb,
            &s.v_com_w,
            &s.omega_b,
            |i| motors[i].speed[k],
            |i| motors[i].accel[k],
            env,
        );
        let w = s.omega_b;
        let q_dot = s.q_wb.quaternion() * Quaternion::new(0.0, w.x, w.y, w.z) * 0.5;
        (s.v_com_w, a, q_dot)
    };
    let advance = |d: &(Vec3, Accel, Quaternion<f64>), dt: f64| BodyState {
        p_com_w: y.p_com_w + d.0 * dt,
        v_com_w: y.v_com_w + d.1.linear_w * dt,
        q_wb: Quat::new_normalize(y.q_wb.quaternion() + d.2 * dt),
        omega_b: y.omega_b + d.1.angular_b * dt,
    };
    let k1 = eval(y, 0);
    let k2 = eval(&advance(&k1, 0.5 * h), 1);
    let k3 = eval(&advance(&k2, 0.5 * h), 1);
    let k4 = eval(&advance(&k3, h), 2);
    let c = h / 6.0;
    BodyState {
        p_com_w: y.p_com_w + (k1.0 + (k2.0 + k3.0) * 2.0 + k4.0) * c,
        v_com_w: y.v_com_w + (k1.1.linear_w + (k2.1.linear_w + k3.1.linear_w) * 2.0 + k4.1.linear_w) * c,
        q_wb: Quat::new_normalize(y.q_wb.quaternion() + (k1.2 + (k2.2 + k3.2) * 2.0 + k4.2) * c),
        omega_b: y.omega_b + (k1.1.angular_b + (k2.1.angular_b + k3.1.angular_b) * 2.0 + k4.1.angular_b) * c,
    }
}

/// Velocities after one symplectic-Euler kick (used while in contact, where rapier's solver
/// then corrects them): accelerations at the step's midpoint rotor speeds, and the exact
/// reaction impulse of the rotors' speed change.
pub fn contact_kick(
    model: &VehicleModel,
    inertia_inv_b: &Mat3,
    y: &BodyState,
    motors: &[MotorStep],
    env: &Surroundings,
    h: f64,
) -> (Vec3, Vec3) {
    let a = accelerations(
        model,
        inertia_inv_b,
        &y.q_wb,
        &y.v_com_w,
        &y.omega_b,
        |i| motors[i].speed[1],
        |_| 0.0,
        env,
    );
    let reaction = rotor_reaction_impulse_b(model, inertia_inv_b, motors);
    (y.v_com_w + a.linear_w * h, y.omega_b + a.angular_b * h + reaction)
}

impl Default for BodyState {
    fn default() -> Self {
        BodyState {
            p_com_w: Vec3::zeros(),
            v_com_w: Vec3::zeros(),
            q_wb: Quat::identity(),
            omega_b: Vec3::zeros(),
        }
    }
}
