//! Contact events: a vehicle started touching something during a step. The other body is a
//! typed id ([`Body`]); names are resolved only where a contact is shown or recorded
//! ([`crate::sim::Sim::body_name`]).

use crate::math::Vec3;

/// A body of the world a vehicle can touch.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Body {
    /// The ground plane.
    Ground,
    /// An obstacle, by its index in the world's obstacles.
    Obstacle(usize),
    /// A vehicle, by its index in the world's vehicles.
    Vehicle(usize),
}

/// A vehicle began touching another body during a step.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct ContactEvent {
    /// Step during which the contact began (time = (tick + 1) · dt at its end).
    pub tick: u64,
    /// The vehicle, by index.
    pub vehicle: usize,
    /// What it touched.
    pub other: Body,
    /// Normal impulse of the first contact step, N s.
    pub impulse: f64,
    /// Deepest contact point, world, m.
    pub point_w: [f64; 3],
    /// Contact normal from the vehicle towards the other body.
    pub normal_w: [f64; 3],
}

pub(crate) fn arr(v: &Vec3) -> [f64; 3] {
    [v.x, v.y, v.z]
}
