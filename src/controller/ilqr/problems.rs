//! Ready-made problems: the thesis reproduction (SPEC.md §7 cost as written) and a flip that the
//! X quad can actually fly.

use std::f64::consts::TAU;

use super::cost::{PositionBand, RollLimit};
use super::{Ilqr, IlqrError, IlqrSettings, RawQuaternionCost, RawWeights, SolveReport, TrackingCost, TrackingWeights};
use crate::controller::model::{Control, ErrorState, Integrator, QuadModel, QuadState, ThesisParams};
use crate::math::{attitude, so3, Quat, Vec3};
use crate::model::VehicleModel;

/// The thesis's flip problem (thesis §2.4): cost on raw quaternion components, roll
/// reference rising linearly 0 → 2π over `flip_duration_s`, hover start.
///
/// Defaults (the reproduction mode): Q, R = 1e-3 I, Q_f as written (SPEC.md §7) with no ½
/// factor, `J = Σ_{k<N} ℓ(x_k, u_k) + ℓ_f(x_N)`; u_ref = hover; reference at t_k = k dt:
/// p = (0, 0, 5) m, v = 0, q = (cos ½φ_k, sin ½φ_k, 0, 0) with φ_k = 2π t_k/T (no sign
/// normalisation, so it ends at (−1, 0, 0, 0)), ω = (2π/T, 0, 0); the thesis's "+" model with its
/// explicit Euler and g = 9.81 m/s². Solved from hover controls.
///
/// Conventions the reproduction target leaves open and how they were settled: the reference body rate is
/// 2π/T, because with ω_ref = 0 the optimum is J ≈ 1171 at 13.5° of roll, nowhere near the
/// J ≈ 8186 the target quotes; with 2π/T it is J = 8201.6 at 101.2° (R/100: 318.1°). The
/// remaining 0.2 % is within what the target's unstated details (integrator ordering, g) move:
/// our accurate integrator gives 8229, g = 9.80665 gives 8202.0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ThesisSetup {
    /// Multiplier of R = 1e-3 I (1: as written; 0.01: the target's "R/100").
    pub r_scale: f64,
    /// N.
    pub horizon: usize,
    /// s.
    pub dt_s: f64,
    /// s, the roll reference reaches 2π here.
    pub flip_duration_s: f64,
    /// Hover start and position reference, m.
    pub start_altitude_m: f64,
    /// Reference body roll rate 2π/T (true) or 0.
    pub reference_roll_rate: bool,
    /// The thesis vehicle (SPEC.md §3, g = 9.81).
    pub params: ThesisParams,
    /// [`Integrator::ExplicitEuler`] as the thesis steps its model.
    pub integrator: Integrator,
}

impl Default for ThesisSetup {
    fn default() -> Self {
        ThesisSetup {
            r_scale: 1.0,
            horizon: 50,
            dt_s: 0.02,
            flip_duration_s: 1.0,
            start_altitude_m: 5.0,
            reference_roll_rate: true,
            params: ThesisParams::default(),
            integrator: Integrator::ExplicitEuler,
        }
    }
}

/// The pieces of the thesis problem.
#[derive(Debug, Clone)]
pub struct ThesisProblem {
    /// The thesis's "+" model at the setup's step.
    pub model: QuadModel,
    /// Hover at the start altitude.
    pub x0: QuadState,
    /// The raw-quaternion cost on the roll reference.
    pub cost: RawQuaternionCost,
    /// Steps N.
    pub horizon: usize,
    /// The hover rotor speeds (the warm start and the reference control), rad/s.
    pub hover: Control,
}

impl ThesisSetup {
    /// Model (thesis "+" equations), start state and cost.
    pub fn build(&self) -> Result<ThesisProblem, IlqrError> {
        let model = QuadModel::thesis_plus(&self.params, self.dt_s)?.with_integrator(self.integrator);
        let hover = model.hover_control();
        let p0 = Vec3::new(0.0, 0.0, self.start_altitude_m);
        let rate = if self.reference_roll_rate {
            TAU / self.flip_duration_s
        } else {
            0.0
        };
        let states = (0..=self.horizon)
            .map(|k| {
                let t = k as f64 * self.dt_s;
                let roll = TAU * (t / self.flip_duration_s).min(1.0);
                // The quaternion "from the roll angle", its sign as the formula gives it:
                // (cos ½φ, sin ½φ, 0, 0), which ends at (−1, 0, 0, 0) for φ = 2π.
                let q = Quat::new_unchecked(nalgebra::Quaternion::new(
                    (0.5 * roll).cos(),
                    (0.5 * roll).sin(),
                    0.0,
                    0.0,
                ));
                QuadState {
                    p_w: p0,
                    v_w: Vec3::zeros(),
                    q_wb: q,
                    omega_b: Vec3::new(rate, 0.0, 0.0),
                    rotor_speed: hover,
                }
            })
            .collect();
        let mut w = RawWeights::thesis();
        w.r *= self.r_scale;
        let cost = RawQuaternionCost::new(states, vec![hover], w)?;
        Ok(ThesisProblem {
            x0: model.hover_state(p0),
            model,
            cost,
            horizon: self.horizon,
            hover,
        })
    }

    /// Solve from hover controls and report.
    pub fn run(&self, settings: IlqrSettings) -> Result<ThesisReport, IlqrError> {
        let p = self.build()?;
        let mut solver = Ilqr::new(p.model.clone(), p.horizon, settings)?;
        solver.set_constant_controls(p.hover)?;
        let report = solver.solve(&p.x0, &p.cost)?;
        let xs = solver.states();
        let roll = attitude::cumulative_roll(xs.iter().map(|x| &x.q_wb));
        let z0 = p.x0.p_w.z;
        let z_min = xs.iter().map(|x| x.p_w.z).fold(f64::INFINITY, f64::min);
        Ok(ThesisReport {
            iterations: report.iterations,
            cost: report.cost,
            roll_reached_deg: roll.last().copied().unwrap_or(0.0).to_degrees(),
            max_roll_deg: roll.iter().copied().fold(f64::NEG_INFINITY, f64::max).to_degrees(),
            altitude_loss_m: (z0 - z_min).max(0.0),
            final_altitude_change_m: xs[xs.len() - 1].p_w.z - z0,
            final_tilt_deg: attitude::tilt(&xs[xs.len() - 1].q_wb).to_degrees(),
            report,
        })
    }
}

/// What the thesis problem converges to.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ThesisReport {
    /// Iterations the solve took.
    pub iterations: usize,
    /// J of the solution.
    pub cost: f64,
    /// Unwrapped cumulative roll at the end of the horizon (t = N dt), deg.
    pub roll_reached_deg: f64,
    /// Largest unwrapped roll along the horizon, deg.
    pub max_roll_deg: f64,
    /// Start altitude minus the lowest altitude, m.
    pub altitude_loss_m: f64,
    /// Final minus start altitude, m.
    pub final_altitude_change_m: f64,
    /// Tilt (angle of body z from world z) at the end, deg.
    pub final_tilt_deg: f64,
    /// The solver's report.
    pub report: SolveReport,
}

/// A flip the X quad can fly: a pre-climb, a 360° roll about body x along a rest-to-rest
/// (bang-bang in acceleration) roll reference, and a recovery to hover at the start point —
/// with as little sideways drift as the physics allows (below).
///
/// Why these durations (SPEC.md §3 quad): a rest-to-rest 2π roll in T needs a peak roll
/// acceleration 4·2π/T² — 25 rad/s² for T = 1 s against ≈ 31 rad/s² available (two rotors at
/// w_max, two stopped) — so T = 1.1 s (21 rad/s²) leaves margin for thrust and motor lag. While
/// inverted the thrust cannot hold altitude, so the plan climbs first (≈ g T/2 upwards at the
/// flip's start makes the flip a ballistic arc that ends near the start height) and the recovery
/// brakes the fall. The attitude reference is q_ref = Exp(φ_ref(t) x̂), tracked on the manifold;
/// the control reference is the reference's inverse dynamics (roll torque I φ̈_ref at hover
/// collective thrust, allocated and clipped); the warm start is a simple tracking law flown on
/// the model. Stage weights are given per 20 ms and scaled by dt/20 ms, so N = 50 at 40 ms and
/// N = 100 at 20 ms pose the same problem.
///
/// Lateral drift. The roll torque comes from a thrust difference, so the rotors that torque
/// also push: at full roll authority (one pair at w_max, the other stopped) the thrust is
/// ≈ 1.6 W, and wherever the vehicle is tilted that thrust sweeps it sideways (with the
/// SPEC.md §7-like weights the plan drifts 0.29 m). The default weights therefore hold y (the
/// roll's plane, world y for a flip started at yaw 0 as the reference assumes) hard and leave
/// the height free until the recovery; what the optimiser then finds, and the physics
/// suggests, is: a small roll the other way during the 0.6 s pre-climb that offsets the vehicle
/// and starts a counter-drift, a counter-roll to ≈ −18° so that the hard roll acceleration
/// happens about upright (its sideways pushes on either side of 0° cancel, and it climbs), a
/// coast at ≈ 8 rad/s with the rotors nearly stopped through the sideways and inverted
/// attitudes (no thrust, no sweep: a ballistic arc), and the braking about upright again —
/// ≈ 0.05 m of plan drift for ≈ 0.13 m of height lost. The large lateral weight is reached by
/// continuation from 1/300 of it, and off-axis attitude errors are weighted ×10 in the roll, so
/// the solve stays in the basin of a plain roll (a cold solve with the final weights can land
/// in a pitch flip or a second turn).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlipSetup {
    /// Step, s.
    pub dt_s: f64,
    /// Level pre-climb, s.
    pub climb_s: f64,
    /// Roll from 0 to 2π, s.
    pub flip_s: f64,
    /// Back to hover, s.
    pub recovery_s: f64,
    /// Start (hover) and end position, world, m.
    pub start_p_w: Vec3,
    /// Stage weights on [δp, δv, δθ, δω, δw] per 20 ms step (SPEC.md §7 convention: no ½).
    pub q: ErrorState,
    /// Terminal weights on [δp, δv, δθ, δω, δw].
    pub q_terminal: ErrorState,
    /// Weight on u − u_ref per 20 ms step, 1/(rad/s)².
    pub r: f64,
    /// Component-wise multipliers of `q` on the stages of the pre-climb.
    pub climb_q_scale: ErrorState,
    /// Component-wise multipliers of `q` on the stages of the roll.
    pub roll_q_scale: ErrorState,
    /// Component-wise multipliers of `q` on the stages of the recovery.
    pub recovery_q_scale: ErrorState,
    /// Continuation (keeps the solve in the basin of a plain roll): solve first with the
    /// horizontal-position weights divided by `continuation_ratio`, stepping them up
    /// geometrically over `continuation_steps` solves before the final one (0: solve once).
    pub continuation_steps: usize,
    /// How much smaller the first continuation solve's horizontal-position weights are (> 1).
    pub continuation_ratio: f64,
    /// Where in the flip this problem starts, s after the start of the pre-climb (0: the whole
    /// flip; a re-plan in flight starts where the vehicle is, on the same reference timeline).
    pub from_s: f64,
    /// The MPC's stage weights on the deviation from the plan per 20 ms step, [δp, δv, δθ, δω, δw]
    /// ([`Self::tracking_cost`]; default [`MPC_Q`]).
    pub mpc_q: ErrorState,
    /// The MPC's terminal weights (default [`MPC_Q_TERMINAL`]).
    pub mpc_q_terminal: ErrorState,
    /// Altitudes relative to the start the plan may use without penalty, [below, above], m
    /// ([`PositionBand`]; used with a positive `band_weight`).
    pub height_band_m: [f64; 2],
    /// Horizontal distance from the start the plan may use without penalty, m.
    pub lateral_band_m: f64,
    /// Weight of the position band per 20 ms step, 1/m² (0: none).
    pub band_weight: f64,
    /// The same band in the MPC's cost, weight per 20 ms step, 1/m² (0: none).
    pub mpc_band_weight: f64,
    /// One-sided penalty on rolling past one turn ([`RollLimit`]) once the roll reference is
    /// past 270°, in the plan, weight per 20 ms step, 1/rad² (0: none; the default — in the plan
    /// it makes the solve land in other minima, some that never turn).
    pub roll_limit_weight: f64,
    /// The same in the MPC's cost, weight per 20 ms step, 1/rad² (default 10³).
    pub mpc_roll_limit_weight: f64,
    /// Roll past one turn free of that penalty, rad.
    pub roll_limit_margin_rad: f64,
}

impl Default for FlipSetup {
    fn default() -> Self {
        let mut q = ErrorState::zeros();
        // Position: x (along the roll axis) 10, y (the roll's plane) 10⁴, z 1 — the height
        // is left free while climbing and rolling and held in the recovery.
        q.fixed_rows_mut::<3>(0).copy_from(&Vec3::new(10.0, 1e4, 1.0));
        q.fixed_rows_mut::<3>(3).copy_from(&Vec3::repeat(1.0));
        q.fixed_rows_mut::<3>(6).copy_from(&Vec3::repeat(20.0));
        q.fixed_rows_mut::<3>(9).copy_from(&Vec3::repeat(0.2));
        let mut qf = ErrorState::zeros();
        qf.fixed_rows_mut::<3>(0).copy_from(&Vec3::repeat(50.0));
        qf.fixed_rows_mut::<3>(3).copy_from(&Vec3::repeat(20.0));
        qf.fixed_rows_mut::<3>(6).copy_from(&Vec3::repeat(200.0));
        qf.fixed_rows_mut::<3>(9).copy_from(&Vec3::repeat(20.0));
        // During the roll: off-axis attitude errors (pitch, yaw) ×10 — the roll is about body x
        // and nothing else (without this a large lateral weight can find a pitch flip).
        let mut roll_q_scale = ErrorState::repeat(1.0);
        roll_q_scale[7] = 10.0;
        roll_q_scale[8] = 10.0;
        // Recovery: height ×20, velocity ×100, attitude ×300 and rates ×1000: stop the rotation
        // at 360°, upright, and the motion with it. Weak rate weights let the plan brake late and
        // swing past 360° (×20 each: 7.8° of over-rotation in the plan itself); the heavy rate
        // weight brakes early. Without the velocity weight the plan ends its recovery still
        // drifting sideways at 0.2–0.4 m/s (from the braking about 270°–360°, where the thrust
        // pushes sideways) and bouncing vertically, 0.44 s from 360° to back in hover; with it
        // 0.26 s. Chosen by Monte-Carlo batches (`rotorsim batch` and examples/flip_tradeoff).
        let mut recovery_q_scale = ErrorState::repeat(1.0);
        recovery_q_scale[2] = 20.0;
        for i in 3..6 {
            recovery_q_scale[i] = 100.0;
        }
        for i in 6..9 {
            recovery_q_scale[i] = 300.0;
        }
        for i in 9..12 {
            recovery_q_scale[i] = 1000.0;
        }
        FlipSetup {
            dt_s: 0.02,
            climb_s: 0.45,
            flip_s: 1.2,
            recovery_s: 0.4,
            start_p_w: Vec3::new(0.0, 0.0, 5.0),
            q,
            q_terminal: qf,
            r: 1e-6,
            climb_q_scale: ErrorState::repeat(1.0),
            roll_q_scale,
            recovery_q_scale,
            continuation_steps: 3,
            continuation_ratio: 300.0,
            from_s: 0.0,
            mpc_q: ErrorState::from_column_slice(&MPC_Q),
            mpc_q_terminal: ErrorState::from_column_slice(&MPC_Q_TERMINAL),
            // The room the flip may use without penalty: 0.2 m below the start, 0.85 m above,
            // 0.03 m sideways — inside the acceptance limits (loss 0.3, climb 1.0, deviation
            // 0.15 m) by some of what the closed loop adds (README: the trade-off). The plan
            // cannot stay inside all three: it ends up 0.23 m low, 0.90 m high and 0.10 m aside.
            height_band_m: [-0.2, 0.85],
            lateral_band_m: 0.03,
            band_weight: 1e4,
            mpc_band_weight: 1e3,
            // The MPC brakes the roll in time: past 363° each step costs 10³ per rad² beyond
            // (the tracking weights alone cost a 10° over-rotation 0.6, an undershoot alike);
            // the 3° free leave room for the report's 360° to be passed. The plan itself is
            // left as it is (a penalty there moves its solve into other minima).
            roll_limit_weight: 0.0,
            mpc_roll_limit_weight: 1e3,
            roll_limit_margin_rad: 3f64.to_radians(),
        }
    }
}

impl FlipSetup {
    /// The gentle flip (the default before the position band): a 0.6 s pre-climb, a 1.1 s roll
    /// and a 0.6 s recovery with no position band — the height left free, so it climbs as much
    /// as the ballistic arc needs (1.66 m on the reference quad, 0.91 m on the x500, whose
    /// thrust/weight is 1.69 against 3.25). With little thrust to spare the longer pre-climb is
    /// the more robust to a heavy or weak vehicle; the flip executor flies it where its plan stays
    /// within the limits and the banded [`FlipSetup::default`] elsewhere.
    pub fn gentle() -> Self {
        FlipSetup {
            climb_s: 0.6,
            flip_s: 1.1,
            recovery_s: 0.6,
            band_weight: 0.0,
            mpc_band_weight: 0.0,
            ..FlipSetup::default()
        }
    }
}

/// The pieces of a flip problem.
#[derive(Debug, Clone)]
pub struct FlipProblem {
    /// The controller's model of the vehicle at the setup's step.
    pub model: QuadModel,
    /// The state the plan starts from (hover at the start, or the state a re-plan starts at).
    pub x0: QuadState,
    /// The final cost: the flip reference with the setup's weights and band.
    pub cost: TrackingCost,
    /// Steps N from `x0` to the end of the recovery.
    pub horizon: usize,
    /// Controls of the tracking law flown on the model (the warm start).
    pub warm_start: Vec<Control>,
    /// The continuation's costs, solved in order before `cost`.
    pub continuation: Vec<TrackingCost>,
}

impl FlipProblem {
    /// Solve from `x0`: the warm start, then each continuation cost, then `cost`. The report is
    /// the last solve's with the iterations of all of them.
    pub fn solve(&self, solver: &mut Ilqr, x0: &QuadState) -> Result<SolveReport, IlqrError> {
        solver.set_controls(&self.warm_start)?;
        let mut iterations = 0;
        for c in &self.continuation {
            iterations += solver.solve(x0, c)?.iterations;
        }
        let mut r = solver.solve(x0, &self.cost)?;
        r.iterations += iterations;
        Ok(r)
    }
}

impl FlipSetup {
    /// N = (climb + flip + recovery − from)/dt, rounded.
    pub fn horizon(&self) -> usize {
        ((self.total_s() - self.from_s) / self.dt_s).round() as usize
    }

    /// The whole flip, pre-climb + roll + recovery, s.
    pub fn total_s(&self) -> f64 {
        self.climb_s + self.flip_s + self.recovery_s
    }

    /// Roll reference (φ, φ̇, φ̈) at time t (rad, rad/s, rad/s²): constant acceleration
    /// ±4·2π/T² in the two halves of the flip, at rest before and after.
    pub fn roll_reference(&self, t: f64) -> (f64, f64, f64) {
        let tf = self.flip_s;
        let s = t - self.climb_s;
        let a = 4.0 * TAU / (tf * tf);
        if s <= 0.0 {
            (0.0, 0.0, 0.0)
        } else if s < 0.5 * tf {
            (0.5 * a * s * s, a * s, a)
        } else if s < tf {
            let r = tf - s;
            (TAU - 0.5 * a * r * r, a * r, -a)
        } else {
            (TAU, 0.0, 0.0)
        }
    }

    /// Which segment stage time t is in: 0 climb, 1 roll, 2 recovery.
    fn segment(&self, t: f64) -> usize {
        if t < self.climb_s {
            0
        } else if t < self.climb_s + self.flip_s {
            1
        } else {
            2
        }
    }

    fn check(&self) -> Result<(), IlqrError> {
        let ok = |x: f64| x.is_finite() && x >= 0.0;
        if !(self.dt_s > 0.0 && self.dt_s.is_finite() && ok(self.climb_s) && self.flip_s > 0.0 && ok(self.recovery_s)) {
            return Err(IlqrError::BadSettings("flip durations"));
        }
        if !(ok(self.from_s) && self.from_s < self.total_s()) {
            return Err(IlqrError::BadSettings("from_s: must be in [0, the flip's duration)"));
        }
        let [below, above] = self.height_band_m;
        if !(below <= 0.0
            && above >= 0.0
            && ok(self.lateral_band_m)
            && ok(self.band_weight)
            && ok(self.mpc_band_weight)
            && ok(self.roll_limit_weight)
            && ok(self.mpc_roll_limit_weight)
            && ok(self.roll_limit_margin_rad))
        {
            return Err(IlqrError::BadSettings("position band"));
        }
        if !self.start_p_w.iter().all(|x| x.is_finite()) {
            return Err(IlqrError::BadSettings("start_p_w"));
        }
        if self.horizon() == 0 {
            return Err(IlqrError::ZeroHorizon);
        }
        if self.horizon() > MAX_FLIP_HORIZON {
            return Err(IlqrError::BadSettings("flip horizon: more than 100 000 steps"));
        }
        Ok(())
    }

    /// The problem for `vehicle` under gravity `gravity` (m/s²).
    pub fn build(&self, vehicle: &VehicleModel, gravity: f64) -> Result<FlipProblem, IlqrError> {
        self.check()?;
        let model = QuadModel::from_vehicle(vehicle, gravity, self.dt_s)?;
        self.build_with_model(model)
    }

    /// The problem on a given controller model (its dt is replaced by `dt_s`).
    pub fn build_with_model(&self, model: QuadModel) -> Result<FlipProblem, IlqrError> {
        self.check()?;
        let model = model.with_dt(self.dt_s)?;
        let n = self.horizon();
        let alloc = Allocator::new(&model).ok_or(IlqrError::BadSettings("allocation is singular"))?;
        let weight = model.mass_kg() * model.gravity_w().norm();
        let inertia = *model.inertia_b();
        let hover = model.hover_control();
        // Stage k is at t = from + k dt on the flip's timeline.
        let reference = |t: f64| -> (QuadState, Vec3) {
            let (phi, rate, acc) = self.roll_reference(self.from_s + t);
            let x = QuadState {
                p_w: self.start_p_w,
                v_w: Vec3::zeros(),
                q_wb: so3::exp(&Vec3::new(phi, 0.0, 0.0)),
                omega_b: Vec3::new(rate, 0.0, 0.0),
                rotor_speed: hover,
            };
            (x, Vec3::new(acc, 0.0, 0.0))
        };
        // Control reference: the reference's inverse dynamics (roll torque I φ̈ at hover thrust),
        // sampled mid-step.
        let u_ref: Vec<Control> = (0..n)
            .map(|k| {
                let (_, acc) = reference((k as f64 + 0.5) * self.dt_s);
                alloc.speeds(weight, &(inertia * acc))
            })
            .collect();
        let mut states: Vec<QuadState> = (0..=n).map(|k| reference(k as f64 * self.dt_s).0).collect();
        for (x, u) in states.iter_mut().zip(u_ref.iter()) {
            x.rotor_speed = *u;
        }
        // Warm start: the controls of a simple attitude/position tracking law flown on the model
        // (so the initial rollout already follows the reference and the attitude errors stay
        // well below π, where the manifold cost would point the short way back).
        let x0 = model.hover_state(self.start_p_w);
        let mut x = x0;
        let mut warm_start = Vec::with_capacity(n);
        for k in 0..n {
            let (r, acc) = reference(k as f64 * self.dt_s);
            let e = so3::log(&(r.q_wb.inverse() * x.q_wb));
            let alpha = acc - e * GUESS_KP_ATT - (x.omega_b - r.omega_b) * GUESS_KD_ATT;
            let torque = inertia * alpha + x.omega_b.cross(&(inertia * x.omega_b));
            let a_des = -model.gravity_w() + (r.p_w - x.p_w) * GUESS_KP_POS - x.v_w * GUESS_KD_POS;
            let thrust = model.mass_kg() * a_des.dot(&(x.q_wb * Vec3::z())).max(0.0);
            let u = alloc.speeds(thrust, &torque);
            warm_start.push(u);
            x = model.step(&x, &u);
        }
        let scale = self.dt_s / WEIGHT_STEP_S;
        let weights = TrackingWeights {
            q: self.q * scale,
            r: Control::repeat(self.r * scale),
            q_terminal: self.q_terminal,
        };
        let scales: Vec<ErrorState> = (0..=n)
            .map(|k| match self.segment(self.from_s + k as f64 * self.dt_s) {
                0 => self.climb_q_scale,
                1 => self.roll_q_scale,
                _ => self.recovery_q_scale,
            })
            .collect();
        let cost = TrackingCost::new(states, u_ref, weights)?
            .with_stage_scale(scales)?
            .with_position_band(self.position_band(self.band_weight * scale))?
            .with_roll_limit(self.roll_limit(self.roll_limit_weight * scale))?;
        let steps = self.continuation_steps;
        let continuation = (0..steps)
            .map(|i| {
                let f = self
                    .continuation_ratio
                    .max(1.0)
                    .powf(-((steps - i) as f64) / steps as f64);
                let mut w = weights;
                w.q[0] *= f;
                w.q[1] *= f;
                let mut c = cost.clone();
                c.set_weights(w)?;
                Ok(c)
            })
            .collect::<Result<Vec<_>, IlqrError>>()?;
        Ok(FlipProblem {
            x0,
            model,
            cost,
            horizon: n,
            warm_start,
            continuation,
        })
    }

    /// Build, solve from the tracking-law warm start and report.
    pub fn plan(&self, vehicle: &VehicleModel, gravity: f64, settings: IlqrSettings) -> Result<FlipPlan, IlqrError> {
        let p = self.build(vehicle, gravity)?;
        let mut solver = Ilqr::new(p.model.clone(), p.horizon, settings)?;
        let report = p.solve(&mut solver, &p.x0)?;
        Ok(FlipPlan::evaluate(&solver, &p, report))
    }
}

impl FlipSetup {
    /// The MPC's cost for flying a plan (`states` x₀ … x_N, `controls` u₀ … u_{N−1}): track the
    /// plan itself, and past its end hover (`hover`) at rest, upright, where it ended. Weights per 20 ms
    /// (`mpc_q`, `mpc_q_terminal`, by default [`MPC_Q`], [`MPC_Q_TERMINAL`]): y (the roll's plane) firmly, x (along the roll axis) and
    /// the height moderately, and the x velocity firmly — a gust along the roll axis, or a start
    /// velocity the estimator got wrong, otherwise drifts on through the saturated roll (weights
    /// chosen on 5 × 100 Monte-Carlo runs: with the odometry frame, x / vx 10 / 3 → 50 / 100 took
    /// 94.4 % to 96.8 %). The executor flies the flip in an odometry frame (`ilqr_flip`), so GPS
    /// position corrections are not chased. The plan's own stiff lateral weight would still make
    /// the vehicle chase velocity noise, and could move a re-solve to another local optimum.
    pub fn tracking_cost(
        &self,
        states: &[QuadState],
        controls: &[Control],
        hover: Control,
    ) -> Result<TrackingCost, IlqrError> {
        let Some(last) = states.last() else {
            return Err(IlqrError::ZeroHorizon);
        };
        let mut states = states.to_vec();
        let mut controls = controls.to_vec();
        states.push(QuadState {
            p_w: last.p_w,
            v_w: Vec3::zeros(),
            q_wb: Quat::identity(),
            omega_b: Vec3::zeros(),
            rotor_speed: hover,
        });
        controls.push(hover);
        let scale = self.dt_s / WEIGHT_STEP_S;
        let weights = TrackingWeights {
            q: self.mpc_q * scale,
            r: Control::repeat(self.r * scale),
            q_terminal: self.mpc_q_terminal,
        };
        Ok(TrackingCost::new(states, controls, weights)?
            .with_position_band(self.position_band(self.mpc_band_weight * scale))?
            .with_roll_limit(self.roll_limit(self.mpc_roll_limit_weight * scale))?)
    }

    /// The penalty on rolling past one turn with weight `weight` per step (None for 0), from the
    /// first stage of this problem whose roll reference is past 270°.
    fn roll_limit(&self, weight: f64) -> Option<RollLimit> {
        let from_index = (0..=self.horizon())
            .find(|k| self.roll_reference(self.from_s + *k as f64 * self.dt_s).0 >= 0.75 * TAU)
            .unwrap_or(0);
        (weight > 0.0).then_some(RollLimit {
            upright_wb: Quat::identity(),
            from_index,
            margin_rad: self.roll_limit_margin_rad,
            weight,
        })
    }

    /// The position band about `start_p_w` with weight `weight` per step (None for 0).
    fn position_band(&self, weight: f64) -> Option<PositionBand> {
        (weight > 0.0).then_some(PositionBand {
            center_w: self.start_p_w,
            below_m: self.height_band_m[0],
            above_m: self.height_band_m[1],
            radius_m: self.lateral_band_m,
            weight,
        })
    }
}

/// MPC stage weights on the deviation from the plan per 20 ms step, [δp, δv, δθ, δω, δw].
pub const MPC_Q: [f64; 16] = [
    50.0, 300.0, 30.0, 100.0, 30.0, 1.0, 20.0, 20.0, 20.0, 0.2, 0.2, 0.2, 0.0, 0.0, 0.0, 0.0,
];
/// MPC terminal weights (the window's last stage), [δp, δv, δθ, δω, δw].
pub const MPC_Q_TERMINAL: [f64; 16] = [
    50.0, 50.0, 50.0, 20.0, 20.0, 20.0, 200.0, 200.0, 200.0, 20.0, 20.0, 20.0, 0.0, 0.0, 0.0, 0.0,
];

/// A planned flip and its figures (open loop on the controller model).
#[derive(Debug, Clone, serde::Serialize)]
pub struct FlipPlan {
    /// The solver's report (iterations of every continuation solve included).
    pub report: SolveReport,
    /// Unwrapped cumulative roll at the end, deg.
    pub total_roll_deg: f64,
    /// Largest unwrapped roll, deg (over-rotation = this − 360).
    pub max_roll_deg: f64,
    /// Tilt (angle of body z from world z) at the end, deg.
    pub final_tilt_deg: f64,
    /// ‖ω‖ at the end, rad/s.
    pub final_rate_rad_s: f64,
    /// ‖v‖ at the end, m/s.
    pub final_speed_m_s: f64,
    /// ‖p_N − p_start‖, m.
    pub final_position_error_m: f64,
    /// Start altitude minus the lowest altitude, m.
    pub altitude_loss_m: f64,
    /// Highest altitude minus start altitude, m.
    pub altitude_gain_m: f64,
    /// Largest horizontal distance from the start, m.
    pub max_horizontal_deviation_m: f64,
    /// Fraction of control components at a bound (within 1 rad/s).
    pub saturated_fraction: f64,
    /// Smallest command, rad/s.
    pub min_command_rad_s: f64,
    /// Largest command, rad/s.
    pub max_command_rad_s: f64,
    /// Peak ‖ω‖, rad/s.
    pub peak_rate_rad_s: f64,
    /// The planned states x₀ … x_N (not serialised).
    #[serde(skip)]
    pub states: Vec<QuadState>,
    /// The planned controls u₀ … u_{N−1}, rad/s (not serialised).
    #[serde(skip)]
    pub controls: Vec<Control>,
}

impl FlipPlan {
    fn evaluate(solver: &Ilqr, p: &FlipProblem, report: SolveReport) -> FlipPlan {
        let xs = solver.states();
        let us = solver.controls();
        let roll = attitude::cumulative_roll(xs.iter().map(|x| &x.q_wb));
        let last = xs[xs.len() - 1];
        let z0 = p.x0.p_w.z;
        let (lo, hi) = solver.control_bounds();
        let sat = us
            .iter()
            .flat_map(|u| (0..4).map(move |i| (u[i], i)))
            .filter(|(v, i)| *v <= lo[*i] + 1.0 || *v >= hi[*i] - 1.0)
            .count();
        FlipPlan {
            report,
            total_roll_deg: roll.last().copied().unwrap_or(0.0).to_degrees(),
            max_roll_deg: roll.iter().copied().fold(f64::NEG_INFINITY, f64::max).to_degrees(),
            final_tilt_deg: attitude::tilt(&last.q_wb).to_degrees(),
            final_rate_rad_s: last.omega_b.norm(),
            final_speed_m_s: last.v_w.norm(),
            final_position_error_m: (last.p_w - p.x0.p_w).norm(),
            altitude_loss_m: (z0 - xs.iter().map(|x| x.p_w.z).fold(f64::INFINITY, f64::min)).max(0.0),
            altitude_gain_m: (xs.iter().map(|x| x.p_w.z).fold(f64::NEG_INFINITY, f64::max) - z0).max(0.0),
            max_horizontal_deviation_m: xs.iter().map(|x| (x.p_w - p.x0.p_w).xy().norm()).fold(0.0, f64::max),
            saturated_fraction: sat as f64 / (4 * us.len()) as f64,
            min_command_rad_s: us.iter().flat_map(|u| u.iter().copied()).fold(f64::INFINITY, f64::min),
            max_command_rad_s: us
                .iter()
                .flat_map(|u| u.iter().copied())
                .fold(f64::NEG_INFINITY, f64::max),
            peak_rate_rad_s: xs.iter().map(|x| x.omega_b.norm()).fold(0.0, f64::max),
            states: xs.to_vec(),
            controls: us.to_vec(),
        }
    }
}

/// Longest flip problem accepted, steps (a typo in a duration should not allocate gigabytes).
const MAX_FLIP_HORIZON: usize = 100_000;
/// Step length the flip weights are given for, s.
const WEIGHT_STEP_S: f64 = 0.02;
/// Gains of the warm-start tracking law: attitude (1/s², 1/s) and position (1/s², 1/s).
const GUESS_KP_ATT: f64 = 100.0;
const GUESS_KD_ATT: f64 = 20.0;
const GUESS_KP_POS: f64 = 4.0;
const GUESS_KD_POS: f64 = 4.0;

/// Thrust and torques → rotor speeds through the inverse of the model's 4×4 map, keeping the
/// torque by shifting collective thrust when a rotor would leave [0, w_max], and scaling the
/// torque down only when no shift fits.
struct Allocator {
    inv: nalgebra::Matrix4<f64>,
    max_sq: Control,
}

impl Allocator {
    fn new(model: &QuadModel) -> Option<Self> {
        let inv = model.thrust_torque_map().try_inverse()?;
        Some(Allocator {
            inv,
            max_sq: model.max_speed().component_mul(model.max_speed()),
        })
    }

    /// Range of collective shifts δ (N) with 0 ≤ σ + δ n ≤ max.
    fn shift_range(&self, sigma: &Control, n: &Control) -> (f64, f64) {
        let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
        for i in 0..4 {
            if n[i].abs() < 1e-300 {
                if sigma[i] < 0.0 || sigma[i] > self.max_sq[i] {
                    return (1.0, -1.0);
                }
                continue;
            }
            let (a, b) = (-sigma[i] / n[i], (self.max_sq[i] - sigma[i]) / n[i]);
            lo = lo.max(a.min(b));
            hi = hi.min(a.max(b));
        }
        (lo, hi)
    }

    fn speeds(&self, thrust: f64, torque: &Vec3) -> Control {
        let n: Control = self.inv.column(0).into_owned();
        let s_t = n * thrust;
        let s_tau: Control = self.inv.fixed_columns::<3>(1) * torque;
        let fit = |g: f64| -> Option<Control> {
            let sigma = s_t + s_tau * g;
            let (lo, hi) = self.shift_range(&sigma, &n);
            (lo <= hi).then(|| sigma + n * 0.0f64.clamp(lo, hi))
        };
        let sigma = fit(1.0).unwrap_or_else(|| {
            let (mut lo, mut hi) = (0.0, 1.0);
            for _ in 0..30 {
                let mid = 0.5 * (lo + hi);
                if fit(mid).is_some() {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            fit(lo).unwrap_or(s_t)
        });
        Control::from_fn(|i, _| sigma[i].clamp(0.0, self.max_sq[i]).sqrt())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn vehicle() -> VehicleModel {
        crate::model::load_vehicle(&std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("models/x_quad.urdf"))
            .expect("bundled model")
    }

    /// A problem from part-way through the flip is the whole flip's tail: the same reference
    /// states, controls and weights, stage for stage.
    #[test]
    fn a_problem_from_part_way_is_the_tail_of_the_whole_flip() {
        let v = vehicle();
        let whole = FlipSetup::default().build(&v, 9.80665).unwrap();
        let skip = 17;
        let from = FlipSetup {
            from_s: skip as f64 * 0.02,
            ..FlipSetup::default()
        };
        let tail = from.build(&v, 9.80665).unwrap();
        assert_eq!(tail.horizon, whole.horizon - skip);
        for k in 0..tail.horizon {
            let (a, b) = (tail.cost.reference_state(k), whole.cost.reference_state(k + skip));
            assert!(a.local(b).norm() < 1e-9, "stage {k}");
            assert!((tail.cost.reference_control(k) - whole.cost.reference_control(k + skip)).norm() < 1e-6);
        }
        assert!(FlipSetup {
            from_s: FlipSetup::default().total_s(),
            ..FlipSetup::default()
        }
        .build(&v, 9.80665)
        .is_err());
    }
}
