//! `Sim`: the physics of a world stepped from Python (rotor commands in, state and contact
//! events out, snapshots), over [`rotorsim::sim::Sim`].

use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rotorsim::sim::{ContactEvent, RigidState, StepOutcome};

use crate::convert::{f64_vec, to_py, vec3};
use crate::errors;
use crate::world::World;

/// Physics steps between two checks for Ctrl-C during a long `Sim.step` (about 20 ms).
const STEPS_BETWEEN_SIGNAL_CHECKS: u64 = 20_000;

/// Columns of a state row (`Sim.state_vector`, `VecSim.state`): position (world ENU, m),
/// velocity (world, m/s), attitude quaternion body FLU → world (w, x, y, z), body rates (FLU,
/// rad/s).
pub const STATE_COLUMNS: [&str; 13] = [
    "px", "py", "pz", "vx", "vy", "vz", "qw", "qx", "qy", "qz", "wx", "wy", "wz",
];

/// Writes vehicle `v`'s state row (layout [`STATE_COLUMNS`]) into `out`.
pub fn write_state_row(sim: &rotorsim::sim::Sim, v: usize, out: &mut [f64]) {
    let s = sim.vehicle(v).expect("callers check the index").state();
    out[0..3].copy_from_slice(s.position_w.as_slice());
    out[3..6].copy_from_slice(s.velocity_w.as_slice());
    out[6..10].copy_from_slice(&rotorsim::math::quat_wxyz(&s.q_wb));
    out[10..13].copy_from_slice(s.omega_b.as_slice());
}

/// Steps `sim` `n` times, collecting the contact events that begin; a divergence is the
/// library's [`rotorsim::run::RunError::Diverged`], naming the vehicle and time.
pub fn step_n(
    sim: &mut rotorsim::sim::Sim,
    n: u64,
    contacts: &mut Vec<ContactEvent>,
) -> Result<(), rotorsim::run::RunError> {
    contacts.clear();
    for _ in 0..n {
        if let StepOutcome::Diverged { vehicle } = sim.step() {
            return Err(rotorsim::run::RunError::Diverged {
                vehicle: sim.world().vehicles()[vehicle].name.clone(),
                t_s: sim.time_s(),
            });
        }
        contacts.extend_from_slice(sim.contact_events());
    }
    Ok(())
}

/// Contact events as dicts: tick, vehicle (name), other (the body's name), impulse (N s),
/// point_w, normal_w (world, m and unit).
pub fn contacts_to_py<'py>(
    py: Python<'py>,
    sim: &rotorsim::sim::Sim,
    events: &[ContactEvent],
) -> PyResult<Vec<Bound<'py, PyAny>>> {
    events
        .iter()
        .map(|e| {
            let d = to_py(py, e)?;
            let d = d.cast_into::<PyDict>()?;
            d.set_item("vehicle", &sim.world().vehicles()[e.vehicle].name)?;
            d.set_item("other", sim.body_name(e.other))?;
            Ok(d.into_any())
        })
        .collect()
}

/// An exact copy of a `Sim`'s state (`Sim.snapshot()`), to `restore` later.
#[pyclass(frozen, module = "rotorsim")]
pub struct Snapshot {
    pub inner: rotorsim::sim::Snapshot,
    /// The world it was taken of: restoring it into another is refused.
    pub world: std::sync::Arc<rotorsim::world::WorldModel>,
}

impl Snapshot {
    /// Refuses a snapshot of another world (its state would not fit).
    pub fn check_world(&self, world: &std::sync::Arc<rotorsim::world::WorldModel>) -> PyResult<()> {
        if std::sync::Arc::ptr_eq(&self.world, world) || *self.world == **world {
            Ok(())
        } else {
            Err(errors::value(format!(
                "snapshot of world {:?} cannot be restored into world {:?}",
                self.world.name(),
                world.name()
            )))
        }
    }
}

/// The physics of a world: `Sim(world)`, then `set_motor_commands` and `step(n)` (physics
/// steps of `world.dt_s`). No sensors, estimator or controller (see `Runner` and `run`).
#[pyclass(module = "rotorsim")]
pub struct Sim {
    inner: rotorsim::sim::Sim,
    world: World,
    contacts: Vec<ContactEvent>,
}

impl Sim {
    fn index(&self, v: &Bound<'_, PyAny>) -> PyResult<usize> {
        self.world.vehicle_index(v)
    }
}

#[pymethods]
impl Sim {
    #[new]
    fn new(world: &World) -> PyResult<Self> {
        let inner = rotorsim::sim::Sim::new(world.inner.clone()).map_err(|e| errors::sim_build(&world.inner, e))?;
        Ok(Sim {
            inner,
            world: world.clone(),
            contacts: Vec::new(),
        })
    }

    /// The world simulated.
    #[getter]
    fn world(&self) -> World {
        self.world.clone()
    }

    /// Physics steps taken.
    #[getter]
    fn tick(&self) -> u64 {
        self.inner.tick()
    }

    /// Simulated time, s.
    #[getter]
    fn time_s(&self) -> f64 {
        self.inner.time_s()
    }

    /// The scenario's duration is reached (stepping further is allowed).
    #[getter]
    fn finished(&self) -> bool {
        self.inner.finished()
    }

    /// Advances `n` physics steps with the GIL released; the contact events of these steps are
    /// then in `contact_events()`. Raises RunError if the state diverges. A long step checks
    /// for Ctrl-C every `STEPS_BETWEEN_SIGNAL_CHECKS` steps (KeyboardInterrupt, the simulation
    /// left where it got to).
    #[pyo3(signature = (n = 1))]
    fn step(&mut self, py: Python<'_>, n: u64) -> PyResult<()> {
        let (sim, contacts) = (&mut self.inner, &mut self.contacts);
        let mut chunk = Vec::new();
        contacts.clear();
        let mut left = n;
        loop {
            let k = left.min(STEPS_BETWEEN_SIGNAL_CHECKS);
            let stepped = py.detach(|| step_n(sim, k, &mut chunk));
            contacts.extend_from_slice(&chunk);
            stepped.map_err(|e| errors::RunError::new_err(e.to_string()))?;
            left -= k;
            if left == 0 {
                return Ok(());
            }
            py.check_signals()?;
        }
    }

    /// Rotor speed commands (rad/s, motor order; clamped to [0, ω_max]) of `vehicle` (index or
    /// name), held until changed. ValueError for a wrong count, dtype or a non-finite value.
    fn set_motor_commands(&mut self, vehicle: &Bound<'_, PyAny>, commands: &Bound<'_, PyAny>) -> PyResult<()> {
        let v = self.index(vehicle)?;
        let n = self.world.inner.vehicles()[v].model.rotors.len();
        let c = f64_vec(commands, "commands", Some(n))?;
        self.inner.set_motor_commands(v, &c).map_err(errors::refused)
    }

    /// Places `vehicle`: position and velocity (world, m, m/s), attitude (w, x, y, z; normalised)
    /// and body rates (rad/s).
    #[pyo3(signature = (vehicle, position_w, velocity_w = None, q_wxyz = None, omega_b = None))]
    fn set_state(
        &mut self,
        vehicle: &Bound<'_, PyAny>,
        position_w: &Bound<'_, PyAny>,
        velocity_w: Option<&Bound<'_, PyAny>>,
        q_wxyz: Option<&Bound<'_, PyAny>>,
        omega_b: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let v = self.index(vehicle)?;
        let zero = rotorsim::math::Vec3::zeros();
        let q = match q_wxyz {
            Some(q) => {
                let q = f64_vec(q, "q_wxyz", Some(4))?;
                rotorsim::math::quat_from_wxyz([q[0], q[1], q[2], q[3]])
            }
            None => rotorsim::math::Quat::identity(),
        };
        let s = RigidState {
            position_w: vec3(position_w, "position_w")?,
            velocity_w: velocity_w.map(|x| vec3(x, "velocity_w")).transpose()?.unwrap_or(zero),
            q_wb: q,
            omega_b: omega_b.map(|x| vec3(x, "omega_b")).transpose()?.unwrap_or(zero),
        };
        self.inner.set_vehicle_state(v, &s).map_err(errors::refused)
    }

    /// Rotor speeds of `vehicle` (rad/s, motor order), set at once (no lag).
    fn set_rotor_speeds(&mut self, vehicle: &Bound<'_, PyAny>, speeds: &Bound<'_, PyAny>) -> PyResult<()> {
        let v = self.index(vehicle)?;
        let n = self.world.inner.vehicles()[v].model.rotors.len();
        let s = f64_vec(speeds, "speeds", Some(n))?;
        self.inner.set_rotor_speeds(v, &s).map_err(errors::refused)
    }

    /// The state of `vehicle` as a dict of float64 arrays: position_w, velocity_w, q_wxyz,
    /// omega_b, rotor_speeds, motor_commands; and in_contact.
    fn state<'py>(&self, py: Python<'py>, vehicle: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyDict>> {
        let v = self.index(vehicle)?;
        let r = self.inner.vehicle(v).expect("index checked");
        let s = r.state();
        let d = PyDict::new(py);
        d.set_item("position_w", PyArray1::from_slice(py, s.position_w.as_slice()))?;
        d.set_item("velocity_w", PyArray1::from_slice(py, s.velocity_w.as_slice()))?;
        d.set_item("q_wxyz", PyArray1::from_slice(py, &rotorsim::math::quat_wxyz(&s.q_wb)))?;
        d.set_item("omega_b", PyArray1::from_slice(py, s.omega_b.as_slice()))?;
        d.set_item("rotor_speeds", PyArray1::from_slice(py, r.rotor_speeds()))?;
        d.set_item("motor_commands", PyArray1::from_slice(py, r.motor_commands()))?;
        d.set_item("in_contact", r.in_contact())?;
        Ok(d)
    }

    /// The state of `vehicle` as one row (columns `STATE_COLUMNS`).
    fn state_vector<'py>(&self, py: Python<'py>, vehicle: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let v = self.index(vehicle)?;
        let a = PyArray1::<f64>::zeros(py, 13, false);
        {
            let mut w = a.readwrite();
            write_state_row(&self.inner, v, w.as_slice_mut().expect("fresh array is contiguous"));
        }
        Ok(a)
    }

    /// Contacts that began during the last `step(n)`.
    fn contact_events<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyAny>>> {
        contacts_to_py(py, &self.inner, &self.contacts)
    }

    /// Wind now, world ENU, m/s.
    fn wind_w(&self) -> [f64; 3] {
        self.inner.wind_w().into()
    }

    /// An exact copy of the state; `restore` continues bit-identically.
    fn snapshot(&self) -> Snapshot {
        Snapshot {
            inner: self.inner.snapshot(),
            world: self.world.inner.clone(),
        }
    }

    /// Returns to a snapshot of this simulation (or of another of the same world).
    fn restore(&mut self, snapshot: &Snapshot) -> PyResult<()> {
        snapshot.check_world(&self.world.inner)?;
        self.inner.restore(&snapshot.inner);
        self.contacts.clear();
        Ok(())
    }
}
