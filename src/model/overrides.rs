//! Per-vehicle parameter overrides from a world file (`[vehicles.overrides]`), applied to a
//! loaded model to give the world its own copy. Values replace the URDF's for every rotor;
//! `*_scale` factors multiply (Monte-Carlo mismatch studies).

use serde::Deserialize;

use super::VehicleModel;
use crate::math::{Mat3, Vec3};

/// `[vehicles.overrides]` (and `[vehicles.mismatch]`): replacements and scale factors of a
/// model's parameters; `None` keeps the model's value.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelOverrides {
    /// Total mass, kg.
    pub mass: Option<f64>,
    /// Principal moments about the centre of mass, body axes, kg m² (replaces the tensor).
    pub inertia: Option<[f64; 3]>,
    /// Multiplies the mass (after `mass`).
    pub mass_scale: Option<f64>,
    /// Multiplies the inertia tensor (after `inertia`).
    pub inertia_scale: Option<f64>,
    /// kf of every rotor, N/(rad/s)².
    pub motor_constant: Option<f64>,
    /// Multiplies kf of every rotor (after `motor_constant`).
    pub motor_constant_scale: Option<f64>,
    /// Reaction torque per thrust, m.
    pub moment_constant: Option<f64>,
    /// Motor lag time constant while speeding up, s.
    pub time_constant_up: Option<f64>,
    /// Motor lag time constant while slowing down, s.
    pub time_constant_down: Option<f64>,
    /// Rotor speed limit, rad/s.
    pub max_rot_velocity: Option<f64>,
    /// N/((rad/s)(m/s)).
    pub rotor_drag_coefficient: Option<f64>,
    /// N m/((rad/s)(m/s)).
    pub rolling_moment_coefficient: Option<f64>,
    /// J_r, kg m².
    pub rotor_inertia: Option<f64>,
    /// Body linear drag per body axis, N/(m/s).
    pub linear_drag: Option<[f64; 3]>,
    /// Angular damping per body axis, N m/(rad/s)².
    pub angular_drag: Option<[f64; 3]>,
    /// `[vehicles.overrides.effects]`: switches of the modelled physical effects.
    pub effects: Option<EffectOverrides>,
}

/// `[vehicles.overrides.effects]`: switches the model's physical effects on or off (`None`
/// keeps the model's setting; see `Effects`).
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EffectOverrides {
    /// First-order motor lag (off: rotor speed follows the command at once).
    pub motor_lag: Option<bool>,
    /// Rotor drag (blade flapping / induced drag) against the hub's in-plane air velocity.
    pub rotor_drag: Option<bool>,
    /// Rotor rolling moment from the hub's in-plane air velocity.
    pub rolling_moment: Option<bool>,
    /// Rotor gyroscopic torque and the reaction to rotor acceleration.
    pub rotor_gyroscopic: Option<bool>,
    /// Body linear drag against the air-relative velocity.
    pub body_drag: Option<bool>,
    /// Body angular damping.
    pub angular_drag: Option<bool>,
    /// m/s; 0 switches the effect off.
    pub axial_thrust_loss_speed: Option<f64>,
}

/// A rejected override: the field (as written in the world file) and why.
#[derive(Debug, Clone, PartialEq)]
pub struct OverrideError {
    /// Key below `overrides`, e.g. `mass` or `effects.axial_thrust_loss_speed`.
    pub field: &'static str,
    /// Why the value is refused.
    pub message: String,
}

fn check(field: &'static str, v: f64, allow_zero: bool) -> Result<f64, OverrideError> {
    if v.is_finite() && (v > 0.0 || (allow_zero && v == 0.0)) {
        Ok(v)
    } else {
        let what = if allow_zero {
            "finite and not negative"
        } else {
            "finite and positive"
        };
        Err(OverrideError {
            field,
            message: format!("= {v}: must be {what}"),
        })
    }
}

fn check3(field: &'static str, v: [f64; 3], allow_zero: bool) -> Result<Vec3, OverrideError> {
    for c in v {
        check(field, c, allow_zero)?;
    }
    Ok(Vec3::from(v))
}

impl ModelOverrides {
    /// No override is set (the model is used as loaded).
    pub fn is_empty(&self) -> bool {
        *self == ModelOverrides::default()
    }

    /// The model with these overrides applied.
    pub fn apply(&self, model: &VehicleModel) -> Result<VehicleModel, OverrideError> {
        let mut m = model.clone();
        if let Some(v) = self.mass {
            m.mass_kg = check("mass", v, false)?;
        }
        if let Some(v) = self.mass_scale {
            m.mass_kg *= check("mass_scale", v, false)?;
        }
        if let Some(v) = self.inertia {
            m.inertia_b = Mat3::from_diagonal(&check3("inertia", v, false)?);
        }
        if let Some(v) = self.inertia_scale {
            m.inertia_b *= check("inertia_scale", v, false)?;
        }
        if self.inertia.is_some() {
            super::check_inertia(&m.inertia_b).map_err(|e| OverrideError {
                field: "inertia",
                message: e.to_string(),
            })?;
        }
        for r in &mut m.rotors {
            if let Some(v) = self.motor_constant {
                r.motor_constant = check("motor_constant", v, false)?;
            }
            if let Some(v) = self.motor_constant_scale {
                r.motor_constant *= check("motor_constant_scale", v, false)?;
            }
            if let Some(v) = self.moment_constant {
                r.moment_constant = check("moment_constant", v, false)?;
            }
            if let Some(v) = self.time_constant_up {
                r.time_constant_up_s = check("time_constant_up", v, false)?;
            }
            if let Some(v) = self.time_constant_down {
                r.time_constant_down_s = check("time_constant_down", v, false)?;
            }
            if let Some(v) = self.max_rot_velocity {
                r.max_speed_rad_s = check("max_rot_velocity", v, false)?;
            }
            if let Some(v) = self.rotor_drag_coefficient {
                r.rotor_drag_coefficient = check("rotor_drag_coefficient", v, true)?;
            }
            if let Some(v) = self.rolling_moment_coefficient {
                r.rolling_moment_coefficient = check("rolling_moment_coefficient", v, true)?;
            }
            if let Some(v) = self.rotor_inertia {
                r.inertia_kg_m2 = check("rotor_inertia", v, true)?;
            }
        }
        if let Some(v) = self.linear_drag {
            m.aero.linear_drag_b = check3("linear_drag", v, true)?;
        }
        if let Some(v) = self.angular_drag {
            m.aero.angular_drag_b = check3("angular_drag", v, true)?;
        }
        if let Some(e) = &self.effects {
            let fx = &mut m.effects;
            let flags = [
                (e.motor_lag, &mut fx.motor_lag),
                (e.rotor_drag, &mut fx.rotor_drag),
                (e.rolling_moment, &mut fx.rolling_moment),
                (e.rotor_gyroscopic, &mut fx.rotor_gyroscopic),
                (e.body_drag, &mut fx.body_drag),
                (e.angular_drag, &mut fx.angular_drag),
            ];
            for (value, slot) in flags {
                if let Some(v) = value {
                    *slot = v;
                }
            }
            if let Some(v) = e.axial_thrust_loss_speed {
                fx.axial_thrust_loss_speed = (check("effects.axial_thrust_loss_speed", v, true)? > 0.0).then_some(v);
            }
        }
        Ok(m)
    }
}
