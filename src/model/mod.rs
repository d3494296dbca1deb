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
mod sdf;
mod urdf;

pub use allocation::AllocationMatrix;
pub use error::ModelError;
pub use overrides::{EffectOverrides, ModelOverrides, OverrideError};
pub use sdf::is_sdf;
pub use urdf::load_vehicle;

/// Loads a vehicle file whose inertia the caller replaces (a world's `[vehicles.overrides]
/// inertia`): everything is checked except the file's composite inertia, so a physically
/// invalid one (RotorS's firefly) can be corrected without editing the file.
pub fn load_vehicle_replacing_inertia(path: &std::path::Path) -> Result<VehicleModel, ModelError> {
    urdf::load(path, false)
}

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
    /// Spin direction seen from above the rotor (along +axis): sets the sign of the reaction
    /// torque, rolling moment and rotor angular momentum.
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
    /// Rotor drag on the hub's air-relative velocity perpendicular to the axis.
    pub rotor_drag: bool,
    /// Rolling moment on the hub's air-relative velocity perpendicular to the axis.
    pub rolling_moment: bool,
    /// Rotor gyroscopic torque −ω × h and reaction to rotor acceleration −dh/dt.
    pub rotor_gyroscopic: bool,
    /// Linear body drag ([`BodyAero::linear_drag_b`]).
    pub body_drag: bool,
    /// Angular damping ([`BodyAero::angular_drag_b`]).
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
    /// The URDF `<robot name="…">`.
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
    /// Body drag and angular damping coefficients.
    pub aero: BodyAero,
    /// Which effects the world computes for this vehicle.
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
    /// A principal moment is not positive (or is NaN, or negligible next to the largest).
    #[error("not positive definite (principal moments {:.4e} {:.4e} {:.4e})", .moments[0], .moments[1], .moments[2])]
    NotPositiveDefinite {
        /// The principal moments (eigenvalues of the tensor), kg m², in no particular order.
        moments: [f64; 3],
    },
    /// A principal moment exceeds the sum of the other two.
    #[error("principal moments {:.4e} {:.4e} {:.4e} violate the triangle inequality (no real body has them)", .moments[0], .moments[1], .moments[2])]
    TriangleInequality {
        /// The principal moments (eigenvalues of the tensor), kg m², in no particular order.
        moments: [f64; 3],
    },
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

/// The smallest change of an inertia tensor that satisfies [`check_inertia`], in its principal
/// axes: for a triangle-inequality violation c > a + b (a ≤ b ≤ c the principal moments) the
/// largest moment must drop by at least c − a − b (or the other two rise by that much together);
/// for a tensor that is not positive definite, its smallest moment must rise above zero.
#[derive(Debug, Clone, PartialEq)]
pub struct InertiaFix {
    /// Unit principal axis whose moment is wrong, in the tensor's own axes.
    pub axis: Vec3,
    /// The moment about `axis` now, kg m².
    pub moment_kg_m2: f64,
    /// Change of that moment that makes the tensor valid, kg m² (negative: lower it).
    pub change_kg_m2: f64,
    /// All three principal moments after the change, ascending, kg m².
    pub fixed_moments_kg_m2: [f64; 3],
    /// The tensor after the change (same principal axes), kg m².
    pub fixed_kg_m2: Mat3,
}

/// Where [`check_inertia`] fails, the smallest change that would make it pass; `None` for a
/// valid (or non-finite) tensor.
pub fn inertia_fix(inertia: &Mat3) -> Option<InertiaFix> {
    if !inertia.iter().all(|v| v.is_finite()) || check_inertia(inertia).is_ok() {
        return None;
    }
    let eig = nalgebra::SymmetricEigen::new(*inertia);
    let mut order = [0usize, 1, 2];
    order.sort_by(|&i, &j| eig.eigenvalues[i].total_cmp(&eig.eigenvalues[j]));
    let [a, b, c] = order.map(|i| eig.eigenvalues[i]);
    let (k, change) = if a <= 1e-12 * c.abs().max(1e-30) {
        // Raise the smallest moment to a small positive share of the others (it must exceed 0).
        (order[0], (b.max(c) * 1e-3).max(1e-9) - a)
    } else {
        (order[2], -(c - a - b))
    };
    let mut fixed = [a, b, c];
    if k == order[2] {
        fixed[2] += change;
    } else {
        fixed[0] += change;
    }
    fixed.sort_by(f64::total_cmp);
    let axis: Vec3 = eig.eigenvectors.column(k).into_owned();
    Some(InertiaFix {
        fixed_kg_m2: inertia + axis * axis.transpose() * change,
        axis,
        moment_kg_m2: eig.eigenvalues[k],
        change_kg_m2: change,
        fixed_moments_kg_m2: fixed,
    })
}

/// The tail of an inertia error: the smallest valid change, in the axes of the file's tensor
/// `local` (rotated into the composite's axes by `to_composite`), named by `fields` (x, y, z
/// moments as the format spells them), and the world override that replaces it.
pub(crate) fn describe_inertia_fix(composite: &Mat3, to_composite: &Mat3, local: &Mat3, fields: [&str; 3]) -> String {
    let Some(fix) = inertia_fix(composite) else {
        return String::new();
    };
    let axis_local = to_composite.transpose() * fix.axis;
    let f = &fix.fixed_kg_m2;
    let off_diagonal = f[(0, 1)].abs() + f[(0, 2)].abs() + f[(1, 2)].abs();
    let override_hint = if off_diagonal <= 1e-9 * f.trace() {
        format!(
            "; or replace it in the world: [vehicles.overrides] inertia = [{:.6}, {:.6}, {:.6}]",
            f[(0, 0)],
            f[(1, 1)],
            f[(2, 2)]
        )
    } else {
        let [a, b, c] = fix.fixed_moments_kg_m2;
        format!("; or replace it in the world: [vehicles.overrides] inertia = principal moments [x, y, z] (e.g. {a:.6}, {b:.6}, {c:.6})")
    };
    let change = fix.change_kg_m2;
    let (verb, bound) = if change < 0.0 {
        ("lower", "at most")
    } else {
        ("raise", "at least")
    };
    match (0..3).find(|&k| axis_local[k].abs() > 0.999) {
        Some(k) => format!(
            "; smallest fix: {} = {:.6} must be {bound} {:.6} ({verb} it by {:.6}){override_hint}",
            fields[k],
            local[(k, k)],
            local[(k, k)] + change,
            change.abs()
        ),
        None => format!(
            "; smallest fix: {verb} the moment about the principal axis {:.3?} by {:.6} kg m^2{override_hint}",
            axis_local.as_slice(),
            change.abs()
        ),
    }
}
