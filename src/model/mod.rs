//! The immutable vehicle description: compiled once from a URDF (plus its Gazebo motor-model
//! plugin blocks and the rotorsim extension block) and never written again. Everything that
//! evolves during a run lives in `sim::state`.
//!
//! A vehicle is one rigid body; rotors are data (a table with units), not spinning links.

mod allocation;
mod attributes;
mod error;
mod overrides;
mod plugins;
mod urdf;

pub use allocation::AllocationMatrix;
pub use error::ModelError;
pub use overrides::{EffectOverrides, ModelOverrides, OverrideError};
pub use urdf::load_vehicle;

use std::path::PathBuf;

use crate::math::{Mat3, Vec3, STANDARD_GRAVITY};
use crate::shape::PlacedShape;

/// Spin direction of a rotor seen from above its thrust axis (Gazebo `turningDirection`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Spin {
    /// Counter-clockwise: angular momentum along +axis, reaction torque along −axis.
    Ccw,
    /// Clockwise: angular momentum along −axis, reaction torque along +axis.
    Cw,
}

impl Spin {
    /// d_i of SPEC.md §4: +1 counter-clockwise, −1 clockwise (RotorS' `turning_direction_`).
    pub fn sign(self) -> f64 {
        match self {
            Spin::Ccw => 1.0,
            Spin::Cw => -1.0,
        }
    }
}

/// One rotor: geometry and constants, in body frame FLU about the base link origin.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Rotor {
    /// Joint name in the URDF (the rotor's continuous joint).
    pub joint: String,
    /// Rotor link name in the URDF.
    pub link: String,
    /// Gazebo `motorNumber`, 0-based; rotor tables are sorted by it and commands use this order.
    pub motor_number: usize,
    /// Rotor hub position in the base link frame, m.
    pub position_b: Vec3,
    /// Unit thrust axis in the base link frame.
    pub axis_b: Vec3,
    pub spin: Spin,
    /// kf: thrust = kf ω², N/(rad/s)² (Gazebo `motorConstant`).
    pub motor_constant: f64,
    /// Reaction torque per unit thrust, m (Gazebo `momentConstant`, = km/kf).
    pub moment_constant: f64,
    /// Motor lag time constant when speeding up, s (`timeConstantUp`).
    pub time_constant_up_s: f64,
    /// Motor lag time constant when slowing down, s (`timeConstantDown`).
    pub time_constant_down_s: f64,
    /// Speed limit, rad/s (`maxRotVelocity`).
    pub max_speed_rad_s: f64,
    /// Rotor drag: F = −|ω| c v⊥, N/((rad/s)(m/s)) (`rotorDragCoefficient`).
    pub rotor_drag_coefficient: f64,
    /// Rolling moment: M = −d |ω| c v⊥, N m/((rad/s)(m/s)) (`rollingMomentCoefficient`).
    pub rolling_moment_coefficient: f64,
    /// Moment of inertia of the spinning parts about the axis, kg m² (J_r).
    pub inertia_kg_m2: f64,
}

/// Body aerodynamics (rotorsim extension block `<body_drag>`), body axes.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct BodyAero {
    /// Linear drag F = −c ⊙ v_air (body axes), N/(m/s).
    pub linear_drag_b: Vec3,
    /// Angular damping M = −c ⊙ ‖ω‖ ω (body axes), N m/(rad/s)².
    pub angular_drag_b: Vec3,
}

/// Which effects the world computes; each can be switched off so both the thesis model
/// (SPEC.md §3–§4) and the Gazebo motor model are expressible.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Effects {
    /// First-order motor lag; off: rotor speed equals the (clamped) command at once.
    pub motor_lag: bool,
    pub rotor_drag: bool,
    pub rolling_moment: bool,
    /// Rotor gyroscopic torque −ω × h and reaction to rotor acceleration −dh/dt.
    pub rotor_gyroscopic: bool,
    pub body_drag: bool,
    pub angular_drag: bool,
    /// Gazebo's thrust reduction with axial inflow: thrust × clamp(1 − v∥/v0, 0, 1); None = off.
    pub axial_thrust_loss_speed: Option<f64>,
}

impl Default for Effects {
    fn default() -> Self {
        Effects {
            motor_lag: true,
            rotor_drag: true,
            rolling_moment: true,
            rotor_gyroscopic: true,
            body_drag: true,
            angular_drag: true,
            axial_thrust_loss_speed: None,
        }
    }
}

/// A multirotor, compiled from its URDF.
#[derive(Debug, Clone, PartialEq)]
pub struct VehicleModel {
    pub name: String,
    /// File it was loaded from (for messages).
    pub source: PathBuf,
    /// Total mass of all links, kg.
    pub mass_kg: f64,
    /// Centre of mass in the base link frame, m.
    pub com_b: Vec3,
    /// Inertia about the centre of mass, base link axes, kg m².
    pub inertia_b: Mat3,
    /// Rotors sorted by `motor_number`.
    pub rotors: Vec<Rotor>,
    pub aero: BodyAero,
    pub effects: Effects,
    /// Collision shapes in the base link frame.
    pub collision: Vec<PlacedShape>,
    /// Things the loader accepted but wants the user to know (ignored plugin fields, ...).
    pub warnings: Vec<String>,
}

impl VehicleModel {
    /// Thrust along body +z of all rotors at a common speed ω, per unit ω², N/(rad/s)².
    fn vertical_thrust_per_speed_sq(&self) -> f64 {
        self.rotors.iter().map(|r| r.motor_constant * r.axis_b.z).sum()
    }

    /// Common rotor speed that balances weight upright in still air, rad/s: sqrt(m g / Σ kf a_z).
    pub fn hover_speed(&self, gravity: f64) -> f64 {
        (self.mass_kg * gravity / self.vertical_thrust_per_speed_sq()).sqrt()
    }

    /// Maximum upright thrust over weight at standard gravity.
    pub fn thrust_to_weight(&self) -> f64 {
        let max: f64 = self
            .rotors
            .iter()
            .map(|r| r.motor_constant * r.max_speed_rad_s.powi(2) * r.axis_b.z)
            .sum();
        max / (self.mass_kg * STANDARD_GRAVITY)
    }

    /// Map from squared rotor speeds to the body wrench about the centre of mass.
    pub fn allocation(&self) -> AllocationMatrix {
        AllocationMatrix::from_model(self)
    }
}

/// Why an inertia tensor is not one a real body can have.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum InertiaError {
    #[error("not positive definite (principal moments {:.4e} {:.4e} {:.4e})", .moments[0], .moments[1], .moments[2])]
    NotPositiveDefinite { moments: [f64; 3] },
    #[error("principal moments {:.4e} {:.4e} {:.4e} violate the triangle inequality (no real body has them)", .moments[0], .moments[1], .moments[2])]
    TriangleInequality { moments: [f64; 3] },
}

/// A physical inertia tensor: positive definite, principal moments within the triangle
/// inequality (each at most the sum of the others, as for every real body).
pub fn check_inertia(inertia: &Mat3) -> Result<(), InertiaError> {
    let eig = nalgebra::SymmetricEigen::new(*inertia).eigenvalues;
    let (min, max) = (eig.min(), eig.max());
    let moments = [eig[0], eig[1], eig[2]];
    if min.is_nan() || min <= 1e-12 * max.max(1e-30) {
        return Err(InertiaError::NotPositiveDefinite { moments });
    }
    let sum: f64 = eig.iter().sum();
    if eig.iter().any(|&e| e > sum - e + 1e-9 * sum) {
        return Err(InertiaError::TriangleInequality { moments });
    }
    Ok(())
}
