//! PX4 parameters for a vehicle model and its output mapping, written as the shell snippet PX4's
//! SITL start-up script sources after the airframe file: `px4-rc.params`, found through `PATH`
//! (`rcS`: "user defined params for instances can be in PATH"). `rotorsim px4 <world>
//! --print-params` prints it; `px4/<vehicle>/px4-rc.params` are its output for the bundled
//! models, used with `PATH=$ROTORSIM/px4/<vehicle>:$PATH PX4_SIM_MODEL=none_iris bin/px4`.
//!
//! What a stock airframe (10016 `none_iris`, PX4's multicopter defaults) needs to fly the model:
//! - control allocation geometry: `CA_ROTOR_COUNT`, per rotor `CA_ROTORn_PX/PY/PZ` (body FRD
//!   about the centre of mass, m), `CA_ROTORn_AX/AY/AZ` (thrust axis), `CA_ROTORn_KM` (reaction
//!   torque per thrust, m; positive for a rotor turning counter-clockwise seen from above),
//!   `CA_ROTORn_CT` (thrust at u = 1, N: kf ω_max²);
//! - outputs: `PWM_MAIN_FUNCk` = 100 + n for the output that drives PX4 motor n; PX4's SITL
//!   output range is fixed (u = 0 stopped … 1 full, no idle spin), which is the bridge's range;
//! - thrust curve: `THR_MDL_FAC` (1: thrust ∝ u², the bridge's `linear_speed`; 0: ∝ u);
//! - `MPC_THR_HOVER` = weight / Σ kf ω_max² (the collective thrust that hovers; PX4's hover
//!   thrust estimator refines it in flight);
//! - rate loop gains: `MC_ROLLRATE_K`, `MC_PITCHRATE_K`, `MC_YAWRATE_K` scale PX4's default
//!   PID by the ratio of a reference authority (the bundled x500's, PX4's own x500 airframe
//!   flies on the defaults) to the vehicle's, the angular acceleration one unit of normalised
//!   torque gives after PX4's allocation (pseudo-inverse of the effectiveness matrix, roll and
//!   pitch columns scaled to an RMS of 1/√2 over the rotors that take part, yaw to a maximum of
//!   1, as `ControlAllocationPseudoInverse` does);
//! - `EKF2_GPS_DELAY`: the world's GPS delay.

use nalgebra::{DMatrix, Vector3};

use super::controls::ControlMap;
use crate::bridge::ardupilot::mapping::MappingError;
use crate::model::{Spin, VehicleModel};
use crate::world::ThrottleCurve;
use crate::world::WorldModel;

/// Roll, pitch and yaw angular acceleration per unit of PX4's normalised torque command for
/// which PX4's default rate gains are kept (gain factor 1): the bundled x500's (models/x500.urdf,
/// PX4's gz x500, whose airframe 4001 flies on the defaults), rad/s².
pub const REFERENCE_AUTHORITY: [f64; 3] = [176.5, 175.7, 12.4];
/// PX4's `MC_*RATE_K` range.
const GAIN_FACTOR_RANGE: (f64, f64) = (0.2, 5.0);
/// PX4's `MPC_THR_HOVER` range.
const HOVER_RANGE: (f64, f64) = (0.1, 0.8);

/// One rotor as PX4's control allocation sees it.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Px4Rotor {
    /// PX4 motor number n (1-based; `CA_ROTOR{n-1}`).
    pub motor: usize,
    /// The output (1-based) that carries it.
    pub output: usize,
    /// rotorsim's rotor index.
    pub rotor: usize,
    /// Position about the centre of mass, body FRD, m.
    pub position_frd: [f64; 3],
    /// Thrust axis, body FRD.
    pub axis_frd: [f64; 3],
    /// Thrust at u = 1, N.
    pub ct: f64,
    /// Signed moment ratio, m.
    pub km: f64,
}

/// The estimates, with the figures they come from.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Px4Params {
    /// Control allocation geometry per PX4 motor (`CA_ROTOR*`), in PX4 motor order.
    pub rotors: Vec<Px4Rotor>,
    /// `THR_MDL_FAC`: 1 for the `linear_speed` curve (thrust ∝ u²), 0 for `linear_thrust`.
    pub thrust_model_factor: f64,
    /// `MPC_THR_HOVER` before clamping to PX4's range: weight / Σ kf ω_max².
    pub hover_thrust: f64,
    /// Control value u that hovers (every rotor alike).
    pub hover_control: f64,
    /// Roll, pitch, yaw angular acceleration per unit normalised torque, rad/s².
    pub authority: [f64; 3],
    /// `MC_ROLLRATE_K`, `MC_PITCHRATE_K`, `MC_YAWRATE_K`.
    pub rate_gain_factor: [f64; 3],
    /// `EKF2_GPS_DELAY`: the world's GPS delay, ms.
    pub gps_delay_ms: f64,
}

/// Roll, pitch, yaw angular acceleration per unit torque command after PX4's allocation.
pub fn allocation_authority(rotors: &[Px4Rotor], inertia_diag: [f64; 3]) -> [f64; 3] {
    let n = rotors.len();
    let mut b = DMatrix::<f64>::zeros(6, n);
    for (i, r) in rotors.iter().enumerate() {
        let a = Vector3::from(r.axis_frd).normalize();
        let p = Vector3::from(r.position_frd);
        let thrust = a * r.ct;
        let moment = p.cross(&a) * r.ct - a * (r.ct * r.km);
        for j in 0..3 {
            b[(j, i)] = moment[j];
            b[(j + 3, i)] = thrust[j];
        }
    }
    let Ok(mix) = b.clone().pseudo_inverse(1e-9) else {
        return [0.0; 3];
    };
    let col_scale = |c: usize| {
        let nonzero = (0..n).filter(|&i| mix[(i, c)].abs() > 1e-3).count();
        if nonzero == 0 {
            return 1.0;
        }
        (mix.column(c).norm_squared() / (nonzero as f64 / 2.0)).sqrt()
    };
    let rp = col_scale(0).max(col_scale(1));
    let yaw = mix.column(2).max();
    let scales = [rp, rp, yaw];
    let mut out = [0.0; 3];
    for axis in 0..3 {
        if scales[axis] <= 0.0 {
            continue;
        }
        let u = mix.column(axis) / scales[axis];
        let torque = &b * u;
        out[axis] = torque[axis] / inertia_diag[axis];
    }
    out
}

impl Px4Params {
    /// Estimates for `model` flown through `map` at gravity `g` (m/s²) with a GPS delay (s).
    pub fn estimate(model: &VehicleModel, map: &ControlMap, g: f64, gps_delay_s: f64) -> Px4Params {
        let mut order: Vec<usize> = (0..model.rotors.len()).collect();
        order.sort_by_key(|&i| map.output_of_rotor[i]);
        let rotors: Vec<Px4Rotor> = order
            .iter()
            .enumerate()
            .map(|(k, &i)| {
                let r = &model.rotors[i];
                let p = r.position_b - model.com_b;
                let w = r.max_speed_rad_s * map.speed_fraction(1.0);
                Px4Rotor {
                    motor: k + 1,
                    output: map.output_of_rotor[i],
                    rotor: i,
                    position_frd: [p.x, -p.y, -p.z],
                    axis_frd: [r.axis_b.x, -r.axis_b.y, -r.axis_b.z],
                    ct: r.motor_constant * w * w,
                    km: match r.spin {
                        Spin::Ccw => r.moment_constant,
                        Spin::Cw => -r.moment_constant,
                    },
                }
            })
            .collect();
        let max_thrust: f64 = model
            .rotors
            .iter()
            .zip(&rotors)
            .map(|(r, _)| r.motor_constant * r.max_speed_rad_s.powi(2) * r.axis_b.z)
            .sum();
        let hover_thrust = model.mass_kg * g / max_thrust;
        let w_max = model
            .rotors
            .iter()
            .map(|r| r.max_speed_rad_s)
            .fold(f64::INFINITY, f64::min);
        let hover_control = map.control_for_speed_fraction(model.hover_speed(g) / w_max);
        let i = model.inertia_b;
        let authority = allocation_authority(&rotors, [i[(0, 0)], i[(1, 1)], i[(2, 2)]]);
        let rate_gain_factor = [0, 1, 2].map(|k| {
            if authority[k] > 0.0 {
                (REFERENCE_AUTHORITY[k] / authority[k]).clamp(GAIN_FACTOR_RANGE.0, GAIN_FACTOR_RANGE.1)
            } else {
                1.0
            }
        });
        Px4Params {
            rotors,
            thrust_model_factor: map.thrust_model_factor(),
            hover_thrust,
            hover_control,
            authority,
            rate_gain_factor,
            gps_delay_ms: gps_delay_s * 1e3,
        }
    }

    /// The `px4-rc.params` text (PX4 shell commands with `#` comments).
    pub fn rc_file(&self, model: &VehicleModel, map: &ControlMap) -> String {
        let mut s = String::new();
        let mut line = |t: String| {
            s.push_str(&t);
            s.push('\n');
        };
        let file = model
            .source
            .file_name()
            .map(|f| f.to_string_lossy().into_owned())
            .unwrap_or_default();
        let curve = match map.curve {
            ThrottleCurve::LinearSpeed => "linear_speed (w = u w_max)",
            ThrottleCurve::LinearThrust => "linear_thrust (w = sqrt(u) w_max)",
        };
        line("#!/bin/sh".into());
        line(format!(
            "# PX4 parameters for rotorsim's {} (models/{file})",
            model.name
        ));
        line("# Generated by `rotorsim px4 <world> --print-params`; see docs/px4.md. PX4's SITL start-up".into());
        line("# script sources this file (px4-rc.params, found through PATH) after the airframe, e.g.".into());
        line("#   PATH=$ROTORSIM/px4/<vehicle>:$PATH PX4_SIM_MODEL=none_iris ./bin/px4".into());
        line(format!(
            "# Bridge: controls 0..1, curve {curve}; {}.",
            map.describe(model).join(", ")
        ));
        line(String::new());
        line("# Control allocation: rotor geometry about the centre of mass, body FRD (m), thrust at u = 1 (N)".into());
        line("param set-default CA_AIRFRAME 0".into());
        line(format!("param set-default CA_ROTOR_COUNT {}", self.rotors.len()));
        for r in &self.rotors {
            let n = r.motor - 1;
            let [px, py, pz] = r.position_frd;
            let [ax, ay, az] = r.axis_frd;
            line(format!(
                "# motor {} = output {} = rotor {} ({})",
                r.motor, r.output, r.rotor, model.rotors[r.rotor].joint
            ));
            line(format!("param set-default CA_ROTOR{n}_PX {}", fmt(px, 4)));
            line(format!("param set-default CA_ROTOR{n}_PY {}", fmt(py, 4)));
            line(format!("param set-default CA_ROTOR{n}_PZ {}", fmt(pz, 4)));
            line(format!("param set-default CA_ROTOR{n}_AX {}", fmt(ax, 4)));
            line(format!("param set-default CA_ROTOR{n}_AY {}", fmt(ay, 4)));
            line(format!("param set-default CA_ROTOR{n}_AZ {}", fmt(az, 4)));
            line(format!("param set-default CA_ROTOR{n}_KM {}", fmt(r.km, 4)));
            line(format!("param set-default CA_ROTOR{n}_CT {}", fmt(r.ct, 3)));
        }
        line(String::new());
        line("# Outputs: PX4 motor n on the output the bridge reads for that rotor (SITL range u = 0..1)".into());
        for r in &self.rotors {
            line(format!("param set-default PWM_MAIN_FUNC{} {}", r.output, 100 + r.motor));
        }
        line(String::new());
        line("# Thrust curve as the bridge maps it: thrust/thrust_max = f u^2 + (1 - f) u".into());
        line(format!(
            "param set-default THR_MDL_FAC {}",
            fmt(self.thrust_model_factor, 1)
        ));
        let hover = self.hover_thrust.clamp(HOVER_RANGE.0, HOVER_RANGE.1);
        if hover != self.hover_thrust {
            line(format!(
                "# (weight / full thrust = {:.3} is outside PX4's range {}..{})",
                self.hover_thrust, HOVER_RANGE.0, HOVER_RANGE.1
            ));
        }
        line(format!(
            "# hover: weight / full thrust = {:.3} (u = {:.3}); PX4's hover thrust estimator refines it",
            self.hover_thrust, self.hover_control
        ));
        line(format!("param set-default MPC_THR_HOVER {}", fmt(hover, 3)));
        line(String::new());
        let [ar, ap, ay] = self.authority;
        let [kr, kp, ky] = self.rate_gain_factor;
        let [rr, rp, ry] = REFERENCE_AUTHORITY;
        line(format!(
            "# Rate loops: {ar:.1}/{ap:.1}/{ay:.1} rad/s^2 roll/pitch/yaw per unit torque command; PX4's default"
        ));
        line(format!(
            "# gains scaled by the ratio to the x500's {rr:.1}/{rp:.1}/{ry:.1} (gain factor 1 there)"
        ));
        line(format!("param set-default MC_ROLLRATE_K {}", fmt(kr, 3)));
        line(format!("param set-default MC_PITCHRATE_K {}", fmt(kp, 3)));
        line(format!("param set-default MC_YAWRATE_K {}", fmt(ky, 3)));
        line(String::new());
        line("# EKF: the world's GPS delay (rotorsim's GPS model; PX4 adds none on this interface)".into());
        line(format!(
            "param set-default EKF2_GPS_DELAY {}",
            fmt(self.gps_delay_ms, 1)
        ));
        s
    }
}

/// A number with at most `decimals` decimals, trailing zeros dropped (PX4's `param` reads any).
fn fmt(v: f64, decimals: usize) -> String {
    let v = if v.abs() < 0.5 * 10f64.powi(-(decimals as i32)) {
        0.0
    } else {
        v
    };
    let s = format!("{v:.decimals$}");
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    };
    if s == "-0" {
        "0".into()
    } else {
        s
    }
}

/// The `px4-rc.params` text for vehicle `vehicle` of a world: its nominal model (what the
/// autopilot is tuned on; a `mismatch` only changes the physics), its output mapping, the
/// world's gravity and GPS delay.
pub fn rc_params_for_vehicle(world: &WorldModel, vehicle: usize) -> Result<String, MappingError> {
    let spec = world.vehicles().get(vehicle).ok_or(MappingError::NoVehicle(vehicle))?;
    let map = ControlMap::new(&spec.nominal, &spec.autopilot)?;
    let p = Px4Params::estimate(&spec.nominal, &map, world.gravity_w().norm(), spec.sensors.gps.delay_s);
    Ok(p.rc_file(&spec.nominal, &map))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square_quad(arm: f64, ct: f64, km: f64) -> Vec<Px4Rotor> {
        // PX4 quad X: 1 front-right CCW, 2 rear-left CCW, 3 front-left CW, 4 rear-right CW.
        let a = arm / 2f64.sqrt();
        [(a, a, km), (-a, -a, km), (a, -a, -km), (-a, a, -km)]
            .iter()
            .enumerate()
            .map(|(k, &(x, y, km))| Px4Rotor {
                motor: k + 1,
                output: k + 1,
                rotor: k,
                position_frd: [x, y, 0.0],
                axis_frd: [0.0, 0.0, -1.0],
                ct,
                km,
            })
            .collect()
    }

    /// A square quad X: after normalisation each rotor moves ±1/√2 of its full thrust per unit
    /// roll command, so roll torque = 4 · (1/√2) · ct · arm/√2 = 2 ct arm; yaw: the largest
    /// entry is 1, each rotor ±1, torque 4 ct km.
    #[test]
    fn square_quad_authority_in_closed_form() {
        let (arm, ct, km, i) = (0.25, 10.0, 0.05, 0.02);
        let a = allocation_authority(&square_quad(arm, ct, km), [i, i, 2.0 * i]);
        assert!((a[0] - 2.0 * ct * arm / i).abs() < 1e-9, "{a:?}");
        assert!((a[1] - 2.0 * ct * arm / i).abs() < 1e-9, "{a:?}");
        assert!((a[2] - 4.0 * ct * km / (2.0 * i)).abs() < 1e-9, "{a:?}");
    }

    #[test]
    fn numbers_are_short() {
        assert_eq!(fmt(0.15150, 4), "0.1515");
        assert_eq!(fmt(-0.0, 4), "0");
        assert_eq!(fmt(-0.00001, 4), "0");
        assert_eq!(fmt(1.0, 1), "1");
        assert_eq!(fmt(-1.0, 4), "-1");
        assert_eq!(fmt(110.0, 1), "110");
    }
}
