//! Costs for the iLQR: J = Σ_{k<N} ℓ_k(x_k, u_k) + ℓ_N(x_N), with derivatives in the model's
//! error-state coordinates (δx = [δp, δv, δθ, δω, δw], δθ a right perturbation of q; see
//! `controller::model`). Weights are the diagonals of SPEC.md §7's matrices and the cost has no
//! ½ factor: ℓ = eᵀ Q e + (u − u_ref)ᵀ R (u − u_ref), as the thesis writes it.
//!
//! Hessians are Gauss–Newton (Jᵀ W J, the second derivative of the error map left out), which
//! keeps them positive semi-definite.

use nalgebra::{Matrix4, SMatrix, SVector};

use crate::controller::model::{Control, ErrorState, QuadState, StateJacobian, ITHETA, NX};
use crate::math::{so3, Mat3, Quat, Vec3};

/// ∂ℓ/∂δx, ∂ℓ/∂u, ∂²ℓ/∂δx², ∂²ℓ/∂u², ∂²ℓ/∂u∂δx of one stage.
#[derive(Debug, Clone, PartialEq)]
pub struct StageDerivatives {
    /// ∂ℓ/∂δx, the gradient in the error state.
    pub lx: ErrorState,
    /// ∂ℓ/∂u, the gradient in the rotor speed commands.
    pub lu: Control,
    /// ∂²ℓ/∂δx² (Gauss–Newton).
    pub lxx: StateJacobian,
    /// ∂²ℓ/∂u².
    pub luu: Matrix4<f64>,
    /// ∂²ℓ/∂u∂δx, 4 × NX.
    pub lux: SMatrix<f64, 4, NX>,
}

impl Default for StageDerivatives {
    fn default() -> Self {
        StageDerivatives {
            lx: ErrorState::zeros(),
            lu: Control::zeros(),
            lxx: StateJacobian::zeros(),
            luu: Matrix4::zeros(),
            lux: SMatrix::zeros(),
        }
    }
}

/// ∂ℓ_N/∂δx and ∂²ℓ_N/∂δx² of the terminal cost.
#[derive(Debug, Clone, PartialEq)]
pub struct TerminalDerivatives {
    /// ∂ℓ_N/∂δx.
    pub lx: ErrorState,
    /// ∂²ℓ_N/∂δx² (Gauss–Newton).
    pub lxx: StateJacobian,
}

impl Default for TerminalDerivatives {
    fn default() -> Self {
        TerminalDerivatives {
            lx: ErrorState::zeros(),
            lxx: StateJacobian::zeros(),
        }
    }
}

/// A trajectory cost. `k` is the stage index within the horizon (0 ≤ k < N); the terminal cost
/// is given N. Derivative methods overwrite every field and return the value.
pub trait Cost {
    /// True when every stage and terminal value is ≥ 0 (or NaN) whatever the state and control.
    /// The line search then abandons a trial rollout as soon as its partial sum can no longer be
    /// accepted (the remaining terms can only raise it), which changes no iterate. The default
    /// (false) always rolls out the whole horizon.
    fn is_nonnegative(&self) -> bool {
        false
    }
    /// ℓ_k(x, u): the cost of stage `k` with state `x` and control `u` (rad/s).
    fn stage(&self, k: usize, x: &QuadState, u: &Control) -> f64;
    /// ℓ_k(x, u) with its derivatives written into `d`.
    fn stage_derivatives(&self, k: usize, x: &QuadState, u: &Control, d: &mut StageDerivatives) -> f64;
    /// ℓ_N(x): the terminal cost of the final state, `n` = N.
    fn terminal(&self, n: usize, x: &QuadState) -> f64;
    /// ℓ_N(x) with its derivatives written into `d`.
    fn terminal_derivatives(&self, n: usize, x: &QuadState, d: &mut TerminalDerivatives) -> f64;
}

/// Why a cost could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CostError {
    /// A reference without states or controls (or an empty stage-scale list).
    #[error("the reference needs at least one state and one control")]
    EmptyReference,
    /// A weight that is negative, NaN or infinite (the weight's name).
    #[error("cost weight `{0}` must be finite and ≥ 0")]
    BadWeight(&'static str),
    /// A reference state with a NaN or infinite component (its index).
    #[error("reference is not finite at index {0}")]
    NonFiniteReference(usize),
}

fn check_weights<const D: usize>(w: &SVector<f64, D>, name: &'static str) -> Result<(), CostError> {
    if w.iter().all(|x| x.is_finite() && *x >= 0.0) {
        Ok(())
    } else {
        Err(CostError::BadWeight(name))
    }
}

/// Index `offset + k` into a table, held at its last entry past the end.
#[inline]
fn at<T>(v: &[T], i: usize) -> &T {
    &v[i.min(v.len() - 1)]
}

/// Control part (u − u_r)ᵀ R (u − u_r) and its derivatives.
#[inline]
fn control_term(u: &Control, u_ref: &Control, r: &Control, d: Option<&mut StageDerivatives>) -> f64 {
    let du = u - u_ref;
    let ru = r.component_mul(&du);
    if let Some(d) = d {
        d.lu = ru * 2.0;
        d.luu = Matrix4::from_diagonal(&(r * 2.0));
        d.lux = SMatrix::zeros();
    }
    du.dot(&ru)
}

/// Diagonal weights of the manifold tracking cost.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackingWeights {
    /// Stage weights on [δp, δv, δθ, δω, δw] (16).
    pub q: ErrorState,
    /// Weights on u − u_ref (4), 1/(rad/s)².
    pub r: Control,
    /// Terminal weights on [δp, δv, δθ, δω, δw].
    pub q_terminal: ErrorState,
}

/// Quadratic tracking of a reference trajectory on the manifold:
/// ℓ_k = e_kᵀ Q_k e_k + (u_k − u_ref,k)ᵀ R (u_k − u_ref,k), ℓ_N = e_Nᵀ Q_f e_N with
/// e = x ⊖ x_ref = [p − p_r, v − v_r, Log(q_r⁻¹ q), ω − ω_r, w − w_r]. The attitude error is a
/// rotation vector of angle ≤ π, so q and −q are the same attitude and a reference through a
/// full turn is followed the short way at every instant. Gradient wrt δθ: J_r⁻ᵀ(e_θ) ∂ℓ/∂e_θ.
///
/// The reference is indexed from `offset` (so an MPC loop can slide along a longer plan with
/// [`TrackingCost::set_offset`]); indices past its end hold its last entry.
#[derive(Debug, Clone, PartialEq)]
pub struct TrackingCost {
    states: Vec<QuadState>,
    controls: Vec<Control>,
    /// Per-stage scale factors of Q (held at the last entry), default [1].
    q_scale: Vec<ErrorState>,
    weights: TrackingWeights,
    offset: usize,
    band: Option<PositionBand>,
    roll_limit: Option<RollLimit>,
}

/// One-sided penalty on rolling past upright at the end of a roll: w·(e − m)² where e is the
/// body-x component of Log(q_up⁻¹ q) when it is in (m, [`ROLL_LIMIT_SPAN_RAD`]) (the roll has
/// gone more than `margin_rad` past `upright_wb`), nothing otherwise, at every stage from
/// reference index `from_index` on (and the terminal one).
///
/// A tracking cost alone weights over- and under-rotation alike and, in the last part of a roll,
/// lightly (the roll's attitude weight): a plan that brakes late to keep its height swings past
/// 360° and comes back. Past upright is what the over-rotation limit counts; applied only once
/// the roll is well on its way (the reference beyond 270°), so that e (within ±π) is the roll
/// beyond one turn, never the roll still ahead; and only up to 60° past upright, so that a
/// vehicle far behind its plan (still short of 180° there: e > 60°) is not pushed back the
/// short way.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RollLimit {
    /// The attitude the roll ends in (one turn from the start), world from body.
    pub upright_wb: Quat,
    /// First reference index the penalty applies at.
    pub from_index: usize,
    /// Roll past upright without penalty, rad (a flip must pass 360° to count: aiming a little
    /// past it leaves room on both sides).
    pub margin_rad: f64,
    /// Weight per stage, 1/rad² (the stage weights' convention: no ½).
    pub weight: f64,
}

/// How far past upright [`RollLimit`] applies, rad (60°: no flip over-rotates that far; a roll
/// further "past" upright is one still short of 180°).
pub const ROLL_LIMIT_SPAN_RAD: f64 = std::f64::consts::FRAC_PI_3;

impl RollLimit {
    /// The penalty at reference index `i` for attitude `q` and, with `d`, its (Gauss–Newton)
    /// derivatives added to ∂ℓ/∂δθ, ∂²ℓ/∂δθ².
    #[inline]
    fn add(&self, i: usize, q: &Quat, d: Option<(&mut ErrorState, &mut StateJacobian)>) -> f64 {
        if i < self.from_index {
            return 0.0;
        }
        let e = so3::log(&(self.upright_wb.inverse() * q));
        let over = e.x - self.margin_rad;
        if over <= 0.0 || e.x >= ROLL_LIMIT_SPAN_RAD {
            return 0.0;
        }
        if let Some((lx, lxx)) = d {
            // ∂e/∂δθ = J_r⁻¹(e) for a right perturbation; its first row maps δθ to δe_x.
            let row: Vec3 = so3::right_jacobian_inv(&e).row(0).transpose();
            for a in 0..3 {
                lx[ITHETA + a] += 2.0 * self.weight * over * row[a];
                for b in 0..3 {
                    lxx[(ITHETA + a, ITHETA + b)] += 2.0 * self.weight * row[a] * row[b];
                }
            }
        }
        self.weight * over * over
    }
}

/// One-sided penalties on position outside a box about a centre (world, m) at every stage and
/// the terminal one: w·(z − hi)² above, w·(lo − z)² below, w·(ρ − r)² beyond a horizontal
/// distance ρ > r from the centre, nothing inside. Lets a plan use the room it may (a flip's
/// climb, loss and deviation limits) without pulling it toward one point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PositionBand {
    /// The centre (the flip's start), world, m.
    pub center_w: Vec3,
    /// Lowest altitude without penalty, relative to the centre, m (≤ 0).
    pub below_m: f64,
    /// Highest altitude without penalty, relative to the centre, m (≥ 0).
    pub above_m: f64,
    /// Horizontal distance from the centre without penalty, m (infinite: none).
    pub radius_m: f64,
    /// Weight per stage, 1/m² (the stage weights' convention: no ½).
    pub weight: f64,
}

impl PositionBand {
    /// The penalty at `p` and, with `d`, its (Gauss–Newton) derivatives added to ∂ℓ/∂δp, ∂²ℓ/∂δp².
    #[inline]
    fn add(&self, p: &Vec3, mut d: Option<(&mut ErrorState, &mut StateJacobian)>) -> f64 {
        let e = p - self.center_w;
        let mut j = 0.0;
        let over = if e.z > self.above_m {
            e.z - self.above_m
        } else if e.z < self.below_m {
            e.z - self.below_m
        } else {
            0.0
        };
        if over != 0.0 {
            if let Some((lx, lxx)) = d.as_mut() {
                lx[2] += 2.0 * self.weight * over;
                lxx[(2, 2)] += 2.0 * self.weight;
            }
            j += self.weight * over * over;
        }
        let rho = e.xy().norm();
        if rho > self.radius_m {
            let out = rho - self.radius_m;
            let n = e.xy() / rho;
            if let Some((lx, lxx)) = d.as_mut() {
                for a in 0..2 {
                    lx[a] += 2.0 * self.weight * out * n[a];
                    for b in 0..2 {
                        lxx[(a, b)] += 2.0 * self.weight * n[a] * n[b];
                    }
                }
            }
            j += self.weight * out * out;
        }
        j
    }
}

impl TrackingCost {
    /// `states[k]` is the reference at stage k (k = 0..=N used), `controls[k]` the control
    /// reference (typically hover).
    pub fn new(states: Vec<QuadState>, controls: Vec<Control>, weights: TrackingWeights) -> Result<Self, CostError> {
        if states.is_empty() || controls.is_empty() {
            return Err(CostError::EmptyReference);
        }
        if let Some(i) = states.iter().position(|s| !s.is_finite()) {
            return Err(CostError::NonFiniteReference(i));
        }
        if let Some(i) = controls.iter().position(|u| !u.iter().all(|x| x.is_finite())) {
            return Err(CostError::NonFiniteReference(i));
        }
        check_weights(&weights.q, "q")?;
        check_weights(&weights.r, "r")?;
        check_weights(&weights.q_terminal, "q_terminal")?;
        Ok(TrackingCost {
            states,
            controls,
            q_scale: vec![ErrorState::repeat(1.0)],
            weights,
            offset: 0,
            band: None,
            roll_limit: None,
        })
    }

    /// Add a [`RollLimit`] penalty (or remove it with None).
    pub fn with_roll_limit(mut self, limit: Option<RollLimit>) -> Result<Self, CostError> {
        if let Some(l) = &limit {
            if !l.upright_wb.coords.iter().all(|x| x.is_finite()) {
                return Err(CostError::NonFiniteReference(l.from_index));
            }
            if !(l.weight.is_finite() && l.weight >= 0.0 && (0.0..ROLL_LIMIT_SPAN_RAD).contains(&l.margin_rad)) {
                return Err(CostError::BadWeight("roll limit"));
            }
        }
        self.roll_limit = limit;
        Ok(self)
    }

    /// The roll limit, if any.
    pub fn roll_limit(&self) -> Option<&RollLimit> {
        self.roll_limit.as_ref()
    }

    /// The roll-limit penalty at horizon stage `k` (reference index `offset + k`).
    #[inline]
    fn roll_term(&self, k: usize, x: &QuadState, d: Option<(&mut ErrorState, &mut StateJacobian)>) -> f64 {
        self.roll_limit
            .map_or(0.0, |l| l.add(self.offset.saturating_add(k), &x.q_wb, d))
    }

    /// Add a [`PositionBand`] penalty (or remove it with None).
    pub fn with_position_band(mut self, band: Option<PositionBand>) -> Result<Self, CostError> {
        if let Some(b) = &band {
            let ok =
                b.center_w.iter().all(|x| x.is_finite()) && b.below_m <= 0.0 && b.above_m >= 0.0 && b.radius_m >= 0.0;
            if !ok {
                return Err(CostError::NonFiniteReference(0));
            }
            if !(b.weight.is_finite() && b.weight >= 0.0) {
                return Err(CostError::BadWeight("position band"));
            }
        }
        self.band = band;
        Ok(self)
    }

    /// The position band, if any.
    pub fn position_band(&self) -> Option<&PositionBand> {
        self.band.as_ref()
    }

    /// Per-stage multipliers of the stage weights Q (component-wise), indexed like the reference.
    pub fn with_stage_scale(mut self, scale: Vec<ErrorState>) -> Result<Self, CostError> {
        if scale.is_empty() {
            return Err(CostError::EmptyReference);
        }
        for s in &scale {
            check_weights(s, "stage scale")?;
        }
        self.q_scale = scale;
        Ok(self)
    }

    /// Stage k of the horizon reads reference index `offset + k`.
    pub fn set_offset(&mut self, offset: usize) {
        self.offset = offset;
    }

    /// The reference index stage 0 reads ([`TrackingCost::set_offset`]).
    pub fn offset(&self) -> usize {
        self.offset
    }

    /// The weights in use.
    pub fn weights(&self) -> &TrackingWeights {
        &self.weights
    }

    /// Replace all weights.
    pub fn set_weights(&mut self, weights: TrackingWeights) -> Result<(), CostError> {
        check_weights(&weights.q, "q")?;
        check_weights(&weights.r, "r")?;
        check_weights(&weights.q_terminal, "q_terminal")?;
        self.weights = weights;
        Ok(())
    }

    /// Replace the terminal weights (e.g. for an MPC window that ends mid-manoeuvre, where the
    /// plan's final "at rest" weights do not apply).
    pub fn set_terminal_weights(&mut self, q_terminal: ErrorState) -> Result<(), CostError> {
        check_weights(&q_terminal, "q_terminal")?;
        self.weights.q_terminal = q_terminal;
        Ok(())
    }

    /// The reference state for horizon stage `k`.
    pub fn reference_state(&self, k: usize) -> &QuadState {
        at(&self.states, self.offset.saturating_add(k))
    }

    /// The reference control for horizon stage `k`.
    pub fn reference_control(&self, k: usize) -> &Control {
        at(&self.controls, self.offset.saturating_add(k))
    }

    /// States in the reference (past its end, stages read its last state and control).
    pub fn reference_len(&self) -> usize {
        self.states.len()
    }

    #[inline]
    fn state_term(
        &self,
        x: &QuadState,
        r: &QuadState,
        q: &ErrorState,
        d: Option<(&mut ErrorState, &mut StateJacobian)>,
    ) -> f64 {
        let e = r.local(x);
        let qe = q.component_mul(&e);
        if let Some((lx, lxx)) = d {
            *lx = qe * 2.0;
            *lxx = StateJacobian::zeros();
            for i in 0..NX {
                lxx[(i, i)] = 2.0 * q[i];
            }
            let et: Vec3 = e.fixed_rows::<3>(ITHETA).into_owned();
            let jinv = so3::right_jacobian_inv(&et);
            let wq = Mat3::from_diagonal(&q.fixed_rows::<3>(ITHETA).into_owned());
            lx.fixed_rows_mut::<3>(ITHETA)
                .copy_from(&(jinv.transpose() * qe.fixed_rows::<3>(ITHETA) * 2.0));
            lxx.fixed_view_mut::<3, 3>(ITHETA, ITHETA)
                .copy_from(&(jinv.transpose() * wq * jinv * 2.0));
        }
        e.dot(&qe)
    }

    fn stage_q(&self, k: usize) -> ErrorState {
        self.weights
            .q
            .component_mul(at(&self.q_scale, self.offset.saturating_add(k)))
    }
}

impl Cost for TrackingCost {
    /// Sums of squares with weights checked ≥ 0.
    fn is_nonnegative(&self) -> bool {
        true
    }

    fn stage(&self, k: usize, x: &QuadState, u: &Control) -> f64 {
        self.state_term(x, self.reference_state(k), &self.stage_q(k), None)
            + control_term(u, self.reference_control(k), &self.weights.r, None)
            + self.band.map_or(0.0, |b| b.add(&x.p_w, None))
            + self.roll_term(k, x, None)
    }

    fn stage_derivatives(&self, k: usize, x: &QuadState, u: &Control, d: &mut StageDerivatives) -> f64 {
        let q = self.stage_q(k);
        let s = self.state_term(x, self.reference_state(k), &q, Some((&mut d.lx, &mut d.lxx)));
        let b = self.band.map_or(0.0, |b| b.add(&x.p_w, Some((&mut d.lx, &mut d.lxx))));
        let o = self.roll_term(k, x, Some((&mut d.lx, &mut d.lxx)));
        s + b + o + control_term(u, self.reference_control(k), &self.weights.r, Some(d))
    }

    fn terminal(&self, n: usize, x: &QuadState) -> f64 {
        self.state_term(x, self.reference_state(n), &self.weights.q_terminal, None)
            + self.band.map_or(0.0, |b| b.add(&x.p_w, None))
            + self.roll_term(n, x, None)
    }

    fn terminal_derivatives(&self, n: usize, x: &QuadState, d: &mut TerminalDerivatives) -> f64 {
        let s = self.state_term(
            x,
            self.reference_state(n),
            &self.weights.q_terminal,
            Some((&mut d.lx, &mut d.lxx)),
        );
        let b = self.band.map_or(0.0, |b| b.add(&x.p_w, Some((&mut d.lx, &mut d.lxx))));
        s + b + self.roll_term(n, x, Some((&mut d.lx, &mut d.lxx)))
    }
}

/// Weights of the thesis's cost on the raw 13-component state [p, v, q(w, x, y, z), ω].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RawWeights {
    /// Stage weights on [p, v, q(w, x, y, z), ω] (the diagonal of Q).
    pub q: SVector<f64, 13>,
    /// Control weights on each rotor speed command (the diagonal of R), 1/(rad/s)².
    pub r: Control,
    /// Terminal weights on [p, v, q, ω] (the diagonal of Q_f).
    pub q_terminal: SVector<f64, 13>,
}

impl RawWeights {
    /// SPEC.md §7 / thesis §2.4: Q = diag(1,1,10, 1,1,1, 0,50,50,0, 5,5,1), R = 1e-3 I,
    /// Q_f = diag(1,1,10, 0.1,0.1,0.1, 0,100,100,0, 10,10,1).
    pub fn thesis() -> Self {
        RawWeights {
            q: SVector::from_column_slice(&[1.0, 1.0, 10.0, 1.0, 1.0, 1.0, 0.0, 50.0, 50.0, 0.0, 5.0, 5.0, 1.0]),
            r: Control::repeat(1e-3),
            q_terminal: SVector::from_column_slice(&[
                1.0, 1.0, 10.0, 0.1, 0.1, 0.1, 0.0, 100.0, 100.0, 0.0, 10.0, 10.0, 1.0,
            ]),
        }
    }
}

/// The thesis's cost **as written**: quadratic in the raw components
/// z = [p, v, q_w, q_x, q_y, q_z, ω] (13), ℓ = (z − z_r)ᵀ Q (z − z_r) + (u − u_r)ᵀ R (u − u_r).
/// It is *not* a proper attitude cost — q and −q are the same attitude but far apart in these
/// components (SPEC.md §7) — and exists to reproduce the thesis. Rotor speeds are not weighted.
/// Derivative of q wrt δθ: ∂(q ⊗ Exp(δθ))/∂δθ = ½ [−q_vᵀ; q_w I + \[q_v\]×].
#[derive(Debug, Clone, PartialEq)]
pub struct RawQuaternionCost {
    states: Vec<QuadState>,
    controls: Vec<Control>,
    weights: RawWeights,
}

impl RawQuaternionCost {
    /// The cost of tracking `states` and `controls` (stage k reads index k, the last one past
    /// the end) with `weights`. Empty or non-finite references and negative weights are refused.
    pub fn new(states: Vec<QuadState>, controls: Vec<Control>, weights: RawWeights) -> Result<Self, CostError> {
        if states.is_empty() || controls.is_empty() {
            return Err(CostError::EmptyReference);
        }
        if let Some(i) = states.iter().position(|s| !s.is_finite()) {
            return Err(CostError::NonFiniteReference(i));
        }
        check_weights(&weights.q, "q")?;
        check_weights(&weights.r, "r")?;
        check_weights(&weights.q_terminal, "q_terminal")?;
        Ok(RawQuaternionCost {
            states,
            controls,
            weights,
        })
    }

    fn raw(x: &QuadState) -> SVector<f64, 13> {
        let q = &x.q_wb;
        let mut z = SVector::<f64, 13>::zeros();
        z.fixed_rows_mut::<3>(0).copy_from(&x.p_w);
        z.fixed_rows_mut::<3>(3).copy_from(&x.v_w);
        z[6] = q.w;
        z[7] = q.i;
        z[8] = q.j;
        z[9] = q.k;
        z.fixed_rows_mut::<3>(10).copy_from(&x.omega_b);
        z
    }

    fn state_term(
        x: &QuadState,
        r: &QuadState,
        w: &SVector<f64, 13>,
        d: Option<(&mut ErrorState, &mut StateJacobian)>,
    ) -> f64 {
        let e = Self::raw(x) - Self::raw(r);
        let we = w.component_mul(&e);
        if let Some((lx, lxx)) = d {
            // Map from δx (16) to z (13): identity on p, v, ω; G (4×3) from δθ to q.
            let q = &x.q_wb;
            let qv = q.imag();
            let mut g = SMatrix::<f64, 4, 3>::zeros();
            g.row_mut(0).copy_from(&(-qv.transpose() * 0.5));
            g.fixed_view_mut::<3, 3>(1, 0)
                .copy_from(&((Mat3::identity() * q.w + so3::skew(&qv)) * 0.5));
            let mut jz = SMatrix::<f64, 13, NX>::zeros();
            jz.fixed_view_mut::<6, 6>(0, 0).fill_with_identity();
            jz.fixed_view_mut::<4, 3>(6, ITHETA).copy_from(&g);
            jz.fixed_view_mut::<3, 3>(10, 9).fill_with_identity();
            *lx = jz.transpose() * we * 2.0;
            let wj = SMatrix::<f64, 13, 13>::from_diagonal(w) * jz;
            *lxx = jz.transpose() * wj * 2.0;
        }
        e.dot(&we)
    }
}

impl Cost for RawQuaternionCost {
    /// Sums of squares with weights checked ≥ 0.
    fn is_nonnegative(&self) -> bool {
        true
    }

    fn stage(&self, k: usize, x: &QuadState, u: &Control) -> f64 {
        Self::state_term(x, at(&self.states, k), &self.weights.q, None)
            + control_term(u, at(&self.controls, k), &self.weights.r, None)
    }

    fn stage_derivatives(&self, k: usize, x: &QuadState, u: &Control, d: &mut StageDerivatives) -> f64 {
        let s = Self::state_term(x, at(&self.states, k), &self.weights.q, Some((&mut d.lx, &mut d.lxx)));
        s + control_term(u, at(&self.controls, k), &self.weights.r, Some(d))
    }

    fn terminal(&self, n: usize, x: &QuadState) -> f64 {
        Self::state_term(x, at(&self.states, n), &self.weights.q_terminal, None)
    }

    fn terminal_derivatives(&self, n: usize, x: &QuadState, d: &mut TerminalDerivatives) -> f64 {
        Self::state_term(
            x,
            at(&self.states, n),
            &self.weights.q_terminal,
            Some((&mut d.lx, &mut d.lxx)),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::controller::model::Control;

    fn band() -> PositionBand {
        PositionBand {
            center_w: Vec3::new(1.0, 2.0, 5.0),
            below_m: -0.2,
            above_m: 0.8,
            radius_m: 0.1,
            weight: 50.0,
        }
    }

    /// Nothing inside the box; outside, w·(distance out)² with the gradient of that.
    #[test]
    fn the_position_band_costs_only_outside_and_its_gradient_matches_differences() {
        let b = band();
        assert_eq!(b.add(&Vec3::new(1.05, 2.05, 5.5), None), 0.0);
        for p in [
            Vec3::new(1.0, 2.0, 5.9),
            Vec3::new(1.0, 2.0, 4.6),
            Vec3::new(1.2, 1.9, 5.0),
            Vec3::new(0.7, 2.3, 6.1),
        ] {
            let (mut lx, mut lxx) = (ErrorState::zeros(), StateJacobian::zeros());
            let j = b.add(&p, Some((&mut lx, &mut lxx)));
            assert!(j > 0.0, "{p}");
            for i in 0..3 {
                let h = 1e-6;
                let mut e = Vec3::zeros();
                e[i] = h;
                let fd = (b.add(&(p + e), None) - b.add(&(p - e), None)) / (2.0 * h);
                assert!(
                    (fd - lx[i]).abs() < 1e-5 * (1.0 + fd.abs()),
                    "{p} d/dp{i}: {fd} vs {}",
                    lx[i]
                );
                assert!(lxx[(i, i)] >= 0.0);
            }
        }
    }

    /// The band adds to a tracking cost's stage and terminal terms, and is checked when given.
    #[test]
    fn a_tracking_cost_with_a_band_adds_it() {
        let x = QuadState::at_rest(Vec3::new(1.0, 2.0, 6.0), 1000.0);
        let weights = TrackingWeights {
            q: ErrorState::zeros(),
            r: Control::zeros(),
            q_terminal: ErrorState::zeros(),
        };
        let reference = QuadState::at_rest(Vec3::new(1.0, 2.0, 6.0), 1000.0);
        let plain = TrackingCost::new(vec![reference], vec![Control::repeat(1000.0)], weights).unwrap();
        let banded = plain.clone().with_position_band(Some(band())).unwrap();
        let u = Control::repeat(1000.0);
        assert_eq!(plain.stage(0, &x, &u), 0.0);
        assert!((banded.stage(0, &x, &u) - 50.0 * 0.2 * 0.2).abs() < 1e-12);
        assert!((banded.terminal(1, &x) - 50.0 * 0.2 * 0.2).abs() < 1e-12);
        let bad = PositionBand { below_m: 0.1, ..band() };
        assert!(plain.with_position_band(Some(bad)).is_err());
    }

    /// Past upright (about body x) costs w·e², short of it nothing, before `from_index` nothing;
    /// the gradient wrt the right attitude perturbation matches central differences.
    #[test]
    fn the_roll_limit_costs_only_past_upright_and_its_gradient_matches_differences() {
        let l = RollLimit {
            upright_wb: Quat::identity(),
            from_index: 3,
            margin_rad: 0.05,
            weight: 40.0,
        };
        let at = |roll: f64, pitch: f64| so3::exp(&Vec3::new(roll, pitch, 0.02));
        assert_eq!(l.add(5, &at(-0.3, 0.0), None), 0.0, "short of upright");
        assert_eq!(l.add(2, &at(0.3, 0.0), None), 0.0, "before from_index");
        assert_eq!(l.add(5, &at(2.0, 0.0), None), 0.0, "still short of 180 deg");
        assert_eq!(l.add(5, &at(0.04, 0.0), None), 0.0, "within the margin");
        assert!((l.add(3, &at(0.1, 0.0), None) - 40.0 * (so3::log(&at(0.1, 0.0)).x - 0.05).powi(2)).abs() < 1e-12);
        for q in [at(0.1, 0.0), at(0.4, -0.2), at(0.9, 0.3)] {
            let (mut lx, mut lxx) = (ErrorState::zeros(), StateJacobian::zeros());
            let j = l.add(4, &q, Some((&mut lx, &mut lxx)));
            assert!(j > 0.0);
            for i in 0..3 {
                let h = 1e-6;
                let mut d = Vec3::zeros();
                d[i] = h;
                let fd = (l.add(4, &(q * so3::exp(&d)), None) - l.add(4, &(q * so3::exp(&-d)), None)) / (2.0 * h);
                let g = lx[ITHETA + i];
                assert!((fd - g).abs() < 1e-5 * (1.0 + fd.abs()), "d/dθ{i}: {fd} vs {g}");
                assert!(lxx[(ITHETA + i, ITHETA + i)] >= 0.0);
            }
        }
        let x = QuadState {
            q_wb: at(0.2, 0.0),
            ..QuadState::at_rest(Vec3::zeros(), 1000.0)
        };
        let weights = TrackingWeights {
            q: ErrorState::zeros(),
            r: Control::zeros(),
            q_terminal: ErrorState::zeros(),
        };
        let reference = QuadState::at_rest(Vec3::zeros(), 1000.0);
        let mut c = TrackingCost::new(vec![reference], vec![Control::repeat(1000.0)], weights)
            .unwrap()
            .with_roll_limit(Some(l))
            .unwrap();
        let u = Control::repeat(1000.0);
        assert_eq!(c.stage(2, &x, &u), 0.0);
        c.set_offset(1);
        assert!(c.stage(2, &x, &u) > 0.0, "the offset counts toward from_index");
        assert!(c.terminal(5, &x) > 0.0);
        assert!(c
            .clone()
            .with_roll_limit(Some(RollLimit { weight: -1.0, ..l }))
            .is_err());
        assert!(c.with_roll_limit(Some(RollLimit { margin_rad: 2.0, ..l })).is_err());
    }
}
