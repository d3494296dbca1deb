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

mod build;
mod euler;
mod step;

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
    /// The vehicle does not have exactly 4 rotors.
    #[error("the controller model is for quadrotors: `{vehicle}` has {rotors} rotors, need exactly 4")]
    RotorCount {
        /// Name of the vehicle.
        vehicle: String,
        /// Its number of rotors.
        rotors: usize,
    },
    /// A parameter with a value the model cannot use.
    #[error("controller model parameter `{name}` = {value}: {why}")]
    BadParameter {
        /// The parameter's name.
        name: &'static str,
        /// Its value.
        value: f64,
        /// What it must be.
        why: &'static str,
    },
    /// The inertia tensor of the named vehicle has no inverse.
    #[error("inertia of `{0}` is not invertible")]
    SingularInertia(String),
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
