//! Barometric altitude: h(x) = p_z, with the pressure noise converted to metres at the
//! predicted altitude (ISA).

use nalgebra::{SMatrix, SVector};

use crate::estimator::ekf::filter::{Filter, Fusion, Nominal, CHI2_9999, N, P};
use crate::estimator::ekf::EkfConfig;
use crate::sensors::baro::{altitude_per_pascal, pressure_at};

/// Fuses altitude `z_m` above home.
pub fn fuse(f: &mut Filter, at: &Nominal, z_m: f64, cfg: &EkfConfig) -> Fusion {
    let y = SVector::<f64, 1>::new(z_m - at.p.z);
    let mut h = SMatrix::<f64, 1, N>::zeros();
    h[(0, P + 2)] = 1.0;
    let sigma_m = cfg.baro_sigma_pa * altitude_per_pascal(pressure_at(at.p.z + cfg.home.altitude_m));
    f.update(&y, &h, &SMatrix::<f64, 1, 1>::new(sigma_m * sigma_m), CHI2_9999[0])
}
