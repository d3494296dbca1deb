//! Everything that changes during a run, in one cloneable value: cloning it is an exact
//! snapshot (rapier's sets included), restoring it continues bit-identically.

use super::contact::Body;
use super::contact::ContactEvent;
use super::physics::{ObstacleBody, PhysicsState, VehicleBody};
use crate::math::{Transform, Vec3};
use crate::world::file::GustProfile;

#[derive(Clone)]
pub struct SimState {
    /// Steps taken; time = tick · dt.
    pub tick: u64,
    pub physics: PhysicsState,
    pub vehicles: Vec<VehicleState>,
    pub obstacles: Vec<ObstacleBody>,
    /// Constant wind (changed by `set_wind` events), world, m/s.
    pub base_wind_w: Vec3,
    pub gusts: Vec<ActiveGust>,
    pub pushes: Vec<ActivePush>,
    pub moves: Vec<ActiveMove>,
    /// Index of the next scripted event to apply.
    pub next_event: usize,
    /// Contacts that started during the last step.
    pub contact_events: Vec<ContactEvent>,
}

#[derive(Clone)]
pub struct VehicleState {
    pub body: VehicleBody,
    /// Actual rotor speeds, rad/s, motor order.
    pub rotor_speeds: Vec<f64>,
    /// Latched commands after clamping to [0, max], rad/s.
    pub commands: Vec<f64>,
    /// Failed rotors (command forced to 0).
    pub failed: Vec<bool>,
    /// Velocity of the centre of mass, world, m/s, at the current tick.
    pub v_com_w: Vec3,
    /// Body rates, FLU, rad/s, at the current tick.
    pub omega_b: Vec3,
    /// Some contact carried impulse in the last step.
    pub in_contact: bool,
    /// Bodies touched in the last step, sorted (to report contact starts).
    pub touching: Vec<Body>,
    /// Mean acceleration of the centre of mass over the last step, world, m/s².
    pub last_step_accel_w: Vec3,
    /// Asleep at rest: pose frozen, velocities zero, a fixed body in rapier until woken.
    pub asleep: bool,
    /// Consecutive steps it has met the conditions to fall asleep.
    pub rest_steps: u32,
    /// Wind at the vehicle when it fell asleep (a change wakes it), world, m/s.
    pub sleep_wind_w: Vec3,
}

#[derive(Clone, Debug)]
pub struct ActiveGust {
    pub delta_w: Vec3,
    pub start_tick: u64,
    pub end_tick: u64,
    pub profile: GustProfile,
}

impl ActiveGust {
    /// Wind added at `tick`.
    pub fn at(&self, tick: u64) -> Vec3 {
        match self.profile {
            GustProfile::Step => self.delta_w,
            GustProfile::OneMinusCosine => {
                let span = (self.end_tick - self.start_tick).max(1) as f64;
                let phase = (tick.saturating_sub(self.start_tick)) as f64 / span;
                self.delta_w * (0.5 * (1.0 - (2.0 * std::f64::consts::PI * phase.min(1.0)).cos()))
            }
        }
    }
}

#[derive(Clone, Debug)]
pub struct ActivePush {
    pub vehicle: usize,
    pub force_w: Vec3,
    pub end_tick: u64,
}

#[derive(Clone, Debug)]
pub struct ActiveMove {
    pub obstacle: usize,
    pub from: Transform,
    pub to: Transform,
    pub start_tick: u64,
    pub end_tick: u64,
}

impl ActiveMove {
    /// Pose at `tick`, linear in position and spherical-linear in attitude.
    pub fn at(&self, tick: u64) -> Transform {
        let span = (self.end_tick - self.start_tick) as f64;
        let s = if span <= 0.0 {
            1.0
        } else {
            ((tick - self.start_tick) as f64 / span).clamp(0.0, 1.0)
        };
        Transform {
            rotation: self.from.rotation.slerp(&self.to.rotation, s),
            translation: self.from.translation.lerp(&self.to.translation, s),
        }
    }
}

/// An exact copy of a simulation's state (see [`super::Sim::snapshot`]).
#[derive(Clone)]
pub struct Snapshot(pub(crate) SimState);
