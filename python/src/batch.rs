//! Monte-Carlo batches over [`rotorsim::run::batch`] (the engine of `rotorsim batch`): the
//! whole batch in Rust threads (`backend="local"`), or its runs one chunk at a time for
//! another scheduler (the Ray backend in python/rotorsim/batch.py) and the report assembled
//! from their results. Every run is `run_variation` of the same variations, so both give the
//! CLI's per-run figures bit for bit.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, RecvTimeoutError};
use std::sync::Mutex;

use pyo3::prelude::*;
use pyo3::types::PyDict;
use rotorsim::run::batch::{self as engine, BatchOptions, BatchRun, ConditionChanges};
use rotorsim::run::components::{ControllerKind, EstimatorKind, UnknownKind};

use crate::errors;
use crate::world::World;

/// How often a long call (a batch, a run) takes the GIL to check for Ctrl-C.
pub const SIGNAL_CHECK_PERIOD: std::time::Duration = std::time::Duration::from_millis(50);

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
    let estimator: EstimatorKind = get(d, "estimator", "ekf".to_string())?.parse().map_err(kind)?;
    let default_jobs = std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1);
    let runs: usize = get(d, "runs", 100usize)?;
    let jobs: usize = get(d, "jobs", default_jobs)?;
    let mismatch: Option<f64> = get(d, "mismatch", None)?;
    let gust_m_s: Option<f64> = get(d, "gust_m_s", None)?;
    let wind_m_s: Option<[f64; 3]> = get(d, "wind_m_s", None)?;
    let vehicle: Option<std::path::PathBuf> = get(d, "vehicle", None)?;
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
    let opts = BatchOptions {
        runs,
        seed: get(d, "seed", 1u64)?,
        controllers,
        estimator,
        condition,
        jobs,
        log_dir: None,
    };
    // The library's checks, as `rotorsim batch`'s.
    opts.check(&world.inner).map_err(|e| match e.field {
        None => errors::value(format!("{}: {}", world.inner.source().display(), e.message)),
        Some("vehicle") => errors::WorldError::new_err(e.to_string()),
        Some(_) => errors::value(e.to_string()),
    })?;
    Ok(opts)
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
    // The batch runs on a thread of its own; this (the main) thread relays its progress to
    // Python and checks for Ctrl-C, which stops the batch within a control tick of each run
    // under way (KeyboardInterrupt).
    let stop = AtomicBool::new(false);
    let (tx, rx) = mpsc::channel::<(usize, usize)>();
    // Behind a mutex so that a GIL-free wait may borrow it (a Receiver is not Sync).
    let rx = Mutex::new(rx);
    let (report, interrupt) = std::thread::scope(|scope| {
        let worker = scope.spawn(|| {
            let tx = Mutex::new(tx);
            engine::batch_until_stopped(
                w,
                &opts,
                &|done, total| {
                    let _ = tx.lock().expect("not poisoned").send((done, total));
                },
                &stop,
            )
        });
        let mut interrupt = None;
        loop {
            match py.detach(|| rx.lock().expect("not poisoned").recv_timeout(SIGNAL_CHECK_PERIOD)) {
                Ok((done, total)) => {
                    if let Some(p) = &progress {
                        if let Err(e) = p.call1(py, (done, total)) {
                            e.print(py);
                        }
                    }
                }
                Err(RecvTimeoutError::Timeout) => {}
                Err(RecvTimeoutError::Disconnected) => break,
            }
            if interrupt.is_none() {
                if let Err(e) = py.check_signals() {
                    stop.store(true, Ordering::SeqCst);
                    interrupt = Some(e);
                }
            }
        }
        let report = py.detach(|| worker.join()).expect("the batch thread does not panic");
        (report, interrupt)
    });
    if let Some(e) = interrupt {
        return Err(e);
    }
    let report = report.map_err(errors::run)?;
    let text = serde_json::to_string(&report).map_err(|e| errors::value(e.to_string()))?;
    Ok((text, engine::table(&report)))
}
