//! Body torques from the X geometry and the rotors' gyroscopic effects.
//!
//! With rotor i at (x_i, y_i), thrust T_i = kf ω_i² and spin d_i (+1 CCW):
//! τx = Σ y_i T_i, τy = −Σ x_i T_i, τz = −Σ d_i km ω_i², and I ω̇ = τ − ω × (I ω + h) with the
//! rotors' angular momentum h = J_r Σ d_i ω_i ẑ. The expected values below are computed from
//! these formulas and the SPEC.md §3 numbers, not from the simulator's allocation matrix.

mod common;
use common::*;
use rotorsim::math::{Vec3, STANDARD_GRAVITY};
use rotorsim::model::ModelOverrides;

const REL_TOL: f64 = 0.01;
const KF: f64 = 1.48e-6;
const KM: f64 = 9.4e-8;
const I: f64 = 0.045;
const J_R: f64 = 6.56e-6;

/// Arm projection of every rotor on x and y, m.
fn a() -> f64 {
    0.15 / 2f64.sqrt()
}

/// Angular acceleration measured over the first step from rest, rad/s².
fn angular_accel(speeds: [f64; 4], omega0: Vec3, model: rotorsim::model::VehicleModel) -> Vec3 {
    let mut w = builder_with(model, Vec3::new(0.0, 0.0, 50.0), false, false);
    w.gravity_w(Vec3::zeros());
    w.vehicles_mut()[0].rotor_speeds = speeds.to_vec();
    w.vehicles_mut()[0].omega_b = omega0;
    let mut sim = rotorsim::sim::Sim::new(w.build().unwrap()).unwrap();
    sim.step();
    (sim.vehicle(0).unwrap().state().omega_b - omega0) / DT
}

fn assert_close(got: f64, want: f64, what: &str) {
    assert!(
        (got - want).abs() <= REL_TOL * want.abs(),
        "{what}: got {got}, want {want}"
    );
    assert_eq!(got.signum(), want.signum(), "{what}: sign");
}

#[test]
fn pure_roll_pitch_and_yaw_commands_give_tau_over_i_with_the_documented_sign() {
    let model = without_aero(&x_quad());
    let h = x_quad().hover_speed(STANDARD_GRAVITY);
    let delta = 200_000.0; // change of ω², (rad/s)²
    let up = (h * h + delta).sqrt();
    let down = (h * h - delta).sqrt();
    // Motor order: 0 front-right CCW, 1 rear-left CCW, 2 front-left CW, 3 rear-right CW.
    // Roll: left rotors (1, 2) faster → left side up → +x rotation.
    let roll = angular_accel([down, up, up, down], Vec3::zeros(), model.clone());
    assert_close(roll.x, 4.0 * a() * KF * delta / I, "roll");
    assert!(roll.y.abs() < 1e-9 && roll.z.abs() < 1e-9, "pure roll: {roll:?}");
    // Pitch: rear rotors (1, 3) faster → nose down → +y rotation (FLU).
    let pitch = angular_accel([down, up, down, up], Vec3::zeros(), model.clone());
    assert_close(pitch.y, 4.0 * a() * KF * delta / I, "pitch");
    assert!(pitch.x.abs() < 1e-9 && pitch.z.abs() < 1e-9, "pure pitch: {pitch:?}");
    // Yaw: CW rotors (2, 3) faster → their reaction turns the body counter-clockwise (+z).
    let yaw = angular_accel([down, down, up, up], Vec3::zeros(), model);
    assert_close(yaw.z, 4.0 * KM * delta / I, "yaw");
    assert!(yaw.x.abs() < 1e-9 && yaw.y.abs() < 1e-9, "pure yaw: {yaw:?}");
}

#[test]
fn rotor_gyroscopic_torque_matches_minus_omega_cross_h() {
    let mut model = x_quad();
    model.effects.body_drag = false;
    model.effects.angular_drag = false;
    // CCW rotors fast, CW slow: net rotor momentum along +z.
    let (fast, slow) = (2000.0, 500.0);
    let omega0 = Vec3::new(2.0, 0.0, 0.0);
    let h = J_R * (2.0 * fast - 2.0 * slow);
    let alpha = angular_accel([fast, fast, slow, slow], omega0, model);
    // −ω × h ẑ = −(2 x̂) × (h ẑ) = +2h ŷ.
    assert_close(alpha.y, 2.0 * h / I, "gyroscopic pitch acceleration");
    let yaw = -KM * (2.0 * fast * fast - 2.0 * slow * slow) / I;
    assert_close(alpha.z, yaw, "yaw from reaction torques");
}

#[test]
fn spinning_up_rotors_conserves_angular_momentum() {
    // With (almost) no aerodynamic reaction torque, I ω_z + Σ J_r d_i ω_i stays 0.
    let model = ModelOverrides {
        moment_constant: Some(1e-12),
        ..Default::default()
    }
    .apply(&without_aero(&x_quad()))
    .unwrap();
    let mut model = model;
    model.effects.rotor_gyroscopic = true;
    let mut w = builder_with(model, Vec3::new(0.0, 0.0, 50.0), false, false);
    w.gravity_w(Vec3::zeros());
    let mut sim = rotorsim::sim::Sim::new(w.build().unwrap()).unwrap();
    sim.set_motor_commands(0, &[1500.0, 1500.0, 0.0, 0.0]).unwrap();
    for _ in 0..100 {
        sim.step();
        let speeds = sim.vehicle(0).unwrap().rotor_speeds();
        let h = J_R * (speeds[0] + speeds[1] - speeds[2] - speeds[3]);
        let body = I * sim.vehicle(0).unwrap().state().omega_b.z;
        // RK4 integrates the reaction −dh/dt with Simpson's rule: exact to ~1e-9 relative.
        assert!((body + h).abs() < 1e-8 * h.abs().max(1e-6), "I ω_z = {body}, h = {h}");
    }
    assert!(
        sim.vehicle(0).unwrap().state().omega_b.z < -0.1,
        "the body turns against the rotors"
    );
}
