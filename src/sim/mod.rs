//! The mutable simulation of a [`WorldModel`]: [`Sim`] holds the immutable world, the state
//! (`state::SimState`, cloneable: a [`Snapshot`] is a copy of it) and scratch memory.
//!
//! # One step, in order (each stage reads what the earlier ones wrote)
//! 1. **Scripted events** due at this tick: wind changes and gusts, pushes, motor failures,
//!    obstacle motion; expired gusts/pushes end.
//! 2. **Latch commands**: the command set through [`Sim::set_motor_commands`] (clamped to
//!    [0, ω_max], 0 for failed rotors) holds for the whole step.
//! 3. **Motor lag**: each rotor's exact speed profile over the step.
//! 4. **Integrate**: in free flight, one RK4 step of the full model (rotor speeds sampled from
//!    their exact profile); rapier is handed the constant velocities that carry the body to
//!    the RK4 pose. In contact (the previous step's contact solve carried impulse), one
//!    symplectic-Euler kick instead, for rapier's solver to correct.
//! 5. **Physics** (rapier): drift, collision detection, contact solve.
//! 6. **Read back**: without contact impulse the RK4 velocities stand; with it, the solver's.
//!    Contact events and divergence are checked here.
//!
//! rapier alone integrates with first-order symplectic Euler (free fall off ½gt² by ½g·t·dt);
//! the free-flight RK4 makes the world agree with an independent fine-step reference to
//! micrometres, while contacts keep rapier's solver.
//!
//! # The free-flight fast path
//! When no awake vehicle can reach any collider within the step (judged on bounds of rapier's
//! own broad-phase leaves, see `physics::free_flight`), stage 5 does not run rapier's
//! pipeline: each body is moved by exactly the floating-point operations rapier's solver
//! would have applied, so results are bit-identical with the fast path on or off
//! ([`Sim::set_fast_path`]; tests/fast_path.rs flies into walls, a thin plate, a thin pole,
//! another vehicle and a moving obstacle both ways). The first step in reach of something is
//! rapier's.
//!
//! # Sleeping at rest
//! A vehicle falls asleep after resting [`SLEEP_AFTER_S`] in contact with something, slower
//! than [`SLEEP_SPEED_M_S`] and [`SLEEP_RATE_RAD_S`], with its rotors below lift-off (their
//! thrust at their speeds and at their commands at most [`SLEEP_THRUST_FRACTION`] of its
//! weight) and no push on it. Asleep, its pose is frozen, its velocities and acceleration are
//! exactly zero (an accelerometer reads −g), its rotors still follow their motor lag, and
//! rapier holds it as a fixed body, so it costs next to nothing. It wakes, at rest and in
//! contact, when
//! - its latched motor commands change ([`Sim::set_motor_commands`] with other values), a
//!   rotor fails or is repaired, its rotor speeds or state are set;
//! - a push event acts on it, or the wind at it changes (a gust, a `set_wind` event);
//! - an awake vehicle or a moving obstacle comes within reach of it (the same bounds as the
//!   fast path: before any contact is possible);
//! - sleeping is turned off ([`Sim::set_sleeping`]).
//!
//! Sleeping changes results against never sleeping by what rapier's solver would still have
//! done to a body at rest (pose creep of order 1e-19 m per step, velocities of order 1e-16).

mod contact;
pub mod dynamics;
mod physics;
mod state;

use std::sync::Arc;

use thiserror::Error;

pub use contact::{Body, ContactEvent};
pub use physics::ShapeError;
pub use state::Snapshot;

use crate::actuators::{MotorLag, MotorStep};
use crate::math::{all_finite, Mat3, Quat, Transform, Vec3};
use crate::time::tick_seconds;
use crate::world::{EventKind, VehicleSpec, WorldModel};
use dynamics::{contact_kick, rk4_step, BodyState, Surroundings};
use physics::{ContactSample, Motion, PhysicsScratch, PhysicsState, Plan};
use state::{ActiveGust, ActiveMove, ActivePush, SimState, VehicleState};

/// Why a world cannot be simulated, or a call into the simulation was refused (nothing changes
/// then).
#[derive(Debug, Error, PartialEq)]
pub enum SimError {
    /// A vehicle's collision shape cannot become a collider.
    #[error("vehicle {vehicle}: collision shape {shape:?}: {source}")]
    VehicleShape {
        /// The vehicle's name.
        vehicle: String,
        /// The shape's name in the vehicle's model.
        shape: String,
        /// Why.
        #[source]
        source: ShapeError,
    },
    /// An obstacle's shape cannot become a collider.
    #[error("obstacle {obstacle}: {source}")]
    ObstacleShape {
        /// The obstacle's name.
        obstacle: String,
        /// Why.
        #[source]
        source: ShapeError,
    },
    /// A vehicle's inertia tensor cannot be inverted (the rotational dynamics need its inverse).
    #[error("vehicle {vehicle}: inertia is singular")]
    SingularInertia {
        /// The vehicle's name.
        vehicle: String,
    },
    /// A vehicle placed overlapping something (resting on the ground is fine).
    #[error("vehicle {vehicle}: starts {depth_mm:.1} mm inside {other} (move vehicles[{index}].position)")]
    StartsInside {
        /// The vehicle's name.
        vehicle: String,
        /// Its index in the world file's `vehicles`.
        index: usize,
        /// How deep it overlaps, mm.
        depth_mm: f64,
        /// "the ground", `obstacle "name"` or `vehicle "name"`.
        other: String,
    },
    /// A state handed to the simulation is not finite.
    #[error("vehicle {vehicle}: the {what} must be finite")]
    NotFinite {
        /// The vehicle's name.
        vehicle: String,
        /// What was handed in (`state`: a [`RigidState`]).
        what: &'static str,
    },
    /// A call named a vehicle index the world does not have.
    #[error("no vehicle with index {0}")]
    NoVehicle(usize),
    /// A call named a rotor index the vehicle does not have.
    #[error("vehicle {vehicle}: no rotor {rotor} (it has {rotors})")]
    NoRotor {
        /// The vehicle's name.
        vehicle: String,
        /// The rotor index given.
        rotor: usize,
        /// Rotors the vehicle has.
        rotors: usize,
    },
    /// A command or rotor-speed vector does not have one value per rotor.
    #[error("vehicle {vehicle}: expected {expected} rotor commands, got {got}")]
    CommandCount {
        /// The vehicle's name.
        vehicle: String,
        /// Rotors the vehicle has.
        expected: usize,
        /// Values given.
        got: usize,
    },
    /// A rotor command is NaN or infinite.
    #[error("vehicle {vehicle}: rotor {rotor} command {value} is not a finite number")]
    CommandNotFinite {
        /// The vehicle's name.
        vehicle: String,
        /// The rotor, in motor order.
        rotor: usize,
        /// The value given.
        value: f64,
    },
}

/// A vehicle may start this deep in contact (m): resting on the ground is fine, inside a wall is not.
const START_OVERLAP_TOLERANCE_M: f64 = 1e-3;

/// Below these speeds a vehicle in contact counts as resting (m/s, rad/s).
const SETTLED_SPEED_M_S: f64 = 0.05;
const SETTLED_RATE_RAD_S: f64 = 0.1;

/// A vehicle in contact falls asleep after resting this long, s, below [`SLEEP_SPEED_M_S`]
/// and [`SLEEP_RATE_RAD_S`] with its rotors below lift-off; see the module docs for what wakes
/// it.
pub const SLEEP_AFTER_S: f64 = 0.2;
/// The linear speed below which a vehicle in contact may fall asleep, m/s.
pub const SLEEP_SPEED_M_S: f64 = 1e-6;
/// The angular rate below which a vehicle in contact may fall asleep, rad/s.
pub const SLEEP_RATE_RAD_S: f64 = 1e-5;
/// "Below lift-off": the rotors' thrust, at their speeds and at their commands, is at most
/// this fraction of the vehicle's weight.
pub const SLEEP_THRUST_FRACTION: f64 = 0.25;

/// How a step ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StepOutcome {
    /// The step completed; the simulation may go on.
    Running,
    /// A vehicle's state became non-finite (numerical blow-up); the simulation should stop.
    Diverged {
        /// Index of the first vehicle found diverged.
        vehicle: usize,
    },
}

/// Kinematic state of a vehicle's base link (ENU world, FLU body).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RigidState {
    /// Base link origin, world, m.
    pub position_w: Vec3,
    /// Velocity of the base link origin, world, m/s.
    pub velocity_w: Vec3,
    /// Attitude, body → world.
    pub q_wb: Quat,
    /// Body rates, FLU, rad/s.
    pub omega_b: Vec3,
}

/// Per-vehicle constants derived from the model and dt once.
#[derive(Debug, Clone)]
struct Derived {
    lags: Vec<MotorLag>,
    inertia_inv_b: Mat3,
}

/// The mutable simulation of one world: every vehicle's rigid body, rotors and contacts, stepped
/// one physics step (`dt`) at a time by [`Sim::step`] in the stage order of the module docs.
/// Commands go in through [`Sim::set_motor_commands`]; state comes out through [`Sim::vehicle`].
/// Deterministic: the same world and calls give bit-identical states, and
/// [`Sim::snapshot`]/[`Sim::restore`] resume exactly.
pub struct Sim {
    world: Arc<WorldModel>,
    derived: Vec<Derived>,
    state: SimState,
    scratch: PhysicsScratch,
    contacts: Vec<ContactSample>,
    scratch_vehicles: Vec<StepScratch>,
    /// Steps in which no vehicle can reach anything skip rapier (see [`Sim::set_fast_path`]).
    fast_path: bool,
    /// Steps taken on the fast path since the simulation was built (a statistic, not state).
    fast_steps: u64,
    /// Vehicles at rest fall asleep (see [`Sim::set_sleeping`]).
    sleeping: bool,
    /// [`SLEEP_AFTER_S`] in steps.
    sleep_after_steps: u64,
    /// Scratch: sleepers the step's plan found something near.
    wake_list: Vec<usize>,
}

/// One vehicle of a [`Sim`], read through [`Sim::vehicle`]: the index was checked once.
#[derive(Clone, Copy)]
pub struct VehicleRef<'a> {
    sim: &'a Sim,
    index: usize,
}

impl<'a> VehicleRef<'a> {
    fn vs(&self) -> &'a VehicleState {
        &self.sim.state.vehicles[self.index]
    }

    /// Index in the world's vehicles.
    pub fn index(&self) -> usize {
        self.index
    }

    /// The vehicle as placed in the world (name, simulated and nominal models, start).
    pub fn spec(&self) -> &'a VehicleSpec {
        &self.sim.world.vehicles()[self.index]
    }

    /// Base link state.
    pub fn state(&self) -> RigidState {
        let vs = self.vs();
        let (p, q) = self.sim.state.physics.base_pose(&vs.body);
        let com_w = q * self.spec().model.com_b;
        let omega_w = q * vs.omega_b;
        RigidState {
            position_w: p,
            velocity_w: vs.v_com_w - omega_w.cross(&com_w),
            q_wb: q,
            omega_b: vs.omega_b,
        }
    }

    /// Actual rotor speeds, rad/s, motor order.
    pub fn rotor_speeds(&self) -> &'a [f64] {
        &self.vs().rotor_speeds
    }

    /// Latched (clamped) commands, rad/s, motor order.
    pub fn motor_commands(&self) -> &'a [f64] {
        &self.vs().commands
    }

    /// Which rotors have failed.
    pub fn rotor_failed(&self) -> &'a [bool] {
        &self.vs().failed
    }

    /// Mean acceleration of the centre of mass over the last step, world, m/s² (contacts
    /// included): what an accelerometer at the centre of mass integrates.
    pub fn last_step_accel_w(&self) -> Vec3 {
        self.vs().last_step_accel_w
    }

    /// The vehicle touched something with impulse in the last step (a sleeping vehicle rests
    /// on what it touched when it fell asleep).
    pub fn in_contact(&self) -> bool {
        self.vs().in_contact
    }

    /// The vehicle is asleep at rest (see the [`crate::sim`] module docs).
    pub fn asleep(&self) -> bool {
        self.vs().asleep
    }
}

impl Sim {
    /// Builds the simulation of `world` (valid by construction): every shape becomes a collider,
    /// and no vehicle may start inside something.
    pub fn new(world: impl Into<Arc<WorldModel>>) -> Result<Sim, SimError> {
        let world: Arc<WorldModel> = world.into();
        let mut physics = PhysicsState::new(world.dt_s());
        if let Some(g) = &world.ground() {
            physics.add_ground(g.height, g.friction, g.restitution);
        }
        let mut obstacles = Vec::new();
        for (i, o) in world.obstacles().iter().enumerate() {
            let body = physics
                .add_obstacle(i, &o.shape, o.friction, o.restitution, o.movable)
                .map_err(|source| SimError::ObstacleShape {
                    obstacle: o.shape.name.clone(),
                    source,
                })?;
            obstacles.push(body);
        }
        let mut vehicles = Vec::new();
        let mut derived = Vec::new();
        for (i, spec) in world.vehicles().iter().enumerate() {
            let m = &spec.model;
            let body = physics
                .add_vehicle(i, &spec.pose, m.mass_kg, &m.com_b, &m.inertia_b, &m.collision)
                .map_err(|(shape, source)| SimError::VehicleShape {
                    vehicle: spec.name.clone(),
                    shape,
                    source,
                })?;
            let inertia_inv_b = m.inertia_b.try_inverse().ok_or_else(|| SimError::SingularInertia {
                vehicle: spec.name.clone(),
            })?;
            let lags = m
                .rotors
                .iter()
                .map(|r| {
                    if m.effects.motor_lag {
                        MotorLag::new(r.time_constant_up_s, r.time_constant_down_s, world.dt_s())
                    } else {
                        MotorLag::instant()
                    }
                })
                .collect();
            derived.push(Derived { lags, inertia_inv_b });
            // The file gives the base link's velocity; the state keeps the centre of mass's.
            let omega_w = spec.pose.rotation * spec.omega_b;
            let v_com_w = spec.velocity_w + omega_w.cross(&(spec.pose.rotation * m.com_b));
            let speeds: Vec<f64> = spec.rotor_speeds.clone();
            vehicles.push(VehicleState {
                body,
                commands: speeds.clone(),
                rotor_speeds: speeds,
                failed: vec![false; m.rotors.len()],
                v_com_w,
                omega_b: spec.omega_b,
                in_contact: false,
                touching: Vec::new(),
                last_step_accel_w: Vec3::zeros(),
                asleep: false,
                rest_steps: 0,
                sleep_wind_w: Vec3::zeros(),
            });
        }
        physics.prepare_queries();
        for (i, vs) in vehicles.iter().enumerate() {
            if let Some((other, depth)) = physics.deepest_overlap(&vs.body, START_OVERLAP_TOLERANCE_M) {
                let other = match other {
                    Body::Ground => "the ground".to_string(),
                    Body::Obstacle(j) => format!("obstacle {:?}", world.obstacles()[j].shape.name),
                    Body::Vehicle(j) => format!("vehicle {:?}", world.vehicles()[j].name),
                };
                return Err(SimError::StartsInside {
                    vehicle: world.vehicles()[i].name.clone(),
                    index: i,
                    depth_mm: depth * 1e3,
                    other,
                });
            }
        }
        let state = SimState {
            tick: 0,
            physics,
            vehicles,
            obstacles,
            base_wind_w: world.wind_w(),
            gusts: Vec::new(),
            pushes: Vec::new(),
            moves: Vec::new(),
            next_event: 0,
            contact_events: Vec::new(),
        };
        let sleep_after_steps = (SLEEP_AFTER_S / world.dt_s()).round().max(1.0) as u64;
        Ok(Sim {
            world,
            derived,
            state,
            scratch: PhysicsScratch::default(),
            contacts: Vec::new(),
            scratch_vehicles: Vec::new(),
            fast_path: true,
            fast_steps: 0,
            sleeping: true,
            sleep_after_steps,
            wake_list: Vec::new(),
        })
    }

    /// The world this simulates (immutable).
    pub fn world(&self) -> &WorldModel {
        &self.world
    }

    /// Steps taken so far.
    pub fn tick(&self) -> u64 {
        self.state.tick
    }

    /// Simulated time, s.
    pub fn time_s(&self) -> f64 {
        tick_seconds(self.world.dt_ns(), self.state.tick)
    }

    /// The scenario's duration has been simulated.
    pub fn finished(&self) -> bool {
        self.state.tick >= self.world.duration_ticks()
    }

    /// Number of vehicles.
    pub fn vehicle_count(&self) -> usize {
        self.state.vehicles.len()
    }

    /// Vehicle `index`, or `None` if the world has no such vehicle.
    pub fn vehicle(&self, index: usize) -> Option<VehicleRef<'_>> {
        (index < self.state.vehicles.len()).then_some(VehicleRef { sim: self, index })
    }

    /// The vehicle named `name`.
    pub fn vehicle_named(&self, name: &str) -> Option<VehicleRef<'_>> {
        self.world.vehicle_index(name).and_then(|i| self.vehicle(i))
    }

    /// Every vehicle, in the world's order.
    pub fn vehicles(&self) -> impl Iterator<Item = VehicleRef<'_>> {
        (0..self.state.vehicles.len()).map(|index| VehicleRef { sim: self, index })
    }

    /// The name of a body a contact event refers to: "ground", an obstacle's or a vehicle's
    /// name ("?" for an index this world does not have).
    pub fn body_name(&self, body: Body) -> &str {
        match body {
            Body::Ground => "ground",
            Body::Obstacle(i) => self.world.obstacles().get(i).map_or("?", |o| o.shape.name.as_str()),
            Body::Vehicle(i) => self.world.vehicles().get(i).map_or("?", |v| v.name.as_str()),
        }
    }

    /// Sets the rotor speed commands (rad/s, motor order) held from the next step on.
    /// Values are clamped to [0, ω_max]; a non-finite value is refused and nothing changes.
    pub fn set_motor_commands(&mut self, vehicle: usize, commands: &[f64]) -> Result<(), SimError> {
        let spec = self.world.vehicles().get(vehicle).ok_or(SimError::NoVehicle(vehicle))?;
        let rotors = &spec.model.rotors;
        if commands.len() != rotors.len() {
            return Err(SimError::CommandCount {
                vehicle: spec.name.clone(),
                expected: rotors.len(),
                got: commands.len(),
            });
        }
        if let Some((rotor, &value)) = commands.iter().enumerate().find(|(_, c)| !c.is_finite()) {
            return Err(SimError::CommandNotFinite {
                vehicle: spec.name.clone(),
                rotor,
                value,
            });
        }
        let vs = &mut self.state.vehicles[vehicle];
        let mut changed = false;
        for ((slot, &c), r) in vs.commands.iter_mut().zip(commands).zip(rotors) {
            let c = c.clamp(0.0, r.max_speed_rad_s);
            changed |= *slot != c;
            *slot = c;
        }
        if changed {
            self.wake(vehicle);
        }
        Ok(())
    }

    /// Forces the rotors' speeds (and commands), e.g. for tests and system identification;
    /// refused as [`Sim::set_motor_commands`] refuses.
    pub fn set_rotor_speeds(&mut self, vehicle: usize, speeds: &[f64]) -> Result<(), SimError> {
        self.set_motor_commands(vehicle, speeds)?;
        let vs = &mut self.state.vehicles[vehicle];
        if vs.rotor_speeds != vs.commands {
            vs.rotor_speeds = vs.commands.clone();
            self.wake(vehicle);
        }
        Ok(())
    }

    /// Fails (or repairs) a rotor: a failed rotor's command is 0, it spins down with the lag.
    pub fn set_rotor_failed(&mut self, vehicle: usize, rotor: usize, failed: bool) -> Result<(), SimError> {
        let spec = self.world.vehicles().get(vehicle).ok_or(SimError::NoVehicle(vehicle))?;
        let rotors = spec.model.rotors.len();
        if rotor >= rotors {
            return Err(SimError::NoRotor {
                vehicle: spec.name.clone(),
                rotor,
                rotors,
            });
        }
        if self.state.vehicles[vehicle].failed[rotor] != failed {
            self.state.vehicles[vehicle].failed[rotor] = failed;
            self.wake(vehicle);
        }
        Ok(())
    }

    /// Teleports a vehicle to a base link state (keeps rotor speeds); a non-finite state is
    /// refused.
    pub fn set_vehicle_state(&mut self, vehicle: usize, s: &RigidState) -> Result<(), SimError> {
        let spec = self.world.vehicles().get(vehicle).ok_or(SimError::NoVehicle(vehicle))?;
        let finite = all_finite(s.position_w.as_slice())
            && all_finite(s.velocity_w.as_slice())
            && all_finite(s.omega_b.as_slice())
            && s.q_wb.coords.iter().all(|c| c.is_finite());
        if !finite {
            return Err(SimError::NotFinite {
                vehicle: spec.name.clone(),
                what: "state",
            });
        }
        let com_b = spec.model.com_b;
        self.wake(vehicle);
        let vs = &mut self.state.vehicles[vehicle];
        self.state.physics.set_base_pose(
            &vs.body,
            &Transform {
                rotation: s.q_wb,
                translation: s.position_w,
            },
        );
        let omega_w = s.q_wb * s.omega_b;
        vs.v_com_w = s.velocity_w + omega_w.cross(&(s.q_wb * com_b));
        vs.omega_b = s.omega_b;
        Ok(())
    }

    /// Turns the free-flight fast path on (the default) or off. With it, a step in which no
    /// vehicle can reach any collider skips rapier's pipeline and moves every body exactly
    /// where rapier would have (bit-identical results either way: this switch exists to
    /// prove that and to measure what the fast path saves).
    pub fn set_fast_path(&mut self, enabled: bool) {
        self.fast_path = enabled;
    }

    /// Whether the free-flight fast path is on.
    pub fn fast_path(&self) -> bool {
        self.fast_path
    }

    /// Turns sleeping at rest on (the default) or off; turning it off wakes every sleeper.
    /// What puts a vehicle to sleep and what wakes it is in the module docs.
    pub fn set_sleeping(&mut self, enabled: bool) {
        self.sleeping = enabled;
        if !enabled {
            for i in 0..self.state.vehicles.len() {
                self.wake(i);
            }
        }
    }

    /// Whether vehicles at rest fall asleep.
    pub fn sleeping(&self) -> bool {
        self.sleeping
    }

    /// Steps this simulation took on the fast path since it was built (not part of the state:
    /// a snapshot neither saves nor restores it).
    pub fn fast_path_steps(&self) -> u64 {
        self.fast_steps
    }

    /// Contacts that began during the last step.
    pub fn contact_events(&self) -> &[ContactEvent] {
        &self.state.contact_events
    }

    /// Wind at the current tick, world, m/s.
    pub fn wind_w(&self) -> Vec3 {
        self.wind_at(self.state.tick)
    }

    fn wind_at(&self, tick: u64) -> Vec3 {
        self.state.base_wind_w + self.state.gusts.iter().map(|g| g.at(tick)).sum::<Vec3>()
    }

    fn push_on(&self, vehicle: usize) -> Vec3 {
        self.state
            .pushes
            .iter()
            .filter(|p| p.vehicle == vehicle)
            .map(|p| p.force_w)
            .sum()
    }

    /// Distance along a ray from `origin_w` in unit direction `dir_w` to the first collider
    /// within `max_range` m, ignoring `exclude_vehicle`'s own colliders (an index the world
    /// does not have excludes nothing).
    pub fn cast_ray(
        &self,
        origin_w: &Vec3,
        dir_w: &Vec3,
        max_range: f64,
        exclude_vehicle: Option<usize>,
    ) -> Option<f64> {
        let exclude = exclude_vehicle
            .and_then(|i| self.state.vehicles.get(i))
            .map(|v| &v.body);
        self.state.physics.cast_ray(origin_w, dir_w, max_range, exclude)
    }

    /// Current pose of obstacle `obstacle`.
    pub fn obstacle_pose(&self, obstacle: usize) -> Option<Transform> {
        let body = self.state.obstacles.get(obstacle)?;
        Some(self.state.physics.obstacle_pose(body))
    }

    /// An exact copy of the whole mutable state.
    pub fn snapshot(&self) -> Snapshot {
        Snapshot(self.state.clone())
    }

    /// Returns to a snapshot taken from this simulation (or another of the same world); the
    /// run continues bit-identically.
    pub fn restore(&mut self, snapshot: &Snapshot) {
        self.state = snapshot.0.clone();
        self.scratch = PhysicsScratch::default();
    }

    /// Stage 1: scripted events due now, and the end of expired gusts and pushes.
    fn apply_events(&mut self) {
        let tick = self.state.tick;
        self.state.gusts.retain(|g| g.end_tick > tick);
        self.state.pushes.retain(|p| p.end_tick > tick);
        while let Some(e) = self.world.events().get(self.state.next_event) {
            if e.tick > tick {
                break;
            }
            self.state.next_event += 1;
            match &e.kind {
                EventKind::Gust {
                    delta_w,
                    end_tick,
                    profile,
                } => self.state.gusts.push(ActiveGust {
                    delta_w: *delta_w,
                    start_tick: tick,
                    end_tick: *end_tick,
                    profile: *profile,
                }),
                EventKind::SetWind { wind_w } => self.state.base_wind_w = *wind_w,
                EventKind::Push {
                    vehicle,
                    force_w,
                    end_tick,
                } => self.state.pushes.push(ActivePush {
                    vehicle: *vehicle,
                    force_w: *force_w,
                    end_tick: *end_tick,
                }),
                EventKind::MotorFailure { vehicle, rotor } => {
                    self.state.vehicles[*vehicle].failed[*rotor] = true;
                    self.wake(*vehicle);
                }
                EventKind::MoveObstacle {
                    obstacle,
                    target,
                    end_tick,
                } => {
                    let from = self.state.physics.obstacle_pose(&self.state.obstacles[*obstacle]);
                    self.state.moves.retain(|m| m.obstacle != *obstacle);
                    self.state.moves.push(ActiveMove {
                        obstacle: *obstacle,
                        from,
                        to: *target,
                        start_tick: tick,
                        end_tick: *end_tick,
                    });
                }
            }
        }
        for m in &self.state.moves {
            let target = m.at(tick + 1);
            self.state
                .physics
                .set_obstacle_target(&self.state.obstacles[m.obstacle], &target);
        }
        self.state.moves.retain(|m| m.end_tick > tick + 1);
    }

    fn surroundings(&self, vehicle: usize, tick: u64) -> Surroundings {
        Surroundings {
            gravity_w: self.world.gravity_w(),
            wind_w: self.wind_at(tick),
            external_force_w: self.push_on(vehicle),
        }
    }

    fn body_state(&self, vehicle: usize) -> BodyState {
        let vs = &self.state.vehicles[vehicle];
        let (p, q) = self.state.physics.base_pose(&vs.body);
        BodyState {
            p_com_w: p + q * self.world.vehicles()[vehicle].model.com_b,
            v_com_w: vs.v_com_w,
            q_wb: q,
            omega_b: vs.omega_b,
        }
    }

    /// Stages 2–4 for vehicle `i`: motor lag over the step, and either the free-flight RK4
    /// step with the drift velocities that carry rapier's body to its pose, or (in contact)
    /// the kick for rapier's contact solve. A vehicle asleep gets its motor lag only.
    fn prepare(&mut self, i: usize, tick: u64) {
        let dt = self.world.dt_s();
        let d = &self.derived[i];
        let vs = &self.state.vehicles[i];
        let sc = &mut self.scratch_vehicles[i];
        sc.motor.clear();
        for (((&w, &c), &failed), lag) in vs.rotor_speeds.iter().zip(&vs.commands).zip(&vs.failed).zip(&d.lags) {
            sc.motor.push(lag.step(w, if failed { 0.0 } else { c }));
        }
        sc.in_contact = vs.in_contact;
        if vs.asleep {
            return;
        }
        let env = self.surroundings(i, tick);
        let y0 = self.body_state(i);
        let model = &self.world.vehicles()[i].model;
        let vs = &self.state.vehicles[i];
        let sc = &mut self.scratch_vehicles[i];
        sc.drift = if vs.in_contact {
            let (v, w_b) = contact_kick(model, &d.inertia_inv_b, &y0, &sc.motor, &env, dt);
            (v, y0.q_wb * w_b)
        } else {
            // rapier drifts with the velocities that carry the body to the RK4 pose. Its
            // solver rotates by the linearised update q ← normalise((1, ½ω dt) ⊗ q), so the
            // rate that lands exactly on the turn (w, v) is 2v / (w dt), not its log map.
            let y1 = rk4_step(model, &d.inertia_inv_b, &y0, &sc.motor, &env, dt);
            let mut turn = (y1.q_wb * y0.q_wb.inverse()).into_inner();
            if turn.w < 0.0 {
                turn = -turn;
            }
            sc.y1 = y1;
            ((y1.p_com_w - y0.p_com_w) / dt, turn.imag() * (2.0 / (turn.w * dt)))
        };
    }

    /// Wakes a sleeping vehicle: at rest, in contact, a dynamic body in rapier again.
    fn wake(&mut self, i: usize) {
        let vs = &mut self.state.vehicles[i];
        vs.rest_steps = 0;
        if vs.asleep {
            vs.asleep = false;
            self.state.physics.set_asleep(&vs.body, false);
        }
    }

    /// The rotors of vehicle `i` (at their speeds and at their commands) cannot lift it: their
    /// thrust is below [`SLEEP_THRUST_FRACTION`] of its weight.
    fn below_lift_off(&self, i: usize) -> bool {
        let model = &self.world.vehicles()[i].model;
        let vs = &self.state.vehicles[i];
        let thrust: f64 = model
            .rotors
            .iter()
            .zip(&vs.rotor_speeds)
            .zip(vs.commands.iter().zip(&vs.failed))
            .map(|((r, &w), (&c, &failed))| {
                let c = if failed { 0.0 } else { c };
                r.motor_constant * w.max(c).powi(2)
            })
            .sum();
        thrust <= SLEEP_THRUST_FRACTION * model.mass_kg * self.world.gravity_w().norm()
    }

    /// After a step: counts the steps vehicle `i` has rested, and puts it to sleep once it
    /// has rested long enough.
    fn maybe_fall_asleep(&mut self, i: usize) {
        let rests = {
            let vs = &self.state.vehicles[i];
            self.sleeping
                && vs.in_contact
                && vs.v_com_w.norm() < SLEEP_SPEED_M_S
                && vs.omega_b.norm() < SLEEP_RATE_RAD_S
                && self.push_on(i) == Vec3::zeros()
                && self.below_lift_off(i)
                && !PhysicsState::was_near_a_mover(&self.scratch, i)
        };
        let wind = self.wind_at(self.state.tick);
        let vs = &mut self.state.vehicles[i];
        if !rests {
            vs.rest_steps = 0;
            return;
        }
        vs.rest_steps += 1;
        if vs.rest_steps as u64 >= self.sleep_after_steps {
            vs.asleep = true;
            vs.v_com_w = Vec3::zeros();
            vs.omega_b = Vec3::zeros();
            vs.sleep_wind_w = wind;
            self.state.physics.set_asleep(&vs.body, true);
        }
    }

    /// Advances the world by one physics step (stages in the module docs).
    pub fn step(&mut self) -> StepOutcome {
        self.apply_events();
        let dt = self.world.dt_s();
        let tick = self.state.tick;
        let n = self.state.vehicles.len();
        self.scratch_vehicles.resize_with(n, StepScratch::default);

        // Sleepers wake for a push or a change of the wind.
        for i in 0..n {
            let vs = &self.state.vehicles[i];
            if vs.asleep && (self.push_on(i) != Vec3::zeros() || self.wind_at(tick) != vs.sleep_wind_w) {
                self.wake(i);
            }
        }

        // Stages 2–4: latch, motor lag, integrate (free flight) or kick (contact).
        for i in 0..n {
            self.prepare(i, tick);
        }

        // Stage 5: the free-flight fast path when nothing is within reach, else rapier; what
        // comes near a sleeper wakes it first. A vehicle resting since the last step needs
        // less contact effort than one arriving (see physics::IMPACT_STABILIZATION_ITERATIONS).
        let plan = {
            let (vehicles, scratch) = (&self.state.vehicles, &self.scratch_vehicles);
            self.state.physics.plan_free_step(
                &mut self.scratch,
                n,
                |i| {
                    let vs = &vehicles[i];
                    let motion = if vs.asleep {
                        Motion::Asleep
                    } else {
                        let (v_com_w, omega_w) = scratch[i].drift;
                        Motion::Drift {
                            v_com_w,
                            omega_w,
                            settled: vs.rest_steps > 0,
                        }
                    };
                    (&vs.body, motion)
                },
                &mut self.wake_list,
            )
        };
        for k in 0..self.wake_list.len() {
            let i = self.wake_list[k];
            self.wake(i);
            self.prepare(i, tick);
        }
        let free = self.fast_path && plan == Plan::Free && self.wake_list.is_empty();
        self.wake_list.clear();
        if free {
            let vehicles = &self.state.vehicles;
            self.state
                .physics
                .apply_free_step(&self.scratch, n, |i| &vehicles[i].body);
            self.fast_steps += 1;
        } else {
            for (vs, sc) in self.state.vehicles.iter().zip(&self.scratch_vehicles) {
                if !vs.asleep {
                    self.state.physics.set_velocity(&vs.body, &sc.drift.0, &sc.drift.1);
                }
            }
            let settled = self.state.vehicles.iter().all(|v| {
                !v.in_contact || (v.v_com_w.norm() < SETTLED_SPEED_M_S && v.omega_b.norm() < SETTLED_RATE_RAD_S)
            });
            self.state.physics.step(&mut self.scratch, settled);
        }
        self.state.tick += 1;

        // Stage 6: velocities, contacts, divergence, sleep.
        self.state.contact_events.clear();
        let mut outcome = StepOutcome::Running;
        for i in 0..n {
            let sc = &mut self.scratch_vehicles[i];
            if self.state.vehicles[i].asleep {
                let vs = &mut self.state.vehicles[i];
                vs.last_step_accel_w = Vec3::zeros();
                for (w, m) in vs.rotor_speeds.iter_mut().zip(&sc.motor) {
                    *w = m.end_speed();
                }
                continue;
            }
            let body = &self.state.vehicles[i].body;
            if free {
                self.contacts.clear();
            } else {
                self.state.physics.contacts(body, &mut self.contacts);
            }
            let touching = !self.contacts.is_empty();
            let (p1, q1) = self.state.physics.base_pose(body);
            let (v_end, w_end) = if !sc.in_contact && !touching {
                (sc.y1.v_com_w, sc.y1.omega_b)
            } else {
                // The contact solve's velocities stand.
                let (v1, w1_w) = self.state.physics.velocity(body);
                (v1, q1.inverse_transform_vector(&w1_w))
            };
            let vs = &mut self.state.vehicles[i];
            vs.last_step_accel_w = (v_end - vs.v_com_w) / dt;
            vs.v_com_w = v_end;
            vs.omega_b = w_end;
            for (w, m) in vs.rotor_speeds.iter_mut().zip(&sc.motor) {
                *w = m.end_speed();
            }
            vs.in_contact = touching;
            if touching || !vs.touching.is_empty() {
                let mut now: Vec<Body> = self.contacts.iter().map(|c| c.other).collect();
                now.sort();
                now.dedup();
                for c in &self.contacts {
                    let started = !vs.touching.contains(&c.other)
                        && !self
                            .state
                            .contact_events
                            .iter()
                            .any(|e| e.vehicle == i && e.other == c.other);
                    if started {
                        self.state.contact_events.push(ContactEvent {
                            tick,
                            vehicle: i,
                            other: c.other,
                            impulse: c.impulse,
                            point_w: contact::arr(&c.point_w),
                            normal_w: contact::arr(&c.normal_w),
                        });
                    }
                }
                vs.touching = now;
            }
            let finite = all_finite(p1.as_slice())
                && all_finite(v_end.as_slice())
                && all_finite(w_end.as_slice())
                && q1.coords.iter().all(|c| c.is_finite());
            if !finite && outcome == StepOutcome::Running {
                outcome = StepOutcome::Diverged { vehicle: i };
            }
            if touching {
                self.maybe_fall_asleep(i);
            } else {
                self.state.vehicles[i].rest_steps = 0;
            }
        }
        outcome
    }
}

/// Per-vehicle buffers of one step (not state: rebuilt every step, never snapshotted).
#[derive(Default)]
struct StepScratch {
    motor: Vec<MotorStep>,
    in_contact: bool,
    y1: BodyState,
    /// Velocities rapier drifts the body with (centre of mass, angular; world frame).
    drift: (Vec3, Vec3),
}
