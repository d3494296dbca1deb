//! Attitude measures shared by the controller, the flip report, the plots and the optimiser's
//! reports: one definition each.
//!
//! **Cumulative roll** is the integral of the body-x component of the rotation between
//! consecutive attitudes, Σ Log(q_{k−1}⁻¹ q_k)·x̂: what a roll-rate gyro integrates, so a full
//! flip reads 2π however the vehicle yaws or pitches on the way. (An unwrapped Euler roll, the
//! other candidate, changes meaning near ±90° of pitch and is not what the flip's phase machine
//! can measure in flight.) Consecutive attitudes must differ by less than π.

use super::{Quat, Vec3};

/// Tilt: the angle between body z and world z, rad, in [0, π].
pub fn tilt(q_wb: &Quat) -> f64 {
    (q_wb * Vec3::z()).angle(&Vec3::z())
}

/// Euler roll (ZYX convention) atan2(R₃₂, R₃₃) ∈ (−π, π], rad.
pub fn euler_roll(q_wb: &Quat) -> f64 {
    let (w, x, y, z) = (q_wb.w, q_wb.i, q_wb.j, q_wb.k);
    (2.0 * (w * x + y * z)).atan2(1.0 - 2.0 * (x * x + y * y))
}

/// Body-x component of the rotation from `from` to `to` (rad): one increment of the
/// cumulative roll.
pub fn roll_increment(from: &Quat, to: &Quat) -> f64 {
    (from.inverse() * to).scaled_axis().x
}

/// The cumulative roll of a stream of attitudes (module docs), updated one attitude at a time.
#[derive(Debug, Clone, Default)]
pub struct RollCounter {
    last: Option<Quat>,
    total_rad: f64,
}

impl RollCounter {
    /// Starts counting from `q` (the total becomes 0).
    pub fn reset(&mut self, q: &Quat) {
        self.last = Some(*q);
        self.total_rad = 0.0;
    }

    /// Adds the roll from the previous attitude to `q`; returns the total, rad.
    pub fn update(&mut self, q: &Quat) -> f64 {
        if let Some(prev) = self.last {
            self.total_rad += roll_increment(&prev, q);
        }
        self.last = Some(*q);
        self.total_rad
    }

    /// Roll accumulated since the last reset, rad.
    pub fn total_rad(&self) -> f64 {
        self.total_rad
    }
}

/// The cumulative roll along a sequence of attitudes relative to the first, rad.
pub fn cumulative_roll<'a>(attitudes: impl IntoIterator<Item = &'a Quat>) -> Vec<f64> {
    let mut counter = RollCounter::default();
    let mut out = Vec::new();
    for (i, q) in attitudes.into_iter().enumerate() {
        if i == 0 {
            counter.reset(q);
        }
        out.push(counter.update(q));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::{FRAC_PI_2, PI, TAU};

    fn roll(a: f64) -> Quat {
        Quat::from_axis_angle(&Vec3::x_axis(), a)
    }

    #[test]
    fn a_full_roll_in_steps_reads_two_pi_and_unwraps_past_pi() {
        let qs: Vec<Quat> = (0..=100).map(|k| roll(TAU * k as f64 / 100.0)).collect();
        let r = cumulative_roll(&qs);
        assert_eq!(r[0], 0.0);
        assert!((r[50] - PI).abs() < 1e-12, "{}", r[50]);
        assert!((r[100] - TAU).abs() < 1e-12, "{}", r[100]);
    }

    #[test]
    fn roll_is_measured_about_body_x_whatever_the_heading() {
        // A vehicle facing north (yaw 90°) rolling about its own x axis: world y.
        let yaw = Quat::from_axis_angle(&Vec3::z_axis(), FRAC_PI_2);
        let qs: Vec<Quat> = (0..=40).map(|k| yaw * roll(-TAU * k as f64 / 40.0)).collect();
        let r = cumulative_roll(&qs);
        assert!((r[40] + TAU).abs() < 1e-12, "{}", r[40]);
    }

    #[test]
    fn a_pure_pitch_or_yaw_adds_no_roll() {
        let mut c = RollCounter::default();
        c.reset(&Quat::identity());
        for k in 1..=50 {
            let a = 0.05 * k as f64;
            c.update(&Quat::from_axis_angle(&Vec3::y_axis(), a));
        }
        assert!(c.total_rad().abs() < 1e-12);
    }

    #[test]
    fn tilt_of_upright_level_and_inverted() {
        assert_eq!(tilt(&Quat::identity()), 0.0);
        assert!((tilt(&roll(FRAC_PI_2)) - FRAC_PI_2).abs() < 1e-12);
        assert!((tilt(&roll(PI)) - PI).abs() < 1e-7);
        // Yaw does not tilt.
        assert!(tilt(&Quat::from_axis_angle(&Vec3::z_axis(), 1.0)) < 1e-12);
    }

    #[test]
    fn euler_roll_wraps_at_pi() {
        assert!((euler_roll(&roll(3.0 * FRAC_PI_2)) + FRAC_PI_2).abs() < 1e-12);
    }
}
