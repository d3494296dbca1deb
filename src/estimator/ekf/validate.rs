//! Sanity checks on incoming sensor messages: a NaN, an infinity or an impossible value is
//! rejected (and counted), never propagated into the filter.

use crate::messages::{SensorBaro, SensorGps, SensorMag, VehicleImu};

fn finite(v: &[f64]) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// An IMU interval is usable: finite, non-empty, of the expected length (±50 %), plausible.
pub fn imu_ok(m: &VehicleImu, expected_dt_ns: u64) -> bool {
    let dt = m.integral_dt_ns as f64;
    finite(&m.delta_angle_rad)
        && finite(&m.delta_velocity_m_s)
        && finite(&m.gyro_rad_s)
        && finite(&m.accel_m_s2)
        && m.samples > 0
        && dt >= 0.5 * expected_dt_ns as f64
        && dt <= 1.5 * expected_dt_ns as f64
        && m.delta_velocity_m_s.iter().all(|d| d.abs() / (dt * 1e-9) < 2000.0)
        && m.delta_angle_rad.iter().all(|d| d.abs() / (dt * 1e-9) < 200.0)
}

/// A barometer message is usable: a finite pressure between 1 kPa and 200 kPa.
pub fn baro_ok(m: &SensorBaro) -> bool {
    m.pressure_pa.is_finite() && (1_000.0..200_000.0).contains(&m.pressure_pa)
}

/// A magnetometer message is usable: a finite field under 10 gauss in magnitude (Earth's is about
/// 0.5).
pub fn mag_ok(m: &SensorMag) -> bool {
    finite(&m.field_gauss) && m.field_gauss.iter().map(|x| x * x).sum::<f64>().sqrt() < 10.0
}

/// A GPS fix is usable: finite position, accuracies and velocity, latitude and longitude in range,
/// and at least a 3-D fix (`fix_type` ≥ 3).
pub fn gps_ok(m: &SensorGps) -> bool {
    finite(&[
        m.latitude_deg,
        m.longitude_deg,
        m.altitude_m,
        m.eph_m,
        m.epv_m,
        m.speed_accuracy_m_s,
    ]) && finite(&m.velocity_enu_m_s)
        && m.latitude_deg.abs() <= 90.0
        && m.longitude_deg.abs() <= 180.0
        && m.fix_type >= 3
}
