//! `rotorsim batch`: Monte-Carlo runs of a world with seeded variations — mass, inertia and kf
//! mismatch between the flying vehicle and the model the estimator and controller are given,
//! sensor noise seeds, and a 2 m/s gust near the flip — flown by each requested controller on
//! the same variations, in parallel over the cores. Reports success rates and the distribution
//! of every flip metric.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

use rand::{Rng, SeedableRng};
use serde::Serialize;

use super::components::{Components, ControllerKind, EstimatorKind};
use super::recorder::RecordPaths;
use super::{run_in_process, RunError};
use crate::math::Vec3;
use crate::model::ModelOverrides;
use crate::record::flip::FlipReport;
use crate::world::file::GustProfile;
use crate::world::{EventKind, ScheduledEvent, WorldModel};

/// The flip acceptance figures (README "The flip") for one flip.
pub const MAX_ALTITUDE_LOSS_M: f64 = 0.5;
pub const MAX_HORIZONTAL_DEVIATION_M: f64 = 0.15;
pub const MAX_OVER_ROTATION_DEG: f64 = 10.0;
pub const MAX_TIME_TO_UPRIGHT_S: f64 = 0.5;

#[derive(Debug, Clone)]
pub struct BatchOptions {
    pub runs: usize,
    pub seed: u64,
    pub controllers: Vec<ControllerKind>,
    pub estimator: EstimatorKind,
    /// Half-width of the uniform mass / inertia / kf mismatch (0.1: ±10 %).
    pub mismatch: f64,
    /// Peak gust speed, m/s.
    pub gust_m_s: f64,
    pub jobs: usize,
    /// Write each run's log (`log.csv` columns) here as `<controller>-<variation>.csv`.
    pub log_dir: Option<std::path::PathBuf>,
}

/// The variation of one run (the same for every controller).
#[derive(Debug, Clone, Serialize)]
pub struct Variation {
    pub index: usize,
    pub world_seed: u64,
    pub mass_scale: f64,
    pub inertia_scale: f64,
    pub motor_constant_scale: f64,
    pub gust_start_s: f64,
    pub gust_velocity_m_s: [f64; 3],
}

#[derive(Debug, Clone, Serialize)]
pub struct BatchRun {
    pub variation: usize,
    pub controller: String,
    pub flip: Option<FlipReport>,
    /// The flip completed (360° and upright again).
    pub completed: bool,
    /// Completed within every acceptance limit.
    pub within_acceptance: bool,
    pub error: Option<String>,
}

#[derive(Debug, Clone, Serialize)]
pub struct Distribution {
    pub mean: f64,
    pub median: f64,
    pub p95: f64,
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

#[derive(Debug, Clone, Serialize)]
pub struct ControllerStats {
    pub controller: String,
    pub runs: usize,
    pub completed_rate: f64,
    pub success_rate: f64,
    pub altitude_loss_m: Option<Distribution>,
    pub max_horizontal_deviation_m: Option<Distribution>,
    pub over_rotation_deg: Option<Distribution>,
    pub time_to_upright_s: Option<Distribution>,
    pub peak_rate_rad_s: Option<Distribution>,
    pub saturated_fraction: Option<Distribution>,
}

#[derive(Debug, Clone, Serialize)]
pub struct BatchReport {
    pub world: String,
    pub seed: u64,
    pub mismatch: f64,
    pub gust_m_s: f64,
    /// Acceptance used for `success_rate`.
    pub acceptance: [f64; 4],
    pub stats: Vec<ControllerStats>,
    pub variations: Vec<Variation>,
    pub runs: Vec<BatchRun>,
}

fn controller_name(c: ControllerKind) -> String {
    c.name().to_string()
}

/// The variations of a batch, from its seed.
pub fn variations(world: &WorldModel, opts: &BatchOptions) -> Vec<Variation> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(opts.seed);
    let m = opts.mismatch;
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
                gust_velocity_m_s: [opts.gust_m_s * heading.cos(), opts.gust_m_s * heading.sin(), 0.0],
            }
        })
        .collect()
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

fn acceptable(f: &FlipReport) -> bool {
    f.completed
        && f.altitude_loss_m <= MAX_ALTITUDE_LOSS_M
        && f.max_horizontal_deviation_m <= MAX_HORIZONTAL_DEVIATION_M
        && f.over_rotation_deg <= MAX_OVER_ROTATION_DEG
        && f.time_to_upright_s <= MAX_TIME_TO_UPRIGHT_S
}

/// Runs the batch; `progress` is called after each finished run with (done, total).
pub fn batch(world: &WorldModel, opts: &BatchOptions, progress: &(dyn Fn(usize, usize) + Sync)) -> BatchReport {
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
                let paths = RecordPaths {
                    log: opts
                        .log_dir
                        .as_ref()
                        .map(|d| d.join(format!("{}-{i}.csv", controller_name(controller)))),
                    ..Default::default()
                };
                let outcome = varied_world(world, &vars[i]).and_then(|w| {
                    let components = Components::built_in(&w, opts.estimator, controller)?;
                    run_in_process(w, components, &paths)
                });
                let run = match outcome {
                    Ok(summary) => {
                        let flip = summary.flip.into_iter().next();
                        BatchRun {
                            variation: i,
                            controller: controller_name(controller),
                            completed: flip.as_ref().is_some_and(|f| f.completed),
                            within_acceptance: flip.as_ref().is_some_and(acceptable),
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
                        error: Some(e.to_string()),
                    },
                };
                results.lock().expect("no poisoned runs").push(run);
                progress(done.fetch_add(1, Ordering::SeqCst) + 1, jobs.len());
            });
        }
    });
    let mut runs = results.into_inner().expect("no poisoned runs");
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
                max_horizontal_deviation_m: metric(&|f| f.max_horizontal_deviation_m),
                over_rotation_deg: metric(&|f| f.over_rotation_deg),
                time_to_upright_s: metric(&|f| f.time_to_upright_s),
                peak_rate_rad_s: metric(&|f| f.peak_rate_rad_s),
                saturated_fraction: metric(&|f| f.saturated_fraction),
            }
        })
        .collect();
    BatchReport {
        world: world.source().display().to_string(),
        seed: opts.seed,
        mismatch: opts.mismatch,
        gust_m_s: opts.gust_m_s,
        acceptance: [
            MAX_ALTITUDE_LOSS_M,
            MAX_HORIZONTAL_DEVIATION_M,
            MAX_OVER_ROTATION_DEG,
            MAX_TIME_TO_UPRIGHT_S,
        ],
        stats,
        variations: vars,
        runs,
    }
}

/// The report as a table.
pub fn table(r: &BatchReport) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{} runs per controller, ±{:.0} % mass/inertia/kf mismatch, {:.1} m/s gust, seed {}",
        r.variations.len(),
        r.mismatch * 100.0,
        r.gust_m_s,
        r.seed
    );
    let _ = writeln!(
        s,
        "{:<10} {:>9} {:>9} | {:>22} | {:>22} | {:>22} | {:>22}",
        "controller",
        "completed",
        "success",
        "altitude loss (m)",
        "horiz. deviation (m)",
        "over-rotation (deg)",
        "time to upright (s)"
    );
    let _ = writeln!(
        s,
        "{:<10} {:>9} {:>9} | {:>22} | {:>22} | {:>22} | {:>22}",
        "", "", "", "median / p95 / max", "median / p95 / max", "median / p95 / max", "median / p95 / max"
    );
    for c in &r.stats {
        let d = |x: &Option<Distribution>| {
            x.as_ref()
                .map(|d| format!("{:.3} / {:.3} / {:.3}", d.median, d.p95, d.max))
                .unwrap_or_else(|| "-".into())
        };
        let _ = writeln!(
            s,
            "{:<10} {:>8.0}% {:>8.0}% | {:>22} | {:>22} | {:>22} | {:>22}",
            c.controller,
            c.completed_rate * 100.0,
            c.success_rate * 100.0,
            d(&c.altitude_loss_m),
            d(&c.max_horizontal_deviation_m),
            d(&c.over_rotation_deg),
            d(&c.time_to_upright_s)
        );
    }
    s
}
