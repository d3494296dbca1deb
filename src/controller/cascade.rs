//! The cascaded multirotor controller of PX4's structure: position → velocity → attitude
//! (quaternion error) → body rates (PI with anti-windup) → allocation. Gains are derived from
//! the vehicle model (inertia, mass, motor time constant), not tuned per vehicle: each loop's
//! bandwidth is a fixed fraction of the next inner one, the innermost below the motor lag.

use super::margin;
use super::mixer::{Mix, Mixer};
use crate::math::{Quat, Vec3};
use crate::model::VehicleModel;

/// Loop bandwidths (rad/s) and limits, derived from the model.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct CascadeGains {
    /// The rate loop's bandwidth before the per-axis margin check: 0.4 / τ_motor.
    pub rate_bandwidth: f64,
    /// Rate-loop bandwidth per body axis (x, y, z): `rate_bandwidth`, lowered on an axis whose
    /// loop would keep less than [`margin::TARGET_PHASE_MARGIN_DEG`] (heavy rotors on yaw).
    pub rate_bandwidth_axes: [f64; 3],
    /// Attitude bandwidth per body axis: a quarter of that axis's rate bandwidth.
    pub attitude_bandwidth_axes: [f64; 3],
    /// Attitude bandwidth of the tilt axes: a quarter of the slower of the roll and pitch rate
    /// bandwidths.
    pub attitude_bandwidth: f64,
    /// Velocity loop bandwidth: a third of `attitude_bandwidth`.
    pub velocity_bandwidth: f64,
    /// Position loop bandwidth: a third of `velocity_bandwidth`.
    pub position_bandwidth: f64,
    /// Tilt limit, rad.
    pub max_tilt: f64,
    /// Body rate limit, rad/s.
    pub max_rate: f64,
    /// Horizontal speed limit of the position loop, m/s.
    pub max_speed_xy: f64,
    /// Vertical speed limit of the position loop (up and down), m/s.
    pub max_speed_z: f64,
}

impl CascadeGains {
    /// Gains for `model` flown at control period `dt_s` under `gravity` (m/s²). The rate loop
    /// is designed for a gyro averaged over the whole control period (the slowest IMU the
    /// loop can use without reusing samples); `rotorsim check` reports the margin with the
    /// world's actual timing.
    pub fn from_model(model: &VehicleModel, gravity: f64, dt_s: f64) -> Self {
        let tau = model
            .rotors
            .iter()
            .map(|r| r.time_constant_up_s.max(r.time_constant_down_s))
            .fold(0.0, f64::max);
        // The rate loop stays a factor 2.5 below the motor lag's corner frequency.
        let rate = 0.4 / tau.max(1e-3);
        let loops = margin::rate_loops(model, gravity, [rate; 3], dt_s, dt_s, 0.0);
        let rate_axes: [f64; 3] = std::array::from_fn(|k| {
            margin::bandwidth_for_margin(&loops.loops[k], rate, margin::TARGET_PHASE_MARGIN_DEG)
        });
        // The outer loops follow the slower of roll and pitch.
        let tilt_rate = rate_axes[0].min(rate_axes[1]);
        CascadeGains {
            rate_bandwidth: rate,
            rate_bandwidth_axes: rate_axes,
            attitude_bandwidth_axes: rate_axes.map(|r| r / 4.0),
            attitude_bandwidth: tilt_rate / 4.0,
            velocity_bandwidth: tilt_rate / 12.0,
            position_bandwidth: tilt_rate / 36.0,
            max_tilt: 35f64.to_radians(),
            max_rate: 25.0,
            max_speed_xy: 5.0,
            max_speed_z: 3.0,
        }
    }
}

/// What the position loop should achieve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PositionSetpoint {
    /// Target position, world ENU, m.
    pub position_w: Vec3,
    /// Velocity feed-forward added to the position loop's demand, world ENU, m/s.
    pub velocity_ff_w: Vec3,
    /// Target heading, rad (from +x towards +y about world z).
    pub yaw: f64,
}

/// The estimated state the controller flies on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlightState {
    /// Base link origin, world ENU, m.
    pub position_w: Vec3,
    /// Velocity, world ENU, m/s.
    pub velocity_w: Vec3,
    /// Attitude, body → world.
    pub q_wb: Quat,
    /// Body rates, FLU, rad/s.
    pub omega_b: Vec3,
}

/// The cascade with its integrator states: call one of [`Cascade::position`],
/// [`Cascade::velocity`], … once per control tick; each returns the mixed rotor speeds.
#[derive(Debug, Clone)]
pub struct Cascade {
    /// The gains derived from the model (the Clover flip takes its roll rate from them).
    pub gains: CascadeGains,
    mixer: Mixer,
    mass: f64,
    inertia: crate::math::Mat3,
    gravity: f64,
    dt: f64,
    velocity_integral: Vec3,
    rate_integral: Vec3,
}

impl Cascade {
    /// The cascade for `model` under `gravity` (m/s²) at a control period of `dt` seconds, gains
    /// from [`CascadeGains::from_model`], integrators zero.
    pub fn new(model: &VehicleModel, gravity: f64, dt: f64) -> Self {
        Cascade {
            gains: CascadeGains::from_model(model, gravity, dt),
            mixer: Mixer::new(model),
            mass: model.mass_kg,
            inertia: model.inertia_b,
            gravity,
            dt,
            velocity_integral: Vec3::zeros(),
            rate_integral: Vec3::zeros(),
        }
    }

    /// Zeroes the velocity and rate integrators, so that what they gathered while the cascade
    /// was not in charge (a flip, ticks without a valid estimate) does not kick when it is again.
    pub fn reset(&mut self) {
        self.velocity_integral = Vec3::zeros();
        self.rate_integral = Vec3::zeros();
    }

    /// Forget the rate loop's integral but keep the velocity loop's: its vertical part is the
    /// thrust the vehicle needs beyond the model's weight (a heavy or weak vehicle), its
    /// horizontal part a steady push (wind, a trim offset) — properties of the vehicle and its
    /// surroundings that a manoeuvre flown by another controller does not change. Handing back
    /// with it zeroed, a vehicle 10–20 % heavier than the model sinks at 0.3 m/s for most of a
    /// second while the integral winds up again.
    pub fn reset_rates(&mut self) {
        self.rate_integral = Vec3::zeros();
    }

    /// Position → velocity → acceleration → thrust vector, then attitude and rates.
    pub fn position(&mut self, sp: &PositionSetpoint, s: &FlightState) -> Mix {
        let g = &self.gains;
        let mut v_d = (sp.position_w - s.position_w) * g.position_bandwidth + sp.velocity_ff_w;
        let vxy = v_d.xy().norm();
        if vxy > g.max_speed_xy {
            v_d.x *= g.max_speed_xy / vxy;
            v_d.y *= g.max_speed_xy / vxy;
        }
        v_d.z = v_d.z.clamp(-g.max_speed_z, g.max_speed_z);
        self.velocity(&v_d, sp.yaw, s)
    }

    /// Velocity control with integral action (PI with a critically damped pair of poles).
    pub fn velocity(&mut self, v_d: &Vec3, yaw: f64, s: &FlightState) -> Mix {
        let wv = self.gains.velocity_bandwidth;
        let err = v_d - s.velocity_w;
        let accel = err * (2.0 * wv) + self.velocity_integral * (wv * wv);
        let (thrust_w, limited) = self.limit_thrust(&accel);
        // Anti-windup: integrate only while the demand is achievable.
        if !limited {
            self.velocity_integral += err * self.dt;
        }
        self.thrust_vector(&thrust_w, yaw, s)
    }

    /// Thrust force (world) for an acceleration demand, with the tilt limit and a minimum
    /// upward thrust; the flag says whether it was limited.
    fn limit_thrust(&self, accel_w: &Vec3) -> (Vec3, bool) {
        let mut f = (accel_w + Vec3::new(0.0, 0.0, self.gravity)) * self.mass;
        let mut limited = false;
        let min_up = 0.1 * self.mass * self.gravity;
        if f.z < min_up {
            f.z = min_up;
            limited = true;
        }
        let max_xy = f.z * self.gains.max_tilt.tan();
        let xy = f.xy().norm();
        if xy > max_xy {
            f.x *= max_xy / xy;
            f.y *= max_xy / xy;
            limited = true;
        }
        (f, limited)
    }

    /// Attitude that points body z along `thrust_w` with heading `yaw`, and the collective
    /// thrust it takes along the current body z.
    pub fn thrust_vector(&mut self, thrust_w: &Vec3, yaw: f64, s: &FlightState) -> Mix {
        let z_d = thrust_w.normalize();
        let x_c = Vec3::new(yaw.cos(), yaw.sin(), 0.0);
        let y_d = z_d.cross(&x_c).normalize();
        let x_d = y_d.cross(&z_d);
        let r_d = nalgebra::Rotation3::from_matrix_unchecked(nalgebra::Matrix3::from_columns(&[x_d, y_d, z_d]));
        let q_d = Quat::from_rotation_matrix(&r_d);
        let collective = thrust_w.dot(&(s.q_wb * Vec3::z())).max(0.0);
        self.attitude(&q_d, collective, s)
    }

    /// Attitude loop: body rates from the quaternion error (shortest way, q and −q alike).
    pub fn attitude(&mut self, q_d: &Quat, collective: f64, s: &FlightState) -> Mix {
        let q_e = s.q_wb.inverse() * q_d;
        let sign = if q_e.w < 0.0 { -1.0 } else { 1.0 };
        let bw = &self.gains.attitude_bandwidth_axes;
        let v = q_e.imag();
        let mut w_d = Vec3::new(
            v.x * (2.0 * sign * bw[0]),
            v.y * (2.0 * sign * bw[1]),
            v.z * (2.0 * sign * bw[2]),
        );
        let n = w_d.norm();
        if n > self.gains.max_rate {
            w_d *= self.gains.max_rate / n;
        }
        self.rates(&w_d, collective, s)
    }

    /// Body-rate loop: PI on the rate error scaled by inertia, plus the gyroscopic feedforward.
    pub fn rates(&mut self, w_d: &Vec3, collective: f64, s: &FlightState) -> Mix {
        let wr = Vec3::from(self.gains.rate_bandwidth_axes);
        let err = w_d - s.omega_b;
        let alpha = err.component_mul(&wr)
            + self
                .rate_integral
                .component_mul(&wr.component_mul(&wr).map(|w| w / 4.0));
        let torque = self.inertia * alpha + s.omega_b.cross(&(self.inertia * s.omega_b));
        let mix = self.mixer.mix(collective, &torque);
        if !mix.saturated {
            self.rate_integral += err * self.dt;
        }
        mix
    }
}
