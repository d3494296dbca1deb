//! `Runner`: the world side of a closed loop driven from Python, one control tick at a time,
//! with every vehicle's sensors (IMU, baro, mag, GPS, rangefinder, ESC, ground truth), over
//! [`rotorsim::run::WorldRunner`].

use pyo3::prelude::*;
use pyo3::types::PyDict;
use rotorsim::messages::{ActuatorMotors, Stamp};

use crate::convert::{f64_vec, to_py};
use crate::errors;
use crate::sim::contacts_to_py;
use crate::world::World;

/// The world side of a run: per control tick, `frame(v)` (the sensor samples of the interval
/// that ended now), `apply(v, commands)`, then `advance()` to the next tick. The same type the
/// CLI's `run` and `sitl` drive, so a loop written against it sees the same sensors.
#[pyclass(module = "rotorsim")]
pub struct Runner {
    inner: rotorsim::run::WorldRunner,
    world: World,
}

#[pymethods]
impl Runner {
    #[new]
    fn new(world: &World) -> PyResult<Self> {
        let inner = rotorsim::run::WorldRunner::new((*world.inner).clone()).map_err(errors::run)?;
        Ok(Runner {
            inner,
            world: world.clone(),
        })
    }

    /// Control tick now.
    #[getter]
    fn tick(&self) -> u64 {
        self.inner.tick()
    }

    /// Last tick of the scenario.
    #[getter]
    fn end_tick(&self) -> u64 {
        self.inner.end_tick()
    }

    /// The scenario's last tick is reached.
    #[getter]
    fn finished(&self) -> bool {
        self.inner.finished()
    }

    /// Simulated time, s.
    #[getter]
    fn time_s(&self) -> f64 {
        self.inner.sim().time_s()
    }

    /// The sensor frame of `vehicle` (index or name) for this tick, as a dict: `clock` (stamp,
    /// flags, which sensors are present), `odometry` (ground truth: position_m, velocity_m_s,
    /// q_wxyz, angular_velocity_rad_s) and `imu`, `baro`, `mag`, `gps`, `range`, `esc` (each
    /// None when the sensor has no new sample this tick). Fields and units as in
    /// docs/messages.md.
    fn frame<'py>(&mut self, py: Python<'py>, vehicle: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyDict>> {
        let v = self.world.vehicle_index(vehicle)?;
        let f = self
            .inner
            .frame(v)
            .ok_or_else(|| pyo3::exceptions::PyValueError::new_err(format!("no vehicle with index {v}")))?;
        let d = PyDict::new(py);
        d.set_item("clock", to_py(py, &f.clock)?)?;
        d.set_item("odometry", to_py(py, &f.odometry)?)?;
        d.set_item("imu", to_py(py, &f.imu)?)?;
        d.set_item("baro", to_py(py, &f.baro)?)?;
        d.set_item("mag", to_py(py, &f.mag)?)?;
        d.set_item("gps", to_py(py, &f.gps)?)?;
        d.set_item("range", to_py(py, &f.range)?)?;
        let esc = match &f.esc {
            Some(e) => {
                let e2 = to_py(py, e)?.cast_into::<PyDict>()?;
                // Only the vehicle's rotors, not the message's fixed-size slots.
                e2.set_item("rotor_speed_rad_s", &e.rotor_speed_rad_s[..e.count as usize])?;
                e2.into_any()
            }
            None => py.None().into_bound(py),
        };
        d.set_item("esc", esc)?;
        Ok(d)
    }

    /// Rotor speed commands for `vehicle` (rad/s, motor order) for this tick.
    fn apply(&mut self, vehicle: &Bound<'_, PyAny>, commands: &Bound<'_, PyAny>) -> PyResult<()> {
        let v = self.world.vehicle_index(vehicle)?;
        let n = self.world.inner.vehicles()[v].model.rotors.len();
        let c = f64_vec(commands, "commands", Some(n))?;
        let stamp = Stamp {
            tick: self.inner.tick(),
            time_ns: self.inner.tick() * self.world.inner.control_period_ns(),
        };
        self.inner
            .apply(v, &ActuatorMotors::new(stamp, &c, true))
            .map_err(errors::run)
    }

    /// Physics steps to the next control tick (GIL released), sampling the sensors.
    fn advance(&mut self, py: Python<'_>) -> PyResult<()> {
        let inner = &mut self.inner;
        py.detach(|| inner.advance()).map_err(errors::run)
    }

    /// Contacts that began during the last `advance()`.
    fn contact_events<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyAny>>> {
        contacts_to_py(py, self.inner.sim(), self.inner.contacts())
    }
}
