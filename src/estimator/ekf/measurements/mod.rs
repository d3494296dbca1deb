//! The measurement models the filter fuses, one file each: innovation y = z − h(x̂), Jacobian
//! H = ∂h/∂δx in the filter's error state, noise R and the χ² gate. Each is evaluated at the
//! state at the measurement's own sample time (the delayed fusion horizon).

pub mod altitude;
pub mod drag;
pub mod field;
pub mod gps;
pub mod zero_velocity;

use super::filter::{Filter, Fusion, Nominal};
use super::EkfConfig;
use crate::math::Vec3;

pub use gps::GpsFix;

/// One measurement waiting for the fusion horizon.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Measurement {
    /// Barometric altitude above home, m.
    Altitude(f64),
    /// Magnetometer field, body FLU, Gauss.
    Field(Vec3),
    /// A GPS fix in the world frame.
    Gps(GpsFix),
    /// Landed with motors off: the velocity is zero.
    ZeroVelocity,
    /// Mean body x/y specific force over an IMU interval and the drag factors then (1/s).
    Drag {
        /// Body x/y specific force, m/s².
        force_xy: [f64; 2],
        /// Drag per unit body velocity, x and y, 1/s.
        per_mass: [f64; 2],
    },
}

impl Measurement {
    /// Fuses this measurement into `f` linearised at `at` (the state at its sample time).
    pub fn fuse(&self, f: &mut Filter, at: &Nominal, cfg: &EkfConfig) -> Fusion {
        match self {
            Measurement::Altitude(z) => altitude::fuse(f, at, *z, cfg),
            Measurement::Field(b) => field::fuse(f, at, b, cfg),
            Measurement::Gps(fix) => gps::fuse(f, at, fix),
            Measurement::Drag { force_xy, per_mass } => drag::fuse(f, at, force_xy, per_mass),
            Measurement::ZeroVelocity => zero_velocity::fuse(f, at),
        }
    }
}
