//! `rotorsim batch`: Monte-Carlo runs of a world with seeded variations — mass, inertia and kf
//! mismatch between the flying vehicle and the model the estimator and controller are given,
//! sensor noise seeds, and a gust near the flip — flown by each requested controller on the same
//! variations, in parallel over the cores. Reports success rates and the distribution of every
//! flip metric (hover to hover, [`crate::record::flip`]).
//!
//! What varies is a named [`BatchCondition`] (mismatch range, gust speed, steady wind, the
//! vehicle flown, the limits a flip must stay within); [`standard_conditions`] is the suite of
//! the flip-quality targets (README) that `rotorsim batch --suite` runs for the world's vehicle and the x500. Every run
//! depends only on the batch seed, its index and the condition — never on which thread ran it or
//! when — so a batch can be reproduced run for run elsewhere.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Mutex;

use rand::{Rng, SeedableRng};
use serde::Serialize;

use super::components::{Components, ControllerKind, EstimatorKind};
use super::recorder::RecordPaths;
use super::{run_in_process, run_until_stopped, RunError};
use crate::math::Vec3;
use crate::model::ModelOverrides;
use crate::record::flip::FlipReport;
use crate::world::file::GustProfile;
use crate::world::{EventKind, ScheduledEvent, WorldModel};

/// The acceptance of one flip, on the hover-to-hover figures of [`FlipReport`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FlipLimits {
    /// Largest altitude loss below the flip's start, m ([`FlipReport::altitude_loss_m`]).
    pub altitude_loss_m: f64,
    /// Largest climb above the flip's start, m ([`FlipReport::max_climb_m`]).
    pub climb_m: f64,
    /// Largest horizontal distance from the flip's start, m
    /// ([`FlipReport::max_horizontal_deviation_m`]).
    pub horizontal_deviation_m: f64,
    /// Largest roll past 360°, deg ([`FlipReport::over_rotation_deg`]).
    pub over_rotation_deg: f64,
    /// Longest time from 360° to back in hover, s ([`FlipReport::time_to_restabilise_s`]).
    pub restabilise_s: f64,
}

impl Default for FlipLimits {
    /// The flip's acceptance limits: loss ≤ 0.3 m, climb ≤ 1.0 m, deviation ≤ 0.15 m, over-rotation ≤ 10°,
    /// re-stabilised ≤ 0.5 s after 360°.
    fn default() -> Self {
        FlipLimits {
            altitude_loss_m: 0.3,
            climb_m: 1.0,
            horizontal_deviation_m: 0.15,
            over_rotation_deg: 10.0,
            restabilise_s: 0.5,
        }
    }
}

impl FlipLimits {
    /// Why `f` is not within the limits (empty: it is): the flip's own failure, then every
    /// figure over its limit.
    pub fn violations(&self, f: &FlipReport) -> Vec<String> {
        let mut out: Vec<String> = f.failure.iter().map(|x| x.describe().to_string()).collect();
        let mut over = |name: &str, v: f64, limit: f64| {
            if v.is_nan() || v > limit {
                out.push(format!("{name} {v:.3} > {limit}"));
            }
        };
        over("altitude loss", f.altitude_loss_m, self.altitude_loss_m);
        over("climb", f.max_climb_m, self.climb_m);
        over("deviation", f.max_horizontal_deviation_m, self.horizontal_deviation_m);
        over("over-rotation", f.over_rotation_deg, self.over_rotation_deg);
        if f.failure.is_none() {
            over(
                "re-stabilise",
                f.time_to_restabilise_s.unwrap_or(f64::NAN),
                self.restabilise_s,
            );
        }
        out
    }
}

/// What a batch varies and what its flips must stay within, by name (`batch.json`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BatchCondition {
    /// The condition's name (`default`, `gust-4`, …; `<name>-custom` once changed).
    pub name: String,
    /// Half-width of the uniform mass / inertia / kf mismatch (0.1: ±10 %).
    pub mismatch: f64,
    /// Peak gust speed, m/s (a 1−cos gust of 2 s at a random time and heading per run).
    pub gust_m_s: f64,
    /// Steady wind added to the world's, world ENU, m/s.
    pub wind_m_s: [f64; 3],
    /// A URDF flown in place of the world's vehicle (physics and the controller's model), or
    /// None for the world's own.
    pub vehicle: Option<std::path::PathBuf>,
    /// What a flip must stay within to count as a success.
    pub limits: FlipLimits,
    /// Fraction of flips within the limits that the condition's target asks for.
    pub target_within: Option<f64>,
}

impl Default for BatchCondition {
    /// The default batch: ±10 % mismatch, a 2 m/s gust, no extra wind, the world's vehicle.
    fn default() -> Self {
        BatchCondition {
            name: "default".into(),
            mismatch: 0.1,
            gust_m_s: 2.0,
            wind_m_s: [0.0; 3],
            vehicle: None,
            limits: FlipLimits::default(),
            target_within: Some(0.98),
        }
    }
}

/// The standard conditions of the flip-quality targets (for one vehicle): `default` (±10 %, 2 m/s gust, ≥ 98 %),
/// `gust-4` (4 m/s, ≥ 95 %), `gust-6` (6 m/s, deviation ≤ 0.25 m, ≥ 90 %), `mismatch-20` (±20 %,
/// 2 m/s gust, ≥ 90 %).
pub fn standard_conditions() -> Vec<BatchCondition> {
    let base = BatchCondition::default();
    vec![
        base.clone(),
        BatchCondition {
            name: "gust-4".into(),
            gust_m_s: 4.0,
            target_within: Some(0.95),
            ..base.clone()
        },
        BatchCondition {
            name: "gust-6".into(),
            gust_m_s: 6.0,
            limits: FlipLimits {
                horizontal_deviation_m: 0.25,
                ..FlipLimits::default()
            },
            target_within: Some(0.90),
            ..base.clone()
        },
        BatchCondition {
            name: "mismatch-20".into(),
            mismatch: 0.2,
            target_within: Some(0.90),
            ..base
        },
    ]
}

/// A condition's mismatch half-width is below this (0.5: ±50 %).
pub const MAX_MISMATCH: f64 = 0.5;
/// A condition's gust is at most this fast, m/s.
pub const MAX_GUST_M_S: f64 = 50.0;
/// Each component of a condition's added wind is at most this, m/s.
pub const MAX_WIND_M_S: f64 = 30.0;

/// What a user changes in a standard condition (`rotorsim batch --mismatch/--gust/--wind/--vehicle`,
/// `rotorsim.batch(...)` in Python); `None` keeps the condition's own.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ConditionChanges {
    /// [`BatchCondition::mismatch`] (`--mismatch`), at most [`MAX_MISMATCH`].
    pub mismatch: Option<f64>,
    /// [`BatchCondition::gust_m_s`] (`--gust`), m/s, at most [`MAX_GUST_M_S`].
    pub gust_m_s: Option<f64>,
    /// [`BatchCondition::wind_m_s`] (`--wind`), world ENU, m/s, each at most [`MAX_WIND_M_S`].
    pub wind_m_s: Option<[f64; 3]>,
    /// [`BatchCondition::vehicle`] (`--vehicle`): a URDF flown in place of the world's vehicle.
    pub vehicle: Option<std::path::PathBuf>,
}

impl BatchCondition {
    /// This condition with `changes`: any change makes it `<name>-custom`, without the
    /// standard condition's target.
    pub fn changed(mut self, changes: &ConditionChanges) -> BatchCondition {
        let ConditionChanges {
            mismatch,
            gust_m_s,
            wind_m_s,
            vehicle,
        } = changes;
        if let Some(m) = mismatch {
            self.mismatch = *m;
        }
        if let Some(g) = gust_m_s {
            self.gust_m_s = *g;
        }
        if let Some(w) = wind_m_s {
            self.wind_m_s = *w;
        }
        if let Some(v) = vehicle {
            self.vehicle = Some(v.clone());
        }
        if *changes != ConditionChanges::default() {
            self.target_within = None;
            self.name = format!("{}-custom", self.name);
        }
        self
    }
}

/// The standard condition called `name`.
pub fn standard_condition(name: &str) -> Option<BatchCondition> {
    standard_conditions().into_iter().find(|c| c.name == name)
}

/// What a batch runs: how many variations from which seed, flown by which controllers on which
/// estimator, under which condition, on how many threads.
#[derive(Debug, Clone)]
pub struct BatchOptions {
    /// Variations (each flown by every controller).
    pub runs: usize,
    /// The batch seed every variation is drawn from ([`variations`]).
    pub seed: u64,
    /// Controllers to fly every variation with (`mission`: iLQR, `clover`: the baseline).
    pub controllers: Vec<ControllerKind>,
    /// The estimator every run flies on.
    pub estimator: EstimatorKind,
    /// What varies and the limits a flip must stay within.
    pub condition: BatchCondition,
    /// Worker threads (0 counts as 1). Results do not depend on it.
    pub jobs: usize,
    /// Write each run's log (`log.csv` columns) here as `<controller>-<variation>.csv` (the
    /// directory is made if missing).
    pub log_dir: Option<std::path::PathBuf>,
}

/// A batch that cannot run as asked: `field` is the option at fault (`runs`, `jobs`,
/// `controllers`, `mismatch`, `gust_m_s`, `wind_m_s`, `vehicle`), or None for the world itself
/// (the caller names its file). The CLI and the Python package word their flags and keywords
/// from `field`; the reason is the same for both.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}{message}", field.map(|f| format!("{f}: ")).unwrap_or_default())]
pub struct BatchOptionError {
    /// The option at fault, None for the world.
    pub field: Option<&'static str>,
    /// Why, in one line.
    pub message: String,
}

impl BatchOptions {
    /// Refuses a batch of `world` that cannot run or would not measure flips: no vehicle or
    /// no `[vehicles.mission.flip]`, `hold` among the controllers, a controller that cannot
    /// fly a vehicle of the world, no runs or jobs, a condition out of range (mismatch in
    /// [0, [`MAX_MISMATCH`]), gust in [0, [`MAX_GUST_M_S`]] m/s, wind components within
    /// ±[`MAX_WIND_M_S`] m/s) or a vehicle file that does not load. One home for what both
    /// `rotorsim batch` and `rotorsim.batch` (Python) check before starting.
    pub fn check(&self, world: &WorldModel) -> Result<(), BatchOptionError> {
        let bad = |field: Option<&'static str>, message: String| Err(BatchOptionError { field, message });
        match world.vehicles().first() {
            None => return bad(None, "no vehicle, and a batch evaluates flips".into()),
            Some(v) if v.mission.flip.is_none() => {
                return bad(
                    None,
                    format!(
                        "vehicle {:?} has no [vehicles.mission.flip], and a batch evaluates flips",
                        v.name
                    ),
                )
            }
            Some(_) => {}
        }
        if self.controllers.contains(&ControllerKind::Hold) {
            return bad(
                Some("controllers"),
                "`hold` flies no flip (use mission and/or clover)".into(),
            );
        }
        if self.controllers.is_empty() {
            return bad(Some("controllers"), "at least one (mission and/or clover)".into());
        }
        for &kind in &self.controllers {
            for v in 0..world.vehicles().len() {
                if let Err(e) = super::components::check_controller(kind, world, v) {
                    return bad(None, e.to_string());
                }
            }
        }
        if self.runs == 0 {
            return bad(Some("runs"), "at least 1".into());
        }
        if self.jobs == 0 {
            return bad(Some("jobs"), "at least 1".into());
        }
        let c = &self.condition;
        if !(0.0..MAX_MISMATCH).contains(&c.mismatch) {
            return bad(
                Some("mismatch"),
                format!("{}: must be in [0, {MAX_MISMATCH})", c.mismatch),
            );
        }
        if !(0.0..=MAX_GUST_M_S).contains(&c.gust_m_s) {
            return bad(
                Some("gust_m_s"),
                format!("{}: must be in [0, {MAX_GUST_M_S}] m/s", c.gust_m_s),
            );
        }
        if !c.wind_m_s.iter().all(|w| (-MAX_WIND_M_S..=MAX_WIND_M_S).contains(w)) {
            return bad(
                Some("wind_m_s"),
                format!(
                    "{:?}: each component must be in [-{MAX_WIND_M_S}, {MAX_WIND_M_S}] m/s",
                    c.wind_m_s
                ),
            );
        }
        if let Some(v) = &c.vehicle {
            if !v.is_file() {
                return bad(Some("vehicle"), format!("{}: no such file", v.display()));
            }
            if let Err(e) = crate::model::load_vehicle(v) {
                return bad(Some("vehicle"), e.to_string());
            }
        }
        Ok(())
    }
}

/// The variation of one run (the same for every controller).
#[derive(Debug, Clone, Serialize)]
pub struct Variation {
    /// Its index in the batch, 0-based.
    pub index: usize,
    /// The world seed the run uses (its sensor noise), derived from the world's, the index and
    /// the batch seed.
    pub world_seed: u64,
    /// Factor on the flying vehicle's mass (the estimator and controller keep the nominal).
    pub mass_scale: f64,
    /// Factor on the flying vehicle's inertia.
    pub inertia_scale: f64,
    /// Factor on the flying vehicle's rotor thrust constants kf.
    pub motor_constant_scale: f64,
    /// When the 2 s 1−cos gust starts, s of simulated time (20–45 % into the scenario).
    pub gust_start_s: f64,
    /// The gust's peak wind added, world ENU, m/s (horizontal, random heading).
    pub gust_velocity_m_s: [f64; 3],
}

/// One run's outcome (serialisable both ways, so runs computed elsewhere can be reported).
#[derive(Debug, Clone, Serialize, serde::Deserialize, PartialEq)]
pub struct BatchRun {
    /// [`Variation::index`] of the variation flown.
    pub variation: usize,
    /// The controller's name (`mission`, `clover`, …).
    pub controller: String,
    /// The run's flip report (`None`: no flip, or the run failed).
    pub flip: Option<FlipReport>,
    /// The flip completed (360° and upright again).
    pub completed: bool,
    /// Completed within every limit.
    pub within_acceptance: bool,
    /// Why not: the flip's failure and every figure over its limit.
    pub violations: Vec<String>,
    /// The run's error if it failed before its end (one line).
    pub error: Option<String>,
}

/// Summary statistics of one flip figure over a batch's runs (non-finite values left out).
#[derive(Debug, Clone, Serialize)]
pub struct Distribution {
    /// Arithmetic mean.
    pub mean: f64,
    /// Median (nearest rank).
    pub median: f64,
    /// 95th percentile (nearest rank).
    pub p95: f64,
    /// Largest value.
    pub max: f64,
}

impl Distribution {
    fn of(mut v: Vec<f64>) -> Option<Distribution> {
        v.retain(|x| x.is_finite());
        if v.is_empty() {
            return None;
        }
        v.sort_by(f64::total_cmp);
        let at = |q: f64| v[((v.len() - 1) as f64 * q).round() as usize];
        Some(Distribution {
            mean: v.iter().sum::<f64>() / v.len() as f64,
            median: at(0.5),
            p95: at(0.95),
            max: v[v.len() - 1],
        })
    }
}

/// One controller's results over a batch: rates and the distribution of every flip figure
/// (`None`: no run gave that figure). Units as in [`FlipReport`].
#[derive(Debug, Clone, Serialize)]
pub struct ControllerStats {
    /// The controller's name.
    pub controller: String,
    /// Runs it flew.
    pub runs: usize,
    /// Fraction of runs whose flip completed (360° and upright again).
    pub completed_rate: f64,
    /// Fraction of runs within every limit of the condition.
    pub success_rate: f64,
    /// Altitude loss, m.
    pub altitude_loss_m: Option<Distribution>,
    /// Climb, m.
    pub max_climb_m: Option<Distribution>,
    /// Horizontal deviation, m.
    pub max_horizontal_deviation_m: Option<Distribution>,
    /// Over-rotation, deg.
    pub over_rotation_deg: Option<Distribution>,
    /// Time from 360° to upright, s.
    pub time_to_upright_s: Option<Distribution>,
    /// Time from 360° to back in hover, s.
    pub time_to_restabilise_s: Option<Distribution>,
    /// Hover to hover, s.
    pub duration_s: Option<Distribution>,
    /// Peak body rate, rad/s.
    pub peak_rate_rad_s: Option<Distribution>,
    /// Fraction of the flip with a rotor saturated.
    pub saturated_fraction: Option<Distribution>,
    /// How many runs broke each limit or failed for each reason, by [`violation_kind`] (a run
    /// can count under several kinds, once under each).
    pub violations: std::collections::BTreeMap<String, usize>,
}

/// What a violation (a line of [`BatchRun::violations`]) is about: its text before the first
/// figure or colon — a limit's name ("altitude loss", "climb", "deviation", "over-rotation",
/// "re-stabilise"), a flip failure ("never turned", "handed over before back in hover", "not
/// back in hover when the run ended"), "no flip" or "run failed". [`ControllerStats::violations`]
/// counts runs by it.
pub fn violation_kind(v: &str) -> String {
    v.split(|c: char| c.is_ascii_digit() || c == ':')
        .next()
        .unwrap_or(v)
        .trim()
        .to_string()
}

/// How many of `runs` broke each kind of limit or failed for each reason ([`violation_kind`]);
/// a run counts once per kind.
fn violation_counts(runs: &[&BatchRun]) -> std::collections::BTreeMap<String, usize> {
    let mut counts = std::collections::BTreeMap::new();
    for r in runs {
        let kinds: std::collections::BTreeSet<String> = r.violations.iter().map(|v| violation_kind(v)).collect();
        for k in kinds {
            *counts.entry(k).or_insert(0) += 1;
        }
    }
    counts
}

/// A batch's result (`batch.json`): what ran, per-controller statistics, every variation and
/// every run (sorted by controller, then variation).
#[derive(Debug, Clone, Serialize)]
pub struct BatchReport {
    /// Path of the world file.
    pub world: String,
    /// The batch seed.
    pub seed: u64,
    /// What varied, and the limits `success_rate` counts flips within.
    pub condition: BatchCondition,
    /// One per controller, in the order asked for.
    pub stats: Vec<ControllerStats>,
    /// Every variation, by index.
    pub variations: Vec<Variation>,
    /// Every run.
    pub runs: Vec<BatchRun>,
}

fn controller_name(c: ControllerKind) -> String {
    c.name().to_string()
}

/// The variations of a batch, from its seed.
pub fn variations(world: &WorldModel, opts: &BatchOptions) -> Vec<Variation> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(opts.seed);
    let m = opts.condition.mismatch;
    let scale = |rng: &mut rand_chacha::ChaCha8Rng| {
        if m > 0.0 {
            rng.random_range(1.0 - m..=1.0 + m)
        } else {
            1.0
        }
    };
    let t_end = world.duration_s();
    (0..opts.runs)
        .map(|index| {
            let heading: f64 = rng.random_range(0.0..std::f64::consts::TAU);
            Variation {
                index,
                // Sensor noise differs per run and per batch seed (seed 1 keeps the world seed
                // + 1 + index it always had; every other seed gets its own 2³² block).
                world_seed: world
                    .seed()
                    .wrapping_add(1 + index as u64)
                    .wrapping_add(opts.seed.wrapping_sub(1) << 32),
                mass_scale: scale(&mut rng),
                inertia_scale: scale(&mut rng),
                motor_constant_scale: scale(&mut rng),
                gust_start_s: rng.random_range((0.2 * t_end)..(0.45 * t_end)),
                gust_velocity_m_s: [
                    opts.condition.gust_m_s * heading.cos(),
                    opts.condition.gust_m_s * heading.sin(),
                    0.0,
                ],
            }
        })
        .collect()
}

/// The world a condition flies in, before the per-run variations: its vehicle in place of the
/// world's (physics and nominal model, hovering if the world's was), its wind added.
pub fn condition_world(world: &WorldModel, c: &BatchCondition) -> Result<WorldModel, RunError> {
    let mut w = world.to_builder();
    w.wind_w(world.wind_w() + Vec3::from(c.wind_m_s));
    if let Some(path) = &c.vehicle {
        let model = crate::model::load_vehicle(path).map_err(|e| RunError::Vehicle(Box::new(e)))?;
        let gravity = world.gravity_w().norm();
        for spec in w.vehicles_mut() {
            let hovering = spec.rotor_speeds.iter().any(|s| *s > 0.0);
            let speed = if hovering { model.hover_speed(gravity) } else { 0.0 };
            spec.rotor_speeds = vec![speed; model.rotors.len()];
            spec.model = model.clone();
            spec.nominal = model.clone();
        }
    }
    Ok(w.build()?)
}

/// The world of one variation: physics mismatched, noise reseeded, a 1−cos gust of 2 s.
pub fn varied_world(world: &WorldModel, v: &Variation) -> Result<WorldModel, RunError> {
    let mut w = world.to_builder();
    w.seed(v.world_seed);
    let mismatch = ModelOverrides {
        mass_scale: Some(v.mass_scale),
        inertia_scale: Some(v.inertia_scale),
        motor_constant_scale: Some(v.motor_constant_scale),
        ..Default::default()
    };
    for spec in w.vehicles_mut() {
        spec.model = mismatch.apply(&spec.model).map_err(|error| RunError::Mismatch {
            vehicle: spec.name.clone(),
            error,
        })?;
    }
    let tick = crate::time::step_at_or_after(world.dt_ns(), v.gust_start_s);
    let end_tick = crate::time::step_at_or_after(world.dt_ns(), v.gust_start_s + 2.0);
    w.event(ScheduledEvent {
        tick,
        kind: EventKind::Gust {
            delta_w: Vec3::from(v.gust_velocity_m_s),
            end_tick,
            profile: GustProfile::OneMinusCosine,
        },
    });
    Ok(w.build()?)
}

/// Runs the batch; `progress` is called after each finished run with (done, total).
pub fn batch(
    world: &WorldModel,
    opts: &BatchOptions,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<BatchReport, RunError> {
    batch_with(world, opts, progress, &|w, kind| {
        Components::built_in(w, opts.estimator, kind)
    })
}

/// How a batch builds the estimator and controller of a run: from its varied world and the
/// controller kind the run is reported under.
pub type MakeComponents<'a> = dyn Fn(&WorldModel, ControllerKind) -> Result<Components, RunError> + Sync + 'a;

/// [`batch`] with components of your own: `make` builds the estimator and controller of each
/// run (e.g. a mission with a flip executor configured otherwise, reported as `mission`).
pub fn batch_with(
    world: &WorldModel,
    opts: &BatchOptions,
    progress: &(dyn Fn(usize, usize) + Sync),
    make: &MakeComponents<'_>,
) -> Result<BatchReport, RunError> {
    drive_batch(world, opts, progress, make, None)
}

/// [`batch`], stopping once `stop` is set (a Ctrl-C seen by the caller): no run starts after
/// it, the runs under way end at their next control tick, and the batch ends with
/// [`RunError::Interrupted`] (no report: a part of a batch is not its statistics).
pub fn batch_until_stopped(
    world: &WorldModel,
    opts: &BatchOptions,
    progress: &(dyn Fn(usize, usize) + Sync),
    stop: &AtomicBool,
) -> Result<BatchReport, RunError> {
    let make = |w: &WorldModel, kind| Components::built_in(w, opts.estimator, kind);
    drive_batch(world, opts, progress, &make, Some(stop))
}

fn drive_batch(
    world: &WorldModel,
    opts: &BatchOptions,
    progress: &(dyn Fn(usize, usize) + Sync),
    make: &MakeComponents<'_>,
    stop: Option<&AtomicBool>,
) -> Result<BatchReport, RunError> {
    let stopped = || stop.is_some_and(|s| s.load(Ordering::SeqCst));
    if let Some(dir) = &opts.log_dir {
        std::fs::create_dir_all(dir).map_err(|source| RunError::Io {
            path: dir.clone(),
            source,
        })?;
    }
    let source = world.source().display().to_string();
    let world = &condition_world(world, &opts.condition)?;
    let vars = variations(world, opts);
    let jobs: Vec<(usize, ControllerKind)> = opts
        .controllers
        .iter()
        .flat_map(|c| (0..vars.len()).map(move |i| (i, *c)))
        .collect();
    let next = AtomicUsize::new(0);
    let done = AtomicUsize::new(0);
    let results: Mutex<Vec<BatchRun>> = Mutex::new(Vec::new());
    std::thread::scope(|scope| {
        for _ in 0..opts.jobs.max(1) {
            scope.spawn(|| loop {
                let k = next.fetch_add(1, Ordering::SeqCst);
                let Some(&(i, controller)) = jobs.get(k) else {
                    break;
                };
                if stopped() {
                    break;
                }
                let run = fly_variation(world, opts, &vars[i], controller, make, stop);
                results.lock().expect("no poisoned runs").push(run);
                progress(done.fetch_add(1, Ordering::SeqCst) + 1, jobs.len());
            });
        }
    });
    if stopped() {
        return Err(RunError::Interrupted { t_s: 0.0 });
    }
    Ok(report(
        source,
        opts,
        vars,
        results.into_inner().expect("no poisoned runs"),
    ))
}

/// One run of a batch: variation `v` of `world` (the condition's world, [`condition_world`])
/// flown by `controller` with the batch's estimator, judged by the condition's limits, its
/// log written to `opts.log_dir` if set. [`batch`] runs exactly this for every (variation,
/// controller) pair, so a run computed alone (e.g. in a Ray task of the Python package) is
/// bit-identical to the same run inside `rotorsim batch`.
pub fn run_variation(world: &WorldModel, opts: &BatchOptions, v: &Variation, controller: ControllerKind) -> BatchRun {
    run_variation_with(world, opts, v, controller, &|w, kind| {
        Components::built_in(w, opts.estimator, kind)
    })
}

/// [`run_variation`] with components of your own ([`batch_with`]).
pub fn run_variation_with(
    world: &WorldModel,
    opts: &BatchOptions,
    v: &Variation,
    controller: ControllerKind,
    make: &MakeComponents<'_>,
) -> BatchRun {
    fly_variation(world, opts, v, controller, make, None)
}

fn fly_variation(
    world: &WorldModel,
    opts: &BatchOptions,
    v: &Variation,
    controller: ControllerKind,
    make: &MakeComponents<'_>,
    stop: Option<&AtomicBool>,
) -> BatchRun {
    let i = v.index;
    let paths = RecordPaths {
        log: opts
            .log_dir
            .as_ref()
            .map(|d| d.join(format!("{}-{i}.csv", controller_name(controller)))),
        ..Default::default()
    };
    let outcome = varied_world(world, v).and_then(|w| {
        let components = make(&w, controller)?;
        match stop {
            Some(stop) => run_until_stopped(w, components, &paths, stop),
            None => run_in_process(w, components, &paths),
        }
    });
    match outcome {
        Ok(summary) => {
            let flip = summary.flip.into_iter().next();
            let violations = match &flip {
                Some(f) => opts.condition.limits.violations(f),
                None => vec!["no flip".to_string()],
            };
            BatchRun {
                variation: i,
                controller: controller_name(controller),
                completed: flip.as_ref().is_some_and(|f| f.completed),
                within_acceptance: violations.is_empty(),
                violations,
                flip,
                error: None,
            }
        }
        Err(e) => BatchRun {
            variation: i,
            controller: controller_name(controller),
            flip: None,
            completed: false,
            within_acceptance: false,
            violations: vec![format!("run failed: {e}")],
            error: Some(e.to_string()),
        },
    }
}

/// The report of a batch of the world from `source` from its variations and runs (in any
/// order: they are sorted by controller and variation), with the statistics of every
/// controller in `opts`.
pub fn report(source: String, opts: &BatchOptions, vars: Vec<Variation>, mut runs: Vec<BatchRun>) -> BatchReport {
    runs.sort_by(|a, b| (a.controller.as_str(), a.variation).cmp(&(b.controller.as_str(), b.variation)));
    let stats = opts
        .controllers
        .iter()
        .map(|c| {
            let name = controller_name(*c);
            let mine: Vec<&BatchRun> = runs.iter().filter(|r| r.controller == name).collect();
            let metric = |f: &dyn Fn(&FlipReport) -> f64| {
                Distribution::of(mine.iter().filter_map(|r| r.flip.as_ref()).map(f).collect())
            };
            let n = mine.len().max(1) as f64;
            ControllerStats {
                controller: name.clone(),
                runs: mine.len(),
                completed_rate: mine.iter().filter(|r| r.completed).count() as f64 / n,
                success_rate: mine.iter().filter(|r| r.within_acceptance).count() as f64 / n,
                altitude_loss_m: metric(&|f| f.altitude_loss_m),
                max_climb_m: metric(&|f| f.max_climb_m),
                max_horizontal_deviation_m: metric(&|f| f.max_horizontal_deviation_m),
                over_rotation_deg: metric(&|f| f.over_rotation_deg),
                time_to_upright_s: metric(&|f| f.time_to_upright_s.unwrap_or(f64::NAN)),
                time_to_restabilise_s: metric(&|f| f.time_to_restabilise_s.unwrap_or(f64::NAN)),
                duration_s: metric(&|f| f.duration_s.unwrap_or(f64::NAN)),
                peak_rate_rad_s: metric(&|f| f.peak_rate_rad_s),
                saturated_fraction: metric(&|f| f.saturated_fraction),
                violations: violation_counts(&mine),
            }
        })
        .collect();
    BatchReport {
        world: source,
        seed: opts.seed,
        condition: opts.condition.clone(),
        stats,
        variations: vars,
        runs,
    }
}

/// What a condition varies, in words.
pub fn describe(c: &BatchCondition) -> String {
    let mut s = format!(
        "±{:.0} % mass/inertia/kf mismatch, {:.1} m/s gust",
        c.mismatch * 100.0,
        c.gust_m_s
    );
    if c.wind_m_s.iter().any(|w| *w != 0.0) {
        s += &format!(", wind [{}, {}, {}] m/s", c.wind_m_s[0], c.wind_m_s[1], c.wind_m_s[2]);
    }
    if let Some(v) = &c.vehicle {
        s += &format!(", vehicle {}", v.display());
    }
    s
}

/// The report as a table.
pub fn table(r: &BatchReport) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let c = &r.condition;
    let l = &c.limits;
    let _ = writeln!(
        s,
        "{}: {} runs per controller, {}, seed {}; hover-to-hover limits: loss {} m, climb {} m, deviation {} m, over-rotation {} deg, re-stabilise {} s",
        c.name,
        r.variations.len(),
        describe(c),
        r.seed,
        l.altitude_loss_m,
        l.climb_m,
        l.horizontal_deviation_m,
        l.over_rotation_deg,
        l.restabilise_s
    );
    let cols = [
        "altitude loss (m)",
        "climb (m)",
        "deviation (m)",
        "over-rotation (deg)",
        "re-stabilise (s)",
        "hover to hover (s)",
    ];
    let _ = write!(s, "{:<10} {:>9} {:>7}", "controller", "completed", "within");
    for c in cols {
        let _ = write!(s, " | {c:>20}");
    }
    let _ = write!(s, "\n{:<10} {:>9} {:>7}", "", "", "");
    for _ in cols {
        let _ = write!(s, " | {:>20}", "median / p95 / max");
    }
    s.push('\n');
    for c in &r.stats {
        let d = |x: &Option<Distribution>| {
            x.as_ref()
                .map(|d| format!("{:.2} / {:.2} / {:.2}", d.median, d.p95, d.max))
                .unwrap_or_else(|| "-".into())
        };
        let _ = write!(
            s,
            "{:<10} {:>8.0}% {:>6.0}%",
            c.controller,
            c.completed_rate * 100.0,
            c.success_rate * 100.0
        );
        for x in [
            &c.altitude_loss_m,
            &c.max_climb_m,
            &c.max_horizontal_deviation_m,
            &c.over_rotation_deg,
            &c.time_to_restabilise_s,
            &c.duration_s,
        ] {
            let _ = write!(s, " | {:>20}", d(x));
        }
        s.push('\n');
    }
    for c in &r.stats {
        let why: Vec<String> = c.violations.iter().map(|(k, n)| format!("{k} {n}")).collect();
        if !why.is_empty() {
            let _ = writeln!(s, "{} runs outside a limit: {}", c.controller, why.join(", "));
        }
    }
    s
}

/// One batch of a suite: the vehicle's name and its report.
#[derive(Debug, Clone, Serialize)]
pub struct SuiteBatch {
    /// The vehicle's name (the world's, or the condition's URDF).
    pub vehicle: String,
    /// The batch's report.
    pub report: BatchReport,
}

/// A suite as one table: per vehicle, condition and controller the fraction within the limits
/// (against the condition's target) and the figures that decide it.
pub fn suite_table(batches: &[SuiteBatch]) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    if let Some(b) = batches.first() {
        let _ = writeln!(
            s,
            "{} runs per controller and condition, seed {}; median / p95 (hover to hover)",
            b.report.variations.len(),
            b.report.seed
        );
    }
    let _ = writeln!(
        s,
        "{:<8} {:<12} {:<8} {:>6} {:>7} {:>5} | {:>13} | {:>11} | {:>13} | {:>11} | {:>13} | {:>14} | runs outside a limit",
        "vehicle",
        "condition",
        "flip",
        "within",
        "target",
        "met",
        "loss (m)",
        "climb (m)",
        "deviation (m)",
        "over-rot (°)",
        "re-stab. (s)",
        "hover-hover (s)"
    );
    for b in batches {
        let c = &b.report.condition;
        for st in &b.report.stats {
            let d = |x: &Option<Distribution>, digits: usize| {
                x.as_ref()
                    .map(|d| format!("{:.*} / {:.*}", digits, d.median, digits, d.p95))
                    .unwrap_or_else(|| "-".into())
            };
            let (target, met) = match c.target_within {
                Some(t) => (
                    format!("{:.0}%", t * 100.0),
                    if st.success_rate >= t - 1e-9 { "yes" } else { "no" },
                ),
                None => ("-".into(), "-"),
            };
            let why: Vec<String> = st.violations.iter().map(|(k, n)| format!("{k} {n}")).collect();
            let _ = writeln!(
                s,
                "{:<8} {:<12} {:<8} {:>5.0}% {:>7} {:>5} | {:>13} | {:>11} | {:>13} | {:>11} | {:>13} | {:>14} | {}",
                b.vehicle,
                c.name,
                st.controller,
                st.success_rate * 100.0,
                target,
                met,
                d(&st.altitude_loss_m, 3),
                d(&st.max_climb_m, 2),
                d(&st.max_horizontal_deviation_m, 3),
                d(&st.over_rotation_deg, 1),
                d(&st.time_to_restabilise_s, 2),
                d(&st.duration_s, 2),
                why.join(", ")
            );
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::record::flip::{FlipFailure, FlipTiming};

    fn flip(failure: Option<FlipFailure>) -> FlipReport {
        FlipReport {
            vehicle: "quad".into(),
            completed: failure.is_none(),
            failure,
            altitude_loss_m: 0.45,
            max_climb_m: 1.2,
            max_horizontal_deviation_m: 0.2,
            over_rotation_deg: 12.0,
            time_to_upright_s: Some(0.1),
            time_to_restabilise_s: Some(0.7),
            peak_rate_rad_s: 8.0,
            saturated_fraction: 0.5,
            start_s: 4.0,
            rotation_s: Some(1.0),
            duration_s: Some(1.7),
            window_s: 1.9,
            total_roll_deg: 372.0,
            timing: FlipTiming {
                mpc_solves: 0,
                iterations_median: 0.0,
                iterations_max: 0.0,
                solve_time_median_us: 0.0,
                solve_time_max_us: 0.0,
            },
        }
    }

    fn run(violations: Vec<String>) -> BatchRun {
        BatchRun {
            variation: 0,
            controller: "mission".into(),
            flip: None,
            completed: false,
            within_acceptance: violations.is_empty(),
            violations,
            error: None,
        }
    }

    /// Every violation the limits can produce has its kind, and a run counts once per kind.
    #[test]
    fn violations_are_counted_by_kind_once_per_run() {
        let limits = FlipLimits::default();
        let all = limits.violations(&flip(None));
        let kinds: Vec<String> = all.iter().map(|v| violation_kind(v)).collect();
        assert_eq!(
            kinds,
            ["altitude loss", "climb", "deviation", "over-rotation", "re-stabilise"]
        );
        let handed = limits.violations(&flip(Some(FlipFailure::HandedOver)));
        assert_eq!(violation_kind(&handed[0]), "handed over before back in hover");
        assert_eq!(
            violation_kind(&limits.violations(&flip(Some(FlipFailure::NeverTurned)))[0]),
            "never turned"
        );
        assert_eq!(violation_kind("run failed: controller died"), "run failed");
        let runs = [
            run(all.clone()),
            run(vec!["deviation 0.200 > 0.15".into(), "deviation 0.300 > 0.15".into()]),
            run(Vec::new()),
            run(handed),
        ];
        let counts = violation_counts(&runs.iter().collect::<Vec<_>>());
        assert_eq!(counts["deviation"], 3, "{counts:?}");
        assert_eq!(counts["climb"], 2, "{counts:?}");
        assert_eq!(counts["re-stabilise"], 1, "{counts:?}");
        assert_eq!(counts["handed over before back in hover"], 1, "{counts:?}");
        assert!(!counts.contains_key("never turned"));
    }

    #[test]
    fn a_batch_that_cannot_measure_flips_is_refused_naming_the_option() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        let flip = WorldModel::load(&root.join("worlds/default.toml")).unwrap();
        let hover = WorldModel::load(&root.join("worlds/hover.toml")).unwrap();
        let ok = BatchOptions {
            runs: 2,
            seed: 1,
            controllers: vec![ControllerKind::Mission, ControllerKind::Clover],
            estimator: EstimatorKind::Ekf,
            condition: BatchCondition::default(),
            jobs: 1,
            log_dir: None,
        };
        assert_eq!(ok.check(&flip), Ok(()));
        let field = |o: BatchOptions, w: &WorldModel| o.check(w).unwrap_err().field;
        assert_eq!(field(ok.clone(), &hover), None, "no flip in the world");
        let with = |f: &dyn Fn(&mut BatchOptions)| {
            let mut o = ok.clone();
            f(&mut o);
            field(o, &flip)
        };
        assert_eq!(
            with(&|o| o.controllers = vec![ControllerKind::Hold]),
            Some("controllers")
        );
        assert_eq!(with(&|o| o.runs = 0), Some("runs"));
        assert_eq!(with(&|o| o.jobs = 0), Some("jobs"));
        assert_eq!(with(&|o| o.condition.mismatch = MAX_MISMATCH), Some("mismatch"));
        assert_eq!(with(&|o| o.condition.gust_m_s = f64::NAN), Some("gust_m_s"));
        assert_eq!(with(&|o| o.condition.wind_m_s = [0.0, 31.0, 0.0]), Some("wind_m_s"));
        assert_eq!(
            with(&|o| o.condition.vehicle = Some("/no/such.urdf".into())),
            Some("vehicle")
        );
    }
}
