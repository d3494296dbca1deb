//! The controller's own discrete-time dynamics model of a quadrotor (SPEC.md §4), built from the
//! vehicle model and independent of rapier and of `sim::dynamics`, so model mismatch is
//! deliberate and testable. Used by the iLQR trajectory optimiser (`controller::ilqr`).
//!
//! # State, control, frames
//!
//! State x = (p, v, q, ω, w): position p and velocity v of the centre of mass (world ENU, m,
//! m/s), attitude q = q_wb (unit quaternion, body FLU → world), body rates ω (body FLU, rad/s) and
//! the four rotor speeds w (rad/s, motor order). Control u = the four rotor speed commands
//! (rad/s), box-constrained to [0, w_max,i] by the optimiser — never clipped in here.
//!
//! Error state (tangent space), 16 dims: δx = [δp, δv, δθ, δω, δw] with
//! x ⊕ δx = (p + δp, v + δv, q ⊗ Exp(δθ), ω + δω, w + δw): δθ is a **right (local, body-frame)**
//! rotation-vector perturbation. [`QuadState::retract`] is ⊕ and [`QuadState::local`] its inverse
//! ⊖; the Jacobians A = ∂(f(x ⊕ δx, u) ⊖ f(x, u))/∂δx (16×16) and B = ∂(f(x, u + δu) ⊖ f(x, u))/∂δu
//! (16×4) are in these coordinates.
//!
//! # Continuous model
//!
//! Per rotor i (axis a_i, hub r_i relative to the centre of mass c, spin d_i = ±1):
//! - motor lag ẇ_i = (u_i − w_i)/τ_i (τ_up when speeding up, τ_down when slowing down), or "no
//!   lag": w_i = u_i at once (the thesis model);
//! - thrust F_i = kf_i w_i² a_i at r_i, torque (r_i − c) × F_i; reaction torque −d_i km_i w_i² a_i
//!   (km_i = kf_i · momentConstant_i) — the geometry comes from the vehicle model, never
//!   hard-coded, except in the [`QuadModel::thesis_plus`] variant which reproduces the thesis's
//!   own "+" equations (roll = l(T₂ − T₄), pitch = l(T₃ − T₁), yaw = km(w₁² − w₂² + w₃² − w₄²));
//! - rotor angular momentum h = Σ J_i d_i w_i a_i: gyroscopic torque −ω × h and reaction to rotor
//!   acceleration −ḣ (when the vehicle's `rotor_gyroscopic` effect is on).
//!
//! Body: m v̇ = R(q) Σ F_i + m g − R C_v Rᵀ v (linear drag, per body axis),
//! I ω̇ = τ − ω × (I ω + h) − ḣ − C_ω ‖ω‖ ω, q̇ = ½ q ⊗ (0, ω). Rotor drag and rolling moment
//! (Gazebo motor model) are not modelled here (zero in the thesis quad).
//!
//! # Discretisation (one step of length h = dt)
//!
//! 1. Rotor speeds: exact solution of the lag for a command held over the step,
//!    w(t) = u + (w₀ − u) e^(−t/τ), sampled at t = 0, h/2, h (nodes n₀, n½, n₁); w⁺ = n₁.
//! 2. Body rates: classical RK4 on ω alone (it depends on nothing but ω and the rotor speeds),
//!    with the rotor speeds and accelerations taken exactly from the lag profile at the stage
//!    times — the same sampling the world's integrator uses.
//! 3. Attitude: q⁺ = q ⊗ Exp(φ), the exact quaternion exponential of φ = ∫ω dt evaluated with
//!    the RK4 quadrature h/6 (ω₀ + 2ω_b + 2ω_c + ω_d) of the stage values. This neglects only the
//!    non-commutativity (coning) of the rotation within a step, ≈ (h³/12) |ω × ω̇|: zero for a
//!    pure roll, ≈ 5e-4 rad at 25 rad/s with 30 rad/s² of cross-axis acceleration.
//! 4. Translation: Simpson's rule on the acceleration a(t) = R(t) F(t)/m + g with the thrust
//!    direction rotated to the node times (R(h/2) = R Exp(φ½), φ½ = φ/2 − h(ω⁺ − ω₀)/8 the
//!    second-order rotation at mid-step; R(h) = R Exp(φ)) and the thrust from the exact node
//!    speeds: v⁺ = v + h/6 (a₀ + 4a½ + a₁), p⁺ = p + h v + h²/6 (a₀ + 2a½) (exact for an
//!    acceleration quadratic in time). The small linear drag is applied once at mid-step with the
//!    mid-step velocity and attitude (midpoint rule).
//!
//! Measured against the world's integrator (RK4 at 1 ms with the exact motor lag; test
//! `controller_model_matches_the_world_integrator_over_one_step_at_flip_rates`, 200 random
//! states with |ω_x| ≤ 25 rad/s, any attitude, rotors far from their commands), the worst
//! one-step errors at dt = 20 ms are 3e-5 m, 6e-4 m/s, 2.5e-4 rad and 8e-4 rad/s (the thesis's
//! explicit Euler, [`Integrator::ExplicitEuler`]: 1.2e-3 m, 0.16 m/s, 4.9e-3 rad, 0.30 rad/s);
//! a whole 2 s planned flip flown open loop in both ends 2 mm and 0.03° apart.
//!
//! The analytic Jacobians are the exact derivatives of this discrete map (chain rule through
//! every stage above; checked against central differences to ~1e-9 relative).

use std::ops::AddAssign;

use nalgebra::{Matrix3x4, Matrix4, SMatrix, SVector, Vector4};
use thiserror::Error;

use crate::math::{so3, Mat3, Quat, Vec3};
use crate::model::VehicleModel;

/// Error-state dimension: δp, δv, δθ, δω (3 each) and δw (4).
pub const NX: usize = 16;
/// Control dimension: four rotor speed commands.
pub const NU: usize = 4;
/// Offset of δp in the error state.
pub const IP: usize = 0;
/// Offset of δv in the error state.
pub const IV: usize = 3;
/// Offset of δθ (right rotation-vector perturbation) in the error state.
pub const ITHETA: usize = 6;
/// Offset of δω in the error state.
pub const IOMEGA: usize = 9;
/// Offset of δw (rotor speeds) in the error state.
pub const IROTOR: usize = 12;

/// Sparsity of A = ∂x⁺/∂δx: column c is zero from row `A_NONZERO_ROWS[c]` down (A is block upper
/// triangular in (p, v, θ, ω, w): p⁺ depends on everything, v⁺ not on p, θ⁺ only on θ, ω, w,
/// ω⁺ only on ω, w, and w⁺ only on w). The backward pass relies on it.
pub const A_NONZERO_ROWS: [usize; NX] = [3, 3, 3, 6, 6, 6, 9, 9, 9, 12, 12, 12, 16, 16, 16, 16];

/// Four rotor speeds or speed commands, rad/s, motor order.
pub type Control = Vector4<f64>;
/// A tangent-space state increment δx = [δp, δv, δθ, δω, δw].
pub type ErrorState = SVector<f64, NX>;
/// A = ∂x⁺/∂x in error-state coordinates.
pub type StateJacobian = SMatrix<f64, NX, NX>;
/// B = ∂x⁺/∂u in error-state coordinates.
pub type InputJacobian = SMatrix<f64, NX, NU>;

/// Derivatives of a 3-vector with respect to [δx (16), δu (4)].
type Row3 = SMatrix<f64, 3, 20>;
/// Derivatives with respect to [δω (3), δw (4), δu (4)]: columns 9..20 of a [`Row3`].
type Row3Rot = SMatrix<f64, 3, 11>;

/// Why a controller model could not be built.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ControllerModelError {
    #[error("the controller model is for quadrotors: `{vehicle}` has {rotors} rotors, need exactly 4")]
    RotorCount { vehicle: String, rotors: usize },
    #[error("controller model parameter `{name}` = {value}: {why}")]
    BadParameter {
        name: &'static str,
        value: f64,
        why: &'static str,
    },
    #[error("inertia of `{0}` is not invertible")]
    SingularInertia(String),
}

fn check(name: &'static str, value: f64, ok: bool, why: &'static str) -> Result<(), ControllerModelError> {
    if value.is_finite() && ok {
        Ok(())
    } else {
        Err(ControllerModelError::BadParameter { name, value, why })
    }
}

/// Full state of the controller model (see the module docs for frames and units).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QuadState {
    /// Centre-of-mass position, world ENU, m.
    pub p_w: Vec3,
    /// Centre-of-mass velocity, world ENU, m/s.
    pub v_w: Vec3,
    /// Attitude, body FLU → world ENU.
    pub q_wb: Quat,
    /// Body rates, body FLU, rad/s.
    pub omega_b: Vec3,
    /// Rotor speeds, rad/s, motor order.
    pub rotor_speed: Control,
}

impl QuadState {
    /// At rest at `p_w`, level, every rotor at `rotor_speed` (rad/s).
    pub fn at_rest(p_w: Vec3, rotor_speed: f64) -> Self {
        QuadState {
            p_w,
            v_w: Vec3::zeros(),
            q_wb: Quat::identity(),
            omega_b: Vec3::zeros(),
            rotor_speed: Control::repeat(rotor_speed),
        }
    }

    /// x ⊕ δx: (p + δp, v + δv, q ⊗ Exp(δθ), ω + δω, w + δw).
    pub fn retract(&self, dx: &ErrorState) -> Self {
        QuadState {
            p_w: self.p_w + dx.fixed_rows::<3>(IP),
            v_w: self.v_w + dx.fixed_rows::<3>(IV),
            q_wb: self.q_wb * so3::exp(&dx.fixed_rows::<3>(ITHETA).into_owned()),
            omega_b: self.omega_b + dx.fixed_rows::<3>(IOMEGA),
            rotor_speed: self.rotor_speed + dx.fixed_rows::<4>(IROTOR),
        }
    }

    /// `other` ⊖ `self`: the δx with `self ⊕ δx = other` (δθ = Log(q_selfᵀ q_other), the shorter
    /// way round, |δθ| ≤ π).
    pub fn local(&self, other: &QuadState) -> ErrorState {
        let mut dx = ErrorState::zeros();
        dx.fixed_rows_mut::<3>(IP).copy_from(&(other.p_w - self.p_w));
        dx.fixed_rows_mut::<3>(IV).copy_from(&(other.v_w - self.v_w));
        dx.fixed_rows_mut::<3>(ITHETA)
            .copy_from(&so3::log(&(self.q_wb.inverse() * other.q_wb)));
        dx.fixed_rows_mut::<3>(IOMEGA)
            .copy_from(&(other.omega_b - self.omega_b));
        dx.fixed_rows_mut::<4>(IROTOR)
            .copy_from(&(other.rotor_speed - self.rotor_speed));
        dx
    }

    /// True when every component is finite.
    pub fn is_finite(&self) -> bool {
        self.p_w
            .iter()
            .chain(self.v_w.iter())
            .chain(self.omega_b.iter())
            .chain(self.rotor_speed.iter())
            .all(|x| x.is_finite())
            && self.q_wb.coords.iter().all(|x| x.is_finite())
    }
}

/// Exact first-order lag constants of one rotor for one step direction.
#[derive(Debug, Clone, Copy, PartialEq)]
struct LagConsts {
    /// 1/τ, 1/s (0: no lag).
    inv_tau: f64,
    /// Weights of (w₀ − u) in the speeds at t = 0, h/2, h: (1, e^(−h/2τ), e^(−h/τ)); no lag: 0.
    e: [f64; 3],
}

impl LagConsts {
    fn new(tau_s: f64, dt_s: f64, lag: bool) -> Self {
        if !lag || tau_s == 0.0 {
            return LagConsts {
                inv_tau: 0.0,
                e: [0.0; 3],
            };
        }
        LagConsts {
            inv_tau: 1.0 / tau_s,
            e: [1.0, (-0.5 * dt_s / tau_s).exp(), (-dt_s / tau_s).exp()],
        }
    }
}

/// Which torque equations the model uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TorqueLayout {
    /// r_i × F_i and −d_i km_i w_i² a_i from the vehicle's rotor table.
    Geometry,
    /// The thesis's "+" equations (SPEC.md §3: an error we reproduce only on request).
    ThesisPlus,
}

/// How [`QuadModel::step`] integrates over one step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Integrator {
    /// Exact motor lag, RK4 body rates, quaternion exponential, Simpson translation (module docs).
    #[default]
    Accurate,
    /// The thesis's explicit Euler (thesis eqs. 1.23–1.29): every derivative at the start of the
    /// step, v⁺ = v + a h, p⁺ = p + v h + ½ a h², ω⁺ = ω + ω̇ h, q⁺ = normalize(q + ½ q ⊗ (0, ω) h)
    /// (= q ⊗ Exp(2 atan(h‖ω‖/2) ω/‖ω‖), under-rotating by 2 % at 25 rad/s and 20 ms). Rotor
    /// speeds keep the exact lag; forces use the speeds at the start of the step. For
    /// reproducing the thesis only.
    ExplicitEuler,
}

/// Parameters of the thesis's own model (thesis §1.3, SPEC.md §3): a "+" torque layout, no drag,
/// no motor lag, no rotor inertia.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ThesisParams {
    /// kg.
    pub mass_kg: f64,
    /// Principal inertia, kg m².
    pub inertia_diag: Vec3,
    /// Arm length l, m.
    pub arm_m: f64,
    /// kf, N/(rad/s)².
    pub kf: f64,
    /// km, N m/(rad/s)².
    pub km: f64,
    /// rad/s.
    pub max_speed_rad_s: f64,
    /// m/s² (the thesis uses 9.81).
    pub gravity: f64,
}

impl Default for ThesisParams {
    /// SPEC.md §3 values with the thesis's g = 9.81 m/s².
    fn default() -> Self {
        ThesisParams {
            mass_kg: 0.82,
            inertia_diag: Vec3::repeat(0.045),
            arm_m: 0.15,
            kf: 1.48e-6,
            km: 9.4e-8,
            max_speed_rad_s: 2100.0,
            gravity: 9.81,
        }
    }
}

/// The controller's discrete-time quadrotor model x⁺ = f(x, u) for a fixed step `dt`.
#[derive(Debug, Clone, PartialEq)]
pub struct QuadModel {
    dt_s: f64,
    mass_kg: f64,
    inertia_b: Mat3,
    inertia_inv_b: Mat3,
    gravity_w: Vec3,
    /// Body force per squared rotor speed: column i = kf_i a_i, N/(rad/s)².
    force_per_sq: Matrix3x4<f64>,
    /// Body torque about the centre of mass per squared rotor speed, N m/(rad/s)².
    torque_per_sq: Matrix3x4<f64>,
    /// Rotor angular momentum per rotor speed: column i = J_i d_i a_i, kg m².
    momentum_per_speed: Matrix3x4<f64>,
    /// I⁻¹ · momentum_per_speed.
    momentum_inv: Matrix3x4<f64>,
    /// I⁻¹ · torque_per_sq.
    torque_inv: Matrix3x4<f64>,
    /// Body linear drag C_v, N/(m/s), per body axis.
    linear_drag_b: Vec3,
    /// Angular damping C_ω, N m/(rad/s)², per body axis.
    angular_drag_b: Vec3,
    max_speed: Control,
    lag_up: [LagConsts; 4],
    lag_down: [LagConsts; 4],
    layout: TorqueLayout,
    hover_speed: f64,
    integrator: Integrator,
    drag: DragKind,
    /// Any rotor inertia (gyroscopic terms).
    rotor_inertia: bool,
    /// Any angular damping.
    angular_drag: bool,
}

/// Shape of the linear drag matrix C_v (for cheaper Jacobians).
#[derive(Debug, Clone, Copy, PartialEq)]
enum DragKind {
    None,
    Isotropic(f64),
    General,
}

impl QuadModel {
    /// The model of `vehicle` (exactly 4 rotors) under gravity `gravity` (m/s², along −z world)
    /// for steps of `dt_s` seconds. Effects follow the vehicle's switches: motor lag, rotor
    /// gyroscopic terms, body drag and angular damping.
    pub fn from_vehicle(vehicle: &VehicleModel, gravity: f64, dt_s: f64) -> Result<Self, ControllerModelError> {
        if vehicle.rotors.len() != 4 {
            return Err(ControllerModelError::RotorCount {
                vehicle: vehicle.name.clone(),
                rotors: vehicle.rotors.len(),
            });
        }
        check("dt_s", dt_s, dt_s > 0.0, "must be positive")?;
        check("gravity", gravity, true, "must be finite")?;
        check("mass_kg", vehicle.mass_kg, vehicle.mass_kg > 0.0, "must be positive")?;
        let inertia_inv_b = vehicle
            .inertia_b
            .try_inverse()
            .ok_or_else(|| ControllerModelError::SingularInertia(vehicle.name.clone()))?;
        let fx = &vehicle.effects;
        let mut force_per_sq = Matrix3x4::zeros();
        let mut torque_per_sq = Matrix3x4::zeros();
        let mut momentum_per_speed = Matrix3x4::zeros();
        let mut max_speed = Control::zeros();
        let mut lag_up = [LagConsts::new(0.0, dt_s, false); 4];
        let mut lag_down = lag_up;
        for (i, r) in vehicle.rotors.iter().enumerate() {
            check(
                "motor_constant",
                r.motor_constant,
                r.motor_constant > 0.0,
                "must be positive",
            )?;
            check("moment_constant", r.moment_constant, true, "must be finite")?;
            check(
                "max_speed_rad_s",
                r.max_speed_rad_s,
                r.max_speed_rad_s > 0.0,
                "must be positive",
            )?;
            check(
                "time_constant_up_s",
                r.time_constant_up_s,
                r.time_constant_up_s >= 0.0,
                "must be ≥ 0",
            )?;
            check(
                "time_constant_down_s",
                r.time_constant_down_s,
                r.time_constant_down_s >= 0.0,
                "must be ≥ 0",
            )?;
            let arm = r.position_b - vehicle.com_b;
            let force = r.axis_b * r.motor_constant;
            let torque = arm.cross(&force) - r.axis_b * (r.spin.sign() * r.moment_constant * r.motor_constant);
            force_per_sq.set_column(i, &force);
            torque_per_sq.set_column(i, &torque);
            if fx.rotor_gyroscopic {
                momentum_per_speed.set_column(i, &(r.axis_b * (r.inertia_kg_m2 * r.spin.sign())));
            }
            max_speed[i] = r.max_speed_rad_s;
            lag_up[i] = LagConsts::new(r.time_constant_up_s, dt_s, fx.motor_lag);
            lag_down[i] = LagConsts::new(r.time_constant_down_s, dt_s, fx.motor_lag);
        }
        let aero = &vehicle.aero;
        let linear_drag_b = if fx.body_drag {
            aero.linear_drag_b
        } else {
            Vec3::zeros()
        };
        let angular_drag_b = if fx.angular_drag {
            aero.angular_drag_b
        } else {
            Vec3::zeros()
        };
        Self::assemble(AssembleArgs {
            dt_s,
            mass_kg: vehicle.mass_kg,
            inertia_b: vehicle.inertia_b,
            inertia_inv_b,
            gravity,
            force_per_sq,
            torque_per_sq,
            momentum_per_speed,
            linear_drag_b,
            angular_drag_b,
            max_speed,
            lag_up,
            lag_down,
            layout: TorqueLayout::Geometry,
        })
    }

    /// The thesis's own model (thesis eqs. 1.20–1.31): thrust kf w² along body z, torques
    /// τ = [l kf (w₂² − w₄²), l kf (w₃² − w₁²), km (w₁² − w₂² + w₃² − w₄²)] (rotors numbered 1–4
    /// as the thesis does = motor order 0–3 here), no drag, no lag, no rotor inertia.
    pub fn thesis_plus(params: &ThesisParams, dt_s: f64) -> Result<Self, ControllerModelError> {
        let p = params;
        check("dt_s", dt_s, dt_s > 0.0, "must be positive")?;
        check("mass_kg", p.mass_kg, p.mass_kg > 0.0, "must be positive")?;
        check("kf", p.kf, p.kf > 0.0, "must be positive")?;
        check("km", p.km, true, "must be finite")?;
        check("arm_m", p.arm_m, p.arm_m > 0.0, "must be positive")?;
        check(
            "max_speed_rad_s",
            p.max_speed_rad_s,
            p.max_speed_rad_s > 0.0,
            "must be positive",
        )?;
        check("gravity", p.gravity, true, "must be finite")?;
        for k in 0..3 {
            check(
                "inertia_diag",
                p.inertia_diag[k],
                p.inertia_diag[k] > 0.0,
                "must be positive",
            )?;
        }
        let inertia_b = Mat3::from_diagonal(&p.inertia_diag);
        let inertia_inv_b = Mat3::from_diagonal(&p.inertia_diag.map(|x| 1.0 / x));
        let lk = p.arm_m * p.kf;
        #[rustfmt::skip]
        let torque_per_sq = Matrix3x4::new(
            0.0, lk, 0.0, -lk,
            -lk, 0.0, lk, 0.0,
            p.km, -p.km, p.km, -p.km,
        );
        let mut force_per_sq = Matrix3x4::zeros();
        force_per_sq.row_mut(2).fill(p.kf);
        let none = [LagConsts::new(0.0, dt_s, false); 4];
        Self::assemble(AssembleArgs {
            dt_s,
            mass_kg: p.mass_kg,
            inertia_b,
            inertia_inv_b,
            gravity: p.gravity,
            force_per_sq,
            torque_per_sq,
            momentum_per_speed: Matrix3x4::zeros(),
            linear_drag_b: Vec3::zeros(),
            angular_drag_b: Vec3::zeros(),
            max_speed: Control::repeat(p.max_speed_rad_s),
            lag_up: none,
            lag_down: none,
            layout: TorqueLayout::ThesisPlus,
        })
    }

    fn assemble(a: AssembleArgs) -> Result<Self, ControllerModelError> {
        let vertical: f64 = a.force_per_sq.row(2).sum();
        let weight = a.mass_kg * a.gravity;
        check(
            "vertical thrust per ω²",
            vertical,
            vertical > 0.0,
            "rotors must push up",
        )?;
        Ok(QuadModel {
            dt_s: a.dt_s,
            mass_kg: a.mass_kg,
            inertia_b: a.inertia_b,
            inertia_inv_b: a.inertia_inv_b,
            gravity_w: Vec3::new(0.0, 0.0, -a.gravity),
            force_per_sq: a.force_per_sq,
            torque_per_sq: a.torque_per_sq,
            momentum_per_speed: a.momentum_per_speed,
            momentum_inv: a.inertia_inv_b * a.momentum_per_speed,
            torque_inv: a.inertia_inv_b * a.torque_per_sq,
            linear_drag_b: a.linear_drag_b,
            angular_drag_b: a.angular_drag_b,
            max_speed: a.max_speed,
            lag_up: a.lag_up,
            lag_down: a.lag_down,
            layout: a.layout,
            integrator: Integrator::Accurate,
            drag: match a.linear_drag_b {
                c if c == Vec3::zeros() => DragKind::None,
                c if c.x == c.y && c.y == c.z => DragKind::Isotropic(c.x),
                _ => DragKind::General,
            },
            rotor_inertia: a.momentum_per_speed != Matrix3x4::zeros(),
            angular_drag: a.angular_drag_b != Vec3::zeros(),
            hover_speed: (weight.max(0.0) / vertical).sqrt(),
        })
    }

    /// The same model for another step length.
    pub fn with_dt(&self, dt_s: f64) -> Result<Self, ControllerModelError> {
        check("dt_s", dt_s, dt_s > 0.0, "must be positive")?;
        let mut m = self.clone();
        let relag = |l: &LagConsts| LagConsts::new(if l.inv_tau > 0.0 { 1.0 / l.inv_tau } else { 0.0 }, dt_s, true);
        m.lag_up = self.lag_up.map(|l| relag(&l));
        m.lag_down = self.lag_down.map(|l| relag(&l));
        m.dt_s = dt_s;
        Ok(m)
    }

    /// The same model with another integrator.
    pub fn with_integrator(mut self, integrator: Integrator) -> Self {
        self.integrator = integrator;
        self
    }

    pub fn integrator(&self) -> Integrator {
        self.integrator
    }

    /// Step length, s.
    pub fn dt_s(&self) -> f64 {
        self.dt_s
    }

    /// kg.
    pub fn mass_kg(&self) -> f64 {
        self.mass_kg
    }

    /// kg m², body axes about the centre of mass.
    pub fn inertia_b(&self) -> &Mat3 {
        &self.inertia_b
    }

    /// World gravity vector, m/s².
    pub fn gravity_w(&self) -> Vec3 {
        self.gravity_w
    }

    /// Upper bounds of the control box, rad/s (lower bounds are 0).
    pub fn max_speed(&self) -> &Control {
        &self.max_speed
    }

    /// Body force (N) per squared rotor speed, columns in motor order.
    pub fn force_per_sq(&self) -> &Matrix3x4<f64> {
        &self.force_per_sq
    }

    /// Body torque (N m) per squared rotor speed, columns in motor order.
    pub fn torque_per_sq(&self) -> &Matrix3x4<f64> {
        &self.torque_per_sq
    }

    pub fn layout(&self) -> TorqueLayout {
        self.layout
    }

    /// True when the rotor speeds lag their commands (otherwise w⁺ = u).
    pub fn has_motor_lag(&self) -> bool {
        self.lag_up.iter().chain(self.lag_down.iter()).any(|l| l.inv_tau > 0.0)
    }

    /// Common rotor speed that balances weight level in still air, rad/s.
    pub fn hover_speed(&self) -> f64 {
        self.hover_speed
    }

    /// Rotor commands that hover.
    pub fn hover_control(&self) -> Control {
        Control::repeat(self.hover_speed)
    }

    /// Hovering at `p_w` (rotors at hover speed).
    pub fn hover_state(&self, p_w: Vec3) -> QuadState {
        QuadState::at_rest(p_w, self.hover_speed)
    }

    /// Squared-speed map to [collective thrust along body z; τx; τy; τz] (rows), for allocation.
    pub fn thrust_torque_map(&self) -> Matrix4<f64> {
        let mut m = Matrix4::zeros();
        m.row_mut(0).copy_from(&self.force_per_sq.row(2));
        m.fixed_rows_mut::<3>(1).copy_from(&self.torque_per_sq);
        m
    }

    /// One step: x⁺ = f(x, u). `u` is used as given (the optimiser keeps it in the box).
    #[inline]
    pub fn step(&self, x: &QuadState, u: &Control) -> QuadState {
        let mut a = StateJacobian::zeros();
        let mut b = InputJacobian::zeros();
        match self.integrator {
            Integrator::Accurate => self.step_impl::<false>(x, u, &mut a, &mut b),
            Integrator::ExplicitEuler => self.step_euler::<false>(x, u, &mut a, &mut b),
        }
    }

    /// One step and its Jacobians A = ∂x⁺/∂δx, B = ∂x⁺/∂u in error-state coordinates (module
    /// docs). Every entry of `a` and `b` is overwritten.
    #[inline]
    pub fn step_with_jacobians(
        &self,
        x: &QuadState,
        u: &Control,
        a: &mut StateJacobian,
        b: &mut InputJacobian,
    ) -> QuadState {
        match self.integrator {
            Integrator::Accurate => self.step_impl::<true>(x, u, a, b),
            Integrator::ExplicitEuler => self.step_euler::<true>(x, u, a, b),
        }
    }

    /// Body angular acceleration I⁻¹(g − ω × (Iω + h) − C_ω ‖ω‖ ω) for node torque g and rotor
    /// momentum h, and (with `JAC`) its Jacobian in ω.
    #[inline(always)]
    fn omega_dot<const JAC: bool>(&self, w: &Vec3, g: &Vec3, h: &Vec3) -> (Vec3, Mat3) {
        let iw = self.inertia_b * w;
        let n = w.norm();
        let drag = self.angular_drag_b.component_mul(w) * n;
        let f = self.inertia_inv_b * (g - w.cross(&(iw + h)) - drag);
        if !JAC {
            return (f, Mat3::zeros());
        }
        let mut dd = Mat3::zeros();
        if n > 1e-12 && self.angular_drag {
            let c = &self.angular_drag_b;
            dd = Mat3::from_diagonal(&(c * n)) + Mat3::from_diagonal(c) * (w * w.transpose()) / n;
        }
        let jac = self.inertia_inv_b * (so3::skew(&(iw + h)) - so3::skew(w) * self.inertia_b - dd);
        (f, jac)
    }

    #[inline(always)]
    fn step_impl<const JAC: bool>(
        &self,
        x: &QuadState,
        u: &Control,
        a_out: &mut StateJacobian,
        b_out: &mut InputJacobian,
    ) -> QuadState {
        let h = self.dt_s;
        let w0 = &x.rotor_speed;
        // 1. Rotor speed nodes n_j = u + (w₀ − u) e_j and accelerations ṅ_j = −(w₀ − u) e_j / τ.
        let mut e = [Control::zeros(); 3];
        let mut inv_tau = Control::zeros();
        for i in 0..4 {
            let l = if u[i] > w0[i] {
                &self.lag_up[i]
            } else {
                &self.lag_down[i]
            };
            inv_tau[i] = l.inv_tau;
            for (ej, lj) in e.iter_mut().zip(l.e) {
                ej[i] = lj;
            }
        }
        let dw = w0 - u;
        let nodes: [Control; 3] = std::array::from_fn(|j| u + dw.component_mul(&e[j]));
        let sq: [Control; 3] = std::array::from_fn(|j| nodes[j].component_mul(&nodes[j]));
        let torque: [Vec3; 3] = std::array::from_fn(|j| {
            let ndot = -dw.component_mul(&e[j]).component_mul(&inv_tau);
            self.torque_per_sq * sq[j] - self.momentum_per_speed * ndot
        });
        let mom: [Vec3; 3] = std::array::from_fn(|j| self.momentum_per_speed * nodes[j]);

        // Stage input Jacobian [0₃ | ∂f/∂w₀ | ∂f/∂u] of ω̇ at node j and rates ω.
        let stage_input = |j: usize, w: &Vec3| -> Row3Rot {
            let mut s = Row3Rot::zeros();
            if JAC {
                let gyro = if self.rotor_inertia {
                    self.inertia_inv_b * so3::skew(w) * self.momentum_per_speed
                } else {
                    Matrix3x4::zeros()
                };
                for i in 0..4 {
                    let col = self.torque_inv.column(i) * (2.0 * nodes[j][i]) - gyro.column(i);
                    let react = self.momentum_inv.column(i) * (e[j][i] * inv_tau[i]);
                    s.set_column(3 + i, &(col * e[j][i] + react));
                    s.set_column(7 + i, &(col * (1.0 - e[j][i]) - react));
                }
            }
            s
        };

        // 2. RK4 on ω; D_* are the derivatives of the stage points with respect to [ω₀, w₀, u].
        let om0 = x.omega_b;
        let mut d0 = Row3Rot::zeros();
        if JAC {
            d0.fixed_columns_mut::<3>(0).copy_from(&Mat3::identity());
        }
        let (k1, f1) = self.omega_dot::<JAC>(&om0, &torque[0], &mom[0]);
        let omb = om0 + k1 * (0.5 * h);
        let (k2, f2) = self.omega_dot::<JAC>(&omb, &torque[1], &mom[1]);
        let omc = om0 + k2 * (0.5 * h);
        let (k3, f3) = self.omega_dot::<JAC>(&omc, &torque[1], &mom[1]);
        let omd = om0 + k3 * h;
        let (k4, f4) = self.omega_dot::<JAC>(&omd, &torque[2], &mom[2]);
        let om1 = om0 + (k1 + (k2 + k3) * 2.0 + k4) * (h / 6.0);
        let phi = (om0 + (omb + omc) * 2.0 + omd) * (h / 6.0);
        let phi_half = phi * 0.5 - (om1 - om0) * (h / 8.0);

        let (mut d_om1, mut d_phi, mut d_phi_half) = (Row3Rot::zeros(), Row3Rot::zeros(), Row3Rot::zeros());
        if JAC {
            let dk1 = f1 * d0 + stage_input(0, &om0);
            let db = d0 + dk1 * (0.5 * h);
            let dk2 = f2 * db + stage_input(1, &omb);
            let dc = d0 + dk2 * (0.5 * h);
            let dk3 = f3 * dc + stage_input(1, &omc);
            let dd = d0 + dk3 * h;
            let dk4 = f4 * dd + stage_input(2, &omd);
            d_om1 = d0 + (dk1 + (dk2 + dk3) * 2.0 + dk4) * (h / 6.0);
            d_phi = (d0 + (db + dc) * 2.0 + dd) * (h / 6.0);
            d_phi_half = d_phi * 0.5 - (d_om1 - d0) * (h / 8.0);
        }

        // 3. Attitude.
        let q_step = so3::exp(&phi);
        let q_half = so3::exp(&phi_half);
        let r0 = so3::matrix(&x.q_wb);
        let e1 = so3::matrix(&q_step);
        let eh = so3::matrix(&q_half);
        let rh = r0 * eh;
        let r1 = r0 * e1;
        let q1 = Quat::new_normalize(*(x.q_wb * q_step).quaternion());

        // 4. Translation: Simpson on thrust + gravity, midpoint drag.
        let inv_m = 1.0 / self.mass_kg;
        let bacc: [Vec3; 3] = std::array::from_fn(|j| self.force_per_sq * sq[j] * inv_m);
        let g = self.gravity_w;
        let a0 = r0 * bacc[0] + g;
        let ah = rh * bacc[1] + g;
        let a1 = r1 * bacc[2] + g;
        let y = x.v_w + ah * (0.5 * h);
        let yb = rh.transpose() * y;
        let cyb = self.linear_drag_b.component_mul(&yb);
        let drag = -(rh * cyb) * inv_m;
        let v1 = x.v_w + (a0 + ah * 4.0 + a1) * (h / 6.0) + drag * h;
        let p1 = x.p_w + x.v_w * h + (a0 + ah * 2.0) * (h * h / 6.0) + drag * (0.5 * h * h);

        let w1 = nodes[2];
        if JAC {
            let jr1 = so3::right_jacobian(&phi);
            let jrh = so3::right_jacobian(&phi_half);
            // Attitude rows.
            let d_theta1 = jr1 * d_phi;
            // Rotation perturbations (in each node's body frame) of R₀, R½, R₁.
            let mut rho_h = Row3::zeros();
            rho_h.fixed_columns_mut::<3>(ITHETA).copy_from(&eh.transpose());
            rho_h.fixed_columns_mut::<11>(IOMEGA).copy_from(&(jrh * d_phi_half));
            // Acceleration derivatives.
            let node_speed_cols = |da: &mut Row3, r: &Mat3, j: usize| {
                let m = r * self.force_per_sq * inv_m;
                for i in 0..4 {
                    let col = m.column(i) * (2.0 * nodes[j][i]);
                    let mut c = da.column_mut(IROTOR + i);
                    c += col * e[j][i];
                    let mut c = da.column_mut(16 + i);
                    c += col * (1.0 - e[j][i]);
                }
            };
            let mut da0 = Row3::zeros();
            da0.fixed_columns_mut::<3>(ITHETA)
                .copy_from(&(-(r0 * so3::skew(&bacc[0]))));
            node_speed_cols(&mut da0, &r0, 0);
            let mut dah = -(rh * so3::skew(&bacc[1])) * rho_h;
            node_speed_cols(&mut dah, &rh, 1);
            let mut da1 = Row3::zeros();
            let s1 = -(r1 * so3::skew(&bacc[2]));
            da1.fixed_columns_mut::<3>(ITHETA).copy_from(&(s1 * e1.transpose()));
            da1.fixed_columns_mut::<11>(IOMEGA).copy_from(&(s1 * jr1 * d_phi));
            node_speed_cols(&mut da1, &r1, 2);
            // Drag: d = −(1/m) R½ C R½ᵀ y, y = v + h/2 a½.
            let mut dy = dah * (0.5 * h);
            dy.fixed_columns_mut::<3>(IV).add_assign(&Mat3::identity());
            let ddrag = match self.drag {
                DragKind::None => Row3::zeros(),
                // R C Rᵀ = c I: no attitude dependence.
                DragKind::Isotropic(c) => dy * (-c * inv_m),
                DragKind::General => {
                    let c = Mat3::from_diagonal(&self.linear_drag_b);
                    let d_dy = -(rh * c * rh.transpose()) * inv_m;
                    let d_drho = -(rh * (c * so3::skew(&yb) - so3::skew(&cyb))) * inv_m;
                    d_dy * dy + d_drho * rho_h
                }
            };

            let mut dv1 = (da0 + dah * 4.0 + da1) * (h / 6.0) + ddrag * h;
            dv1.fixed_columns_mut::<3>(IV).add_assign(&Mat3::identity());
            let mut dp1 = (da0 + dah * 2.0) * (h * h / 6.0) + ddrag * (0.5 * h * h);
            dp1.fixed_columns_mut::<3>(IP).add_assign(&Mat3::identity());
            dp1.fixed_columns_mut::<3>(IV).add_assign(&(Mat3::identity() * h));

            *a_out = StateJacobian::zeros();
            *b_out = InputJacobian::zeros();
            a_out
                .fixed_view_mut::<3, 16>(IP, 0)
                .copy_from(&dp1.fixed_columns::<16>(0));
            b_out
                .fixed_view_mut::<3, 4>(IP, 0)
                .copy_from(&dp1.fixed_columns::<4>(16));
            a_out
                .fixed_view_mut::<3, 16>(IV, 0)
                .copy_from(&dv1.fixed_columns::<16>(0));
            b_out
                .fixed_view_mut::<3, 4>(IV, 0)
                .copy_from(&dv1.fixed_columns::<4>(16));
            a_out.fixed_view_mut::<3, 3>(ITHETA, ITHETA).copy_from(&e1.transpose());
            a_out
                .fixed_view_mut::<3, 7>(ITHETA, IOMEGA)
                .copy_from(&d_theta1.fixed_columns::<7>(0));
            b_out
                .fixed_view_mut::<3, 4>(ITHETA, 0)
                .copy_from(&d_theta1.fixed_columns::<4>(7));
            a_out
                .fixed_view_mut::<3, 7>(IOMEGA, IOMEGA)
                .copy_from(&d_om1.fixed_columns::<7>(0));
            b_out
                .fixed_view_mut::<3, 4>(IOMEGA, 0)
                .copy_from(&d_om1.fixed_columns::<4>(7));
            for i in 0..4 {
                a_out[(IROTOR + i, IROTOR + i)] = e[2][i];
                b_out[(IROTOR + i, i)] = 1.0 - e[2][i];
            }
        }
        QuadState {
            p_w: p1,
            v_w: v1,
            q_wb: q1,
            omega_b: om1,
            rotor_speed: w1,
        }
    }

    /// [`Integrator::ExplicitEuler`].
    fn step_euler<const JAC: bool>(
        &self,
        x: &QuadState,
        u: &Control,
        a_out: &mut StateJacobian,
        b_out: &mut InputJacobian,
    ) -> QuadState {
        let h = self.dt_s;
        let w0 = &x.rotor_speed;
        let mut e0 = Control::zeros();
        let mut e1 = Control::zeros();
        let mut inv_tau = Control::zeros();
        for i in 0..4 {
            let l = if u[i] > w0[i] {
                &self.lag_up[i]
            } else {
                &self.lag_down[i]
            };
            inv_tau[i] = l.inv_tau;
            e0[i] = l.e[0];
            e1[i] = l.e[2];
        }
        let dw = w0 - u;
        let n0 = u + dw.component_mul(&e0);
        let sq = n0.component_mul(&n0);
        let ndot = -dw.component_mul(&e0).component_mul(&inv_tau);
        let torque = self.torque_per_sq * sq - self.momentum_per_speed * ndot;
        let mom = self.momentum_per_speed * n0;
        let om0 = x.omega_b;
        let (k1, f1) = self.omega_dot::<JAC>(&om0, &torque, &mom);
        let om1 = om0 + k1 * h;
        // Normalised Euler quaternion step = rotation by 2 atan(h s / 2) about ω, s = ‖ω‖.
        let s = om0.norm();
        let (gs, dg) = if s < 1e-9 {
            (h, h)
        } else {
            (2.0 * (0.5 * h * s).atan() / s, h / (1.0 + (0.5 * h * s).powi(2)))
        };
        let phi = om0 * gs;
        let q_step = so3::exp(&phi);
        let q1 = Quat::new_normalize(*(x.q_wb * q_step).quaternion());
        let r0 = so3::matrix(&x.q_wb);
        let inv_m = 1.0 / self.mass_kg;
        let b0 = self.force_per_sq * sq * inv_m;
        let vb = r0.transpose() * x.v_w;
        let cvb = self.linear_drag_b.component_mul(&vb);
        let acc = r0 * b0 + self.gravity_w - (r0 * cvb) * inv_m;
        let v1 = x.v_w + acc * h;
        let p1 = x.p_w + x.v_w * h + acc * (0.5 * h * h);
        let w1 = u + dw.component_mul(&e1);
        if JAC {
            // Acceleration derivative wrt [δx, δu].
            let mut da = Row3::zeros();
            let c = Mat3::from_diagonal(&self.linear_drag_b);
            let d_rho = -(r0 * so3::skew(&b0)) - (r0 * (c * so3::skew(&vb) - so3::skew(&cvb))) * inv_m;
            da.fixed_columns_mut::<3>(ITHETA).copy_from(&d_rho);
            da.fixed_columns_mut::<3>(IV)
                .copy_from(&(-(r0 * c * r0.transpose()) * inv_m));
            let m = r0 * self.force_per_sq * inv_m;
            // ω̇ derivative wrt [δω, δw, δu].
            let gyro = self.inertia_inv_b * so3::skew(&om0) * self.momentum_per_speed;
            let mut dk = Row3Rot::zeros();
            dk.fixed_columns_mut::<3>(0).copy_from(&f1);
            for i in 0..4 {
                let col = m.column(i) * (2.0 * n0[i]);
                let mut cw = da.column_mut(IROTOR + i);
                cw += col * e0[i];
                let mut cu = da.column_mut(16 + i);
                cu += col * (1.0 - e0[i]);
                let tcol = self.torque_inv.column(i) * (2.0 * n0[i]) - gyro.column(i);
                let react = self.momentum_inv.column(i) * (e0[i] * inv_tau[i]);
                dk.set_column(3 + i, &(tcol * e0[i] + react));
                dk.set_column(7 + i, &(tcol * (1.0 - e0[i]) - react));
            }
            let om_hat = if s < 1e-9 { Vec3::zeros() } else { om0 / s };
            let oo = om_hat * om_hat.transpose();
            let dphi = (Mat3::identity() - oo) * gs + oo * dg;
            *a_out = StateJacobian::zeros();
            *b_out = InputJacobian::zeros();
            let mut dp = da * (0.5 * h * h);
            dp.fixed_columns_mut::<3>(IP).add_assign(&Mat3::identity());
            dp.fixed_columns_mut::<3>(IV).add_assign(&(Mat3::identity() * h));
            let mut dv = da * h;
            dv.fixed_columns_mut::<3>(IV).add_assign(&Mat3::identity());
            a_out
                .fixed_view_mut::<3, 16>(IP, 0)
                .copy_from(&dp.fixed_columns::<16>(0));
            b_out
                .fixed_view_mut::<3, 4>(IP, 0)
                .copy_from(&dp.fixed_columns::<4>(16));
            a_out
                .fixed_view_mut::<3, 16>(IV, 0)
                .copy_from(&dv.fixed_columns::<16>(0));
            b_out
                .fixed_view_mut::<3, 4>(IV, 0)
                .copy_from(&dv.fixed_columns::<4>(16));
            a_out
                .fixed_view_mut::<3, 3>(ITHETA, ITHETA)
                .copy_from(&so3::matrix(&q_step).transpose());
            a_out
                .fixed_view_mut::<3, 3>(ITHETA, IOMEGA)
                .copy_from(&(so3::right_jacobian(&phi) * dphi));
            let mut dom = dk * h;
            dom.fixed_columns_mut::<3>(0).add_assign(&Mat3::identity());
            a_out
                .fixed_view_mut::<3, 7>(IOMEGA, IOMEGA)
                .copy_from(&dom.fixed_columns::<7>(0));
            b_out
                .fixed_view_mut::<3, 4>(IOMEGA, 0)
                .copy_from(&dom.fixed_columns::<4>(7));
            for i in 0..4 {
                a_out[(IROTOR + i, IROTOR + i)] = e1[i];
                b_out[(IROTOR + i, i)] = 1.0 - e1[i];
            }
        }
        QuadState {
            p_w: p1,
            v_w: v1,
            q_wb: q1,
            omega_b: om1,
            rotor_speed: w1,
        }
    }
}

struct AssembleArgs {
    dt_s: f64,
    mass_kg: f64,
    inertia_b: Mat3,
    inertia_inv_b: Mat3,
    gravity: f64,
    force_per_sq: Matrix3x4<f64>,
    torque_per_sq: Matrix3x4<f64>,
    momentum_per_speed: Matrix3x4<f64>,
    linear_drag_b: Vec3,
    angular_drag_b: Vec3,
    max_speed: Control,
    lag_up: [LagConsts; 4],
    lag_down: [LagConsts; 4],
    layout: TorqueLayout,
}
