//! Initial attitude from gravity and the Earth's field (TRIAD): the mean specific force over
//! the first samples gives "up" in the body, the magnetometer gives north; valid at rest and in
//! steady hover (where the accelerometer also reads +g up). Only samples in which the force
//! holding the vehicle up dominates count: a vehicle placed a few centimetres above its feet falls for the first tens of
//! milliseconds (the accelerometer reads ~0, so "up" is noise) and then hits the ground (a spike),
//! and a mean over either gives an attitude up to 180° wrong that the filter never recovers from.

use crate::math::{Mat3, Quat, Vec3};

/// Rotation body → world mapping body vectors `up_b`, `mag_b` onto world `up_w`, `mag_w`,
/// exact for the first pair.
pub fn triad(up_b: &Vec3, mag_b: &Vec3, up_w: &Vec3, mag_w: &Vec3) -> Option<Quat> {
    let frame = |a: &Vec3, b: &Vec3| -> Option<Mat3> {
        let t1 = a.try_normalize(1e-9)?;
        let t2 = t1.cross(b).try_normalize(1e-9)?;
        Some(Mat3::from_columns(&[t1, t2, t1.cross(&t2)]))
    };
    let body = frame(up_b, mag_b)?;
    let world = frame(up_w, mag_w)?;
    let r = world * body.transpose();
    Some(Quat::from_rotation_matrix(&nalgebra::Rotation3::from_matrix_unchecked(
        r,
    )))
}

/// The band of specific-force magnitudes, as fractions of gravity's, in which a sample counts
/// towards alignment. "Up" is the direction of the force holding the vehicle against gravity
/// (the ground, or thrust along the body z axis in hover and climb): below half of g the vehicle
/// is falling and the direction is noise; above twice g it is an impact or a crash spike. A
/// vehicle handed over in flight, climbing or turning gently, stays inside and aligns in its
/// first samples as before.
pub const ALIGN_FORCE_BAND_G: (f64, f64) = (0.5, 2.0);

/// Running means of specific force and field while the filter waits to align.
#[derive(Debug, Clone, Default)]
pub struct Alignment {
    force_sum: Vec3,
    samples: usize,
    mag: Option<Vec3>,
    /// Latest barometric altitude above home, m (world z): the filter's starting height.
    pub altitude: Option<f64>,
}

impl Alignment {
    /// Adds one IMU interval's mean specific force (delta velocity / dt, body, m/s²) in gravity
    /// of magnitude `gravity_m_s2`. A sample outside [`ALIGN_FORCE_BAND_G`] (free fall, an
    /// impact) restarts the average: alignment needs its samples in a row.
    pub fn add_imu(&mut self, specific_force_b: &Vec3, gravity_m_s2: f64) {
        let ratio = specific_force_b.norm() / gravity_m_s2;
        if (ALIGN_FORCE_BAND_G.0..=ALIGN_FORCE_BAND_G.1).contains(&ratio) {
            self.force_sum += specific_force_b;
            self.samples += 1;
        } else {
            self.force_sum = Vec3::zeros();
            self.samples = 0;
        }
    }

    /// Records the latest magnetometer reading, body, Gauss.
    pub fn add_mag(&mut self, field_b: &Vec3) {
        self.mag = Some(*field_b);
    }

    /// Specific-force samples averaged so far.
    pub fn samples(&self) -> usize {
        self.samples
    }

    /// The attitude, once enough samples and a field reading are in.
    pub fn attitude(&self, min_samples: usize, mag_w: &Vec3) -> Option<Quat> {
        if self.samples < min_samples {
            return None;
        }
        let up_b = self.force_sum / self.samples as f64;
        triad(&up_b, self.mag.as_ref()?, &Vec3::z(), mag_w)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn triad_recovers_an_attitude() {
        let q = Quat::from_euler_angles(0.2, -0.4, 2.5);
        let mag_w = Vec3::new(0.0075, 0.2152, -0.4253);
        let up_b = q.inverse() * Vec3::z() * 9.8;
        let mag_b = q.inverse() * mag_w;
        let got = triad(&up_b, &mag_b, &Vec3::z(), &mag_w).unwrap();
        assert!(got.angle_to(&q) < 1e-9);
    }

    #[test]
    fn free_fall_and_an_impact_restart_the_average() {
        let g = 9.80665;
        let mag_w = Vec3::new(0.0075, 0.2152, -0.4253);
        let mut a = Alignment::default();
        a.add_mag(&mag_w);
        // Falling: specific force ~0 with noise pointing anywhere.
        for k in 0..10 {
            a.add_imu(&Vec3::new(0.03 * k as f64, -0.02, 0.01), g);
        }
        assert_eq!(a.samples(), 0, "free fall is not rest");
        // The impact: several g.
        a.add_imu(&Vec3::new(0.0, 0.0, g), g);
        a.add_imu(&Vec3::new(0.0, 0.0, 40.0), g);
        assert_eq!(a.samples(), 0, "an impact restarts the average");
        // At rest, level.
        for _ in 0..10 {
            a.add_imu(&Vec3::new(0.0, 0.0, g + 0.02), g);
        }
        let q = a.attitude(10, &mag_w).expect("aligned after 10 samples at rest");
        assert!(q.angle_to(&Quat::identity()) < 1e-3, "{q:?}");
    }
}
