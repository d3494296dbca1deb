//! `World` (an immutable, validated [`WorldModel`]) and `WorldBuilder` (a world built in code:
//! vehicles from URDF, obstacles, wind, scripted events), over `rotorsim::world`.

use std::path::PathBuf;
use std::sync::Arc;

use pyo3::prelude::*;
use pyo3::types::PyDict;
use rotorsim::math::{Quat, Transform, Vec3};
use rotorsim::shape::{Geometry, PlacedShape};
use rotorsim::world::file::GustProfile;
use rotorsim::world::{EventKind, Obstacle, ScheduledEvent, VehicleSpec, WorldModel};

use crate::convert::vec3;
use crate::errors;

/// A validated world, loaded from a file or TOML text or built with `WorldBuilder`. Immutable:
/// `to_builder()` makes a variation.
#[pyclass(frozen, module = "rotorsim")]
#[derive(Clone)]
pub struct World {
    pub inner: Arc<WorldModel>,
    /// How to make it again in another process (pickling, Ray tasks).
    origin: Origin,
}

/// Where a world came from.
#[derive(Clone)]
enum Origin {
    /// A file, by absolute path.
    File(PathBuf),
    /// TOML text and the path that named it.
    Toml(Arc<str>, PathBuf),
    /// Built in code (or a variation): not picklable.
    Code,
}

impl World {
    /// A world that can also be simulated (shapes, start poses): checked here, as the CLI does,
    /// so a bad world fails where it is loaded.
    pub fn checked(w: WorldModel) -> PyResult<World> {
        Self::checked_from(w, Origin::Code)
    }

    fn checked_from(w: WorldModel, origin: Origin) -> PyResult<World> {
        rotorsim::sim::Sim::new(w.clone()).map_err(|e| errors::sim_build(&w, e))?;
        Ok(World {
            inner: Arc::new(w),
            origin,
        })
    }

    /// The index of vehicle `v` (an index or a name).
    pub fn vehicle_index(&self, v: &Bound<'_, PyAny>) -> PyResult<usize> {
        if let Ok(name) = v.extract::<String>() {
            return self
                .inner
                .vehicle_index(&name)
                .ok_or_else(|| errors::value(format!("no vehicle named {name:?} in world {:?}", self.inner.name())));
        }
        let i: usize = v
            .extract()
            .map_err(|_| errors::value("vehicle: expected an index or a name"))?;
        if i >= self.inner.vehicles().len() {
            return Err(errors::value(format!(
                "no vehicle with index {i} (world {:?} has {})",
                self.inner.name(),
                self.inner.vehicles().len()
            )));
        }
        Ok(i)
    }
}

#[pymethods]
impl World {
    /// Loads a world file (TOML); vehicle paths are relative to it. Raises WorldError with the
    /// CLI's message (`file:line: field: why`).
    #[staticmethod]
    fn load(py: Python<'_>, path: PathBuf) -> PyResult<World> {
        let w = py.detach(|| WorldModel::load(&path)).map_err(errors::world)?;
        let absolute = std::path::absolute(&path).unwrap_or(path);
        World::checked_from(w, Origin::File(absolute))
    }

    /// A world from TOML text; `path` names it in messages and anchors relative paths (default:
    /// the current directory).
    #[staticmethod]
    #[pyo3(signature = (text, path = None))]
    fn from_toml(py: Python<'_>, text: &str, path: Option<PathBuf>) -> PyResult<World> {
        let path = path.unwrap_or_else(|| PathBuf::from("<string>.toml"));
        let w = py.detach(|| WorldModel::from_str(text, &path)).map_err(errors::world)?;
        World::checked_from(w, Origin::Toml(text.into(), path))
    }

    /// A builder holding this world (for a validated variation).
    fn to_builder(&self) -> WorldBuilder {
        WorldBuilder {
            inner: self.inner.to_builder(),
        }
    }

    /// This world with another seed (sensor noise).
    fn with_seed(&self, seed: u64) -> PyResult<World> {
        let mut b = self.inner.to_builder();
        b.seed(seed);
        World::checked(b.build().map_err(errors::world)?)
    }

    #[getter]
    fn name(&self) -> String {
        self.inner.name().to_string()
    }
    #[getter]
    fn description(&self) -> String {
        self.inner.description().to_string()
    }
    /// The file the world came from (`<name>` for one built in code).
    #[getter]
    fn source(&self) -> PathBuf {
        self.inner.source().to_path_buf()
    }
    /// Physics step, s.
    #[getter]
    fn dt_s(&self) -> f64 {
        self.inner.dt_s()
    }
    /// Scenario length, s.
    #[getter]
    fn duration_s(&self) -> f64 {
        self.inner.duration_s()
    }
    /// Physics steps per control tick.
    #[getter]
    fn control_steps(&self) -> u64 {
        self.inner.sitl().control_steps
    }
    /// Control period, s.
    #[getter]
    fn control_period_s(&self) -> f64 {
        self.inner.control_period_ns() as f64 * 1e-9
    }
    #[getter]
    fn seed(&self) -> u64 {
        self.inner.seed()
    }
    /// Gravity, world ENU, m/s².
    #[getter]
    fn gravity_w(&self) -> [f64; 3] {
        self.inner.gravity_w().into()
    }
    /// Constant wind at the start, world ENU, m/s.
    #[getter]
    fn wind_w(&self) -> [f64; 3] {
        self.inner.wind_w().into()
    }
    /// Vehicle names, in index order.
    #[getter]
    fn vehicles(&self) -> Vec<String> {
        self.inner.vehicles().iter().map(|v| v.name.clone()).collect()
    }
    /// Obstacle names, in index order.
    #[getter]
    fn obstacles(&self) -> Vec<String> {
        self.inner.obstacles().iter().map(|o| o.shape.name.clone()).collect()
    }

    /// What a controller needs to know about vehicle `v` (index or name), as the nominal model
    /// the estimator and controller are given: mass_kg, inertia_kg_m2 (3×3, body FLU), rotors,
    /// max_rotor_speed_rad_s, hover_speed_rad_s, motor_constants (kf, N/(rad/s)²), start pose.
    fn vehicle_info<'py>(&self, py: Python<'py>, v: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyDict>> {
        let spec = &self.inner.vehicles()[self.vehicle_index(v)?];
        let m = &spec.nominal;
        let d = PyDict::new(py);
        d.set_item("name", &spec.name)?;
        d.set_item("model", m.source.display().to_string())?;
        d.set_item("mass_kg", m.mass_kg)?;
        let i = &m.inertia_b;
        let rows: Vec<[f64; 3]> = (0..3).map(|r| [i[(r, 0)], i[(r, 1)], i[(r, 2)]]).collect();
        d.set_item("inertia_kg_m2", rows)?;
        d.set_item("rotors", m.rotors.len())?;
        d.set_item(
            "max_rotor_speed_rad_s",
            m.rotors.iter().map(|r| r.max_speed_rad_s).fold(f64::INFINITY, f64::min),
        )?;
        d.set_item("hover_speed_rad_s", m.hover_speed(self.inner.gravity_w().norm()))?;
        d.set_item(
            "motor_constants",
            m.rotors.iter().map(|r| r.motor_constant).collect::<Vec<_>>(),
        )?;
        let p: [f64; 3] = spec.pose.translation.into();
        let q = spec.pose.rotation;
        d.set_item("position_w", p)?;
        d.set_item("q_wxyz", rotorsim::math::quat_wxyz(&q))?;
        d.set_item("start_rotor_speeds", spec.rotor_speeds.clone())?;
        Ok(d)
    }

    /// The `rotorsim check` summary of the world.
    fn summary(&self) -> String {
        rotorsim::summary::world_summary(&self.inner)
    }

    /// Pickling (Ray tasks, multiprocessing): a world from a file is loaded again from its
    /// absolute path, one from TOML text from the text; a world built in code cannot travel.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, Bound<'py, pyo3::types::PyTuple>)> {
        let ty = py.get_type::<World>();
        match &self.origin {
            Origin::File(p) => Ok((ty.getattr("load")?, (p.clone(),).into_pyobject(py)?)),
            Origin::Toml(text, p) => Ok((
                ty.getattr("from_toml")?,
                (text.to_string(), p.clone()).into_pyobject(py)?,
            )),
            Origin::Code => Err(pyo3::exceptions::PyTypeError::new_err(format!(
                "world {:?} was built in code and cannot be sent to another process: load it from a file or TOML text",
                self.inner.name()
            ))),
        }
    }

    fn __repr__(&self) -> String {
        format!(
            "World({:?}, source={:?}, vehicles={:?}, duration_s={})",
            self.inner.name(),
            self.inner.source().display().to_string(),
            self.vehicles(),
            self.inner.duration_s()
        )
    }
}

/// A world in code: `WorldBuilder("name", dt_s=0.001)`, then vehicles, obstacles, wind and
/// events (each method returns the builder), then `build()`. Starts with a ground plane at
/// z = 0, standard gravity, no wind, 10 s, control at 250 Hz. Values are checked by `build()`
/// (WorldError naming the field).
#[pyclass(module = "rotorsim")]
pub struct WorldBuilder {
    inner: rotorsim::world::WorldBuilder,
}

fn rotation_from_yaw(yaw_rad: f64) -> Quat {
    Quat::from_euler_angles(0.0, 0.0, yaw_rad)
}

impl WorldBuilder {
    fn tick(&self, t_s: f64, what: &str) -> PyResult<u64> {
        if !(t_s.is_finite() && t_s >= 0.0) {
            return Err(errors::value(format!(
                "{what} = {t_s}: must be finite and not negative"
            )));
        }
        Ok(rotorsim::time::step_at_or_after(self.dt_ns(), t_s))
    }

    fn dt_ns(&self) -> u64 {
        self.inner.dt_ns()
    }

    fn obstacle(&mut self, name: &str, geometry: Geometry, position: Vec3, yaw_rad: f64, friction: f64) {
        self.inner.obstacle(Obstacle {
            shape: PlacedShape {
                name: name.to_string(),
                pose: Transform {
                    rotation: rotation_from_yaw(yaw_rad),
                    translation: position,
                },
                geometry,
            },
            friction,
            restitution: 0.0,
            movable: false,
        });
    }

    fn vehicle_of(&self, vehicle: &str) -> PyResult<usize> {
        self.inner
            .vehicle_index(vehicle)
            .ok_or_else(|| errors::value(format!("no vehicle named {vehicle:?} (add it first)")))
    }
}

#[pymethods]
impl WorldBuilder {
    #[new]
    #[pyo3(signature = (name, dt_s = 0.001))]
    fn new(name: &str, dt_s: f64) -> PyResult<Self> {
        Ok(WorldBuilder {
            inner: WorldModel::builder(name, dt_s).map_err(errors::world)?,
        })
    }

    fn seed(mut slf: PyRefMut<'_, Self>, seed: u64) -> PyRefMut<'_, Self> {
        slf.inner.seed(seed);
        slf
    }

    fn duration_s(mut slf: PyRefMut<'_, Self>, seconds: f64) -> PyRefMut<'_, Self> {
        slf.inner.duration_s(seconds);
        slf
    }

    fn control_rate_hz(mut slf: PyRefMut<'_, Self>, hz: f64) -> PyRefMut<'_, Self> {
        slf.inner.control_rate_hz(hz);
        slf
    }

    fn description<'py>(mut slf: PyRefMut<'py, Self>, text: &str) -> PyRefMut<'py, Self> {
        slf.inner.description(text);
        slf
    }

    /// Constant wind, world ENU, m/s.
    fn wind_w<'py>(mut slf: PyRefMut<'py, Self>, wind: &Bound<'py, PyAny>) -> PyResult<PyRefMut<'py, Self>> {
        let w = vec3(wind, "wind_w")?;
        slf.inner.wind_w(w);
        Ok(slf)
    }

    /// No ground plane (free space).
    fn no_ground(mut slf: PyRefMut<'_, Self>) -> PyRefMut<'_, Self> {
        slf.inner.ground(None);
        slf
    }

    /// A vehicle from a URDF at `position` (world ENU, m), upright with `yaw_rad`, rotors at
    /// hover speed if `hover`. `sensors` is a preset name (`thesis`, `px4-iris-classic`,
    /// `px4-x500`) or None for the defaults. The mission (what the built-in `mission`
    /// controller flies): take off to `takeoff_altitude`, hold `hold_s`, fly `waypoints`
    /// (world ENU, m), flip 360° at `flip_altitude` if given (planned over `flip_duration_s`),
    /// land if `land`.
    #[allow(clippy::too_many_arguments)]
    #[pyo3(signature = (name, urdf, position, *, yaw_rad = 0.0, hover = false, sensors = None,
                        takeoff_altitude = None, hold_s = None, waypoints = None, flip_altitude = None,
                        flip_duration_s = 1.0, land = false))]
    fn vehicle<'py>(
        mut slf: PyRefMut<'py, Self>,
        name: &str,
        urdf: PathBuf,
        position: &Bound<'py, PyAny>,
        yaw_rad: f64,
        hover: bool,
        sensors: Option<&str>,
        takeoff_altitude: Option<f64>,
        hold_s: Option<f64>,
        waypoints: Option<Vec<[f64; 3]>>,
        flip_altitude: Option<f64>,
        flip_duration_s: f64,
        land: bool,
    ) -> PyResult<PyRefMut<'py, Self>> {
        let py = slf.py();
        let model = py
            .detach(|| rotorsim::model::load_vehicle(&urdf))
            .map_err(|e| errors::WorldError::new_err(format!("{}: {e}", urdf.display())))?;
        let p = vec3(position, "position")?;
        let g = slf.inner.gravity().norm();
        let mut spec = VehicleSpec::new(name, model, p, g, hover);
        spec.pose.rotation = rotation_from_yaw(yaw_rad);
        if let Some(preset) = sensors {
            spec.sensors = rotorsim::sensors::SensorConfig::preset(preset).ok_or_else(|| {
                errors::value(format!(
                    "sensors = {preset:?}: no such preset (expected one of: {})",
                    rotorsim::sensors::SensorConfig::PRESETS.join(", ")
                ))
            })?;
        }
        spec.mission.takeoff_altitude = takeoff_altitude;
        if let Some(h) = hold_s {
            spec.mission.hold_s = h;
        }
        spec.mission.waypoints = waypoints.unwrap_or_default();
        if let Some(a) = flip_altitude {
            spec.mission.flip = Some(rotorsim::world::FlipConfig {
                altitude: Some(a),
                duration_s: flip_duration_s,
            });
        }
        spec.mission.land = land;
        slf.inner.vehicle(spec);
        Ok(slf)
    }

    /// A box obstacle of `size` (full extents x, y, z, m) centred at `position`.
    #[pyo3(signature = (name, size, position, *, yaw_rad = 0.0, friction = 0.8))]
    fn box_obstacle<'py>(
        mut slf: PyRefMut<'py, Self>,
        name: &str,
        size: &Bound<'py, PyAny>,
        position: &Bound<'py, PyAny>,
        yaw_rad: f64,
        friction: f64,
    ) -> PyResult<PyRefMut<'py, Self>> {
        let half_extents = vec3(size, "size")? / 2.0;
        let p = vec3(position, "position")?;
        slf.obstacle(name, Geometry::Box { half_extents }, p, yaw_rad, friction);
        Ok(slf)
    }

    /// A vertical cylinder obstacle centred at `position`.
    #[pyo3(signature = (name, radius, length, position, *, friction = 0.8))]
    fn cylinder_obstacle<'py>(
        mut slf: PyRefMut<'py, Self>,
        name: &str,
        radius: f64,
        length: f64,
        position: &Bound<'py, PyAny>,
        friction: f64,
    ) -> PyResult<PyRefMut<'py, Self>> {
        let p = vec3(position, "position")?;
        let geometry = Geometry::Cylinder {
            radius,
            half_length: length / 2.0,
        };
        slf.obstacle(name, geometry, p, 0.0, friction);
        Ok(slf)
    }

    /// A sphere obstacle centred at `position`.
    #[pyo3(signature = (name, radius, position, *, friction = 0.8))]
    fn sphere_obstacle<'py>(
        mut slf: PyRefMut<'py, Self>,
        name: &str,
        radius: f64,
        position: &Bound<'py, PyAny>,
        friction: f64,
    ) -> PyResult<PyRefMut<'py, Self>> {
        let p = vec3(position, "position")?;
        slf.obstacle(name, Geometry::Sphere { radius }, p, 0.0, friction);
        Ok(slf)
    }

    /// A gust at `t_s`: the wind changes by `delta_w` (world ENU, m/s) for `duration_s`, as a
    /// step or a 1−cos profile (`profile="step"|"1-cos"`).
    #[pyo3(signature = (t_s, delta_w, duration_s, profile = "step"))]
    fn gust<'py>(
        mut slf: PyRefMut<'py, Self>,
        t_s: f64,
        delta_w: &Bound<'py, PyAny>,
        duration_s: f64,
        profile: &str,
    ) -> PyResult<PyRefMut<'py, Self>> {
        let profile = match profile {
            "step" => GustProfile::Step,
            "1-cos" | "one-minus-cosine" => GustProfile::OneMinusCosine,
            other => {
                return Err(errors::value(format!(
                    "profile = {other:?}: expected \"step\" or \"1-cos\""
                )))
            }
        };
        let tick = slf.tick(t_s, "t_s")?;
        let end_tick = slf.tick(t_s + duration_s, "t_s + duration_s")?;
        let delta_w = vec3(delta_w, "delta_w")?;
        slf.inner.event(ScheduledEvent {
            tick,
            kind: EventKind::Gust {
                delta_w,
                end_tick,
                profile,
            },
        });
        Ok(slf)
    }

    /// The constant wind becomes `wind_w` (world ENU, m/s) at `t_s`.
    fn set_wind<'py>(
        mut slf: PyRefMut<'py, Self>,
        t_s: f64,
        wind_w: &Bound<'py, PyAny>,
    ) -> PyResult<PyRefMut<'py, Self>> {
        let tick = slf.tick(t_s, "t_s")?;
        let wind_w = vec3(wind_w, "wind_w")?;
        slf.inner.event(ScheduledEvent {
            tick,
            kind: EventKind::SetWind { wind_w },
        });
        Ok(slf)
    }

    /// A force `force_w` (world ENU, N) on `vehicle`'s centre of mass from `t_s` for `duration_s`.
    fn push<'py>(
        mut slf: PyRefMut<'py, Self>,
        vehicle: &str,
        t_s: f64,
        force_w: &Bound<'py, PyAny>,
        duration_s: f64,
    ) -> PyResult<PyRefMut<'py, Self>> {
        let v = slf.vehicle_of(vehicle)?;
        let tick = slf.tick(t_s, "t_s")?;
        let end_tick = slf.tick(t_s + duration_s, "t_s + duration_s")?;
        let force_w = vec3(force_w, "force_w")?;
        slf.inner.event(ScheduledEvent {
            tick,
            kind: EventKind::Push {
                vehicle: v,
                force_w,
                end_tick,
            },
        });
        Ok(slf)
    }

    /// Rotor `rotor` of `vehicle` fails for good at `t_s`.
    fn motor_failure<'py>(
        mut slf: PyRefMut<'py, Self>,
        vehicle: &str,
        rotor: usize,
        t_s: f64,
    ) -> PyResult<PyRefMut<'py, Self>> {
        let v = slf.vehicle_of(vehicle)?;
        let tick = slf.tick(t_s, "t_s")?;
        slf.inner.event(ScheduledEvent {
            tick,
            kind: EventKind::MotorFailure { vehicle: v, rotor },
        });
        Ok(slf)
    }

    /// The validated world (WorldError naming the field if something is wrong).
    fn build(&self, py: Python<'_>) -> PyResult<World> {
        let w = py.detach(|| self.inner.build()).map_err(errors::world)?;
        World::checked(w)
    }
}
