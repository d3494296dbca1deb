//! The iLQR trajectory optimiser and its quadrotor model.
//!
//! Claims checked here:
//! - the analytic Jacobians A = ∂x⁺/∂δx, B = ∂x⁺/∂u (error-state coordinates, right
//!   perturbation δθ of q) equal central finite differences of the step, at random states with
//!   rates up to 25 rad/s and any attitude, for every model variant; A has the block-triangular
//!   sparsity the backward pass relies on;
//! - one 20 ms step of the controller model agrees with the world's own integrator (RK4 at
//!   1 kHz, `sim::dynamics`) to the documented error, far better than the thesis's explicit Euler;
//! - the thesis's cost as written (raw quaternion components, SPEC.md §7) reproduces the thesis's
//!   finding: J ≈ 8186 and only ≈ 102° of roll; ≈ 317° with R/100;
//! - the flip objective plans a full 360° roll of the X quad that ends upright and at rest
//!   near the start, drifting less than 8 cm sideways, inside the control box, at N = 115
//!   (20 ms) and N = 58 (40 ms);
//! - warm-started receding-horizon re-solves of the MPC's plan-tracking cost converge in a few
//!   iterations; the feedback gains
//!   vanish on clamped controls; solves are bit-for-bit deterministic; bad input is refused.

use std::path::Path;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rotorsim::actuators::MotorLag;
use rotorsim::controller::ilqr::problems::{FlipPlan, FlipSetup, ThesisSetup};
use rotorsim::controller::ilqr::{Ilqr, IlqrError, IlqrSettings};
use rotorsim::controller::model::{
    Control, ControllerModelError, ErrorState, InputJacobian, Integrator, QuadModel, QuadState, StateJacobian,
    ThesisParams, A_NONZERO_ROWS, IROTOR, NU, NX,
};
use rotorsim::math::{attitude, so3, Quat, Vec3, STANDARD_GRAVITY};
use rotorsim::model::{load_vehicle, VehicleModel};
use rotorsim::sim::dynamics::{rk4_step, BodyState, Surroundings};

/// Largest |A_fd − A| per column, relative to 1 + max |A column| (and likewise for B).
const JACOBIAN_REL_TOL: f64 = 1e-6;
/// One 20 ms step against the world's 1 kHz RK4 (200 random states, |ω_x| ≤ 25 rad/s).
const STEP_POS_TOL_M: f64 = 1e-4;
const STEP_VEL_TOL_M_S: f64 = 2e-3;
const STEP_ATT_TOL_RAD: f64 = 1e-3;
const STEP_RATE_TOL_RAD_S: f64 = 2e-3;
/// Thesis reproduction: the thesis's figures and how close we must come.
const THESIS_J: f64 = 8186.0;
const THESIS_J_REL_TOL: f64 = 0.02;
const THESIS_ROLL_DEG: (f64, f64) = (90.0, 115.0);
const THESIS_R100_ROLL_DEG: (f64, f64) = (290.0, 340.0);
/// Flip plan acceptance.
const FLIP_MIN_ROLL_DEG: f64 = 360.0;
const FLIP_MAX_FINAL_TILT_DEG: f64 = 5.0;
const FLIP_MAX_FINAL_RATE_RAD_S: f64 = 0.5;
const FLIP_MAX_FINAL_SPEED_M_S: f64 = 0.5;
const FLIP_MAX_FINAL_POSITION_ERROR_M: f64 = 0.3;
const FLIP_MAX_ALTITUDE_LOSS_M: f64 = 0.5;
/// Sideways drift of the plan (the flip acceptance asks ≤ 0.15 m in closed loop; the plan leaves room for
/// the estimator's errors).
const FLIP_MAX_HORIZONTAL_DEVIATION_M: f64 = 0.08;
/// Iterations a warm-started re-solve after a one-step shift may take: typically 3; the first
/// two and the one where the plan starts braking the roll (its recovery weights are stiff) up
/// to 8.
const MPC_MEDIAN_ITERATIONS: usize = 3;
const MPC_MAX_ITERATIONS: usize = 8;

fn vehicle(name: &str) -> VehicleModel {
    load_vehicle(&Path::new(env!("CARGO_MANIFEST_DIR")).join("models").join(name)).expect("model loads")
}

fn random_state(rng: &mut ChaCha8Rng, w_max: f64) -> QuadState {
    let axis = Vec3::new(
        rng.random_range(-1.0..1.0),
        rng.random_range(-1.0..1.0),
        rng.random_range(-1.0..1.0),
    );
    QuadState {
        p_w: Vec3::new(
            rng.random_range(-5.0..5.0),
            rng.random_range(-5.0..5.0),
            rng.random_range(0.0..10.0),
        ),
        v_w: Vec3::new(
            rng.random_range(-8.0..8.0),
            rng.random_range(-8.0..8.0),
            rng.random_range(-8.0..8.0),
        ),
        q_wb: Quat::from_scaled_axis(axis.normalize() * rng.random_range(0.0..3.1)),
        omega_b: Vec3::new(
            rng.random_range(-25.0..25.0),
            rng.random_range(-25.0..25.0),
            rng.random_range(-10.0..10.0),
        ),
        rotor_speed: Control::from_fn(|_, _| rng.random_range(0.05..0.95) * w_max),
    }
}

/// A command at least 50 rad/s away from the rotor speed (the lag's time constant switches
/// between speeding up and slowing down there, a kink finite differences must not straddle).
fn random_command(rng: &mut ChaCha8Rng, x: &QuadState, w_max: f64) -> Control {
    Control::from_fn(|i, _| {
        let c: f64 = rng.random_range(0.0..w_max);
        if (c - x.rotor_speed[i]).abs() < 50.0 {
            (x.rotor_speed[i] + 100.0).min(w_max)
        } else {
            c
        }
    })
}

/// Worst relative column error of A and B against central differences.
fn jacobian_errors(model: &QuadModel, x: &QuadState, u: &Control) -> (f64, f64) {
    let (mut a, mut b) = (StateJacobian::zeros(), InputJacobian::zeros());
    let fx = model.step_with_jacobians(x, u, &mut a, &mut b);
    assert_eq!(fx, model.step(x, u), "step and step_with_jacobians agree bit for bit");
    for c in 0..NX {
        for r in A_NONZERO_ROWS[c]..NX {
            if !(c >= IROTOR && r == c) {
                assert_eq!(a[(r, c)], 0.0, "A[{r},{c}] outside the documented sparsity");
            }
        }
    }
    let (mut ea, mut eb) = (0.0f64, 0.0f64);
    for i in 0..NX {
        let eps = if i >= IROTOR { 1e-3 } else { 1e-6 };
        let mut d = ErrorState::zeros();
        d[i] = eps;
        let plus = fx.local(&model.step(&x.retract(&d), u));
        let minus = fx.local(&model.step(&x.retract(&-d), u));
        let fd = (plus - minus) / (2.0 * eps);
        ea = ea.max((fd - a.column(i)).amax() / (1.0 + a.column(i).amax()));
    }
    for i in 0..NU {
        let eps = 1e-3;
        let (mut up, mut um) = (*u, *u);
        up[i] += eps;
        um[i] -= eps;
        let fd = (fx.local(&model.step(x, &up)) - fx.local(&model.step(x, &um))) / (2.0 * eps);
        eb = eb.max((fd - b.column(i)).amax() / (1e-3 + b.column(i).amax()));
    }
    (ea, eb)
}

#[test]
fn analytic_jacobians_match_central_differences_at_high_rates_and_large_tilt() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let thesis = QuadModel::thesis_plus(&ThesisParams::default(), 0.02).unwrap();
    let models = [
        (
            "x_quad",
            QuadModel::from_vehicle(&vehicle("x_quad.urdf"), STANDARD_GRAVITY, 0.02).unwrap(),
        ),
        // Unequal up/down lag, no body drag, heavier rotors.
        (
            "x500",
            QuadModel::from_vehicle(&vehicle("x500.urdf"), STANDARD_GRAVITY, 0.02).unwrap(),
        ),
        (
            "x_quad 40 ms",
            QuadModel::from_vehicle(&vehicle("x_quad.urdf"), STANDARD_GRAVITY, 0.04).unwrap(),
        ),
        (
            "x_quad euler",
            QuadModel::from_vehicle(&vehicle("x_quad.urdf"), STANDARD_GRAVITY, 0.02)
                .unwrap()
                .with_integrator(Integrator::ExplicitEuler),
        ),
        ("thesis plus", thesis.clone()),
        ("thesis plus euler", thesis.with_integrator(Integrator::ExplicitEuler)),
    ];
    for (name, m) in &models {
        let w_max = m.max_speed()[0];
        let mut worst = (0.0f64, 0.0f64);
        for _ in 0..8 {
            let x = random_state(&mut rng, w_max);
            let u = random_command(&mut rng, &x, w_max);
            let (ea, eb) = jacobian_errors(m, &x, &u);
            worst = (worst.0.max(ea), worst.1.max(eb));
        }
        println!("{name}: worst relative error A {:.1e}, B {:.1e}", worst.0, worst.1);
        assert!(
            worst.0 < JACOBIAN_REL_TOL && worst.1 < JACOBIAN_REL_TOL,
            "{name}: {worst:?}"
        );
    }
}

#[test]
fn controller_model_matches_the_world_integrator_over_one_step_at_flip_rates() {
    let v = vehicle("x_quad.urdf");
    let inertia_inv = v.inertia_b.try_inverse().unwrap();
    let env = Surroundings {
        gravity_w: Vec3::new(0.0, 0.0, -STANDARD_GRAVITY),
        wind_w: Vec3::zeros(),
        external_force_w: Vec3::zeros(),
    };
    let world_step = |x: &QuadState, u: &Control| -> (BodyState, Control) {
        let lags: Vec<MotorLag> = v
            .rotors
            .iter()
            .map(|r| MotorLag::new(r.time_constant_up_s, r.time_constant_down_s, 0.001))
            .collect();
        let mut b = BodyState {
            p_com_w: x.p_w,
            v_com_w: x.v_w,
            q_wb: x.q_wb,
            omega_b: x.omega_b,
        };
        let mut w = x.rotor_speed;
        for _ in 0..20 {
            let steps: Vec<_> = (0..4).map(|i| lags[i].step(w[i], u[i])).collect();
            b = rk4_step(&v, &inertia_inv, &b, &steps, &env, 0.001);
            w = Control::from_fn(|i, _| steps[i].end_speed());
        }
        (b, w)
    };
    for (integrator, must_pass) in [(Integrator::Accurate, true), (Integrator::ExplicitEuler, false)] {
        let m = QuadModel::from_vehicle(&v, STANDARD_GRAVITY, 0.02)
            .unwrap()
            .with_integrator(integrator);
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut worst = [0.0f64; 4];
        for _ in 0..200 {
            let mut x = random_state(&mut rng, 2100.0);
            x.omega_b = Vec3::new(
                rng.random_range(-25.0..25.0),
                rng.random_range(-3.0..3.0),
                rng.random_range(-3.0..3.0),
            );
            let u = Control::from_fn(|_, _| rng.random_range(0.0..2100.0));
            let y = m.step(&x, &u);
            let (b, w) = world_step(&x, &u);
            assert!((y.rotor_speed - w).amax() < 1e-9, "motor lag is exact");
            let e = [
                (y.p_w - b.p_com_w).norm(),
                (y.v_w - b.v_com_w).norm(),
                y.q_wb.angle_to(&b.q_wb),
                (y.omega_b - b.omega_b).norm(),
            ];
            for i in 0..4 {
                worst[i] = worst[i].max(e[i]);
            }
        }
        println!(
            "{integrator:?}: worst one-step error p {:.1e} m, v {:.1e} m/s, attitude {:.1e} rad, ω {:.1e} rad/s",
            worst[0], worst[1], worst[2], worst[3]
        );
        let within = worst[0] < STEP_POS_TOL_M
            && worst[1] < STEP_VEL_TOL_M_S
            && worst[2] < STEP_ATT_TOL_RAD
            && worst[3] < STEP_RATE_TOL_RAD_S;
        assert_eq!(within, must_pass, "{integrator:?}: {worst:?}");
    }
}

#[test]
fn error_state_retract_and_local_are_inverse_and_ignore_the_quaternion_sign() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for _ in 0..50 {
        let x = random_state(&mut rng, 2100.0);
        let mut d = ErrorState::from_fn(|i, _| rng.random_range(-1.0..1.0) * if i >= IROTOR { 100.0 } else { 1.0 });
        d.fixed_rows_mut::<3>(6).scale_mut(0.9); // |δθ| < π
        let y = x.retract(&d);
        assert!((x.local(&y) - d).amax() < 1e-9);
        let mut y_neg = y;
        y_neg.q_wb = Quat::new_unchecked(-y.q_wb.into_inner());
        assert!((x.local(&y_neg) - d).amax() < 1e-9, "q and −q are one attitude");
    }
    // A full turn about x returns to the same attitude (q → −q): zero error.
    let turn = so3::exp(&Vec3::new(std::f64::consts::TAU, 0.0, 0.0));
    assert!(so3::log(&turn).norm() < 1e-12);
}

#[test]
fn cumulative_roll_counts_a_full_turn_where_euler_roll_wraps() {
    let qs: Vec<Quat> = (0..=40)
        .map(|k| so3::exp(&Vec3::new(std::f64::consts::TAU * k as f64 / 40.0, 0.0, 0.0)))
        .collect();
    let roll = attitude::cumulative_roll(qs.iter());
    assert!((roll[40] - std::f64::consts::TAU).abs() < 1e-9, "{}", roll[40]);
    assert!(attitude::euler_roll(&qs[40]).abs() < 1e-9);
    assert!((attitude::tilt(&qs[20]) - std::f64::consts::PI).abs() < 1e-9);
}

#[test]
fn model_is_only_built_for_quadrotors_with_sane_parameters() {
    let mut v = vehicle("x_quad.urdf");
    v.rotors.pop();
    assert!(matches!(
        QuadModel::from_vehicle(&v, STANDARD_GRAVITY, 0.02),
        Err(ControllerModelError::RotorCount { rotors: 3, .. })
    ));
    let v = vehicle("x_quad.urdf");
    assert!(matches!(
        QuadModel::from_vehicle(&v, STANDARD_GRAVITY, 0.0),
        Err(ControllerModelError::BadParameter { .. })
    ));
    assert!(QuadModel::thesis_plus(
        &ThesisParams {
            kf: f64::NAN,
            ..ThesisParams::default()
        },
        0.02
    )
    .is_err());
    // The model's own hover: weight over the summed kf, SPEC.md §3 ≈ 1166 rad/s.
    let m = QuadModel::from_vehicle(&v, STANDARD_GRAVITY, 0.02).unwrap();
    assert!((m.hover_speed() - 1166.0).abs() < 1.0, "{}", m.hover_speed());
    let x = m.hover_state(Vec3::new(0.0, 0.0, 5.0));
    let y = m.step(&x, &m.hover_control());
    assert!(x.local(&y).amax() < 1e-9, "hover is an equilibrium");
}

#[test]
fn thesis_cost_as_written_converges_to_its_cost_and_never_flips() {
    let settings = IlqrSettings {
        cost_tolerance: 1e-8,
        max_iterations: 200,
        ..IlqrSettings::default()
    };
    let base = ThesisSetup::default().run(settings).unwrap();
    let r100 = ThesisSetup {
        r_scale: 0.01,
        ..ThesisSetup::default()
    }
    .run(settings)
    .unwrap();
    // The same problem on our accurate integrator instead of the thesis's explicit Euler.
    let accurate = ThesisSetup {
        integrator: Integrator::Accurate,
        ..ThesisSetup::default()
    }
    .run(settings)
    .unwrap();
    for (name, r) in [
        ("as written", &base),
        ("R/100", &r100),
        ("as written, accurate integrator", &accurate),
    ] {
        println!(
            "thesis {name}: {} iterations ({:?}), J = {:.1}, roll reached {:.1}°, altitude loss {:.3} m",
            r.iterations, r.report.status, r.cost, r.roll_reached_deg, r.altitude_loss_m
        );
        assert!(r.report.status.converged(), "{name}: {:?}", r.report.status);
    }
    assert!(
        (base.cost - THESIS_J).abs() < THESIS_J_REL_TOL * THESIS_J,
        "J = {}",
        base.cost
    );
    assert!(
        (THESIS_ROLL_DEG.0..THESIS_ROLL_DEG.1).contains(&base.roll_reached_deg),
        "{}",
        base.roll_reached_deg
    );
    assert!(
        (THESIS_R100_ROLL_DEG.0..THESIS_R100_ROLL_DEG.1).contains(&r100.roll_reached_deg),
        "{}",
        r100.roll_reached_deg
    );
    // The finding does not hinge on the integrator.
    assert!(
        (accurate.cost - THESIS_J).abs() < THESIS_J_REL_TOL * THESIS_J,
        "J = {}",
        accurate.cost
    );
    assert!((THESIS_ROLL_DEG.0..THESIS_ROLL_DEG.1).contains(&accurate.roll_reached_deg));
    // Neither comes close to a flip.
    assert!(base.roll_reached_deg < 180.0 && r100.roll_reached_deg < 360.0);
}

fn check_flip(name: &str, plan: &FlipPlan, model: &QuadModel, x0: &QuadState) {
    println!(
        "flip {name}: {} iterations ({:?}), J = {:.2}; roll {:.1}° (peak {:.1}°), final tilt {:.2}°, \
         |ω| {:.3} rad/s, |v| {:.3} m/s, position error {:.3} m; altitude loss {:.3} m, gain {:.3} m; \
         horizontal deviation {:.3} m; peak rate {:.1} rad/s; saturated {:.0} %",
        plan.report.iterations,
        plan.report.status,
        plan.report.cost,
        plan.total_roll_deg,
        plan.max_roll_deg,
        plan.final_tilt_deg,
        plan.final_rate_rad_s,
        plan.final_speed_m_s,
        plan.final_position_error_m,
        plan.altitude_loss_m,
        plan.altitude_gain_m,
        plan.max_horizontal_deviation_m,
        plan.peak_rate_rad_s,
        100.0 * plan.saturated_fraction
    );
    // It turns all the way round (the unwrapped roll passes 360°) and ends at 360° ± the tilt bound
    // (a perfect plan ends at exactly 360°, so "≥ 360° at the end" alone would be a coin toss).
    assert!(
        plan.max_roll_deg >= FLIP_MIN_ROLL_DEG,
        "{name}: peak roll {}",
        plan.max_roll_deg
    );
    assert!(
        (plan.total_roll_deg - FLIP_MIN_ROLL_DEG).abs() < FLIP_MAX_FINAL_TILT_DEG,
        "{name}: {}",
        plan.total_roll_deg
    );
    assert!(
        plan.final_tilt_deg < FLIP_MAX_FINAL_TILT_DEG,
        "{name}: tilt {}",
        plan.final_tilt_deg
    );
    assert!(plan.final_rate_rad_s < FLIP_MAX_FINAL_RATE_RAD_S, "{name}");
    assert!(plan.final_speed_m_s < FLIP_MAX_FINAL_SPEED_M_S, "{name}");
    assert!(plan.final_position_error_m < FLIP_MAX_FINAL_POSITION_ERROR_M, "{name}");
    assert!(
        plan.altitude_loss_m < FLIP_MAX_ALTITUDE_LOSS_M,
        "{name}: loss {}",
        plan.altitude_loss_m
    );
    assert!(
        plan.max_horizontal_deviation_m < FLIP_MAX_HORIZONTAL_DEVIATION_M,
        "{name}: drift {}",
        plan.max_horizontal_deviation_m
    );
    let w_max = model.max_speed();
    for u in &plan.controls {
        assert!(
            (0..4).all(|i| u[i] >= 0.0 && u[i] <= w_max[i]),
            "{name}: control {u:?} outside the box"
        );
    }
    // The plan is what the model does with those controls, open loop.
    let mut x = *x0;
    for u in &plan.controls {
        x = model.step(&x, u);
    }
    assert_eq!(x, plan.states[plan.states.len() - 1]);
}

#[test]
fn flip_plan_rolls_a_full_turn_and_ends_upright_at_rest_near_the_start() {
    let v = vehicle("x_quad.urdf");
    for dt in [0.02, 0.04] {
        let setup = FlipSetup {
            dt_s: dt,
            ..FlipSetup::gentle()
        };
        let p = setup.build(&v, STANDARD_GRAVITY).unwrap();
        let plan = setup.plan(&v, STANDARD_GRAVITY, IlqrSettings::default()).unwrap();
        assert!(plan.report.status.converged(), "{:?}", plan.report.status);
        check_flip(
            &format!("N = {} (dt = {} ms)", p.horizon, dt * 1e3),
            &plan,
            &p.model,
            &p.x0,
        );
    }
}

#[test]
fn flip_plan_flown_in_the_world_dynamics_open_loop_stays_close() {
    // Same controls through the world's 1 kHz RK4: only integration error separates them.
    let v = vehicle("x_quad.urdf");
    let setup = FlipSetup::default();
    let plan = setup.plan(&v, STANDARD_GRAVITY, IlqrSettings::default()).unwrap();
    let inertia_inv = v.inertia_b.try_inverse().unwrap();
    let env = Surroundings {
        gravity_w: Vec3::new(0.0, 0.0, -STANDARD_GRAVITY),
        wind_w: Vec3::zeros(),
        external_force_w: Vec3::zeros(),
    };
    let lags: Vec<MotorLag> = v
        .rotors
        .iter()
        .map(|r| MotorLag::new(r.time_constant_up_s, r.time_constant_down_s, 0.001))
        .collect();
    let x0 = plan.states[0];
    let mut b = BodyState {
        p_com_w: x0.p_w,
        v_com_w: x0.v_w,
        q_wb: x0.q_wb,
        omega_b: x0.omega_b,
    };
    let mut w = x0.rotor_speed;
    for u in &plan.controls {
        for _ in 0..20 {
            let steps: Vec<_> = (0..4).map(|i| lags[i].step(w[i], u[i])).collect();
            b = rk4_step(&v, &inertia_inv, &b, &steps, &env, 0.001);
            w = Control::from_fn(|i, _| steps[i].end_speed());
        }
    }
    let end = plan.states[plan.states.len() - 1];
    let (dp, datt) = ((b.p_com_w - end.p_w).norm(), b.q_wb.angle_to(&end.q_wb).to_degrees());
    println!("open-loop flip, world vs controller model after 2 s: position {dp:.3} m, attitude {datt:.2}°");
    assert!(dp < 0.05 && datt < 1.0, "{dp} m, {datt}°");
}

/// The banded flip (the default): a full turn, upright at rest at the end, and inside the
/// acceptance limits of a flip (loss 0.3, climb 1.0, deviation 0.15 m), using the room its band
/// gives (0.2 m below, 0.85 m above, 0.03 m sideways) and more: the three cannot all be kept.
#[test]
fn the_banded_flip_plan_turns_and_stays_inside_the_flip_limits() {
    let v = vehicle("x_quad.urdf");
    let setup = FlipSetup::default();
    let plan = setup.plan(&v, STANDARD_GRAVITY, IlqrSettings::default()).unwrap();
    println!(
        "banded flip: roll {:.1}° (peak {:.1}°), loss {:.3} m, gain {:.3} m, deviation {:.3} m, final |v| {:.2} m/s",
        plan.total_roll_deg,
        plan.max_roll_deg,
        plan.altitude_loss_m,
        plan.altitude_gain_m,
        plan.max_horizontal_deviation_m,
        plan.final_speed_m_s
    );
    assert!(plan.report.status.converged(), "{:?}", plan.report.status);
    assert!(plan.max_roll_deg >= FLIP_MIN_ROLL_DEG && plan.max_roll_deg < 370.0);
    assert!(plan.final_tilt_deg < FLIP_MAX_FINAL_TILT_DEG && plan.final_speed_m_s < FLIP_MAX_FINAL_SPEED_M_S);
    assert!(plan.altitude_loss_m < 0.3 && plan.altitude_gain_m < 1.0, "{plan:?}");
    assert!(plan.max_horizontal_deviation_m < 0.15, "{plan:?}");
    // It does not stay inside its band: the limits are a real trade-off (examples/flip_tradeoff).
    assert!(plan.altitude_loss_m > 0.2 || plan.max_horizontal_deviation_m > 0.03);
}

#[test]
fn warm_started_resolve_after_a_shift_converges_in_a_few_iterations() {
    let v = vehicle("x_quad.urdf");
    let setup = FlipSetup::gentle();
    let p = setup.build(&v, STANDARD_GRAVITY).unwrap();
    let mut solver = Ilqr::new(p.model.clone(), p.horizon, IlqrSettings::default()).unwrap();
    p.solve(&mut solver, &p.x0).unwrap();
    // The MPC flies the plan: its cost tracks the planned trajectory (`IlqrFlip` does the same).
    let mut cost = setup
        .tracking_cost(solver.states(), solver.controls(), p.model.hover_control())
        .unwrap();
    // Receding horizon: the vehicle moved one step along the plan, slightly disturbed.
    let mut iterations = Vec::new();
    for step in 1..=10 {
        let mut x = solver.states()[1];
        x.v_w.y += 0.05;
        x.omega_b.x += 0.1;
        solver.shift(1);
        cost.set_offset(step);
        let r = solver.solve(&x, &cost).unwrap();
        println!(
            "re-solve {step}: {} iterations, J {:.3} (initial {:.3})",
            r.iterations, r.cost, r.initial_cost
        );
        iterations.push(r.iterations);
    }
    iterations.sort();
    let (median, worst) = (iterations[iterations.len() / 2], iterations[iterations.len() - 1]);
    println!("warm-started re-solves: median {median}, at most {worst} iterations");
    assert!(
        median <= MPC_MEDIAN_ITERATIONS && worst <= MPC_MAX_ITERATIONS,
        "{iterations:?}"
    );
}

#[test]
fn feedback_acts_only_on_free_controls_and_reproduces_the_nominal() {
    let v = vehicle("x_quad.urdf");
    let setup = FlipSetup::default();
    let p = setup.build(&v, STANDARD_GRAVITY).unwrap();
    let mut solver = Ilqr::new(p.model.clone(), p.horizon, IlqrSettings::default()).unwrap();
    p.solve(&mut solver, &p.x0).unwrap();
    let mut clamped = 0;
    for k in 0..p.horizon {
        for i in 0..4 {
            let row_zero = solver.gains()[k].row(i).iter().all(|g| *g == 0.0);
            if !solver.free_controls()[k][i] {
                clamped += 1;
                assert!(row_zero, "stage {k}: clamped control {i} has feedback");
            }
        }
        // Exactly, up to the attitude log of x ⊖ x (≈ 1e-20 rad, times K, above a clamped 0).
        assert!((solver.control_at(k, &solver.states()[k]) - solver.controls()[k]).amax() < 1e-12);
    }
    assert!(clamped > 0, "the flip uses the limits");
}

#[test]
fn solves_are_bit_for_bit_deterministic() {
    let v = vehicle("x_quad.urdf");
    let p = FlipSetup::default().build(&v, STANDARD_GRAVITY).unwrap();
    let run = || {
        let mut s = Ilqr::new(p.model.clone(), p.horizon, IlqrSettings::default()).unwrap();
        p.solve(&mut s, &p.x0).unwrap();
        s.solution()
    };
    let (a, b) = (run(), run());
    assert_eq!(a.cost.to_bits(), b.cost.to_bits());
    assert!(a
        .controls
        .iter()
        .zip(&b.controls)
        .all(|(x, y)| x.iter().zip(y.iter()).all(|(p, q)| p.to_bits() == q.to_bits())));
}

#[test]
fn solver_refuses_bad_input_with_a_clear_error() {
    let m = QuadModel::from_vehicle(&vehicle("x_quad.urdf"), STANDARD_GRAVITY, 0.02).unwrap();
    assert!(matches!(
        Ilqr::new(m.clone(), 0, IlqrSettings::default()),
        Err(IlqrError::ZeroHorizon)
    ));
    assert!(matches!(
        Ilqr::new(
            m.clone(),
            10,
            IlqrSettings {
                mu_factor: 1.0,
                ..IlqrSettings::default()
            }
        ),
        Err(IlqrError::BadSettings(_))
    ));
    let mut s = Ilqr::new(m.clone(), 10, IlqrSettings::default()).unwrap();
    assert!(matches!(
        s.set_controls(&[m.hover_control(); 3]),
        Err(IlqrError::ControlsLength { expected: 10, got: 3 })
    ));
    assert!(matches!(
        s.set_constant_controls(Control::repeat(f64::NAN)),
        Err(IlqrError::NonFiniteControl)
    ));
    assert!(matches!(
        s.set_control_bounds(Control::repeat(10.0), Control::repeat(5.0)),
        Err(IlqrError::BadBounds)
    ));
    let p = FlipSetup::default()
        .build(&vehicle("x_quad.urdf"), STANDARD_GRAVITY)
        .unwrap();
    let mut bad = p.x0;
    bad.v_w.x = f64::INFINITY;
    assert!(matches!(s.solve(&bad, &p.cost), Err(IlqrError::NonFiniteState)));
    assert!(FlipSetup {
        flip_s: 0.0,
        ..FlipSetup::default()
    }
    .build(&vehicle("x_quad.urdf"), STANDARD_GRAVITY)
    .is_err());
}
