//! Allocation: collective thrust and body torques → rotor speeds, through the pseudo-inverse of
//! the allocation matrix derived from the vehicle's geometry (`model::AllocationMatrix`).
//!
//! Saturation is handled with PX4's priorities: thrust may shift (up or down) to keep the
//! roll/pitch torques; if that is not enough roll/pitch are scaled down together; yaw gets what
//! authority is left.

use nalgebra::{DMatrix, DVector};

use crate::math::Vec3;
use crate::model::VehicleModel;

/// The allocation inverted once per vehicle: [`Mixer::mix`] turns a collective thrust (N) and body
/// torques (N m, FLU) into rotor speeds within [0, ω_max], cutting the demand in PX4's priority
/// order when the rotors saturate.
#[derive(Debug, Clone)]
pub struct Mixer {
    /// n × 4: ω² per unit of [thrust, τx, τy, τz].
    pinv: DMatrix<f64>,
    max_sq: DVector<f64>,
}

/// Rotor speeds and whether the demand had to be cut.
#[derive(Debug, Clone, PartialEq)]
pub struct Mix {
    /// Rotor speed commands, rad/s, in motor order.
    pub speeds: Vec<f64>,
    /// Roll/pitch or yaw authority was reduced.
    pub saturated: bool,
}

impl Mixer {
    /// The mixer of `model`: the pseudo-inverse of its allocation's thrust and torque rows and its
    /// rotors' speed limits.
    pub fn new(model: &VehicleModel) -> Self {
        let a = model.allocation().thrust_and_torques();
        let pinv = a.clone().pseudo_inverse(1e-12).expect("SVD of a 4×n matrix");
        let max_sq = DVector::from_iterator(
            model.rotors.len(),
            model.rotors.iter().map(|r| r.max_speed_rad_s.powi(2)),
        );
        Mixer { pinv, max_sq }
    }

    /// n × 4: squared rotor speeds ((rad/s)²) per unit of [thrust (N), τx, τy, τz (N m)], the
    /// pseudo-inverse of the allocation's thrust and torque rows.
    pub fn speeds_sq_per_unit(&self) -> &DMatrix<f64> {
        &self.pinv
    }

    fn column(&self, k: usize) -> DVector<f64> {
        self.pinv.column(k).into_owned()
    }

    /// Largest s ∈ [lo, hi] range of shifts along `dir` keeping `u + s·dir` within [0, max].
    fn shift_range(&self, u: &DVector<f64>, dir: &DVector<f64>) -> (f64, f64) {
        let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
        for i in 0..u.len() {
            let (a, b) = (-u[i], self.max_sq[i] - u[i]); // need a ≤ s·dir_i ≤ b
            if dir[i].abs() < 1e-30 {
                if a > 0.0 || b < 0.0 {
                    return (1.0, -1.0);
                }
                continue;
            }
            let (s1, s2) = (a / dir[i], b / dir[i]);
            lo = lo.max(s1.min(s2));
            hi = hi.min(s1.max(s2));
        }
        (lo, hi)
    }

    fn within(&self, u: &DVector<f64>) -> bool {
        u.iter()
            .zip(self.max_sq.iter())
            .all(|(x, m)| *x >= -1e-9 && *x <= m + 1e-9)
    }

    /// Rotor speeds for collective thrust `thrust` (N, along body z) and body torques (N m).
    pub fn mix(&self, thrust: f64, torque_b: &Vec3) -> Mix {
        let thrust_dir = self.column(0);
        let u_t = &thrust_dir * thrust;
        let u_rp = self.column(1) * torque_b.x + self.column(2) * torque_b.y;
        let u_y = self.column(3) * torque_b.z;
        let mut saturated = false;

        // Roll/pitch with a thrust shift; scale roll/pitch down only if no shift fits.
        let fit = |g: f64| -> Option<DVector<f64>> {
            let u = &u_t + &u_rp * g;
            let (lo, hi) = self.shift_range(&u, &thrust_dir);
            (lo <= hi).then(|| &u + &thrust_dir * 0.0f64.clamp(lo, hi))
        };
        let mut u = match fit(1.0) {
            Some(u) => {
                saturated |= !self.within(&(&u_t + &u_rp));
                u
            }
            None => {
                saturated = true;
                let (mut lo, mut hi) = (0.0, 1.0);
                for _ in 0..30 {
                    let mid = 0.5 * (lo + hi);
                    if fit(mid).is_some() {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                fit(lo).unwrap_or_else(|| &u_t * 1.0)
            }
        };
        // Yaw with whatever room is left.
        let (lo, hi) = self.shift_range(&u, &u_y);
        let g = if lo <= hi {
            1.0f64.clamp(lo.max(0.0), hi.max(0.0))
        } else {
            0.0
        };
        if g < 1.0 - 1e-9 && torque_b.z.abs() > 0.0 {
            saturated = true;
        }
        u += &u_y * g;
        let speeds = u
            .iter()
            .zip(self.max_sq.iter())
            .map(|(x, m)| x.clamp(0.0, *m).sqrt())
            .collect();
        Mix { speeds, saturated }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::load_vehicle;

    fn model() -> VehicleModel {
        load_vehicle(std::path::Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/models/x_quad.urdf"
        )))
        .unwrap()
    }

    #[test]
    fn unsaturated_demand_is_reproduced_exactly() {
        let m = model();
        let mixer = Mixer::new(&m);
        let (t, tau) = (9.0, Vec3::new(0.05, -0.03, 0.01));
        let mix = mixer.mix(t, &tau);
        assert!(!mix.saturated);
        let sq: Vec<f64> = mix.speeds.iter().map(|w| w * w).collect();
        let a = m.allocation().thrust_and_torques();
        let got = &a * DVector::from_vec(sq);
        for (g, want) in got.iter().zip([t, tau.x, tau.y, tau.z]) {
            assert!((g - want).abs() < 1e-9, "{got:?}");
        }
    }

    #[test]
    fn roll_authority_is_kept_before_yaw_and_thrust() {
        let m = model();
        let mixer = Mixer::new(&m);
        let a = m.allocation().thrust_and_torques();
        // x_quad is symmetric: one kf and one roll arm (kf·|y|) for every rotor, one speed limit.
        let (kf, roll_arm, max) = (a[(0, 0)], a[(1, 0)].abs(), m.rotors[0].max_speed_rad_s);
        for i in 0..m.rotors.len() {
            assert!((a[(0, i)] - kf).abs() < 1e-15 && (a[(1, i)].abs() - roll_arm).abs() < 1e-15);
            assert_eq!(m.rotors[i].max_speed_rad_s, max);
        }
        // A roll torque beyond what fits at this thrust, plus a yaw demand.
        let (thrust, roll) = (20.0, 1.0);
        assert!(
            thrust / (4.0 * kf) + roll / (4.0 * roll_arm) > max * max,
            "the demand saturates"
        );
        let mix = mixer.mix(thrust, &Vec3::new(roll, 0.0, 0.3));
        assert!(mix.saturated);
        let sq: Vec<f64> = mix.speeds.iter().map(|w| w * w).collect();
        let got = &a * DVector::from_vec(sq);
        // Roll is kept whole (and pitch stays zero) ...
        assert!((got[1] - roll).abs() < 1e-9, "the whole roll demand survives: {got:?}");
        assert!(got[2].abs() < 1e-9, "no pitch appears: {got:?}");
        // ... by shifting thrust down just until the rotors rolling up reach their limit:
        // T/(4 kf) + τx/(4 kf |y|) = ω_max², so T = 4 kf (ω_max² − τx/(4 kf |y|)).
        let kept_thrust = 4.0 * kf * (max * max - roll / (4.0 * roll_arm));
        assert!(
            (got[0] - kept_thrust).abs() < 1e-9,
            "thrust {} N, want {kept_thrust} N: {got:?}",
            got[0]
        );
        assert!(
            kept_thrust < thrust - 1.0,
            "thrust gave way: {kept_thrust} N of {thrust} N"
        );
        for (i, w) in mix.speeds.iter().enumerate() {
            if a[(1, i)] > 0.0 {
                assert!(
                    (w - max).abs() < 1e-6,
                    "rotor {i} rolling up is at its limit: {w} rad/s"
                );
            }
        }
        // Yaw gets what is left, and nothing is: raising either yaw pair needs a rotor already at
        // its limit, so the 0.3 N m of yaw is dropped altogether.
        assert!(got[3].abs() < 1e-9, "yaw gave way: {} N m of 0.3", got[3]);
        assert!(mix.speeds.iter().all(|w| *w <= max + 1e-9 && *w >= 0.0));
    }
}
