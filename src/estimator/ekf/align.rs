//! Initial attitude from gravity and the Earth's field (TRIAD): the mean specific force over
//! the first samples gives "up" in the body, the magnetometer gives north; valid at rest and in
//! steady hover (where the accelerometer also reads +g up).
#![warn(missing_docs)]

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
    /// Adds one mean specific force sample (delta velocity / dt), body, m/s².
    pub fn add_imu(&mut self, specific_force_b: &Vec3) {
        self.force_sum += specific_force_b;
        self.samples += 1;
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
}
