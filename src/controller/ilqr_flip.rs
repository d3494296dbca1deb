//! The feedback-driven flip: an iLQR plan (`ilqr::problems::FlipSetup` — pre-climb, a 360° roll
//! on a rest-to-rest reference, recovery to hover, with the lateral drift held small) computed
//! when the flip begins from the estimated state, then flown by model-predictive control: every
//! plan step (20 ms, 50 Hz) the solver shifts its solution one stage, slides the reference with
//! it and re-solves from the current estimate (warm start: a few iterations); between re-solves
//! the time-varying feedback gains track, at the 250 Hz control rate: u = u_k + g K_k (x ⊖ x_k),
//! with g the adaptive gain of SPEC.md §7 during the roll.
//!
//! The MPC's cost tracks the plan itself (its states and controls), not the plan's design
//! reference: the plan's shape (counter-roll, coast with the rotors nearly stopped, braking
//! about upright) comes from a stiff lateral weight that would also make every re-solve's
//! feedback chase estimator noise and could move a re-solve into another local optimum; the
//! tracking weights (`FlipSetup::tracking_cost`) hold y (the roll's plane) firmly, x (along the
//! roll axis) and the height moderately, and the x velocity firmly (else a gust along the roll
//! axis drifts on through the saturated roll).
//!
//! The flip is flown in an odometry frame: its position is the estimate at the start plus the
//! integral of the estimated velocity, not the estimated position. Each GPS fusion moves the
//! estimated position toward the fixes (the EKF can start a flip 10 cm off and correct most of
//! that within the 1.8 s), and a controller tracking the estimated position would fly that
//! correction — real motion, measured as deviation. Integrated velocity is continuous; its error
//! is the velocity error's integral (a few cm over a flip). The mission's hold after the flip
//! takes the estimated position again (REP 105's odom vs map).
//!
//! Plans are warm-started: the flip is planned once from hover when the executor is made (the
//! full solve with its continuation, ~100 iterations); each plan in flight starts from that
//! nominal plan's feedback policy flown on the model from the current state (and, for the
//! re-plan, from the stage reached), and converges in a few iterations (3 and 6 in the default
//! flight) instead of a cold solve inside one control tick. The cold solve is the fallback.
//!
//! Re-plan on an identified model: a plan that brakes with nearly all of the vehicle's authority
//! cannot be followed by a vehicle weaker or heavier than the model (±10 % kf and inertia turn
//! into 10–15° of over-rotation). The plan's pre-climb starts with a small counter-roll;
//! [`RollEffectiveness`] compares the roll rate it produced with the model's prediction, and
//! [`REPLAN_AFTER_S`] into the pre-climb the flip is planned once more from the current state on a
//! model whose inertia is scaled by what was found, with the roll still starting on time.
//!
//! Thrust identified from hover: before the flip the mission tells the executor what the steady
//! hold commanded ([`FlipExecutor::hover_command`], the mean ω² under the cascade's integral
//! action); a vehicle heavier or weaker than the model needs more. Every plan is made on the
//! model with its rotor constants scaled by the model's hover ω² over the measured one (mass and
//! kf mismatch look alike to thrust), and the MPC's rotor-speed state starts at the measured
//! hover speed; the roll effectiveness is then identified against that model, so the re-plan's
//! inertia correction carries the rest. (On 40 Monte-Carlo runs, seed 101: altitude loss p95
//! 0.48 → 0.29 m.)
//!
//! Braking the roll in time: the MPC's cost adds a one-sided penalty on rolling more than 3°
//! past one turn (`FlipSetup::mpc_roll_limit_weight`, [`super::ilqr::RollLimit`]) once the roll
//! reference is past 270°. Tracking the plan alone weights over- and under-rotation alike and
//! lightly, so a vehicle that carries more rate into the braking than planned swung on past the
//! plan's 366°; the limit counts 370°. (Monte-Carlo, 4 × 60 runs: over-rotation failures
//! 7 / 13 / 24 / 16 → 0 / 0 / 7 / 0.)
//!
//! An MPC re-solve that finds a second turn is discarded: the previous solution, shifted, is
//! flown on with its feedback and the next stage re-solves from the state then (the executor
//! hands over only if the previous solution turns twice too).
//!
//! The rotation is complete (the mission moves on to recovery) on feedback — the unwrapped
//! cumulative roll within 10° of 2π — never on the clock; the executor keeps flying its plan's
//! recovery segment until the plan ends.

use super::cascade::FlightState;
use super::effectiveness::RollEffectiveness;
use super::flip::{adaptive_gain, FlipExecutor, FlipStep};
use super::ilqr::problems::FlipSetup;
use super::ilqr::{Ilqr, IlqrError, IlqrSettings, TrackingCost};
use super::model::{Control, QuadModel, QuadState};
use crate::math::attitude::RollCounter;
use crate::math::Vec3;
use crate::model::VehicleModel;

/// The thrust ratio identified from hover is held to this range (a larger discrepancy is not a
/// parameter error).
const THRUST_RATIO_RANGE: (f64, f64) = (0.7, 1.4);
/// Roll short of 2π at which the rotation counts as complete, rad (10°).
const COMPLETE_MARGIN_RAD: f64 = 0.1745;
/// When the plan is redone on the identified model, s after the flip began (within the pre-climb).
pub const REPLAN_AFTER_S: f64 = 0.3;
/// No re-plan when less of the pre-climb than this remains, s (the default re-plan window's end).
const MIN_CLIMB_LEFT_S: f64 = 0.1;
/// A solution whose cumulative roll (flown so far plus planned) passes this is turning a second
/// time, rad (2π + 30°): a plan like that is refused, and an MPC re-solve that finds one ends
/// the manoeuvre (the cascade levels the vehicle the short way). The tracking cost alone cannot
/// tell 720° from 360° — attitude errors live on the sphere of rotations.
const MAX_ROLL_RAD: f64 = 2.0 * std::f64::consts::PI + std::f64::consts::FRAC_PI_6;

/// What the plan from hover may use of the acceptance limits (altitude loss 0.3 m,
/// climb 1.0 m, deviation 0.15 m) for the gentle flip to be flown, [loss, climb, deviation], m:
/// 0.05 m less each, the room the closed loop needs (estimator noise, mismatch, gusts).
pub const NOMINAL_LIMITS: [f64; 3] = [0.25, 0.95, 0.1];
/// A solution's cumulative roll (flown so far plus planned) may end this far from one turn, rad
/// (30°): the roll must go forward, once.
const TURN_TOLERANCE_RAD: f64 = std::f64::consts::FRAC_PI_6;

/// The largest cumulative roll along `states` relative to the first, rad.
fn planned_roll(states: &[QuadState]) -> f64 {
    roll_extent(states).0
}

/// The largest and the last cumulative roll along `states` relative to the first, rad.
fn roll_extent(states: &[QuadState]) -> (f64, f64) {
    let Some(first) = states.first() else {
        return (0.0, 0.0);
    };
    let mut counter = RollCounter::default();
    counter.reset(&first.q_wb);
    states.iter().skip(1).fold((0.0, 0.0), |(max, _), x| {
        let r = counter.update(&x.q_wb);
        (max.max(r), r)
    })
}

/// A solution from here (`rolled` rad flown already) turns once, forward: it neither turns a
/// second time nor ends short of the turn, backwards or not turning at all (other minima of a
/// cost on attitude alone, which cannot tell 0 from ±2π).
fn turns_once(rolled: f64, states: &[QuadState]) -> bool {
    let (max, last) = roll_extent(states);
    rolled + max <= MAX_ROLL_RAD && (rolled + last - 2.0 * std::f64::consts::PI).abs() <= TURN_TOLERANCE_RAD
}

/// The iLQR flip executor: at the flip's start, a box-constrained iLQR plan of the roll over the
/// controller's model (warm-started by a nominal flip planned from hover at construction); a
/// re-plan [`REPLAN_AFTER_S`] in on the model corrected by the identified roll effectiveness;
/// then an MPC re-solve every plan stage tracking it, in an odometry frame.
pub struct IlqrFlip {
    vehicle: VehicleModel,
    gravity: f64,
    /// The configured flip; `active` is this one at the flip's start position, its pre-climb
    /// shortened after a re-plan.
    setup: FlipSetup,
    active: FlipSetup,
    settings: IlqrSettings,
    solver: Option<Ilqr>,
    cost: Option<TrackingCost>,
    /// Control ticks per plan stage.
    ticks_per_stage: u64,
    ticks: u64,
    start: f64,
    /// Rotor speeds as the controller model expects them (commands through the motor lag).
    rotors: Control,
    lag_alpha: Control,
    rotation_complete: bool,
    /// Position the flip is flown in: the estimate at the start plus the integral of the
    /// estimated velocity since (module docs: GPS position corrections stay out of the flip).
    odometry_p_w: Vec3,
    last_velocity_w: Vec3,
    control_dt: f64,
    effectiveness: RollEffectiveness,
    /// The flip planned once from hover (translation does not matter), as every plan's warm start.
    nominal: Option<Ilqr>,
    replanned: bool,
    /// The re-plan on the identified model happens once, in this window of the flip's timeline
    /// (s since the flip began), as soon as the identification has enough excitation.
    replan_window_s: (f64, f64),
    /// The vehicle as identified before the flip: the model with its rotor constants scaled by
    /// what hovering took ([`FlipExecutor::hover_command`]), and that measured hover speed.
    identified: VehicleModel,
    measured_hover_w2: Option<f64>,
    /// Monotonic clock (ns) for solve-time statistics only; results never depend on it.
    clock: Option<std::sync::Arc<dyn Fn() -> u64 + Send + Sync>>,
}

impl IlqrFlip {
    /// A flip for `vehicle` at control period `control_dt`: the [gentle](FlipSetup::gentle)
    /// flip (its own 1.1 s roll) if its plan from hover stays within [`NOMINAL_LIMITS`], otherwise
    /// the banded [`FlipSetup::default`] with a roll of `flip_s`.
    pub fn new(vehicle: &VehicleModel, gravity: f64, control_dt: f64, flip_s: f64) -> Result<Self, IlqrError> {
        match Self::with_setup(vehicle, gravity, control_dt, FlipSetup::gentle()) {
            Ok(f) if f.nominal_within(&NOMINAL_LIMITS) => Ok(f),
            _ => Self::with_setup(
                vehicle,
                gravity,
                control_dt,
                FlipSetup {
                    flip_s,
                    ..FlipSetup::default()
                },
            ),
        }
    }

    /// The configured flip (its start position is the vehicle's once the flip begins).
    pub fn setup(&self) -> &FlipSetup {
        &self.setup
    }

    /// The plan from hover turns once and keeps its altitude loss, climb and horizontal
    /// deviation within `limits` ([loss, climb, deviation], m).
    fn nominal_within(&self, limits: &[f64; 3]) -> bool {
        let Some(n) = &self.nominal else {
            return false;
        };
        let xs = n.states();
        let p0 = xs[0].p_w;
        let z = |f: fn(f64, f64) -> f64, init: f64| xs.iter().map(|x| x.p_w.z - p0.z).fold(init, f);
        let loss = -z(f64::min, 0.0);
        let climb = z(f64::max, 0.0);
        let deviation = xs.iter().map(|x| (x.p_w - p0).xy().norm()).fold(0.0, f64::max);
        turns_once(0.0, xs) && loss <= limits[0] && climb <= limits[1] && deviation <= limits[2]
    }

    /// The flip `setup` describes (its start position is replaced by the vehicle's when the flip
    /// begins) for `vehicle` at control period `control_dt`; the re-plan window is the default,
    /// [`REPLAN_AFTER_S`] until 0.1 s before the roll.
    pub fn with_setup(
        vehicle: &VehicleModel,
        gravity: f64,
        control_dt: f64,
        setup: FlipSetup,
    ) -> Result<Self, IlqrError> {
        let setup = FlipSetup { from_s: 0.0, ..setup };
        let ticks_per_stage = (setup.dt_s / control_dt).round().max(1.0) as u64;
        let hover = vehicle.hover_speed(gravity);
        let tau: Vec<f64> = vehicle.rotors.iter().map(|r| r.time_constant_up_s).collect();
        let lag_alpha = Control::from_iterator(tau.iter().map(|t| (-control_dt / t).exp()));
        // Plan once from hover: the warm start of the plans made in flight (validates that the
        // problem builds for this vehicle; a solve that fails leaves plans to the cold solve).
        let p = setup.build(vehicle, gravity)?;
        let mut solver = Ilqr::new(p.model.clone(), p.horizon, IlqrSettings::default())?;
        let nominal = p.solve(&mut solver, &p.x0).is_ok().then_some(solver);
        Ok(IlqrFlip {
            vehicle: vehicle.clone(),
            gravity,
            setup,
            settings: IlqrSettings::default(),
            solver: None,
            cost: None,
            ticks_per_stage,
            ticks: 0,
            start: 0.0,
            rotors: Control::repeat(hover),
            lag_alpha,
            rotation_complete: false,
            odometry_p_w: Vec3::zeros(),
            last_velocity_w: Vec3::zeros(),
            control_dt,
            effectiveness: RollEffectiveness::new(QuadModel::from_vehicle(vehicle, gravity, control_dt)?),
            nominal,
            replanned: false,
            replan_window_s: (REPLAN_AFTER_S, setup.climb_s - MIN_CLIMB_LEFT_S),
            identified: vehicle.clone(),
            measured_hover_w2: None,
            active: setup,
            clock: None,
        })
    }

    /// Re-plan on the identified model in this window of the flip (s since it began; the plan
    /// is redone at the first tick in it with enough excitation, or never).
    pub fn with_replan_window(mut self, from_s: f64, until_s: f64) -> Self {
        self.replan_window_s = (from_s, until_s);
        self
    }

    /// Measure solve times with this clock (monotonic ns).
    pub fn with_clock(mut self, clock: std::sync::Arc<dyn Fn() -> u64 + Send + Sync>) -> Self {
        self.clock = Some(clock);
        self
    }

    fn state(&self, s: &FlightState) -> QuadState {
        QuadState {
            p_w: self.odometry_p_w,
            v_w: s.velocity_w,
            q_wb: s.q_wb,
            omega_b: s.omega_b,
            rotor_speed: self.rotors,
        }
    }

    /// Nothing (more) to fly: the mission moves on and the cascade takes over at once.
    fn handover(&self) -> FlipStep {
        FlipStep {
            speeds: vec![self.vehicle.hover_speed(self.gravity); 4],
            saturated: false,
            rotation_complete: true,
            done: true,
            adaptive_gain: 0.0,
            solve_time_us: 0.0,
            iterations: 0,
        }
    }

    /// Controls for `n` stages from `x0`: the nominal plan's feedback policy (its last `n` stages)
    /// flown on `model`, with the plan's start `start_p_w` in place of the nominal's.
    fn warm_start(&self, model: &QuadModel, x0: &QuadState, start_p_w: Vec3, n: usize) -> Vec<Control> {
        let Some(nominal) = &self.nominal else {
            return Vec::new();
        };
        let Some(first) = nominal.horizon().checked_sub(n) else {
            return Vec::new();
        };
        nominal.policy_rollout(model, x0, &(start_p_w - self.setup.start_p_w), first, n)
    }

    /// Plan `self.active` from `s` on `vehicle` (`rolled` rad of the roll flown already) and make
    /// its tracking cost; on failure there is no plan and the executor hands over at once.
    fn plan(&mut self, s: &FlightState, vehicle: &VehicleModel, rolled: f64) {
        let setup = self.active;
        let built = setup.build(vehicle, self.gravity).and_then(|p| {
            let mut solver = Ilqr::new(p.model.clone(), p.horizon, self.settings)?;
            let x0 = QuadState {
                rotor_speed: self.rotors,
                ..self.state(s)
            };
            // The nominal flip's policy flown from here (the stages already flown dropped) starts
            // the solve in the basin of a plain roll; the full continuation solve is the fallback.
            let warm = self.warm_start(&p.model, &x0, setup.start_p_w, p.horizon);
            let warm_ok = warm.len() == p.horizon
                && solver.set_controls(&warm).is_ok()
                && solver.solve(&x0, &p.cost).is_ok()
                && turns_once(rolled, solver.states());
            if !warm_ok {
                p.solve(&mut solver, &x0)?;
            }
            if !turns_once(rolled, solver.states()) {
                return Err(IlqrError::BadSettings("the flip plan does not turn once, forward"));
            }
            let cost = setup.tracking_cost(solver.states(), solver.controls(), p.model.hover_control())?;
            Ok((solver, cost))
        });
        (self.solver, self.cost) = match built {
            Ok((solver, cost)) => (Some(solver), Some(cost)),
            Err(_) => (None, None),
        };
    }

    /// Once, in the re-plan window and with enough excitation: plan again from `s` on the model
    /// corrected by the identified roll effectiveness, on the same timeline (the roll starts and
    /// ends when it would have).
    fn replan_if_identified(&mut self, s: &FlightState, t: f64, rolled: f64) {
        let elapsed = t - self.start;
        let (from, until) = self.replan_window_s;
        if self.replanned || elapsed < from - 1e-9 || elapsed > until + 1e-9 {
            return;
        }
        let Some(eff) = self.effectiveness.estimate() else {
            return;
        };
        self.replanned = true;
        let mut corrected = self.identified.clone();
        corrected.inertia_b /= eff;
        let previous = (self.active, self.solver.take(), self.cost.take());
        // The new plan starts now on the flip's timeline.
        self.active = FlipSetup {
            from_s: elapsed,
            ..self.active
        };
        if self.active.from_s >= self.active.total_s() - self.active.dt_s {
            (self.active, self.solver, self.cost) = previous;
            return;
        }
        self.plan(s, &corrected, rolled);
        if self.solver.is_none() {
            // No acceptable plan on the corrected model: keep flying the first one.
            (self.active, self.solver, self.cost) = previous;
            return;
        }
        self.ticks = 0;
    }
}

impl FlipExecutor for IlqrFlip {
    fn hover_command(&mut self, mean_speed_sq: f64) {
        self.measured_hover_w2 = Some(mean_speed_sq);
    }

    fn begin(&mut self, s: &FlightState, t: f64) {
        // Thrust identified from hover: rotor constants × (model's hover ω² / measured), so the
        // plan knows a heavy or weak vehicle before it flies (mass and kf mismatch look alike to
        // thrust; the roll effectiveness found in the pre-climb then corrects the inertia).
        let nominal_w2 = self.vehicle.hover_speed(self.gravity).powi(2);
        let ratio = self
            .measured_hover_w2
            .filter(|w2| w2.is_finite() && *w2 > 0.0)
            .map_or(1.0, |w2| {
                (nominal_w2 / w2).clamp(THRUST_RATIO_RANGE.0, THRUST_RATIO_RANGE.1)
            });
        self.identified = self.vehicle.clone();
        for r in &mut self.identified.rotors {
            r.motor_constant *= ratio;
        }
        let hover = self.identified.hover_speed(self.gravity);
        self.rotors = Control::repeat(hover);
        if let Ok(m) = QuadModel::from_vehicle(&self.identified, self.gravity, self.control_dt) {
            self.effectiveness = RollEffectiveness::new(m);
        }
        self.start = t;
        self.ticks = 0;
        self.rotation_complete = false;
        self.replanned = false;
        self.effectiveness.reset();
        self.odometry_p_w = s.position_w;
        self.last_velocity_w = s.velocity_w;
        self.active = FlipSetup {
            start_p_w: s.position_w,
            ..self.setup
        };
        let vehicle = self.identified.clone();
        self.plan(s, &vehicle, 0.0);
    }

    fn step(&mut self, s: &FlightState, t: f64, rolled: f64) -> FlipStep {
        self.odometry_p_w += (self.last_velocity_w + s.velocity_w) * (0.5 * self.control_dt);
        self.last_velocity_w = s.velocity_w;
        self.replan_if_identified(s, t, rolled);
        let x = self.state(s);
        let stage = self.ticks / self.ticks_per_stage;
        let mut solve_time_us = 0.0;
        let mut iterations = 0;
        let (Some(solver), Some(cost)) = (self.solver.as_mut(), self.cost.as_mut()) else {
            // No plan (the problem failed to build or solve, or the MPC found a second turn).
            return self.handover();
        };
        if self.ticks > 0 && self.ticks.is_multiple_of(self.ticks_per_stage) {
            // Receding horizon: one stage flown, slide and re-solve from the estimate.
            solver.shift(1);
            cost.set_offset(stage as usize);
            let previous = solver.clone();
            let t0 = self.clock.as_ref().map_or(0, |c| c());
            if let Ok(r) = solver.solve(&x, cost) {
                iterations = r.iterations as u32;
            }
            solve_time_us = (self.clock.as_ref().map_or(0, |c| c()).saturating_sub(t0)) as f64 / 1e3;
            if !turns_once(rolled, solver.states()) {
                // The re-solve found another turn (a second one, backwards, or none): fly on the
                // previous solution (shifted, its feedback from here) and re-solve from the next
                // stage, rather than hand over.
                *solver = previous;
                if rolled + planned_roll(solver.states()) > MAX_ROLL_RAD {
                    self.solver = None;
                    self.cost = None;
                    return self.handover();
                }
            }
        }
        let u_nominal = solver.controls()[0];
        let u_policy = solver.control_at(0, &x);
        let in_roll = t - self.start >= self.active.climb_s && !self.rotation_complete;
        let gain = if in_roll {
            adaptive_gain(1.0, t - self.start - self.active.climb_s, self.active.flip_s, rolled)
        } else {
            1.0
        };
        let (lo, hi) = solver.control_bounds();
        let mut u = u_nominal + (u_policy - u_nominal) * gain;
        let mut saturated = false;
        for i in 0..4 {
            if u[i] <= lo[i] || u[i] >= hi[i] {
                saturated = true;
            }
            u[i] = u[i].clamp(lo[i], hi[i]);
        }
        self.effectiveness.update(&x, &u);
        for i in 0..4 {
            self.rotors[i] = u[i] + (self.rotors[i] - u[i]) * self.lag_alpha[i];
        }
        self.ticks += 1;
        if rolled >= 2.0 * std::f64::consts::PI - COMPLETE_MARGIN_RAD {
            self.rotation_complete = true;
        }
        let plan_over = stage as usize + 1 >= solver.horizon();
        FlipStep {
            speeds: u.iter().copied().collect(),
            saturated,
            rotation_complete: self.rotation_complete,
            done: plan_over,
            adaptive_gain: gain,
            solve_time_us,
            iterations,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Quat;

    fn vehicle() -> VehicleModel {
        crate::model::load_vehicle(&std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("models/x_quad.urdf"))
            .expect("bundled model")
    }

    fn rolling(total_rad: f64, steps: usize) -> Vec<QuadState> {
        (0..=steps)
            .map(|k| {
                let q = Quat::from_axis_angle(&Vec3::x_axis(), total_rad * k as f64 / steps as f64);
                QuadState {
                    q_wb: q,
                    ..QuadState::at_rest(Vec3::zeros(), 0.0)
                }
            })
            .collect()
    }

    /// The guard against a second turn needs the unwrapped roll, which attitude (a point on the
    /// sphere of rotations) cannot give: 720° and 0° are the same attitude.
    #[test]
    fn planned_roll_unwraps_a_second_turn() {
        let one = planned_roll(&rolling(2.0 * std::f64::consts::PI, 60));
        let two = planned_roll(&rolling(4.0 * std::f64::consts::PI, 120));
        assert!((one - 2.0 * std::f64::consts::PI).abs() < 1e-9, "{one}");
        assert!((two - 4.0 * std::f64::consts::PI).abs() < 1e-9, "{two}");
        assert!(one < MAX_ROLL_RAD && two > MAX_ROLL_RAD);
        assert_eq!(planned_roll(&[]), 0.0);
    }

    /// A plan or re-solve must turn once, forward: not backwards, not a second time, not stay
    /// put (each the same attitude at the end); from part-way through, what is left counts.
    #[test]
    fn only_a_solution_that_turns_once_forward_is_flown() {
        let turn = 2.0 * std::f64::consts::PI;
        assert!(turns_once(0.0, &rolling(turn, 60)));
        assert!(!turns_once(0.0, &rolling(-turn, 60)), "backwards");
        assert!(!turns_once(0.0, &rolling(0.0, 60)), "no turn");
        assert!(!turns_once(0.0, &rolling(2.0 * turn, 120)), "twice");
        assert!(turns_once(0.5 * turn, &rolling(0.5 * turn, 30)), "the second half");
        assert!(!turns_once(0.5 * turn, &rolling(-0.5 * turn, 30)), "back the short way");
    }

    /// The reference quad's gentle flip climbs 1.7 m: it flies the banded one; the x500's stays
    /// within the limits (it climbs 0.9 m): it flies the gentle one.
    #[test]
    fn the_gentle_flip_is_flown_where_its_plan_stays_within_the_limits() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("models");
        let g = 9.80665;
        let quad = IlqrFlip::new(&vehicle(), g, 0.004, 1.2).unwrap();
        assert_eq!(quad.setup().band_weight, FlipSetup::default().band_weight);
        assert!(quad.nominal_within(&NOMINAL_LIMITS));
        let x500 = crate::model::load_vehicle(&dir.join("x500.urdf")).unwrap();
        let x500 = IlqrFlip::new(&x500, g, 0.004, 1.2).unwrap();
        assert_eq!(x500.setup().climb_s, FlipSetup::gentle().climb_s);
        assert_eq!(x500.setup().band_weight, 0.0);
    }

    /// Flies the first 0.3 s of a flip on the controller's own model as the vehicle; from 0.1 s
    /// on the reported position is `shift` off (what a GPS fusion does to the estimate).
    fn commands_with_position_shift(shift: Vec3) -> Vec<Vec<f64>> {
        let vehicle = vehicle();
        let dt = 0.004;
        let truth = QuadModel::from_vehicle(&vehicle, 9.80665, dt).unwrap();
        let mut flip = IlqrFlip::new(&vehicle, 9.80665, dt, 1.1).unwrap();
        let mut x = truth.hover_state(Vec3::new(0.0, 0.0, 6.0));
        let reported = |x: &QuadState, k: usize| FlightState {
            position_w: x.p_w + if k >= 25 { shift } else { Vec3::zeros() },
            velocity_w: x.v_w,
            q_wb: x.q_wb,
            omega_b: x.omega_b,
        };
        flip.begin(&reported(&x, 0), 0.0);
        let mut counter = RollCounter::default();
        counter.reset(&x.q_wb);
        (0..75)
            .map(|k| {
                let step = flip.step(&reported(&x, k), k as f64 * dt, counter.update(&x.q_wb));
                x = truth.step(&x, &Control::from_column_slice(&step.speeds));
                step.speeds
            })
            .collect()
    }

    /// A jump of the estimated position (GPS fusion) changes nothing the flip commands: it is
    /// flown on integrated velocity. Tracking the estimated position, the 10 cm jump would be
    /// chased with the firm lateral weight.
    #[test]
    fn a_jump_of_the_estimated_position_does_not_move_the_flip() {
        let steady = commands_with_position_shift(Vec3::zeros());
        let jumped = commands_with_position_shift(Vec3::new(0.1, -0.1, 0.0));
        assert!(
            steady.iter().flatten().any(|w| (w - steady[0][0]).abs() > 100.0),
            "the flip is under way"
        );
        assert_eq!(steady, jumped);
    }

    /// A vehicle 15 % heavier than the model hovers on 15 % more ω²: the flip is planned on
    /// the model with rotor constants / 1.15, its rotor state at the measured hover speed.
    #[test]
    fn the_flip_is_planned_on_the_thrust_hovering_took() {
        let vehicle = vehicle();
        let g = 9.80665;
        let mut flip = IlqrFlip::new(&vehicle, g, 0.004, 1.1).unwrap();
        let w2 = vehicle.hover_speed(g).powi(2) * 1.15;
        flip.hover_command(w2);
        let hover = FlightState {
            position_w: Vec3::new(0.0, 0.0, 6.0),
            velocity_w: Vec3::zeros(),
            q_wb: Quat::identity(),
            omega_b: Vec3::zeros(),
        };
        flip.begin(&hover, 0.0);
        for (id, nominal) in flip.identified.rotors.iter().zip(&vehicle.rotors) {
            assert!((id.motor_constant * 1.15 / nominal.motor_constant - 1.0).abs() < 1e-12);
        }
        assert!((flip.rotors[0] - w2.sqrt()).abs() < 1e-9, "{}", flip.rotors[0]);
        assert!(flip.solver.is_some(), "a plan on the identified model");
    }

    /// The nominal policy flown from another start (elsewhere, moving, the climb partly flown)
    /// warm-starts a solve that converges in a quarter of the iterations (or fewer) of the solve
    /// from the tracking-law warm start with its continuation, to about the nominal cost; on the
    /// banded flip (its one-sided band penalties are further from the local quadratic model) in
    /// half (76 against 163 iterations from elsewhere).
    #[test]
    fn the_nominal_policy_warm_starts_a_plan_from_another_state_in_a_fraction_of_the_iterations() {
        let vehicle = vehicle();
        for (setup, fewer) in [(FlipSetup::gentle(), 4), (FlipSetup::default(), 2)] {
            let flip = IlqrFlip::with_setup(&vehicle, 9.80665, 0.004, setup).unwrap();
            warm_starts_in_fewer_iterations(&vehicle, &flip, fewer);
        }
    }

    fn warm_starts_in_fewer_iterations(vehicle: &VehicleModel, flip: &IlqrFlip, fewer: usize) {
        for (start, dv, climb_flown) in [
            (Vec3::new(3.0, -2.0, 8.0), Vec3::new(0.05, -0.1, 0.0), 0.0),
            (Vec3::zeros(), Vec3::zeros(), 0.3),
        ] {
            let setup = FlipSetup {
                start_p_w: start,
                from_s: climb_flown,
                ..flip.setup
            };
            let p = setup.build(vehicle, 9.80665).unwrap();
            // Where the vehicle is when this plan is made: at rest, or having flown the nominal's
            // first stages.
            let nominal = flip.nominal.as_ref().expect("the nominal flip solves");
            let skip = nominal.horizon() - p.horizon;
            let flown = nominal.states()[skip];
            let x0 = QuadState {
                p_w: flown.p_w - flip.setup.start_p_w + start,
                v_w: flown.v_w + dv,
                ..flown
            };
            let warm = flip.warm_start(&p.model, &x0, start, p.horizon);
            assert_eq!(warm.len(), p.horizon);
            let mut solver = Ilqr::new(p.model.clone(), p.horizon, IlqrSettings::default()).unwrap();
            solver.set_controls(&warm).unwrap();
            let r = solver.solve(&x0, &p.cost).unwrap();
            let mut cold = Ilqr::new(p.model.clone(), p.horizon, IlqrSettings::default()).unwrap();
            let c = p.solve(&mut cold, &x0).unwrap();
            assert!(
                fewer * r.iterations <= c.iterations,
                "{} iterations warm, {} cold",
                r.iterations,
                c.iterations
            );
            assert!(
                r.cost < 1.1 * nominal.cost(),
                "J {} vs nominal {}",
                r.cost,
                nominal.cost()
            );
            assert!((planned_roll(solver.states()) - 2.0 * std::f64::consts::PI).abs() < 0.2);
        }
    }
}
