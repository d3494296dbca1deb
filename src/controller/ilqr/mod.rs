//! iLQR trajectory optimisation with box-constrained controls (box-DDP: Tassa, Mansard &
//! Todorov 2014, "Control-limited differential dynamic programming", ICRA) over the controller's
//! own quadrotor model ([`crate::controller::model::QuadModel`]), in error-state (tangent-space)
//! coordinates so the attitude stays on the unit-quaternion manifold.
//!
//! # Algorithm
//!
//! Given x₀, controls U = (u₀ … u_{N−1}) (warm start) and a [`Cost`]:
//!
//! 1. Roll out X with U (projected into the box [u_min, u_max]).
//! 2. Derivatives along (X, U): A_k, B_k (analytic, `QuadModel::step_with_jacobians`) and ℓ_x,
//!    ℓ_u, ℓ_xx, ℓ_uu, ℓ_ux.
//! 3. Backward pass from V_x = ℓ_N,x, V_xx = ℓ_N,xx:
//!    Q_x = ℓ_x + Aᵀ V_x, Q_u = ℓ_u + Bᵀ V_x, Q_xx = ℓ_xx + Aᵀ V_xx A,
//!    Q_uu = ℓ_uu + Bᵀ V_xx B, Q_ux = ℓ_ux + Bᵀ V_xx A;
//!    the feedforward k solves the box QP min ½ δuᵀ(Q_uu + μI)δu + Q_uᵀδu,
//!    u_min − u_k ≤ δu ≤ u_max − u_k by projected Newton (Tassa 2014 Alg. 3, module `boxqp`); the
//!    feedback K = −(Q_uu + μI)_ff⁻¹ Q_ux,f acts on the free (unclamped) controls only, 0 on the
//!    clamped ones; V_x = Q_x + Kᵀ Q_uu k + Kᵀ Q_u + Q_uxᵀ k,
//!    V_xx = Q_xx + Kᵀ Q_uu K + Kᵀ Q_ux + Q_uxᵀ K; expected change ΔJ(α) = α Σ kᵀQ_u + ½α² Σ kᵀQ_uu k.
//!    A non-positive-definite free block fails the pass: μ is increased and the pass repeated.
//! 4. Forward pass: x̂₀ = x₀, û_k = clamp(u_k + α k_k + K_k (x̂_k ⊖ x_k)), x̂_{k+1} = f(x̂_k, û_k),
//!    backtracking α = 1, ½, ¼, … until the actual reduction is at least `accept_ratio` × the
//!    expected one. For a non-negative cost ([`Cost::is_nonnegative`]) a trial is abandoned as
//!    soon as its partial sum fails that test (the rest can only add to it): same iterates,
//!    fewer model steps.
//! 5. Levenberg–Marquardt schedule (Tassa 2012): on success μ shrinks (factor Δ, Δ ← min(Δ/Δ₀,
//!    1/Δ₀)), on failure it grows (Δ ← max(Δ Δ₀, Δ₀)); μ never drops below `mu_min`.
//! 6. Stop when the relative cost change of an accepted step is below `cost_tolerance`, when the
//!    feedforward is negligible (mean_k max_i |k_k,i|/(|u_k,i| + 1) < `gradient_tolerance`), after
//!    `max_iterations`, or when μ exceeds `mu_max`.
//!
//! The solver keeps (X, U, K, k) after a solve: [`Ilqr::control_at`] evaluates the time-varying
//! feedback policy between re-solves, [`Ilqr::shift`] slides the solution for a receding-horizon
//! warm start, and the next solve's initial rollout then goes through the previous feedback
//! policy (so a disturbed x₀ follows the plan rather than diverging open loop). No allocation
//! after [`Ilqr::new`].
//!
//! Regularisation is on the control Hessian (Q_uu + μI, as the thesis does with μ = 1e-6, which
//! is also the floor of the schedule); a failed Cholesky of the free block raises μ and repeats
//! the pass.
//!
//! # An MPC loop
//!
//! ```no_run
//! # use rotorsim::controller::ilqr::{problems::FlipSetup, Ilqr, IlqrSettings};
//! # use rotorsim::controller::model::{Control, QuadState};
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! # let estimate = || QuadState::at_rest(Default::default(), 1166.0);
//! # let send = |_u: Control| ();
//! let vehicle = rotorsim::model::load_vehicle(std::path::Path::new("models/x_quad.urdf"))?;
//! let mut p = FlipSetup::default().build(&vehicle, 9.80665)?;
//! let mut solver = Ilqr::new(p.model.clone(), p.horizon, IlqrSettings::default())?;
//! solver.set_controls(&p.warm_start)?;
//! solver.solve(&p.x0, &p.cost)?; // the plan
//! for k in 1..p.horizon {
//!     let x = estimate();
//!     solver.shift(1); // drop the stage just flown
//!     p.cost.set_offset(k); // the reference slides with it
//!     solver.solve(&x, &p.cost)?; // warm: typically 1–3 iterations
//!     send(solver.controls()[0]);
//!     // between re-solves: solver.control_at(j, &x) applies u_j + K_j (x ⊖ x_j)
//! }
//! # Ok(())
//! # }
//! ```

mod boxqp;
pub mod cost;
pub mod problems;
mod riccati;

use nalgebra::{Matrix4, SMatrix};

use crate::controller::model::{
    Control, ControllerModelError, ErrorState, InputJacobian, QuadModel, QuadState, StateJacobian, NX,
};
use crate::math::Vec3;
pub use cost::{
    Cost, CostError, PositionBand, RawQuaternionCost, RawWeights, RollLimit, StageDerivatives, TerminalDerivatives,
    TrackingCost, TrackingWeights,
};

/// The gradient test only counts when μ is this small (Tassa's iLQG: a heavily regularised step
/// is small because of μ, not because the solution is stationary).
const GRADIENT_TEST_MAX_MU: f64 = 1e-5;

/// The line search's acceptance test of a trial cost `j_new` against the current `j_old`: a
/// finite, actual reduction of at least `accept_ratio` × the `expected` one (or any reduction
/// when none is expected).
#[inline]
fn line_search_accepts(j_old: f64, j_new: f64, expected: f64, accept_ratio: f64) -> bool {
    let actual = j_old - j_new;
    let z = if expected > 0.0 {
        actual / expected
    } else {
        actual.signum()
    };
    j_new.is_finite() && actual > 0.0 && z > accept_ratio
}

/// Feedback gain K_k: δu = K δx, 4×16, (rad/s) per error-state unit.
pub type Gain = SMatrix<f64, 4, NX>;

/// Solver settings (defaults after Tassa 2014 and the thesis's 1e-6 regularisation floor).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IlqrSettings {
    /// Iterations (backward + forward passes, counting failed ones).
    pub max_iterations: usize,
    /// Converged when an accepted step changes J by less than this fraction of J.
    pub cost_tolerance: f64,
    /// Converged when mean_k max_i |k_k,i|/(|u_k,i| + 1) is below this (and μ is small).
    pub gradient_tolerance: f64,
    /// Initial μ added to the diagonal of Q_uu, (1/(rad/s))² cost units.
    pub mu_init: f64,
    /// Smallest μ.
    pub mu_min: f64,
    /// Give up when μ exceeds this.
    pub mu_max: f64,
    /// Δ₀ of the μ schedule (> 1).
    pub mu_factor: f64,
    /// Line-search trials: α = 1, ½, …, 2^(1−n).
    pub line_search_steps: usize,
    /// Accept a step when actual/expected reduction exceeds this.
    pub accept_ratio: f64,
}

impl Default for IlqrSettings {
    fn default() -> Self {
        IlqrSettings {
            max_iterations: 100,
            cost_tolerance: 1e-4,
            gradient_tolerance: 1e-4,
            mu_init: 1e-6,
            mu_min: 1e-6,
            mu_max: 1e10,
            mu_factor: 1.6,
            line_search_steps: 10,
            accept_ratio: 1e-2,
        }
    }
}

/// Why a solve stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SolveStatus {
    /// Relative cost change below `cost_tolerance`.
    CostConverged,
    /// Feedforward (gradient) below `gradient_tolerance`.
    GradientConverged,
    /// `max_iterations` reached (the best trajectory found is kept).
    MaxIterations,
    /// μ exceeded `mu_max` without an acceptable step (the best trajectory found is kept).
    RegularisationLimit,
}

impl SolveStatus {
    /// The solve met a convergence test (cost or gradient), rather than running out of
    /// iterations or regularisation.
    pub fn converged(self) -> bool {
        matches!(self, SolveStatus::CostConverged | SolveStatus::GradientConverged)
    }
}

/// One iteration of a solve.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct IterationRecord {
    /// Cost after the iteration.
    pub cost: f64,
    /// Step size of the accepted step (0: none accepted).
    pub alpha: f64,
    /// μ used by the backward pass.
    pub mu: f64,
    /// Expected reduction at the accepted α (or at α = 1 when rejected).
    pub expected_reduction: f64,
    /// Actual reduction (0 when rejected).
    pub actual_reduction: f64,
    /// Feedforward size mean_k max_i |k_k,i|/(|u_k,i| + 1).
    pub gradient_norm: f64,
    /// Backward passes this iteration needed (> 1: μ was raised for positive definiteness).
    pub backward_passes: u32,
    /// Forward rollouts of the line search.
    pub line_search_trials: u32,
}

/// Work counts and (with a clock, [`Ilqr::set_clock`]) time per phase of one solve.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct SolveStats {
    /// Evaluations of the model and cost derivatives along the trajectory.
    pub derivative_passes: u32,
    /// Backward (Riccati) passes, failed ones included.
    pub backward_passes: u32,
    /// Backward passes that failed (a free block of Q_uu + μI not positive definite) and were
    /// repeated with a larger μ.
    pub backward_failures: u32,
    /// Forward rollouts: the initial one and every line-search trial.
    pub forward_rollouts: u32,
    /// Nanoseconds in derivative evaluation (0 without a clock).
    pub derivatives_ns: u64,
    /// Nanoseconds in backward passes (0 without a clock).
    pub backward_ns: u64,
    /// Nanoseconds in rollouts (0 without a clock).
    pub forward_ns: u64,
    /// Nanoseconds of the whole solve (0 without a clock).
    pub total_ns: u64,
}

/// Outcome of [`Ilqr::solve`]. The trajectory stays in the solver.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SolveReport {
    /// Why the solve stopped.
    pub status: SolveStatus,
    /// Cost of the initial rollout.
    pub initial_cost: f64,
    /// Final cost J.
    pub cost: f64,
    /// Iterations run (failed ones included).
    pub iterations: usize,
    /// Work counts and timings.
    pub stats: SolveStats,
}

/// An owned copy of a solution.
#[derive(Debug, Clone, PartialEq)]
pub struct Solution {
    /// x₀ … x_N.
    pub states: Vec<QuadState>,
    /// u₀ … u_{N−1}, rad/s.
    pub controls: Vec<Control>,
    /// K₀ … K_{N−1}.
    pub gains: Vec<Gain>,
    /// k₀ … k_{N−1} of the last backward pass.
    pub feedforward: Vec<Control>,
    /// Its cost J.
    pub cost: f64,
}

/// Why the solver refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum IlqrError {
    /// A solver was asked for a horizon of 0 steps.
    #[error("horizon must be at least 1 step")]
    ZeroHorizon,
    /// A warm start did not have one control per horizon step.
    #[error("expected {expected} controls, got {got}")]
    ControlsLength {
        /// The horizon N.
        expected: usize,
        /// Controls given.
        got: usize,
    },
    /// The state a solve starts from has a NaN or infinite component.
    #[error("initial state is not finite")]
    NonFiniteState,
    /// A warm-start control has a NaN or infinite component.
    #[error("a warm-start control is not finite")]
    NonFiniteControl,
    /// The initial rollout's cost is NaN or infinite (it diverged, or the cost is ill-posed).
    #[error("the initial rollout's cost is not finite")]
    NonFiniteCost,
    /// Control bounds that are not finite or have lower above upper.
    #[error("control bounds must be finite with lower ≤ upper")]
    BadBounds,
    /// An [`IlqrSettings`] field outside its range (the field's name).
    #[error("bad setting `{0}`")]
    BadSettings(&'static str),
    /// The controller model could not be built for the vehicle.
    #[error(transparent)]
    Model(#[from] ControllerModelError),
    /// The cost could not be built (bad weights or reference).
    #[error(transparent)]
    Cost(#[from] CostError),
}

/// The box-DDP solver with its workspace for a fixed horizon N.
pub struct Ilqr {
    model: QuadModel,
    n: usize,
    settings: IlqrSettings,
    u_min: Control,
    u_max: Control,
    xs: Vec<QuadState>,
    us: Vec<Control>,
    xs_new: Vec<QuadState>,
    us_new: Vec<Control>,
    kff: Vec<Control>,
    gains: Vec<Gain>,
    free: Vec<[bool; 4]>,
    a: Vec<StateJacobian>,
    b: Vec<InputJacobian>,
    stage: Vec<StageDerivatives>,
    terminal: TerminalDerivatives,
    cost: f64,
    /// (xs, us, gains) come from a solve: the next initial rollout uses the feedback policy.
    has_policy: bool,
    log: Vec<IterationRecord>,
    clock: Option<Box<dyn Fn() -> u64 + Send>>,
}

/// A copy of the solver and its current solution (the clock is not copied).
impl Clone for Ilqr {
    fn clone(&self) -> Self {
        Ilqr {
            model: self.model.clone(),
            n: self.n,
            settings: self.settings,
            u_min: self.u_min,
            u_max: self.u_max,
            xs: self.xs.clone(),
            us: self.us.clone(),
            xs_new: self.xs_new.clone(),
            us_new: self.us_new.clone(),
            kff: self.kff.clone(),
            gains: self.gains.clone(),
            free: self.free.clone(),
            a: self.a.clone(),
            b: self.b.clone(),
            stage: self.stage.clone(),
            terminal: self.terminal.clone(),
            cost: self.cost,
            has_policy: self.has_policy,
            log: self.log.clone(),
            clock: None,
        }
    }
}

impl std::fmt::Debug for Ilqr {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Ilqr")
            .field("horizon", &self.n)
            .field("settings", &self.settings)
            .field("cost", &self.cost)
            .finish()
    }
}

impl Ilqr {
    /// A solver for horizon `horizon` steps of `model.dt_s()`, warm-started at hover, with the
    /// control box [0, w_max].
    pub fn new(model: QuadModel, horizon: usize, settings: IlqrSettings) -> Result<Self, IlqrError> {
        if horizon == 0 {
            return Err(IlqrError::ZeroHorizon);
        }
        let s = &settings;
        if s.max_iterations == 0 {
            return Err(IlqrError::BadSettings("max_iterations"));
        }
        if s.line_search_steps == 0 {
            return Err(IlqrError::BadSettings("line_search_steps"));
        }
        if !(s.mu_factor > 1.0 && s.mu_factor.is_finite()) {
            return Err(IlqrError::BadSettings("mu_factor"));
        }
        if !(s.mu_min > 0.0 && s.mu_init >= 0.0 && s.mu_max > s.mu_min && s.mu_max.is_finite()) {
            return Err(IlqrError::BadSettings("mu_min / mu_init / mu_max"));
        }
        if !(s.cost_tolerance >= 0.0 && s.gradient_tolerance >= 0.0 && s.accept_ratio.is_finite()) {
            return Err(IlqrError::BadSettings("tolerances"));
        }
        let hover = model.hover_control();
        let x0 = model.hover_state(crate::math::Vec3::zeros());
        let u_max = *model.max_speed();
        Ok(Ilqr {
            n: horizon,
            settings,
            u_min: Control::zeros(),
            u_max,
            xs: vec![x0; horizon + 1],
            us: vec![hover; horizon],
            xs_new: vec![x0; horizon + 1],
            us_new: vec![hover; horizon],
            kff: vec![Control::zeros(); horizon],
            gains: vec![Gain::zeros(); horizon],
            free: vec![[true; 4]; horizon],
            a: vec![StateJacobian::zeros(); horizon],
            b: vec![InputJacobian::zeros(); horizon],
            stage: vec![StageDerivatives::default(); horizon],
            terminal: TerminalDerivatives::default(),
            cost: f64::INFINITY,
            has_policy: false,
            log: Vec::with_capacity(settings.max_iterations),
            clock: None,
            model,
        })
    }

    /// A clock (monotonic nanoseconds) for the per-phase times in [`SolveStats`]; the library
    /// reads no wall clock of its own.
    pub fn set_clock(&mut self, clock: Box<dyn Fn() -> u64 + Send>) {
        self.clock = Some(clock);
    }

    fn now(&self) -> u64 {
        self.clock.as_ref().map_or(0, |c| c())
    }

    /// The model the solver plans on.
    pub fn model(&self) -> &QuadModel {
        &self.model
    }

    /// The horizon N, in steps of the model's `dt_s()`.
    pub fn horizon(&self) -> usize {
        self.n
    }

    /// The solver settings.
    pub fn settings(&self) -> &IlqrSettings {
        &self.settings
    }

    /// The solver settings, to change between solves (not checked again: keep them in the
    /// ranges [`Ilqr::new`] accepts).
    pub fn settings_mut(&mut self) -> &mut IlqrSettings {
        &mut self.settings
    }

    /// Narrow the control box (e.g. keep a margin below w_max for feedback authority).
    pub fn set_control_bounds(&mut self, lower: Control, upper: Control) -> Result<(), IlqrError> {
        let ok = (0..4).all(|i| lower[i].is_finite() && upper[i].is_finite() && lower[i] <= upper[i]);
        if !ok {
            return Err(IlqrError::BadBounds);
        }
        self.u_min = lower;
        self.u_max = upper;
        Ok(())
    }

    /// The control box (lower, upper), rad/s per rotor.
    pub fn control_bounds(&self) -> (&Control, &Control) {
        (&self.u_min, &self.u_max)
    }

    /// Warm start from `controls` (N of them, rad/s).
    pub fn set_controls(&mut self, controls: &[Control]) -> Result<(), IlqrError> {
        if controls.len() != self.n {
            return Err(IlqrError::ControlsLength {
                expected: self.n,
                got: controls.len(),
            });
        }
        if controls.iter().any(|u| !u.iter().all(|x| x.is_finite())) {
            return Err(IlqrError::NonFiniteControl);
        }
        self.us.copy_from_slice(controls);
        self.kff.iter_mut().for_each(|k| *k = Control::zeros());
        self.has_policy = false;
        Ok(())
    }

    /// Warm start with one control at every step.
    pub fn set_constant_controls(&mut self, u: Control) -> Result<(), IlqrError> {
        if !u.iter().all(|x| x.is_finite()) {
            return Err(IlqrError::NonFiniteControl);
        }
        self.us.iter_mut().for_each(|x| *x = u);
        self.kff.iter_mut().for_each(|k| *k = Control::zeros());
        self.has_policy = false;
        Ok(())
    }

    /// Receding horizon: drop the first `steps` stages of the solution (states, controls,
    /// gains), repeating the last ones at the end, so the next [`Ilqr::solve`] starts from the
    /// plan the vehicle is expected to be on. Pair with `TrackingCost::set_offset`.
    pub fn shift(&mut self, steps: usize) {
        let n = self.n;
        let s = steps.min(n);
        if s == 0 {
            return;
        }
        let (last_u, last_gain, last_free, last_x) = (self.us[n - 1], self.gains[n - 1], self.free[n - 1], self.xs[n]);
        self.us.rotate_left(s);
        self.kff.rotate_left(s);
        self.gains.rotate_left(s);
        self.free.rotate_left(s);
        self.xs.rotate_left(s);
        for k in n - s..n {
            self.us[k] = last_u;
            self.kff[k] = Control::zeros();
            self.gains[k] = last_gain;
            self.free[k] = last_free;
        }
        for x in &mut self.xs[n + 1 - s..] {
            *x = last_x;
        }
    }

    /// States x₀ … x_N of the current solution.
    pub fn states(&self) -> &[QuadState] {
        &self.xs
    }

    /// Controls u₀ … u_{N−1}.
    pub fn controls(&self) -> &[Control] {
        &self.us
    }

    /// Feedback gains K₀ … K_{N−1}.
    pub fn gains(&self) -> &[Gain] {
        &self.gains
    }

    /// Per stage, which controls the last backward pass left free (false: held at a bound by the
    /// box QP, with a zero row in K).
    pub fn free_controls(&self) -> &[[bool; 4]] {
        &self.free
    }

    /// Feedforward terms k₀ … k_{N−1} of the last backward pass.
    pub fn feedforward(&self) -> &[Control] {
        &self.kff
    }

    /// Cost of the current solution.
    pub fn cost(&self) -> f64 {
        self.cost
    }

    /// Iterations of the last solve.
    pub fn iteration_log(&self) -> &[IterationRecord] {
        &self.log
    }

    /// The time-varying feedback policy u = clamp(u_k + K_k (x ⊖ x_k)) at stage `k` (held at the
    /// last stage past the horizon): what an MPC loop applies between re-solves.
    pub fn control_at(&self, k: usize, x: &QuadState) -> Control {
        let k = k.min(self.n - 1);
        let dx = self.xs[k].local(x);
        self.clamp(&(self.us[k] + self.gains[k] * dx))
    }

    /// The controls of this solution's feedback policy (stages `first`.. `first + n`) flown on
    /// `model` from `x0`, with `offset_w` added to the solution's positions (the same plan
    /// elsewhere): a warm start for a nearby problem whose rollout follows this solution, where
    /// its open-loop controls from another state would drift away from it. Stops at the horizon.
    pub fn policy_rollout(
        &self,
        model: &QuadModel,
        x0: &QuadState,
        offset_w: &Vec3,
        first: usize,
        n: usize,
    ) -> Vec<Control> {
        let mut x = *x0;
        (first..(first + n).min(self.n))
            .map(|k| {
                let relative = QuadState {
                    p_w: x.p_w - offset_w,
                    ..x
                };
                let u = self.control_at(k, &relative);
                x = model.step(&x, &u);
                u
            })
            .collect()
    }

    /// An owned copy of the current solution.
    pub fn solution(&self) -> Solution {
        Solution {
            states: self.xs.clone(),
            controls: self.us.clone(),
            gains: self.gains.clone(),
            feedforward: self.kff.clone(),
            cost: self.cost,
        }
    }

    #[inline]
    fn clamp(&self, u: &Control) -> Control {
        Control::from_fn(|i, _| u[i].clamp(self.u_min[i], self.u_max[i]))
    }

    /// Roll out from x₀ the stored controls — through the stored feedback policy
    /// u = u_k + K_k (x ⊖ x_k) when the stored trajectory comes from a solve (a warm start after
    /// [`Ilqr::shift`] then follows the plan from a disturbed x₀ instead of diverging from it
    /// open loop), as given otherwise — clamped into the box; returns J.
    fn rollout<C: Cost + ?Sized>(&mut self, x0: &QuadState, cost: &C) -> f64 {
        self.xs_new[0] = *x0;
        let mut j = 0.0;
        for k in 0..self.n {
            let u = if self.has_policy {
                self.clamp(&(self.us[k] + self.gains[k] * self.xs[k].local(&self.xs_new[k])))
            } else {
                self.clamp(&self.us[k])
            };
            self.us_new[k] = u;
            j += cost.stage(k, &self.xs_new[k], &u);
            self.xs_new[k + 1] = self.model.step(&self.xs_new[k], &u);
        }
        std::mem::swap(&mut self.xs, &mut self.xs_new);
        std::mem::swap(&mut self.us, &mut self.us_new);
        j + cost.terminal(self.n, &self.xs[self.n])
    }

    fn derivatives<C: Cost + ?Sized>(&mut self, cost: &C) {
        for k in 0..self.n {
            self.model
                .step_with_jacobians(&self.xs[k], &self.us[k], &mut self.a[k], &mut self.b[k]);
            cost.stage_derivatives(k, &self.xs[k], &self.us[k], &mut self.stage[k]);
        }
        cost.terminal_derivatives(self.n, &self.xs[self.n], &mut self.terminal);
    }

    /// One backward pass with regularisation μ; returns (Σ kᵀQ_u, ½ Σ kᵀQ_uu k) or None when a
    /// free block of Q_uu + μI is not positive definite.
    fn backward(&mut self, mu: f64) -> Option<(f64, f64)> {
        #[cfg(target_arch = "x86_64")]
        if std::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2 (checked above).
            return unsafe { self.backward_avx2(mu) };
        }
        self.backward_impl(mu)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn backward_avx2(&mut self, mu: f64) -> Option<(f64, f64)> {
        self.backward_impl(mu)
    }

    #[inline(always)]
    fn backward_impl(&mut self, mu: f64) -> Option<(f64, f64)> {
        let mut vx = self.terminal.lx;
        let mut vxx = self.terminal.lxx;
        let (mut dv1, mut dv2) = (0.0, 0.0);
        for k in (0..self.n).rev() {
            let d = &self.stage[k];
            let e = riccati::expand(&self.a[k], &self.b[k], &d.lxx, &d.lx, &d.lu, &d.luu, &d.lux, &vxx, &vx);
            let quu_reg = e.quu + Matrix4::identity() * mu;
            let lower = self.u_min - self.us[k];
            let upper = self.u_max - self.us[k];
            let qp = boxqp::solve(&quu_reg, &e.qu, &lower, &upper, &self.kff[k]).ok()?;
            let kf = qp.x;
            // K = −H̃⁻¹ Q_ux on the free rows, computed on Kᵀ (whose columns, the rows of K,
            // are contiguous) so the solve runs 16 columns wide.
            let mut kt = -e.quxt;
            qp.solve_free_rows(&mut kt.data.0);
            let gain = kt.transpose();
            dv1 += kf.dot(&e.qu);
            dv2 += 0.5 * kf.dot(&(e.quu * kf));
            riccati::value_update(&e, &kf, &gain, &kt, &mut vxx, &mut vx);
            self.kff[k] = kf;
            self.gains[k] = gain;
            self.free[k] = qp.free;
        }
        Some((dv1, dv2))
    }

    /// Forward pass at step size α into (xs_new, us_new); returns J (∞ if the rollout diverged).
    /// With `reject`, a test of the partial sum that J can no longer pass (valid for a
    /// non-negative cost, whose partial sums only grow), the pass stops as soon as the partial
    /// sum fails it and returns that partial sum (xs_new, us_new are then incomplete).
    fn forward<C: Cost + ?Sized>(&mut self, cost: &C, alpha: f64, reject: Option<&dyn Fn(f64) -> bool>) -> f64 {
        self.xs_new[0] = self.xs[0];
        let mut j = 0.0;
        for k in 0..self.n {
            let dx: ErrorState = self.xs[k].local(&self.xs_new[k]);
            let u = self.clamp(&(self.us[k] + self.kff[k] * alpha + self.gains[k] * dx));
            self.us_new[k] = u;
            j += cost.stage(k, &self.xs_new[k], &u);
            if !j.is_finite() {
                return f64::INFINITY;
            }
            if reject.is_some_and(|r| r(j)) {
                return j;
            }
            self.xs_new[k + 1] = self.model.step(&self.xs_new[k], &u);
        }
        let j = j + cost.terminal(self.n, &self.xs_new[self.n]);
        if j.is_finite() && self.xs_new[self.n].is_finite() {
            j
        } else {
            f64::INFINITY
        }
    }

    fn gradient_norm(&self) -> f64 {
        let sum: f64 = self
            .kff
            .iter()
            .zip(self.us.iter())
            .map(|(k, u)| (0..4).map(|i| k[i].abs() / (u[i].abs() + 1.0)).fold(0.0, f64::max))
            .sum();
        sum / self.n as f64
    }

    /// Optimise from `x0`, warm-started from the stored controls: hover or
    /// [`Ilqr::set_controls`] (rolled out open loop), or the previous solution, possibly
    /// [`Ilqr::shift`]ed (rolled out through its feedback policy).
    pub fn solve<C: Cost + ?Sized>(&mut self, x0: &QuadState, cost: &C) -> Result<SolveReport, IlqrError> {
        if !x0.is_finite() {
            return Err(IlqrError::NonFiniteState);
        }
        if self.us.iter().any(|u| !u.iter().all(|x| x.is_finite())) {
            return Err(IlqrError::NonFiniteControl);
        }
        let s = self.settings;
        let t_start = self.now();
        let mut stats = SolveStats::default();
        self.log.clear();
        let t = self.now();
        self.cost = self.rollout(x0, cost);
        stats.forward_rollouts += 1;
        stats.forward_ns += self.now() - t;
        if !self.cost.is_finite() {
            return Err(IlqrError::NonFiniteCost);
        }
        let initial_cost = self.cost;
        let mut mu = s.mu_init.max(s.mu_min);
        let mut delta: f64 = 1.0;
        let mut need_derivatives = true;
        let mut status = SolveStatus::MaxIterations;
        let mut iterations = 0;
        let alphas = (0..s.line_search_steps).map(|i| 0.5f64.powi(i as i32));

        'outer: for _ in 0..s.max_iterations {
            iterations += 1;
            if need_derivatives {
                let t = self.now();
                self.derivatives(cost);
                stats.derivative_passes += 1;
                stats.derivatives_ns += self.now() - t;
                need_derivatives = false;
            }
            // Backward pass, raising μ until the free blocks are positive definite.
            let mut passes = 0;
            let dv = loop {
                let t = self.now();
                let r = self.backward(mu);
                stats.backward_ns += self.now() - t;
                stats.backward_passes += 1;
                passes += 1;
                match r {
                    Some(dv) => break dv,
                    None => {
                        stats.backward_failures += 1;
                        delta = (delta * s.mu_factor).max(s.mu_factor);
                        mu = (mu * delta).max(s.mu_min);
                        if mu > s.mu_max {
                            status = SolveStatus::RegularisationLimit;
                            break 'outer;
                        }
                    }
                }
            };
            let mu_used = mu;
            let gnorm = self.gradient_norm();
            if gnorm < s.gradient_tolerance && mu < GRADIENT_TEST_MAX_MU {
                status = SolveStatus::GradientConverged;
                self.log.push(IterationRecord {
                    cost: self.cost,
                    alpha: 0.0,
                    mu,
                    expected_reduction: -(dv.0 + dv.1),
                    actual_reduction: 0.0,
                    gradient_norm: gnorm,
                    backward_passes: passes,
                    line_search_trials: 0,
                });
                break;
            }
            // Line search.
            let mut accepted = None;
            let mut trials = 0;
            let t = self.now();
            let j_old = self.cost;
            for alpha in alphas.clone() {
                trials += 1;
                let expected = -alpha * (dv.0 + alpha * dv.1);
                let accepts = |j_new: f64| line_search_accepts(j_old, j_new, expected, s.accept_ratio);
                // Every operation in the test is monotone in J, so a partial sum of a
                // non-negative cost that fails it means the whole rollout fails it.
                let reject = |j_partial: f64| !accepts(j_partial);
                let reject: Option<&dyn Fn(f64) -> bool> = if cost.is_nonnegative() { Some(&reject) } else { None };
                let j_new = self.forward(cost, alpha, reject);
                stats.forward_rollouts += 1;
                if accepts(j_new) {
                    accepted = Some((alpha, j_new, expected, j_old - j_new));
                    break;
                }
            }
            stats.forward_ns += self.now() - t;
            match accepted {
                Some((alpha, j_new, expected, actual)) => {
                    std::mem::swap(&mut self.xs, &mut self.xs_new);
                    std::mem::swap(&mut self.us, &mut self.us_new);
                    let previous = self.cost;
                    self.cost = j_new;
                    need_derivatives = true;
                    delta = (delta / s.mu_factor).min(1.0 / s.mu_factor);
                    mu = (mu * delta).max(s.mu_min);
                    self.log.push(IterationRecord {
                        cost: j_new,
                        alpha,
                        mu: mu_used,
                        expected_reduction: expected,
                        actual_reduction: actual,
                        gradient_norm: gnorm,
                        backward_passes: passes,
                        line_search_trials: trials,
                    });
                    if actual < s.cost_tolerance * previous.abs() {
                        status = SolveStatus::CostConverged;
                        break;
                    }
                }
                None => {
                    self.log.push(IterationRecord {
                        cost: self.cost,
                        alpha: 0.0,
                        mu: mu_used,
                        expected_reduction: -(dv.0 + dv.1),
                        actual_reduction: 0.0,
                        gradient_norm: gnorm,
                        backward_passes: passes,
                        line_search_trials: trials,
                    });
                    delta = (delta * s.mu_factor).max(s.mu_factor);
                    mu = (mu * delta).max(s.mu_min);
                    if mu > s.mu_max {
                        status = SolveStatus::RegularisationLimit;
                        break;
                    }
                }
            }
        }
        self.has_policy = stats.backward_passes > stats.backward_failures;
        stats.total_ns = self.now() - t_start;
        Ok(SolveReport {
            status,
            initial_cost,
            cost: self.cost,
            iterations,
            stats,
        })
    }
}
