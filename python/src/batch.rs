//! Monte-Carlo batches over [`rotorsim::run::batch`] (the engine of `rotorsim batch`): the
//! whole batch in Rust threads (`backend="local"`), or its runs one chunk at a time for
//! another scheduler (the Ray backend in python/rotorsim/batch.py) and the report assembled
//! from their results. Every run is `run_variation` of the same variations, so both give the
//! CLI's per-run figures bit for bit.

use pyo3::prelude::*;
use pyo3::types::PyDict;
use rotorsim::run::batch::{self as engine, BatchOptions, BatchRun, ConditionChanges};
use rotorsim::run::components::{ControllerKind, EstimatorKind, UnknownKind};

use crate::errors;
use crate::world::World;

/// The batch's options from a dict (keys as `rotorsim batch`'s flags: runs, seed, controllers,
/// estimator, condition (a standard condition's name), mismatch, gust_m_s, wind_m_s, vehicle
/// (a URDF), name, jobs; absent or None keys take the CLI's defaults), checked as the CLI
/// checks them.
fn options(world: &World, d: &Bound<'_, PyDict>) -> PyResult<BatchOptions> {
    fn get<'py, T: for<'a> FromPyObject<'a, 'py>>(d: &Bound<'py, PyDict>, key: &str, default: T) -> PyResult<T> {
        match d.get_item(key)? {
            Some(v) if !v.is_none() => v
                .extract::<T>()
                .map_err(|_| errors::value(format!("batch option {key}: wrong type"))),
            _ => Ok(default),
        }
    }
    let kind = |e: UnknownKind| errors::value(e.to_string());
    let controllers: Vec<String> = get(d, "controllers", vec!["mission".to_string(), "clover".to_string()])?;
    let controllers = controllers
        .iter()
        .map(|c| c.parse::<ControllerKind>().map_err(kind))
        .collect::<PyResult<Vec<_>>>()?;
    if controllers.contains(&ControllerKind::Hold) {
        return Err(errors::value(
            "controllers: `hold` flies no flip (use mission and/or clover)",
        ));
    }
    let estimator: EstimatorKind = get(d, "estimator", "ekf".to_string())?.parse().map_err(kind)?;
    let w = &world.inner;
    match w.vehicles().first() {
        Some(v) if v.mission.flip.is_some() => {}
        Some(v) => {
            return Err(errors::value(format!(
                "{}: vehicle {:?} has no [vehicles.mission.flip], and a batch evaluates flips",
                w.source().display(),
                v.name
            )))
        }
        None => return Err(errors::value(format!("{}: no vehicle", w.source().display()))),
    }
    for &c in &controllers {
        for v in 0..w.vehicles().len() {
            rotorsim::run::components::check_controller(c, w, v)
                .map_err(|e| errors::value(format!("{}: {e}", w.source().display())))?;
        }
    }
    let default_jobs = std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1);
    let runs: usize = get(d, "runs", 100usize)?;
    let jobs: usize = get(d, "jobs", default_jobs)?;
    let mismatch: Option<f64> = get(d, "mismatch", None)?;
    let gust_m_s: Option<f64> = get(d, "gust_m_s", None)?;
    let wind_m_s: Option<[f64; 3]> = get(d, "wind_m_s", None)?;
    let vehicle: Option<std::path::PathBuf> = get(d, "vehicle", None)?;
    // The CLI's ranges (its flags refuse the same values).
    if runs == 0 {
        return Err(errors::value("runs: at least 1"));
    }
    if jobs == 0 {
        return Err(errors::value("jobs: at least 1"));
    }
    if let Some(m) = mismatch.filter(|m| !(m.is_finite() && (0.0..0.5).contains(m))) {
        return Err(errors::value(format!("mismatch = {m}: must be in [0, 0.5)")));
    }
    if let Some(g) = gust_m_s.filter(|g| !(g.is_finite() && *g >= 0.0)) {
        return Err(errors::value(format!(
            "gust_m_s = {g}: must be finite and not negative"
        )));
    }
    if let Some(w) = wind_m_s.filter(|w| !w.iter().all(|x| x.is_finite())) {
        return Err(errors::value(format!("wind_m_s = {w:?}: must be finite")));
    }
    if let Some(v) = &vehicle {
        rotorsim::model::load_vehicle(v)
            .map_err(|e| errors::WorldError::new_err(format!("vehicle: {}: {e}", v.display())))?;
    }
    let base: String = get(d, "condition", "default".to_string())?;
    let condition = engine::standard_condition(&base).ok_or_else(|| {
        let names: Vec<String> = engine::standard_conditions().into_iter().map(|c| c.name).collect();
        errors::value(format!("condition = {base:?}: not one of {}", names.join(", ")))
    })?;
    let mut condition = condition.changed(&ConditionChanges {
        mismatch,
        gust_m_s,
        wind_m_s,
        vehicle,
    });
    if let Some(name) = get::<Option<String>>(d, "name", None)? {
        condition.name = name;
    }
    Ok(BatchOptions {
        runs,
        seed: get(d, "seed", 1u64)?,
        controllers,
        estimator,
        condition,
        jobs,
        log_dir: None,
    })
}

/// The world the batch's condition flies in (its vehicle, its wind).
fn condition_world(world: &World, opts: &BatchOptions) -> PyResult<rotorsim::world::WorldModel> {
    engine::condition_world(&world.inner, &opts.condition).map_err(errors::run)
}

/// Every run of the batch as (variation, controller) pairs, in the report's order.
#[pyfunction]
pub fn batch_variations(world: &World, options_: &Bound<'_, PyDict>) -> PyResult<Vec<(usize, String)>> {
    let opts = options(world, options_)?;
    Ok(opts
        .controllers
        .iter()
        .flat_map(|c| (0..opts.runs).map(move |i| (i, c.name().to_string())))
        .collect())
}

/// Runs `jobs` ((variation, controller) pairs of the batch) one after the other (GIL
/// released) and returns each run as JSON text (exact floats), for `batch_report`.
#[pyfunction]
pub fn batch_run_chunk(
    py: Python<'_>,
    world: &World,
    options_: &Bound<'_, PyDict>,
    jobs: Vec<(usize, String)>,
) -> PyResult<Vec<String>> {
    let opts = options(world, options_)?;
    let w = &condition_world(world, &opts)?;
    let vars = engine::variations(w, &opts);
    let mut todo = Vec::new();
    for (i, c) in jobs {
        let v = vars
            .get(i)
            .ok_or_else(|| errors::value(format!("variation {i}: the batch has {}", vars.len())))?;
        let c: ControllerKind = c.parse().map_err(|e: UnknownKind| errors::value(e.to_string()))?;
        todo.push((v, c));
    }
    py.detach(|| {
        todo.into_iter()
            .map(|(v, c)| serde_json::to_string(&engine::run_variation(w, &opts, v, c)))
            .collect::<Result<Vec<_>, _>>()
    })
    .map_err(|e| errors::value(e.to_string()))
}

/// The batch's report (JSON text, as `batch.json`) and table (as the CLI prints it) from the
/// JSON of every run, in any order.
#[pyfunction]
pub fn batch_report(world: &World, options_: &Bound<'_, PyDict>, runs: Vec<String>) -> PyResult<(String, String)> {
    let opts = options(world, options_)?;
    let runs = runs
        .iter()
        .map(|r| serde_json::from_str::<BatchRun>(r))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| errors::value(format!("a run's result: {e}")))?;
    let vars = engine::variations(&condition_world(world, &opts)?, &opts);
    let report = engine::report(world.inner.source().display().to_string(), &opts, vars, runs);
    let text = serde_json::to_string(&report).map_err(|e| errors::value(e.to_string()))?;
    Ok((text, engine::table(&report)))
}

/// The whole batch in this process over `jobs` threads (GIL released); `progress(done, total)`
/// is called after each run if given. Returns the report (JSON) and the table.
#[pyfunction]
#[pyo3(signature = (world, options_, progress = None))]
pub fn batch_local(
    py: Python<'_>,
    world: &World,
    options_: &Bound<'_, PyDict>,
    progress: Option<Py<PyAny>>,
) -> PyResult<(String, String)> {
    let opts = options(world, options_)?;
    let w = &world.inner;
    let report = py
        .detach(|| {
            engine::batch(w, &opts, &|done, total| {
                if let Some(p) = &progress {
                    Python::attach(|py| {
                        if let Err(e) = p.call1(py, (done, total)) {
                            e.print(py);
                        }
                    });
                }
            })
        })
        .map_err(errors::run)?;
    let text = serde_json::to_string(&report).map_err(|e| errors::value(e.to_string()))?;
    Ok((text, engine::table(&report)))
}
