//! `run`: a world flown in one process with the built-in estimator and controller or a
//! Python controller, over [`rotorsim::run::run_observed_until_stopped`]. The loop runs with
//! the GIL released; a Python controller takes it for its own call only, and the loop takes it
//! now and then to check for Ctrl-C.

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Instant;

use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rotorsim::prelude::*;
use rotorsim::run::run_observed_until_stopped;

use crate::batch::SIGNAL_CHECK_PERIOD;
use crate::convert::{f64_vec, to_py};
use crate::errors;
use crate::world::World;

/// A controller written in Python: called with the estimate of each tick (a dict), returns the
/// vehicle's rotor speed commands (rad/s, motor order). An exception (or a wrong answer) stops
/// the run at the next control tick (its rotors commanded to 0 for the tick it failed in), and
/// `run` raises it.
struct PyController {
    call: Py<PyAny>,
    vehicle: String,
    rotors: usize,
    error: Arc<Mutex<Option<PyErr>>>,
    stop: Arc<AtomicBool>,
}

impl PyController {
    fn answer(&self, py: Python<'_>, est: &VehicleStateEstimate) -> PyResult<Vec<f64>> {
        let d = to_py(py, est)?.cast_into::<PyDict>()?;
        d.set_item("vehicle", &self.vehicle)?;
        d.set_item("tick", est.stamp.tick)?;
        d.set_item("t_s", est.stamp.time_ns as f64 * 1e-9)?;
        d.set_item("position_m", PyArray1::from_slice(py, &est.position_m))?;
        d.set_item("velocity_m_s", PyArray1::from_slice(py, &est.velocity_m_s))?;
        d.set_item("q_wxyz", PyArray1::from_slice(py, &est.q_wxyz))?;
        d.set_item(
            "angular_velocity_rad_s",
            PyArray1::from_slice(py, &est.angular_velocity_rad_s),
        )?;
        let out = self.call.bind(py).call1((d,))?;
        f64_vec(
            &out,
            &format!("controller output for {}", self.vehicle),
            Some(self.rotors),
        )
    }
}

impl Controller for PyController {
    fn update(&mut self, est: &VehicleStateEstimate) -> ControlOutput {
        let failed = self.error.lock().expect("not poisoned").is_some();
        if !failed {
            let answer = Python::attach(|py| self.answer(py, est));
            match answer {
                Ok(c) => return ActuatorMotors::new(est.stamp, &c, true).into(),
                Err(e) => {
                    *self.error.lock().expect("not poisoned") = Some(e);
                    self.stop.store(true, Ordering::SeqCst);
                }
            }
        }
        ActuatorMotors::new(est.stamp, &vec![0.0; self.rotors], false).into()
    }
}

/// The log as columns (the names and order of log.csv, see `rotorsim::record::RunLog`; an absent
/// rotor slot is NaN), one row per vehicle per control tick.
struct LogColumns {
    names: Vec<String>,
    rows: Vec<f64>,
    rotors: usize,
}

impl LogColumns {
    fn new(world: &WorldModel) -> Self {
        let rotors = world.vehicles().iter().map(|v| v.model.rotors.len()).max().unwrap_or(0);
        let names = rotorsim::record::log_columns(rotors);
        LogColumns {
            names,
            rows: Vec::new(),
            rotors,
        }
    }

    fn observe(&mut self, t: &TickView) {
        let f = t.frame;
        let o = &f.odometry;
        let e = t.estimate;
        let phase = t.output.phase_or_idle();
        let r = &mut self.rows;
        r.extend([
            f.clock.stamp.tick as f64,
            f.clock.stamp.time_ns as f64 / 1e9,
            t.vehicle as f64,
        ]);
        r.extend(
            o.position_m
                .iter()
                .chain(&o.velocity_m_s)
                .chain(&o.q_wxyz)
                .chain(&o.angular_velocity_rad_s),
        );
        r.extend(e.position_m.iter().chain(&e.velocity_m_s).chain(&e.q_wxyz));
        r.push(e.health as f64);
        let cmds = t.output.motors.commands();
        r.extend((0..self.rotors).map(|i| cmds.get(i).copied().unwrap_or(f64::NAN)));
        let count = f.esc.map(|e| e.count as usize).unwrap_or(0);
        r.extend((0..self.rotors).map(|i| match f.esc {
            Some(esc) if i < count => esc.rotor_speed_rad_s[i],
            _ => f64::NAN,
        }));
        r.extend([
            phase.phase as f64,
            phase.cumulative_roll_rad,
            phase.adaptive_gain,
            phase.iterations as f64,
        ]);
    }

    fn to_py<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let width = self.names.len();
        let n = self.rows.len() / width;
        let d = PyDict::new(py);
        for (c, name) in self.names.iter().enumerate() {
            let col: Vec<f64> = (0..n).map(|i| self.rows[i * width + c]).collect();
            d.set_item(name, PyArray1::from_vec(py, col))?;
        }
        Ok(d)
    }
}

/// Flies `world` to its end in one process (GIL released). `estimator` is a kind name (`ekf`,
/// `dead-reckoning`, `ground-truth`); `controller` a kind name (`mission`, `clover`, `hold`)
/// or a Python callable taking the estimate dict and returning rotor commands. Returns the
/// summary as JSON text (exact floats) and, if `log`, the log as columns; `log_path` also
/// writes log.csv (and timing.csv beside it).
#[pyfunction]
#[pyo3(signature = (world, estimator = "ekf", controller = None, log = false, log_path = None))]
pub fn run<'py>(
    py: Python<'py>,
    world: &World,
    estimator: &str,
    controller: Option<&Bound<'py, PyAny>>,
    log: bool,
    log_path: Option<PathBuf>,
) -> PyResult<(String, Option<Bound<'py, PyDict>>)> {
    let w: WorldModel = (*world.inner).clone();
    let est: EstimatorKind = estimator
        .parse()
        .map_err(|e: rotorsim::run::components::UnknownKind| errors::value(e.to_string()))?;
    let error: Arc<Mutex<Option<PyErr>>> = Arc::new(Mutex::new(None));
    let stop = Arc::new(AtomicBool::new(false));
    let components = match controller {
        None => Components::built_in(&w, est, ControllerKind::Mission).map_err(errors::run)?,
        Some(c) if c.is_instance_of::<pyo3::types::PyString>() => {
            let kind: ControllerKind = c
                .extract::<String>()?
                .parse()
                .map_err(|e: rotorsim::run::components::UnknownKind| errors::value(e.to_string()))?;
            Components::built_in(&w, est, kind).map_err(errors::run)?
        }
        Some(c) => {
            let call: Py<PyAny> = if c.is_callable() {
                c.clone().unbind()
            } else if let Ok(update) = c.getattr("update") {
                update.unbind()
            } else {
                return Err(errors::value(
                    "controller: expected a kind name, a callable or an object with update(estimate)",
                ));
            };
            Components::new(&w, |v| {
                let spec = &w.vehicles()[v];
                let ctl: Box<dyn Controller> = Box::new(PyController {
                    call: Python::attach(|py| call.clone_ref(py)),
                    vehicle: spec.name.clone(),
                    rotors: spec.model.rotors.len(),
                    error: error.clone(),
                    stop: stop.clone(),
                });
                Ok((make_estimator(est, &w, v)?, ctl))
            })
            .map_err(errors::run)?
        }
    };
    let paths = RecordPaths {
        log: log_path,
        ..Default::default()
    };
    let mut columns = log.then(|| LogColumns::new(&w));
    // The run is on this thread with the GIL released; every SIGNAL_CHECK_PERIOD it takes the
    // GIL to check for Ctrl-C (KeyboardInterrupt, raised once the run has stopped).
    let mut checked = Instant::now();
    let outcome = py.detach(|| {
        run_observed_until_stopped(
            w,
            components,
            &paths,
            &mut |t| {
                if let Some(c) = columns.as_mut() {
                    c.observe(t)
                }
                if checked.elapsed() >= SIGNAL_CHECK_PERIOD {
                    checked = Instant::now();
                    if let Err(e) = Python::attach(|py| py.check_signals()) {
                        error.lock().expect("not poisoned").get_or_insert(e);
                        stop.store(true, Ordering::SeqCst);
                    }
                }
            },
            &stop,
        )
    });
    if let Some(e) = error.lock().expect("not poisoned").take() {
        return Err(e);
    }
    let summary = outcome.map_err(errors::run)?;
    let text = serde_json::to_string(&summary).map_err(|e| errors::value(e.to_string()))?;
    let log = columns.map(|c| c.to_py(py)).transpose()?;
    Ok((text, log))
}
