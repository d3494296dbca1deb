//! The world against an independent reference: SPEC.md §4 written out again here as an ODE
//! (rigid body + rotor thrust, reaction torque, rotor drag, rolling moment, rotor gyroscopic
//! and acceleration reaction, body drag, angular damping, first-order motor lag) and
//! integrated with classical RK4 at 0.1 ms. Two seconds of seeded, aggressive commands
//! (zero-order hold at 250 Hz, each rotor a random walk in [0.3, 1] ω_max) make the vehicle tumble;
//! the world (1 kHz, rapier + kick-drift-kick) must stay within 1 mm and 0.05°.
//!
//! Only the parameters come from the loaded model; no simulator code computes the reference.

mod common;
use common::*;
use nalgebra::{Quaternion, UnitQuaternion};
use rand::{Rng, SeedableRng};
use rotorsim::math::{Mat3, Vec3, STANDARD_GRAVITY};
use rotorsim::model::VehicleModel;

const POSITION_TOL_M: f64 = 1e-3;
const ATTITUDE_TOL_DEG: f64 = 0.05;
const REF_DT: f64 = 1e-4;

#[derive(Clone)]
struct State {
    p: Vec3,
    v: Vec3,
    q: Quaternion<f64>,
    w: Vec3,
    rotors: Vec<f64>,
}

struct Deriv {
    p: Vec3,
    v: Vec3,
    q: Quaternion<f64>,
    w: Vec3,
    rotors: Vec<f64>,
}

fn deriv(m: &VehicleModel, i_inv: &Mat3, s: &State, cmd: &[f64]) -> Deriv {
    let q = UnitQuaternion::new_normalize(s.q);
    let v_air_b = q.inverse() * s.v;
    let mut f = Vec3::zeros();
    let mut tau = Vec3::zeros();
    let mut h = Vec3::zeros();
    let mut h_dot = Vec3::zeros();
    let mut rotor_dot = Vec::new();
    for (k, r) in m.rotors.iter().enumerate() {
        let w = s.rotors[k];
        let d = r.spin.sign();
        let arm = r.position_b - m.com_b;
        let hub = v_air_b + s.w.cross(&arm);
        let v_perp = hub - r.axis_b * r.axis_b.dot(&hub);
        let thrust = r.motor_constant * w * w;
        let fi = r.axis_b * thrust - v_perp * (w.abs() * r.rotor_drag_coefficient);
        f += fi;
        tau += arm.cross(&fi)
            - r.axis_b * (d * r.moment_constant * thrust)
            - v_perp * (d * w.abs() * r.rolling_moment_coefficient);
        let tau_lag = if cmd[k] > w {
            r.time_constant_up_s
        } else {
            r.time_constant_down_s
        };
        let wd = (cmd[k] - w) / tau_lag;
        rotor_dot.push(wd);
        h += r.axis_b * (r.inertia_kg_m2 * d * w);
        h_dot += r.axis_b * (r.inertia_kg_m2 * d * wd);
    }
    f -= m.aero.linear_drag_b.component_mul(&v_air_b);
    tau -= m.aero.angular_drag_b.component_mul(&s.w) * s.w.norm();
    let w_dot = i_inv * (tau - s.w.cross(&(m.inertia_b * s.w + h)) - h_dot);
    let v_dot = q * f / m.mass_kg + Vec3::new(0.0, 0.0, -STANDARD_GRAVITY);
    let q_dot = s.q * Quaternion::new(0.0, s.w.x, s.w.y, s.w.z) * 0.5;
    Deriv {
        p: s.v,
        v: v_dot,
        q: q_dot,
        w: w_dot,
        rotors: rotor_dot,
    }
}

fn add(s: &State, d: &Deriv, h: f64) -> State {
    State {
        p: s.p + d.p * h,
        v: s.v + d.v * h,
        q: s.q + d.q * h,
        w: s.w + d.w * h,
        rotors: s.rotors.iter().zip(&d.rotors).map(|(a, b)| a + b * h).collect(),
    }
}

fn rk4(m: &VehicleModel, i_inv: &Mat3, s: &State, cmd: &[f64], h: f64) -> State {
    let k1 = deriv(m, i_inv, s, cmd);
    let k2 = deriv(m, i_inv, &add(s, &k1, h / 2.0), cmd);
    let k3 = deriv(m, i_inv, &add(s, &k2, h / 2.0), cmd);
    let k4 = deriv(m, i_inv, &add(s, &k3, h), cmd);
    let mut out = s.clone();
    out.p += (k1.p + k2.p * 2.0 + k3.p * 2.0 + k4.p) * (h / 6.0);
    out.v += (k1.v + k2.v * 2.0 + k3.v * 2.0 + k4.v) * (h / 6.0);
    out.q += (k1.q + k2.q * 2.0 + k3.q * 2.0 + k4.q) * (h / 6.0);
    out.q = out.q.normalize();
    out.w += (k1.w + k2.w * 2.0 + k3.w * 2.0 + k4.w) * (h / 6.0);
    for (k, r) in out.rotors.iter_mut().enumerate() {
        *r += (k1.rotors[k] + 2.0 * k2.rotors[k] + 2.0 * k3.rotors[k] + k4.rotors[k]) * (h / 6.0);
    }
    out
}

/// Runs world and reference side by side; returns (max position error m, max attitude error deg,
/// rotation angle travelled ∫|ω| dt in deg).
fn compare(model: VehicleModel, seed: u64) -> (f64, f64, f64) {
    let start = Vec3::new(0.0, 0.0, 100.0);
    let w_h = model.hover_speed(STANDARD_GRAVITY);
    let mut world = builder_with(model.clone(), start, true, false);
    world.vehicles_mut()[0].rotor_speeds = vec![w_h; model.rotors.len()];
    let mut sim = rotorsim::sim::Sim::new(world.build().unwrap()).unwrap();
    let i_inv = model.inertia_b.try_inverse().unwrap();
    let mut reference = State {
        p: start + model.com_b,
        v: Vec3::zeros(),
        q: Quaternion::identity(),
        w: Vec3::zeros(),
        rotors: vec![w_h; model.rotors.len()],
    };
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let (mut max_p, mut max_att, mut rotated): (f64, f64, f64) = (0.0, 0.0, 0.0);
    let steps_per_cmd = 4; // 250 Hz commands at 1 kHz physics
    let substeps = (DT / REF_DT).round() as usize;
    let mut cmd = vec![w_h; model.rotors.len()];
    for step in 0..2000 {
        if step % steps_per_cmd == 0 {
            // A bounded random walk: persistent differences between rotors make it tumble.
            for (c, r) in cmd.iter_mut().zip(&model.rotors) {
                let w_max = r.max_speed_rad_s;
                *c = (*c + rng.random_range(-0.15..0.15) * w_max).clamp(0.3 * w_max, w_max);
            }
            sim.set_motor_commands(0, &cmd).unwrap();
        }
        sim.step();
        for _ in 0..substeps {
            reference = rk4(&model, &i_inv, &reference, &cmd, REF_DT);
        }
        let s = sim.vehicle(0).unwrap().state();
        let com = s.position_w + s.q_wb * model.com_b;
        max_p = max_p.max((com - reference.p).norm());
        let q_ref = UnitQuaternion::new_normalize(reference.q);
        max_att = max_att.max(s.q_wb.angle_to(&q_ref).to_degrees());
        rotated += s.omega_b.norm().to_degrees() * DT;
        for (a, b) in sim.vehicle(0).unwrap().rotor_speeds().iter().zip(&reference.rotors) {
            assert!((a - b).abs() < 1e-6, "rotor speeds agree: {a} vs {b}");
        }
    }
    (max_p, max_att, rotated)
}

#[test]
fn world_matches_an_rk4_reference_through_2_s_of_aggressive_commands_x_quad() {
    let (p, att, rotated) = compare(x_quad(), 7);
    eprintln!(
        "x_quad: max position error {p:.3e} m, max attitude error {att:.3e} deg, turned through {rotated:.0} deg"
    );
    assert!(
        rotated > 90.0,
        "the commands are aggressive enough to tumble the vehicle"
    );
    assert!(p < POSITION_TOL_M, "position error {p} m");
    assert!(att < ATTITUDE_TOL_DEG, "attitude error {att} deg");
}

#[test]
fn world_matches_an_rk4_reference_through_2_s_of_aggressive_commands_x500_with_rotor_drag() {
    let model = x500();
    assert!(model.rotors[0].rotor_drag_coefficient > 0.0 && model.rotors[0].rolling_moment_coefficient > 0.0);
    let (p, att, rotated) = compare(model, 11);
    eprintln!("x500: max position error {p:.3e} m, max attitude error {att:.3e} deg, turned through {rotated:.0} deg");
    assert!(
        rotated > 90.0,
        "the commands are aggressive enough to tumble the vehicle"
    );
    assert!(p < POSITION_TOL_M, "position error {p} m");
    assert!(att < ATTITUDE_TOL_DEG, "attitude error {att} deg");
}
