//! ArduCopter parameters estimated from a vehicle model and its servo mapping, written as a
//! `.parm` file (`rotorsim ardupilot <world> --print-params`; `ardupilot/*.parm` are its output).
//!
//! ArduCopter turns a thrust demand φ ∈ [0, 1] into an actuator value
//! a = spin_min + (spin_max − spin_min)·r, where r solves φ = (1 − e)·r + e·r² (e =
//! `MOT_THST_EXPO`), and a into PWM over `MOT_PWM_MIN..MOT_PWM_MAX`. The bridge maps the same PWM
//! range back to a, and a to rotor speed (ω = a·ω_max or √a·ω_max), so the thrust the world
//! produces at each r is known exactly: T(r)/T(r = 1) = f(a(r))/f(spin_max) with f(a) = a²
//! (linear in speed) or a (linear in thrust). From that:
//! - `MOT_SPIN_MAX` = 1: the world's rotors saturate exactly at the top of the PWM range;
//! - `MOT_THST_EXPO` = the e whose curve fits T(r) best in least squares over r ∈ [0, 1];
//! - `MOT_THST_HOVER` = φ at the r that gives hover thrust (what hover learning would find);
//! - roll/pitch rate gains: ArduPilot's defaults scaled by the ratio of a reference rate
//!   authority to the vehicle's, so the rate loop keeps the bandwidth the defaults were tuned for.

use super::mapping::{MappingError, MotorMap};
use crate::model::VehicleModel;
use crate::world::ThrottleCurve;
use crate::world::WorldModel;

/// `MOT_SPIN_ARM`: actuator value (fraction of the PWM range) while armed and idle.
pub const SPIN_ARM: f64 = 0.10;
/// `MOT_SPIN_MIN`: lowest actuator value in flight (thrust demand 0).
pub const SPIN_MIN: f64 = 0.15;
/// `MOT_SPIN_MAX`: highest actuator value; 1, where the world's rotors saturate.
pub const SPIN_MAX: f64 = 1.0;

/// ArduCopter's default roll/pitch rate PID (AC_AttitudeControl_Multi): P, I, D.
pub const DEFAULT_RATE_RP_PID: [f64; 3] = [0.135, 0.135, 0.0036];
/// ArduCopter's default maximum roll/pitch acceleration of the input shaper, cdeg/s².
pub const DEFAULT_ACCEL_RP_MAX_CDEG: f64 = 110_000.0;
/// Roll/pitch angular acceleration per unit of ArduCopter rate-controller output (rad/s²) for
/// which the default rate gains are kept: the bundled x500's (a 2 kg 500-class quad, the class
/// ArduCopter's defaults are tuned on).
pub const REFERENCE_RATE_AUTHORITY: f64 = 125.0;

/// The estimates, with the figures they come from.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ArduCopterParams {
    /// `MOT_PWM_MIN`: the bridge's PWM at zero rotor speed, µs.
    pub pwm_min: f64,
    /// `MOT_PWM_MAX`: the bridge's PWM at full rotor speed, µs.
    pub pwm_max: f64,
    /// `MOT_SPIN_ARM` ([`SPIN_ARM`]).
    pub spin_arm: f64,
    /// `MOT_SPIN_MIN` ([`SPIN_MIN`]).
    pub spin_min: f64,
    /// `MOT_SPIN_MAX` ([`SPIN_MAX`]).
    pub spin_max: f64,
    /// `MOT_THST_EXPO`: least-squares fit of ArduCopter's thrust curve to the world's (0..1).
    pub thrust_expo: f64,
    /// `MOT_THST_HOVER`: thrust demand φ that holds hover.
    pub thrust_hover: f64,
    /// Actuator value (PWM fraction) that holds the vehicle in hover.
    pub hover_actuator: f64,
    /// Roll and pitch acceleration per unit rate-controller output, rad/s².
    pub rate_authority: [f64; 2],
    /// Roll and pitch rate PID (P, I, D): `ATC_RAT_RLL_*`, `ATC_RAT_PIT_*`.
    pub rate_pid: [[f64; 3]; 2],
    /// Roll and pitch input shaper's acceleration limit (`ATC_ACCEL_R_MAX`, `ATC_ACCEL_P_MAX`),
    /// cdeg/s².
    pub accel_max_cdeg: [f64; 2],
}

fn thrust_shape(curve: ThrottleCurve, a: f64) -> f64 {
    match curve {
        ThrottleCurve::LinearSpeed => a * a,
        ThrottleCurve::LinearThrust => a,
    }
}

/// Least-squares MOT_THST_EXPO for the world's thrust curve, and the map r → T(r)/T(1).
fn fit_expo(curve: ThrottleCurve) -> f64 {
    let n = 2000;
    let (mut num, mut den) = (0.0, 0.0);
    for k in 0..=n {
        let r = k as f64 / n as f64;
        let phi = thrust_shape(curve, SPIN_MIN + (SPIN_MAX - SPIN_MIN) * r) / thrust_shape(curve, SPIN_MAX);
        // φ(r) ≈ r + e·(r² − r): linear least squares in e.
        let g = r * r - r;
        let w = if k == 0 || k == n { 0.5 } else { 1.0 };
        num += w * g * (phi - r);
        den += w * g * g;
    }
    // ArduPilot accepts −1…1, but a negative expo only arises from the thrust at spin_min; the
    // straight line is the honest choice then.
    (num / den).clamp(0.0, 1.0)
}

impl ArduCopterParams {
    /// Estimates for `model` flown through `map` at gravity `g` (m/s²).
    pub fn estimate(model: &VehicleModel, map: &MotorMap, g: f64) -> ArduCopterParams {
        let e = fit_expo(map.curve);
        // Hover: every rotor at the common hover speed, as a fraction of the slowest limit.
        let w_max = model
            .rotors
            .iter()
            .map(|r| r.max_speed_rad_s)
            .fold(f64::INFINITY, f64::min);
        let hover_actuator = map.throttle_for_speed_fraction(model.hover_speed(g) / w_max);
        let r = ((hover_actuator - SPIN_MIN) / (SPIN_MAX - SPIN_MIN)).clamp(0.0, 1.0);
        let thrust_hover = (1.0 - e) * r + e * r * r;
        // ArduCopter's quad X mixer moves each motor's thrust demand by ±½ per unit roll (or
        // pitch) output; one unit of thrust demand is the thrust at spin_max.
        let com = model.com_b;
        let (mut roll, mut pitch) = (0.0, 0.0);
        for rotor in &model.rotors {
            let t_ref =
                rotor.motor_constant * (rotor.max_speed_rad_s * map.speed_fraction(SPIN_MAX)).powi(2) * rotor.axis_b.z;
            let p = rotor.position_b - com;
            roll += 0.5 * t_ref * p.y.abs();
            pitch += 0.5 * t_ref * p.x.abs();
        }
        let authority = [roll / model.inertia_b[(0, 0)], pitch / model.inertia_b[(1, 1)]];
        let scale = |a: f64| (REFERENCE_RATE_AUTHORITY / a).clamp(0.25, 8.0);
        let rate_pid = authority.map(|a| DEFAULT_RATE_RP_PID.map(|k| k * scale(a)));
        // Ask the input shaper for at most half of what full differential thrust gives.
        let accel_max_cdeg = authority.map(|a| ((0.5 * a).to_degrees() * 100.0).min(DEFAULT_ACCEL_RP_MAX_CDEG));
        ArduCopterParams {
            pwm_min: map.pwm_min_us,
            pwm_max: map.pwm_max_us,
            spin_arm: SPIN_ARM,
            spin_min: SPIN_MIN,
            spin_max: SPIN_MAX,
            thrust_expo: e,
            thrust_hover,
            hover_actuator,
            rate_authority: authority,
            rate_pid,
            accel_max_cdeg,
        }
    }

    /// The `.parm` text (ArduPilot's `NAME value` lines with `#` comments).
    pub fn parm_file(&self, model: &VehicleModel, map: &MotorMap, world_dt_s: f64) -> String {
        let mut s = String::new();
        let mut line = |t: String| {
            s.push_str(&t);
            s.push('\n');
        };
        let curve = match map.curve {
            ThrottleCurve::LinearSpeed => "linear_speed (w = t w_max)",
            ThrottleCurve::LinearThrust => "linear_thrust (w = sqrt(t) w_max)",
        };
        let file = model
            .source
            .file_name()
            .map(|f| f.to_string_lossy().into_owned())
            .unwrap_or_default();
        line(format!(
            "# ArduCopter parameters for rotorsim's {} (models/{file})",
            model.name
        ));
        line("# Generated by `rotorsim ardupilot <world> --print-params`; see docs/ardupilot.md.".into());
        line(format!(
            "# Bridge: PWM {}..{} us, curve {curve}; {}.",
            self.pwm_min,
            self.pwm_max,
            map.describe(model).join(", ")
        ));
        line(String::new());
        line("# Quad X, ArduCopter motor order (servo n = motor n)".into());
        line("FRAME_CLASS 1".into());
        line("FRAME_TYPE 1".into());
        let mut servos = map.servo_of_rotor.clone();
        servos.sort_unstable();
        if servos == [1, 2, 3, 4] {
            for servo in 1..=4 {
                line(format!("SERVO{servo}_FUNCTION {}", 32 + servo));
            }
        } else {
            line(
                "# (custom servo mapping: set SERVOn_FUNCTION so ArduCopter's motor k comes out on the servo the"
                    .into(),
            );
            line("# world's [vehicles.autopilot] channels assigns to the rotor in motor k's place)".into());
        }
        line(String::new());
        line("# Motor output range and thrust curve as the bridge maps them".into());
        line(format!("MOT_PWM_MIN {}", self.pwm_min));
        line(format!("MOT_PWM_MAX {}", self.pwm_max));
        line(format!("MOT_SPIN_ARM {:.2}", self.spin_arm));
        line(format!("MOT_SPIN_MIN {:.2}", self.spin_min));
        line("# the world's rotors saturate exactly at MOT_PWM_MAX".into());
        line(format!("MOT_SPIN_MAX {:.2}", self.spin_max));
        line("# least-squares fit of ArduCopter's thrust curve to the world's".into());
        line(format!("MOT_THST_EXPO {:.3}", self.thrust_expo));
        line(format!(
            "# hover: {:.1} % of the PWM range ({:.0} us); ArduCopter keeps refining it (MOT_HOVER_LEARN)",
            self.hover_actuator * 100.0,
            self.pwm_min + self.hover_actuator * (self.pwm_max - self.pwm_min)
        ));
        line(format!("MOT_THST_HOVER {:.3}", self.thrust_hover));
        line("# the world has no battery sag: no voltage compensation of thrust".into());
        line("MOT_BAT_VOLT_MAX 0".into());
        line("MOT_BAT_VOLT_MIN 0".into());
        line(String::new());
        let [ar, ap] = self.rate_authority;
        let differs = |k: f64, d: f64| (k / d - 1.0).abs() > 0.05;
        if self.rate_pid.iter().any(|pid| differs(pid[0], DEFAULT_RATE_RP_PID[0])) {
            line(format!(
                "# Rate loops: roll/pitch authority {ar:.1}/{ap:.1} rad/s^2 per unit output; ArduCopter's default gains scaled by {:.2}/{:.2}",
                REFERENCE_RATE_AUTHORITY / ar,
                REFERENCE_RATE_AUTHORITY / ap
            ));
            line(format!(
                "# (the ratio to {REFERENCE_RATE_AUTHORITY} rad/s^2, the x500's, for which the defaults are kept)"
            ));
            for (axis, pid) in ["RLL", "PIT"].iter().zip(&self.rate_pid) {
                line(format!("ATC_RAT_{axis}_P {:.4}", pid[0]));
                line(format!("ATC_RAT_{axis}_I {:.4}", pid[1]));
                line(format!("ATC_RAT_{axis}_D {:.5}", pid[2]));
            }
        } else {
            line(format!(
                "# Rate loops: roll/pitch authority {ar:.1}/{ap:.1} rad/s^2 per unit output: ArduCopter's default gains"
            ));
        }
        if self.accel_max_cdeg.iter().any(|a| *a < DEFAULT_ACCEL_RP_MAX_CDEG) {
            line("# input shaper asks for at most half the available angular acceleration".into());
            line(format!("ATC_ACCEL_R_MAX {:.0}", self.accel_max_cdeg[0]));
            line(format!("ATC_ACCEL_P_MAX {:.0}", self.accel_max_cdeg[1]));
        }
        line(String::new());
        line("# SITL: one ArduPilot frame per physics step of the world".into());
        line(format!("SIM_RATE_HZ {:.0}", 1.0 / world_dt_s));
        s
    }
}

/// The `.parm` text for vehicle `vehicle` of a world: its nominal model (what the autopilot is
/// tuned on; a `mismatch` only changes the physics), its servo mapping, the world's gravity and
/// physics step.
pub fn parm_for_vehicle(world: &WorldModel, vehicle: usize) -> Result<String, MappingError> {
    let spec = world.vehicles().get(vehicle).ok_or(MappingError::NoVehicle(vehicle))?;
    if spec.nominal.rotors.len() != 4 {
        return Err(MappingError::ParamsNeedQuad {
            model: spec.nominal.name.clone(),
            rotors: spec.nominal.rotors.len(),
        });
    }
    let map = MotorMap::new(&spec.nominal, &spec.autopilot)?;
    let p = ArduCopterParams::estimate(&spec.nominal, &map, world.gravity_w().norm());
    Ok(p.parm_file(&spec.nominal, &map, world.dt_s()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn expo_fits() {
        // With s = spin_min, d = 1 − s: φ(r) − r = d²(r² − r) + s²(1 − r) (linear in speed) or
        // s(1 − r) (linear in thrust); with ∫(r² − r)(1 − r) = −1/12 and ∫(r² − r)² = 1/30 the
        // least-squares expo is d² − 2.5 s², respectively −2.5 s (< 0, so the straight line).
        let (s, d) = (SPIN_MIN, SPIN_MAX - SPIN_MIN);
        assert!((fit_expo(ThrottleCurve::LinearSpeed) - (d * d - 2.5 * s * s)).abs() < 1e-6);
        assert_eq!(fit_expo(ThrottleCurve::LinearThrust), 0.0);
    }
}
