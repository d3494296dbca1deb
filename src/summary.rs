//! Human-readable summaries of models and worlds (`rotorsim check`).

use std::fmt::Write;

use crate::controller::margin::{rate_loops, TARGET_PHASE_MARGIN_DEG};
use crate::controller::CascadeGains;
use crate::model::VehicleModel;
use crate::world::WorldModel;

/// The loop timing a rate-loop margin is computed for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoopTiming {
    /// Control period, s.
    pub control_period_s: f64,
    /// Physics step, s: the IMU's raw sample averages the rate over one step.
    pub physics_step_s: f64,
    /// IMU publication period, s.
    pub imu_period_s: f64,
}

impl Default for LoopTiming {
    /// A world's defaults: 250 Hz control, 1 kHz physics, 250 Hz IMU.
    fn default() -> Self {
        LoopTiming {
            control_period_s: 0.004,
            physics_step_s: 0.001,
            imu_period_s: 0.004,
        }
    }
}

/// The rate-loop phase margins under the cascade's gains, one line per axis, and a warning
/// below [`TARGET_PHASE_MARGIN_DEG`] or with an IMU slower than the control loop.
pub fn rate_loop_summary(m: &VehicleModel, gravity: f64, timing: &LoopTiming) -> String {
    let mut s = String::new();
    let t = timing.control_period_s;
    let gains = CascadeGains::from_model(m, gravity, t);
    // An IMU slower than the control loop: its sample is reused, on average half the excess.
    let hold = ((timing.imu_period_s - t) / 2.0).max(0.0);
    let loops = rate_loops(
        m,
        gravity,
        gains.rate_bandwidth_axes,
        t,
        timing.physics_step_s.min(t),
        hold,
    );
    let margins = loops.phase_margins_deg();
    let _ = writeln!(
        s,
        "  rate loop       {:.0} Hz control, gyro averaged over {:.1} ms, IMU {:.0} Hz; target phase margin {TARGET_PHASE_MARGIN_DEG:.0} deg",
        1.0 / t,
        timing.physics_step_s.min(t) * 1e3,
        1.0 / timing.imu_period_s
    );
    for (k, axis) in ["roll (x)", "pitch (y)", "yaw (z)"].iter().enumerate() {
        let lead = loops.loops[k][0].rotor_inertia_lead_s;
        let margin = match margins[k] {
            Some(pm) => format!("{pm:.1} deg"),
            None => "none (unstable)".into(),
        };
        let _ = writeln!(
            s,
            "    {axis:<10} bandwidth {:>6.2} rad/s (nominal {:.2}), J_r lead {:.4} s, phase margin {margin}",
            gains.rate_bandwidth_axes[k], gains.rate_bandwidth, lead
        );
    }
    for (k, axis) in ["roll", "pitch", "yaw"].iter().enumerate() {
        if margins[k].is_none_or(|pm| pm < TARGET_PHASE_MARGIN_DEG - 0.05) {
            let _ = writeln!(
                s,
                "  warning: the {axis} rate loop keeps less than {TARGET_PHASE_MARGIN_DEG:.0} deg of phase margin at this timing: expect oscillation or a fall"
            );
        }
    }
    if timing.imu_period_s > t * (1.0 + 1e-9) {
        let _ = writeln!(
            s,
            "  warning: the control rate ({:.0} Hz) is above the IMU rate ({:.0} Hz): the rate loop reuses gyro samples (raise the IMU rate to the control rate)",
            1.0 / t,
            1.0 / timing.imu_period_s
        );
    }
    s
}

/// Mass, inertia, rotor table, hover speed, thrust-to-weight and allocation of a vehicle, and
/// its rate-loop margins at a world's default timing.
pub fn vehicle_summary(m: &VehicleModel, gravity: f64) -> String {
    vehicle_summary_at(m, gravity, &LoopTiming::default())
}

fn vehicle_summary_at(m: &VehicleModel, gravity: f64, timing: &LoopTiming) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "vehicle {:?} ({})", m.name, m.source.display());
    let _ = writeln!(s, "  mass            {:.4} kg", m.mass_kg);
    let c = m.com_b;
    let _ = writeln!(
        s,
        "  centre of mass  [{:.4}, {:.4}, {:.4}] m (base link frame)",
        c.x, c.y, c.z
    );
    let i = m.inertia_b;
    let _ = writeln!(
        s,
        "  inertia         [[{:.5e}, {:.5e}, {:.5e}], [{:.5e}, {:.5e}, {:.5e}], [{:.5e}, {:.5e}, {:.5e}]] kg m^2",
        i[(0, 0)],
        i[(0, 1)],
        i[(0, 2)],
        i[(1, 0)],
        i[(1, 1)],
        i[(1, 2)],
        i[(2, 0)],
        i[(2, 1)],
        i[(2, 2)]
    );
    let _ = writeln!(s, "  rotors          {}", m.rotors.len());
    let _ = writeln!(s, "    #  joint            position (m)               axis              spin  kf (N/(rad/s)^2)  m (m)     tau up/down (s)  w_max (rad/s)  J_r (kg m^2)");
    for r in &m.rotors {
        let p = r.position_b;
        let a = r.axis_b;
        let _ = writeln!(
            s,
            "    {:<2} {:<16} [{:>7.4}, {:>7.4}, {:>7.4}]  [{:>4.2}, {:>4.2}, {:>4.2}]  {:<4}  {:<16.5e}  {:<8.5}  {:.4}/{:.4}    {:<13.1}  {:.3e}",
            r.motor_number, r.joint, p.x, p.y, p.z, a.x, a.y, a.z, format!("{:?}", r.spin).to_lowercase(), r.motor_constant, r.moment_constant, r.time_constant_up_s, r.time_constant_down_s, r.max_speed_rad_s, r.inertia_kg_m2
        );
    }
    let _ = writeln!(
        s,
        "  hover speed     {:.1} rad/s ({:.0} rpm) at g = {gravity} m/s^2",
        m.hover_speed(gravity),
        m.hover_speed(gravity) * 60.0 / std::f64::consts::TAU
    );
    let _ = writeln!(s, "  thrust/weight   {:.2}", m.thrust_to_weight());
    let d = m.aero.linear_drag_b;
    let w = m.aero.angular_drag_b;
    let _ = writeln!(
        s,
        "  body drag       [{}, {}, {}] N/(m/s); angular [{}, {}, {}] N m/(rad/s)^2",
        d.x, d.y, d.z, w.x, w.y, w.z
    );
    let e = &m.effects;
    let _ = writeln!(s, "  effects         motor_lag={} rotor_drag={} rolling_moment={} rotor_gyroscopic={} body_drag={} angular_drag={} axial_thrust_loss={:?}", e.motor_lag, e.rotor_drag, e.rolling_moment, e.rotor_gyroscopic, e.body_drag, e.angular_drag, e.axial_thrust_loss_speed);
    let _ = writeln!(s, "  collision       {} shapes", m.collision.len());
    let a = m.allocation().thrust_and_torques();
    let _ = writeln!(s, "  allocation [Fz; tx; ty; tz] = A w^2:");
    for r in 0..a.nrows() {
        let row: Vec<String> = (0..a.ncols()).map(|c| format!("{:>11.4e}", a[(r, c)])).collect();
        let _ = writeln!(s, "    [{}]", row.join(" "));
    }
    s += &rate_loop_summary(m, gravity, timing);
    for w in &m.warnings {
        let _ = writeln!(s, "  warning: {w}");
    }
    s
}

/// The `rotorsim check` text for a world file: physics step, gravity, seed, duration, ground, wind,
/// obstacles, scripted events (flagging any after the scenario ends) and each vehicle's summary.
pub fn world_summary(w: &WorldModel) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "world {:?} ({})", w.name(), w.source().display());
    if !w.description().is_empty() {
        let _ = writeln!(s, "  {}", w.description());
    }
    let _ = writeln!(
        s,
        "  physics step    {} ns ({} Hz), gravity [{}, {}, {}] m/s^2, seed {}",
        w.dt_ns(),
        1e9 / w.dt_ns() as f64,
        w.gravity_w().x,
        w.gravity_w().y,
        w.gravity_w().z,
        w.seed()
    );
    let _ = writeln!(
        s,
        "  duration        {} s ({} steps)",
        w.duration_s(),
        w.duration_ticks()
    );
    match &w.ground() {
        Some(g) => {
            let _ = writeln!(
                s,
                "  ground          z = {} m, friction {}, restitution {}",
                g.height, g.friction, g.restitution
            );
        }
        None => {
            let _ = writeln!(s, "  ground          none");
        }
    }
    let _ = writeln!(
        s,
        "  wind            [{}, {}, {}] m/s",
        w.wind_w().x,
        w.wind_w().y,
        w.wind_w().z
    );
    let _ = writeln!(s, "  obstacles       {}", w.obstacles().len());
    for o in w.obstacles() {
        let p = o.shape.pose.translation;
        let _ = writeln!(
            s,
            "    {:<16} at [{}, {}, {}]{}",
            o.shape.name,
            p.x,
            p.y,
            p.z,
            if o.movable { " (moved by events)" } else { "" }
        );
    }
    let _ = writeln!(s, "  events          {}", w.events().len());
    for e in w.events() {
        // An event past the scenario's end never fires in `run`/`sitl` (only `ardupilot`,
        // which runs until stopped, reaches it): say so where the world is checked.
        let late = if e.tick >= w.duration_ticks() {
            "  (after the scenario ends: fires only under `ardupilot`)"
        } else {
            ""
        };
        let _ = writeln!(
            s,
            "    t = {:<8} {:?}{late}",
            crate::time::tick_seconds(w.dt_ns(), e.tick),
            e.kind
        );
    }
    let g = w.gravity_w().norm();
    for v in w.vehicles() {
        let p = v.pose.translation;
        let _ = writeln!(
            s,
            "  vehicle {:?} at [{}, {}, {}], rotors {:?} rad/s",
            v.name, p.x, p.y, p.z, v.rotor_speeds
        );
        let timing = LoopTiming {
            control_period_s: w.control_period_ns() as f64 * 1e-9,
            physics_step_s: w.dt_ns() as f64 * 1e-9,
            imu_period_s: 1.0 / v.sensors.imu.rate_hz,
        };
        for line in vehicle_summary_at(&v.model, g, &timing).lines() {
            let _ = writeln!(s, "    {line}");
        }
    }
    s
}
