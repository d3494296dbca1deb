//! Worlds built in code: [`WorldBuilder`] collects the parts and [`WorldBuilder::build`] checks
//! them as a whole — the same checks every compiled world file passes last — before a
//! [`WorldModel`] exists. There is no other way to make one, so a `WorldModel` is always valid.

use std::path::PathBuf;

use super::compile::{check_command_timeout, check_dt, MAX_DURATION_S};
use super::*;
use crate::math::{all_finite, STANDARD_GRAVITY};
use crate::time::{step_at_or_after, step_ns, steps_per_period};

/// Collects a world's parts; [`WorldBuilder::build`] validates them. Setters take and return
/// `&mut Self`, so they chain or stand alone.
#[derive(Debug, Clone)]
pub struct WorldBuilder {
    draft: WorldModel,
    /// A setter's refusal, reported by `build` (setters do not fail, to keep chains simple).
    refused: Option<InvalidField>,
}

/// Control rate of a world built in code unless set, Hz.
const DEFAULT_CONTROL_RATE_HZ: f64 = 250.0;

impl WorldBuilder {
    /// An empty world named `name` (a ground plane at z = 0, no wind, standard gravity, 10 s)
    /// stepped every `dt_s` seconds.
    pub fn new(name: &str, dt_s: f64) -> Result<WorldBuilder, WorldError> {
        let source = PathBuf::from(format!("<{name}>"));
        let dt_ns = step_ns(dt_s).map_err(|e| WorldError::Invalid(invalid(&source, "physics.dt", e.to_string())))?;
        let control_steps = steps_per_period(dt_ns, DEFAULT_CONTROL_RATE_HZ).unwrap_or(1);
        Ok(WorldBuilder {
            draft: WorldModel {
                source,
                name: name.to_string(),
                description: String::new(),
                dt_ns,
                dt_s: dt_ns as f64 * 1e-9,
                gravity_w: Vec3::new(0.0, 0.0, -STANDARD_GRAVITY),
                seed: 0,
                duration_ticks: step_at_or_after(dt_ns, 10.0),
                ground: Some(Ground {
                    height: 0.0,
                    friction: 0.8,
                    restitution: 0.0,
                }),
                wind_w: Vec3::zeros(),
                obstacles: Vec::new(),
                vehicles: Vec::new(),
                events: Vec::new(),
                sitl: SitlSettings {
                    control_steps,
                    command_timeout_s: 1.0,
                },
            },
            refused: None,
        })
    }

    pub(super) fn from_world(world: WorldModel) -> WorldBuilder {
        WorldBuilder {
            draft: world,
            refused: None,
        }
    }

    fn refuse(&mut self, field: &str, message: String) {
        if self.refused.is_none() {
            self.refused = Some(invalid(&self.draft.source, field, message));
        }
    }

    /// Physics step of the world being built, ns (fixed at [`WorldBuilder::new`]): to turn an
    /// event's time into its tick.
    pub fn dt_ns(&self) -> u64 {
        self.draft.dt_ns
    }

    /// Gravity of the world being built, world ENU, m/s² (e.g. for a vehicle's hover speed).
    pub fn gravity(&self) -> Vec3 {
        self.draft.gravity_w
    }

    /// Index of the vehicle added as `name`, to aim an event at it.
    pub fn vehicle_index(&self, name: &str) -> Option<usize> {
        self.draft.vehicles.iter().position(|v| v.name == name)
    }

    /// One line on what happens in the scenario.
    pub fn description(&mut self, text: &str) -> &mut Self {
        self.draft.description = text.to_string();
        self
    }

    /// Seed of every random process.
    pub fn seed(&mut self, seed: u64) -> &mut Self {
        self.draft.seed = seed;
        self
    }

    /// Scenario length, s (rounded up to whole physics steps).
    pub fn duration_s(&mut self, seconds: f64) -> &mut Self {
        if seconds.is_finite() && seconds > 0.0 && seconds <= MAX_DURATION_S {
            self.draft.duration_ticks = step_at_or_after(self.draft.dt_ns, seconds);
        } else {
            self.refuse(
                "scenario.duration",
                format!("= {seconds}: must be positive and at most {MAX_DURATION_S}"),
            );
        }
        self
    }

    /// Scenario length in physics steps.
    pub fn duration_ticks(&mut self, ticks: u64) -> &mut Self {
        self.draft.duration_ticks = ticks;
        self
    }

    /// Physics steps per lockstep control tick.
    pub fn control_steps(&mut self, steps: u64) -> &mut Self {
        self.draft.sitl.control_steps = steps;
        self
    }

    /// Gravity, world ENU, m/s²: must point down.
    pub fn gravity_w(&mut self, gravity_w: Vec3) -> &mut Self {
        self.draft.gravity_w = gravity_w;
        self
    }

    /// The ground plane, or none.
    pub fn ground(&mut self, ground: Option<Ground>) -> &mut Self {
        self.draft.ground = ground;
        self
    }

    /// Constant wind at the start, world ENU, m/s.
    pub fn wind_w(&mut self, wind_w: Vec3) -> &mut Self {
        self.draft.wind_w = wind_w;
        self
    }

    /// Lockstep control rate, Hz: a whole number of physics steps per tick.
    pub fn control_rate_hz(&mut self, hz: f64) -> &mut Self {
        match steps_per_period(self.draft.dt_ns, hz) {
            Ok(steps) => self.draft.sitl.control_steps = steps,
            Err(e) => self.refuse("sitl.control_rate", e.to_string()),
        }
        self
    }

    /// Wall-clock limit for a SITL peer's answer, s.
    pub fn command_timeout_s(&mut self, seconds: f64) -> &mut Self {
        self.draft.sitl.command_timeout_s = seconds;
        self
    }

    /// Adds an obstacle (its `movable` flag is set from the events when the world is built).
    pub fn obstacle(&mut self, obstacle: Obstacle) -> &mut Self {
        self.draft.obstacles.push(obstacle);
        self
    }

    /// Adds a vehicle.
    pub fn vehicle(&mut self, vehicle: VehicleSpec) -> &mut Self {
        self.draft.vehicles.push(vehicle);
        self
    }

    /// Adds a scripted event.
    pub fn event(&mut self, event: ScheduledEvent) -> &mut Self {
        self.draft.events.push(event);
        self
    }

    /// The vehicles so far, to change one before building (a variation of a loaded world).
    pub fn vehicles_mut(&mut self) -> &mut [VehicleSpec] {
        &mut self.draft.vehicles
    }

    /// Validates the whole and returns the world: names unique, every value finite and in
    /// range, every event referring to a vehicle, rotor or obstacle that exists. Events are
    /// sorted by tick (stable: same-tick events keep their order).
    pub fn build(&self) -> Result<WorldModel, WorldError> {
        if let Some(refused) = &self.refused {
            return Err(WorldError::Invalid(refused.clone()));
        }
        let mut world = self.draft.clone();
        world.events.sort_by_key(|e| e.tick);
        for (i, o) in world.obstacles.iter_mut().enumerate() {
            o.movable = world
                .events
                .iter()
                .any(|e| matches!(e.kind, EventKind::MoveObstacle { obstacle, .. } if obstacle == i));
        }
        validate(&world)?;
        Ok(world)
    }
}

fn invalid(source: &std::path::Path, field: &str, message: String) -> InvalidField {
    InvalidField {
        file: source.display().to_string(),
        line: None,
        field: field.to_string(),
        message,
    }
}

/// The invariants of every world, however it was made.
pub(super) fn validate(w: &WorldModel) -> Result<(), WorldError> {
    let err = |field: String, message: String| Err(WorldError::Invalid(invalid(&w.source, &field, message)));
    let g = w.gravity_w;
    // Zero gravity is a world (space, a collision study); the estimators and controllers
    // refuse it themselves. A world file must give a downward gravity (its compiler checks).
    if !(all_finite(g.as_slice()) && g.x == 0.0 && g.y == 0.0 && g.z <= 0.0) {
        return err(
            "physics.gravity".into(),
            format!(
                "= {:?}: must point down, [0, 0, -g] with g >= 0 (the world is ENU)",
                g.as_slice()
            ),
        );
    }
    if w.duration_ticks == 0 {
        return err("scenario.duration".into(), "must be at least one physics step".into());
    }
    if let Err(e) = check_command_timeout(w.sitl.command_timeout_s) {
        return err("sitl.command_timeout".into(), e.to_string());
    }
    if let Err(e) = check_dt(w.dt_ns) {
        return err("physics.dt".into(), e.to_string());
    }
    if w.sitl.control_steps == 0 {
        return err("sitl.control_rate".into(), "must be at least one physics step".into());
    }
    if !all_finite(w.wind_w.as_slice()) {
        return err("wind.velocity".into(), "must be finite".into());
    }
    if let Some(gr) = &w.ground {
        if !(gr.height.is_finite() && gr.friction.is_finite() && gr.friction >= 0.0) {
            return err(
                "ground".into(),
                "height and friction must be finite, friction not negative".into(),
            );
        }
        if !(0.0..=1.0).contains(&gr.restitution) {
            return err(
                "ground.restitution".into(),
                format!("= {}: must lie in [0, 1]", gr.restitution),
            );
        }
    }
    for (i, o) in w.obstacles.iter().enumerate() {
        let name = &o.shape.name;
        if name.is_empty() || w.obstacles[..i].iter().any(|x| x.shape.name == *name) {
            return err(
                format!("obstacles[{i}].name"),
                format!("{name:?}: obstacle names must be unique and not empty"),
            );
        }
        if let Err(e) = o.shape.geometry.validate() {
            return err(format!("obstacles[{i}].shape"), e.to_string());
        }
        let p = &o.shape.pose;
        if !(all_finite(p.translation.as_slice()) && p.rotation.coords.iter().all(|c| c.is_finite())) {
            return err(format!("obstacles[{i}].position"), "must be finite".into());
        }
        if !(o.friction.is_finite() && o.friction >= 0.0 && (0.0..=1.0).contains(&o.restitution)) {
            return err(
                format!("obstacles[{i}]"),
                "friction must be finite and not negative, restitution in [0, 1]".into(),
            );
        }
    }
    if w.vehicles.is_empty() {
        return err("vehicles".into(), "the world has no vehicle".into());
    }
    for (i, v) in w.vehicles.iter().enumerate() {
        if v.name.is_empty() || w.vehicles[..i].iter().any(|x| x.name == v.name) {
            return err(
                format!("vehicles[{i}].name"),
                format!("{:?}: vehicle names must be unique and not empty", v.name),
            );
        }
        if let Err(e) = v.validate() {
            return err(format!("vehicles[{i}].{}", e.field), e.message);
        }
    }
    for (i, e) in w.events.iter().enumerate() {
        let vehicle_ok = |v: usize| v < w.vehicles.len();
        let ok = match &e.kind {
            EventKind::Gust { delta_w, .. } => all_finite(delta_w.as_slice()),
            EventKind::SetWind { wind_w } => all_finite(wind_w.as_slice()),
            EventKind::Push { vehicle, force_w, .. } => vehicle_ok(*vehicle) && all_finite(force_w.as_slice()),
            EventKind::MotorFailure { vehicle, rotor } => {
                vehicle_ok(*vehicle) && *rotor < w.vehicles[*vehicle].model.rotors.len()
            }
            EventKind::MoveObstacle { obstacle, target, .. } => {
                *obstacle < w.obstacles.len()
                    && all_finite(target.translation.as_slice())
                    && target.rotation.coords.iter().all(|c| c.is_finite())
            }
        };
        if !ok {
            return err(
                format!("events[{i}]"),
                format!(
                    "{:?}: refers to something the world does not have, or is not finite",
                    e.kind
                ),
            );
        }
    }
    Ok(())
}
