//! `VecSim`: N independent copies of a world's physics stepped in parallel (rayon, GIL
//! released, no Python per environment), with batched numpy I/O and optional per-copy domain
//! randomisation. The batch is what the gymnasium vector environment steps.

use std::f64::consts::TAU;
use std::sync::Arc;

use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use rotorsim::math::attitude::RollCounter;
use rotorsim::math::Vec3;
use rotorsim::model::ModelOverrides;
use rotorsim::run::RunError;
use rotorsim::sim::{RigidState, Sim, Snapshot};
use rotorsim::world::WorldModel;

use crate::convert::f64_matrix;
use crate::errors;
use crate::sim::{step_n, write_state_row};
use crate::world::World;

/// Columns of `VecSim.params()`: the physics of each copy relative to the world's.
const PARAM_COLUMNS: usize = 6;

/// Half-widths of the uniform domain randomisation (0.1: ±10 %), and the largest horizontal
/// wind speed drawn (m/s, random heading).
#[derive(Debug, Clone, Copy, Default)]
struct Randomization {
    mass: f64,
    inertia: f64,
    kf: f64,
    wind_m_s: f64,
}

impl Randomization {
    fn is_none(&self) -> bool {
        self.mass == 0.0 && self.inertia == 0.0 && self.kf == 0.0 && self.wind_m_s == 0.0
    }
}

/// One copy: its simulation, the snapshot a reset returns to, its draw.
struct Env {
    sim: Sim,
    start: Snapshot,
    rng: ChaCha8Rng,
    /// mass, inertia and kf scales, wind x, y, z (m/s).
    params: [f64; PARAM_COLUMNS],
    diverged: bool,
    /// Cumulative roll since the reset (updated every `step`; a control tick turns far less
    /// than the π the counter allows).
    roll: RollCounter,
}

fn draw(rng: &mut ChaCha8Rng, r: &Randomization) -> [f64; PARAM_COLUMNS] {
    let mut scale = |half: f64| {
        if half > 0.0 {
            rng.random_range(1.0 - half..=1.0 + half)
        } else {
            1.0
        }
    };
    let (m, i, k) = (scale(r.mass), scale(r.inertia), scale(r.kf));
    let (speed, heading) = if r.wind_m_s > 0.0 {
        (
            rng.random_range(0.0..=r.wind_m_s),
            rng.random_range(0.0..std::f64::consts::TAU),
        )
    } else {
        (0.0, 0.0)
    };
    [m, i, k, speed * heading.cos(), speed * heading.sin(), 0.0]
}

/// The world of one draw: every vehicle's physics scaled (its nominal model unchanged), wind
/// added to the world's.
fn varied(world: &Arc<WorldModel>, p: &[f64; PARAM_COLUMNS]) -> Result<Arc<WorldModel>, RunError> {
    if p[..3] == [1.0, 1.0, 1.0] && p[3..] == [0.0, 0.0, 0.0] {
        return Ok(world.clone());
    }
    let mut b = world.to_builder();
    b.wind_w(world.wind_w() + Vec3::new(p[3], p[4], p[5]));
    let o = ModelOverrides {
        mass_scale: Some(p[0]),
        inertia_scale: Some(p[1]),
        motor_constant_scale: Some(p[2]),
        ..Default::default()
    };
    for spec in b.vehicles_mut() {
        spec.model = o.apply(&spec.model).map_err(|error| RunError::Mismatch {
            vehicle: spec.name.clone(),
            error,
        })?;
    }
    Ok(Arc::new(b.build()?))
}

impl Env {
    fn new(world: &Arc<WorldModel>, seed: u64, r: &Randomization) -> Result<Env, RunError> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let params = draw(&mut rng, r);
        let sim = Sim::new(varied(world, &params)?)?;
        let start = sim.snapshot();
        let mut roll = RollCounter::default();
        roll.reset(&sim.vehicle(0).expect("vehicle 0 checked").state().q_wb);
        Ok(Env {
            sim,
            start,
            rng,
            params,
            diverged: false,
            roll,
        })
    }

    /// Back to the start; with randomisation, a new draw (a new simulation of it).
    fn reset(&mut self, world: &Arc<WorldModel>, r: &Randomization) -> Result<(), RunError> {
        if r.is_none() {
            self.sim.restore(&self.start);
        } else {
            self.params = draw(&mut self.rng, r);
            self.sim = Sim::new(varied(world, &self.params)?)?;
            self.start = self.sim.snapshot();
        }
        self.diverged = false;
        self.restart_roll();
        Ok(())
    }

    fn restart_roll(&mut self) {
        self.roll
            .reset(&self.sim.vehicle(0).expect("vehicle 0 checked").state().q_wb);
    }

    /// Sets vehicle 0's commands (rad/s; count and finiteness checked by the caller), unless
    /// the copy diverged.
    fn command(&mut self, commands: &[f64]) {
        if !self.diverged {
            self.sim
                .set_motor_commands(0, commands)
                .expect("count and finiteness checked");
        }
    }

    /// Steps `steps` physics steps unless the copy diverged (it then stays where it stopped).
    fn advance(&mut self, steps: u64) {
        if self.diverged {
            return;
        }
        let mut contacts = Vec::new();
        if step_n(&mut self.sim, steps, &mut contacts).is_err() {
            self.diverged = true;
        }
    }

    /// Brings the cumulative roll up to the attitude now.
    fn update_roll(&mut self) {
        if !self.diverged {
            self.roll
                .update(&self.sim.vehicle(0).expect("vehicle 0 checked").state().q_wb);
        }
    }

    /// The task observation row of this copy into `o` (float32: position minus `target`,
    /// velocity, attitude, body rates, rotor speeds times `inv_max_speed`, then the cumulative
    /// roll over 2π if `roll_obs`; each computed in f64 and rounded once, as numpy would) and
    /// its per-step task figures.
    fn task_row(&self, target: &[f64; 3], inv_max_speed: f64, roll_obs: bool, o: &mut [f32]) -> TaskRow {
        let mut raw = [0.0; 13];
        write_state_row(&self.sim, 0, &mut raw);
        let v = self.sim.vehicle(0).expect("vehicle 0 checked");
        let e = [raw[0] - target[0], raw[1] - target[1], raw[2] - target[2]];
        for (k, x) in e.iter().chain(&raw[3..]).enumerate() {
            o[k] = *x as f32;
        }
        let speeds = v.rotor_speeds();
        for (k, w) in speeds.iter().enumerate() {
            o[13 + k] = (w * inv_max_speed) as f32;
        }
        let roll = self.roll.total_rad();
        if roll_obs {
            o[13 + speeds.len()] = (roll / TAU) as f32;
        }
        let norm = |x: &[f64]| (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt();
        let distance_m = norm(&e);
        let reward = 1.0 - distance_m - 0.1 * norm(&raw[3..6]) - 0.05 * norm(&raw[10..13]);
        TaskRow {
            hover_reward: if reward.is_finite() { reward } else { DIVERGED_REWARD },
            distance_m,
            crashed: raw[2] < CRASH_ALTITUDE_M || v.in_contact() || self.diverged,
            roll_rad: roll,
        }
    }
}

/// A task's per-copy figures of one step (see `VecSim.step_task`).
#[derive(Debug, Clone, Copy, Default)]
struct TaskRow {
    hover_reward: f64,
    distance_m: f64,
    crashed: bool,
    roll_rad: f64,
}

/// Below this altitude of the body origin (m) a task counts a crash.
const CRASH_ALTITUDE_M: f64 = 0.1;

/// The reward of a copy whose state is not finite (it diverged).
const DIVERGED_REWARD: f64 = -10.0;

/// Physics steps of all copies together (copies × steps) between two checks for a signal
/// (Ctrl-C) during a long `step`: about 20 ms of stepping.
const STEPS_BETWEEN_SIGNAL_CHECKS: u64 = 20_000;

/// Runs `work` over every copy, in parallel from two copies on.
fn for_each_env<T: Send>(envs: &mut [Env], items: Vec<T>, work: impl Fn(&mut Env, T) + Sync + Send) {
    if envs.len() > 1 {
        envs.par_iter_mut().zip(items).for_each(|(e, t)| work(e, t));
    } else {
        envs.iter_mut().zip(items).for_each(|(e, t)| work(e, t));
    }
}

/// Normalised actions (n, rotors), float32 or float64, finite, as f64 values (row major).
fn actions_matrix(obj: &Bound<'_, PyAny>, n: usize, rotors: usize) -> PyResult<Vec<f64>> {
    let shape_err = |shape: &[usize]| errors::value(format!("actions: expected shape ({n}, {rotors}), got {shape:?}"));
    let v: Vec<f64> = if let Ok(a) = obj.extract::<PyReadonlyArray2<'_, f32>>() {
        if a.shape() != [n, rotors] {
            return Err(shape_err(a.shape()));
        }
        a.as_array().iter().map(|&x| f64::from(x)).collect()
    } else if let Ok(a) = obj.extract::<PyReadonlyArray2<'_, f64>>() {
        if a.shape() != [n, rotors] {
            return Err(shape_err(a.shape()));
        }
        a.as_array().iter().copied().collect()
    } else {
        return Err(errors::value(format!(
            "actions: expected a float32 or float64 array of shape ({n}, {rotors})"
        )));
    };
    if let Some((idx, x)) = v.iter().enumerate().find(|(_, x)| !x.is_finite()) {
        return Err(errors::value(format!(
            "actions[{}, {}] = {x}: must be finite",
            idx / rotors,
            idx % rotors
        )));
    }
    Ok(v)
}

/// N copies of a world's physics (vehicle 0 of each is the one commanded and observed):
/// `VecSim(world, n, seed=0, mass=0, inertia=0, kf=0, wind_m_s=0)`. Copy i draws its
/// randomisation from seed + i (uniform ±mass, ±inertia, ±kf fractions, horizontal wind up to
/// wind_m_s at a random heading), again at every reset of it.
#[pyclass(module = "rotorsim")]
pub struct VecSim {
    world: Arc<WorldModel>,
    envs: Vec<Env>,
    rotors: usize,
    randomization: Randomization,
}

impl VecSim {
    /// Observation columns: the state row, rotor speeds, then cumulative roll, contact and
    /// divergence flags (one array per step: one call from Python, not four).
    fn obs_width(&self) -> usize {
        13 + self.rotors + 3
    }

    fn observe_into(&self, out: &mut [f64]) {
        let w = self.obs_width();
        let rotors = self.rotors;
        let fill = |e: &Env, o: &mut [f64]| {
            write_state_row(&e.sim, 0, &mut o[..13]);
            let v = e.sim.vehicle(0).expect("vehicle 0 checked");
            o[13..13 + rotors].copy_from_slice(v.rotor_speeds());
            o[13 + rotors] = e.roll.total_rad();
            o[14 + rotors] = f64::from(u8::from(v.in_contact()));
            o[15 + rotors] = f64::from(u8::from(e.diverged));
        };
        if self.envs.len() > 1 {
            self.envs
                .par_iter()
                .zip(out.par_chunks_mut(w))
                .for_each(|(e, o)| fill(e, o));
        } else {
            self.envs.iter().zip(out.chunks_mut(w)).for_each(|(e, o)| fill(e, o));
        }
    }

    /// Sets every copy's commands (`flat`: n × rotors, row major, rad/s, finite) and steps
    /// them `steps` physics steps, in parallel with the GIL released. Between chunks of about
    /// [`STEPS_BETWEEN_SIGNAL_CHECKS`] copy-steps it takes the GIL to check for a signal: a
    /// Ctrl-C then raises KeyboardInterrupt (the copies part-way). Chunking changes nothing
    /// else: each copy takes the same physics steps in the same order.
    fn command_and_advance(&mut self, py: Python<'_>, flat: &[f64], steps: u64) -> PyResult<()> {
        let rotors = self.rotors;
        let envs = &mut self.envs;
        let chunk = (STEPS_BETWEEN_SIGNAL_CHECKS / envs.len() as u64).max(1);
        let (mut left, mut first) = (steps, true);
        loop {
            let k = left.min(chunk);
            let last = k == left;
            let rows: Vec<&[f64]> = flat.chunks(rotors).collect();
            py.detach(|| {
                for_each_env(envs, rows, |e, c| {
                    if first {
                        e.command(c);
                    }
                    e.advance(k);
                    if last {
                        e.update_roll();
                    }
                })
            });
            if last {
                return Ok(());
            }
            left -= k;
            first = false;
            py.check_signals()?;
        }
    }

    /// The task outputs of every copy now (see `step_task`).
    fn task_outputs<'py>(
        &self,
        py: Python<'py>,
        targets: &[[f64; 3]],
        max_speed_rad_s: f64,
        roll_obs: bool,
    ) -> PyResult<TaskOutputs<'py>> {
        let n = self.envs.len();
        let width = 13 + self.rotors + usize::from(roll_obs);
        let inv_max = 1.0 / max_speed_rad_s;
        let mut obs = vec![0.0f32; n * width];
        let mut rows = vec![TaskRow::default(); n];
        py.detach(|| {
            let work = |((e, o), (t, r)): TaskItem<'_>| {
                *r = e.task_row(t, inv_max, roll_obs, o);
            };
            if n > 1 {
                self.envs
                    .par_iter()
                    .zip(obs.par_chunks_mut(width))
                    .zip(targets.par_iter().zip(rows.par_iter_mut()))
                    .for_each(work);
            } else {
                self.envs
                    .iter()
                    .zip(obs.chunks_mut(width))
                    .zip(targets.iter().zip(rows.iter_mut()))
                    .for_each(work);
            }
        });
        Ok((
            PyArray1::from_vec(py, obs).reshape([n, width])?,
            PyArray1::from_vec(py, rows.iter().map(|r| r.hover_reward).collect()),
            PyArray1::from_vec(py, rows.iter().map(|r| r.distance_m).collect()),
            PyArray1::from_vec(py, rows.iter().map(|r| r.crashed).collect()),
            PyArray1::from_vec(py, rows.iter().map(|r| r.roll_rad).collect()),
        ))
    }
}

/// One copy's share of `task_outputs`: the copy and its observation row, its target and its
/// figures.
type TaskItem<'a> = ((&'a Env, &'a mut [f32]), (&'a [f64; 3], &'a mut TaskRow));

/// What `VecSim.step_task` and `observe_task` return: observation (float32, n × width),
/// hover reward, distance to the target (m), crashed, cumulative roll (rad).
type TaskOutputs<'py> = (
    Bound<'py, PyArray2<f32>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<bool>>,
    Bound<'py, PyArray1<f64>>,
);

/// Task targets (n, 3; world ENU, m; finite) as rows.
fn target_rows(obj: &Bound<'_, PyAny>, n: usize) -> PyResult<Vec<[f64; 3]>> {
    let t = f64_matrix(obj, "targets", n, 3)?;
    let rows: Vec<[f64; 3]> = t.as_array().rows().into_iter().map(|r| [r[0], r[1], r[2]]).collect();
    if let Some(i) = rows.iter().position(|r| !r.iter().all(|x| x.is_finite())) {
        return Err(errors::value(format!("targets[{i}] = {:?}: must be finite", rows[i])));
    }
    Ok(rows)
}

/// A maximum rotor speed for normalised actions: finite and positive, rad/s.
fn max_speed(v: f64) -> PyResult<f64> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(errors::value(format!(
            "max_speed_rad_s = {v}: must be finite and positive"
        )))
    }
}

#[pymethods]
impl VecSim {
    #[new]
    #[allow(clippy::too_many_arguments)]
    #[pyo3(signature = (world, n, seed = 0, *, mass = 0.0, inertia = 0.0, kf = 0.0, wind_m_s = 0.0))]
    fn new(
        py: Python<'_>,
        world: &World,
        n: usize,
        seed: u64,
        mass: f64,
        inertia: f64,
        kf: f64,
        wind_m_s: f64,
    ) -> PyResult<Self> {
        if n == 0 {
            return Err(errors::value("n: at least one copy"));
        }
        for (name, v, max) in [
            ("mass", mass, 0.9),
            ("inertia", inertia, 0.9),
            ("kf", kf, 0.9),
            ("wind_m_s", wind_m_s, 100.0),
        ] {
            if !(v.is_finite() && (0.0..=max).contains(&v)) {
                return Err(errors::value(format!("{name} = {v}: must be in [0, {max}]")));
            }
        }
        let rotors = match world.inner.vehicles().first() {
            Some(v) => v.model.rotors.len(),
            None => return Err(errors::value(format!("world {:?} has no vehicle", world.inner.name()))),
        };
        let randomization = Randomization {
            mass,
            inertia,
            kf,
            wind_m_s,
        };
        let w = world.inner.clone();
        let envs = py
            .detach(|| {
                (0..n)
                    .into_par_iter()
                    .map(|i| Env::new(&w, seed.wrapping_add(i as u64), &randomization))
                    .collect::<Result<Vec<_>, _>>()
            })
            .map_err(|e| errors::WorldError::new_err(e.to_string()))?;
        Ok(VecSim {
            world: world.inner.clone(),
            envs,
            rotors,
            randomization,
        })
    }

    /// Number of copies.
    fn __len__(&self) -> usize {
        self.envs.len()
    }

    /// Rotors of the commanded vehicle.
    #[getter]
    fn rotors(&self) -> usize {
        self.rotors
    }

    /// Physics steps per control tick of the world (the default of `step`).
    #[getter]
    fn control_steps(&self) -> u64 {
        self.world.sitl().control_steps
    }

    /// Sets every copy's rotor commands (`commands`: float64, shape (n, rotors), rad/s) and
    /// steps each `steps` physics steps (default: one control tick), in parallel with the GIL
    /// released. Returns the observation (n, 13 + rotors + 3): `STATE_COLUMNS`, the rotor
    /// speeds (rad/s), the cumulative roll since the reset (rad), 1.0 if the vehicle touched
    /// something with impulse in the last step, 1.0 if its state diverged (the copy then
    /// stops until reset). A long step checks for Ctrl-C now and then: KeyboardInterrupt,
    /// the copies left part-way.
    #[pyo3(signature = (commands, steps = None))]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        commands: &Bound<'py, PyAny>,
        steps: Option<u64>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let n = self.envs.len();
        let rotors = self.rotors;
        let cmds = f64_matrix(commands, "commands", n, rotors)?;
        let flat: Vec<f64> = cmds.as_array().iter().copied().collect();
        if let Some((idx, v)) = flat.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(errors::value(format!(
                "commands[{}, {}] = {v}: must be finite",
                idx / rotors,
                idx % rotors
            )));
        }
        let steps = steps.unwrap_or(self.world.sitl().control_steps);
        self.command_and_advance(py, &flat, steps)?;
        self.observe(py)
    }

    /// One control tick of a gymnasium task (python/rotorsim/envs.py), with everything per
    /// copy in Rust: `actions` (n, rotors; float32 or float64, finite) are normalised rotor
    /// commands, clipped to [-1, 1] (-1: 0 rad/s, +1: `max_speed_rad_s`, linear between);
    /// every copy steps one control tick; `targets` (n, 3; world ENU, m) are read before the
    /// step. Returns, as `observe_task`: the observation (float32, n × (13 + rotors [+ 1])):
    /// position minus target, velocity, attitude (w, x, y, z), body rates, rotor speeds over
    /// `max_speed_rad_s`, then, if `roll_obs`, the cumulative roll over 2π; the hover reward
    /// 1 - |e_p| - 0.1 |v| - 0.05 |w| (-10 for a diverged copy); the distance to the target
    /// (m); crashed (below 0.1 m, touching something, or diverged); the cumulative roll (rad).
    #[pyo3(signature = (actions, targets, max_speed_rad_s, roll_obs = false))]
    fn step_task<'py>(
        &mut self,
        py: Python<'py>,
        actions: &Bound<'py, PyAny>,
        targets: &Bound<'py, PyAny>,
        max_speed_rad_s: f64,
        roll_obs: bool,
    ) -> PyResult<TaskOutputs<'py>> {
        let n = self.envs.len();
        let a = actions_matrix(actions, n, self.rotors)?;
        let targets = target_rows(targets, n)?;
        let max = max_speed(max_speed_rad_s)?;
        // As numpy did it: (clip(a, -1, 1) + 1) * (0.5 max), in f64.
        let half = 0.5 * max;
        let cmds: Vec<f64> = a.iter().map(|&x| (x.clamp(-1.0, 1.0) + 1.0) * half).collect();
        self.command_and_advance(py, &cmds, self.world.sitl().control_steps)?;
        self.task_outputs(py, &targets, max, roll_obs)
    }

    /// The task figures now, as `step_task` returns them (for the first observation after a
    /// reset).
    #[pyo3(signature = (targets, max_speed_rad_s, roll_obs = false))]
    fn observe_task<'py>(
        &self,
        py: Python<'py>,
        targets: &Bound<'py, PyAny>,
        max_speed_rad_s: f64,
        roll_obs: bool,
    ) -> PyResult<TaskOutputs<'py>> {
        let targets = target_rows(targets, self.envs.len())?;
        self.task_outputs(py, &targets, max_speed(max_speed_rad_s)?, roll_obs)
    }

    /// The observation (n, 13 + rotors + 3) now, as `step` returns it.
    fn observe<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let n = self.envs.len();
        let mut out = vec![0.0; n * self.obs_width()];
        py.detach(|| self.observe_into(&mut out));
        PyArray1::from_vec(py, out).reshape([n, self.obs_width()])
    }

    /// Copies whose state diverged (bool, n).
    fn diverged<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        PyArray1::from_vec(py, self.envs.iter().map(|e| e.diverged).collect())
    }

    /// Copies whose vehicle touched something with impulse in the last step (bool, n).
    fn in_contact<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        PyArray1::from_vec(
            py,
            self.envs
                .iter()
                .map(|e| e.sim.vehicle(0).is_some_and(|v| v.in_contact()))
                .collect(),
        )
    }

    /// Cumulative roll of each copy since its reset (rad, n; `rotorsim::math::attitude`: a
    /// full flip reads 2π whatever the yaw and pitch on the way).
    fn cumulative_roll<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.envs.iter().map(|e| e.roll.total_rad()).collect())
    }

    /// Simulated time of each copy, s (n).
    fn time_s<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.envs.iter().map(|e| e.sim.time_s()).collect())
    }

    /// Each copy's draw (n, 6): mass, inertia and kf scales, wind x, y, z added (m/s).
    fn params<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let flat: Vec<f64> = self.envs.iter().flat_map(|e| e.params).collect();
        PyArray1::from_vec(py, flat).reshape([self.envs.len(), PARAM_COLUMNS])
    }

    /// Resets copies `indices` (all if None) to the world's start (a new draw of their
    /// randomisation), then, if given, places them: `state` (len(indices), 13) in
    /// `STATE_COLUMNS` layout and `rotor_speeds` (len(indices), rotors).
    #[pyo3(signature = (indices = None, state = None, rotor_speeds = None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        indices: Option<Vec<usize>>,
        state: Option<&Bound<'py, PyAny>>,
        rotor_speeds: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<()> {
        let n = self.envs.len();
        let indices = indices.unwrap_or_else(|| (0..n).collect());
        if let Some(&bad) = indices.iter().find(|&&i| i >= n) {
            return Err(errors::value(format!("indices: {bad} out of range for {n} copies")));
        }
        let k = indices.len();
        let state = state.map(|s| f64_matrix(s, "state", k, 13)).transpose()?;
        let speeds = rotor_speeds
            .map(|s| f64_matrix(s, "rotor_speeds", k, self.rotors))
            .transpose()?;
        let (world, r) = (self.world.clone(), self.randomization);
        // Row of each copy picked (linear in n: a vector env resets its finished copies at
        // almost every step).
        let mut row_of = vec![None; n];
        for (row, &i) in indices.iter().enumerate() {
            if row_of[i].replace(row).is_some() {
                return Err(errors::value(format!("indices: {i} given twice")));
            }
        }
        let mut picked: Vec<(usize, &mut Env)> = self
            .envs
            .iter_mut()
            .zip(row_of)
            .filter_map(|(e, row)| row.map(|r| (r, e)))
            .collect();
        picked.sort_by_key(|(row, _)| *row);
        py.detach(|| picked.par_iter_mut().try_for_each(|(_, e)| e.reset(&world, &r)))
            .map_err(|e| errors::WorldError::new_err(e.to_string()))?;
        for (row, (_, e)) in picked.iter_mut().enumerate() {
            if let Some(s) = &state {
                let s = s.as_array();
                let s = s.row(row);
                let rs = RigidState {
                    position_w: Vec3::new(s[0], s[1], s[2]),
                    velocity_w: Vec3::new(s[3], s[4], s[5]),
                    q_wb: rotorsim::math::quat_from_wxyz([s[6], s[7], s[8], s[9]]),
                    omega_b: Vec3::new(s[10], s[11], s[12]),
                };
                e.sim.set_vehicle_state(0, &rs).map_err(errors::refused)?;
            }
            if let Some(w) = &speeds {
                let w = w.as_array();
                let w: Vec<f64> = w.row(row).to_vec();
                e.sim.set_rotor_speeds(0, &w).map_err(errors::refused)?;
                e.sim.set_motor_commands(0, &w).map_err(errors::refused)?;
            }
            e.restart_roll();
        }
        Ok(())
    }
}
