//! The messages the bridge sends PX4, built from rotorsim's sensor models and true state:
//! world ENU / body FLU become NED / FRD here and only here (through the ArduPilot bridge's
//! [`frames`](crate::bridge::ardupilot::frames), the one place the conversion is written).
//!
//! PX4's `simulator_mavlink` reads (its `update_sensors`, `handle_message_hil_gps`):
//! - `HIL_SENSOR`: a sensor counts only when *all* of its `fields_updated` bits are set —
//!   accel [`ACCEL`], gyro [`GYRO`], mag [`MAG`], baro [`BARO`] (pressure, pressure altitude and
//!   temperature together), differential pressure [`DIFF_PRESSURE`]; accel is specific force,
//!   m/s², body FRD (≈ (0, 0, −g) at rest), gyro rad/s FRD, mag gauss body FRD, `abs_pressure`
//!   hPa, `temperature` °C; `id` 0 is the IMU whose `time_usec` sets PX4's clock.
//! - `HIL_GPS`: lat/lon degE7, alt mm (PX4 takes it as both MSL and ellipsoid height), eph/epv
//!   cm, velocities cm/s NED, cog cdeg (65535: unknown), `time_usec` as UTC.
//! - `HIL_STATE_QUATERNION`: ground truth topics only (PX4 flies without it).
//!
//! Every message carries rotorsim's modelled measurement: the IMU's delta angle and delta
//! velocity over the IMU period divided by it (noise, bias and clipping of the vehicle's IMU
//! model), the barometer's and magnetometer's samples, the GPS fix with its noise and delay.
//! PX4 adds no noise of its own on this interface.

use mavlink::dialects::common::{HilSensorUpdatedFlags, HIL_GPS_DATA, HIL_SENSOR_DATA, HIL_STATE_QUATERNION_DATA};

use crate::bridge::ardupilot::frames::{attitude_to_ned_frd, enu_to_ned, flu_to_frd};
use crate::math::{Vec3, STANDARD_GRAVITY};
use crate::messages::{SensorBaro, SensorGps, SensorMag, VehicleImu, VehicleOdometry};
use crate::sensors::baro::altitude_from_pressure;
use crate::sensors::Home;

/// `fields_updated` bits of one accelerometer (x, y, z).
pub const ACCEL: u32 = 0x7;
/// Gyroscope (x, y, z).
pub const GYRO: u32 = 0x38;
/// Magnetometer (x, y, z).
pub const MAG: u32 = 0x1C0;
/// Barometer: abs_pressure, pressure_alt and temperature.
pub const BARO: u32 = 0x1A00;
/// Differential pressure (airspeed); never set by this bridge (multirotors carry no pitot).
pub const DIFF_PRESSURE: u32 = 0x400;

/// The UTC time at world time 0 that `HIL_GPS` reports (PX4 takes `time_usec` as UTC): fixed,
/// so runs repeat exactly. 2025-01-01T00:00:00Z.
pub const GPS_EPOCH_UTC_US: u64 = 1_735_689_600_000_000;

/// HIL_GPS `cog` when the course is unknown.
pub const COG_UNKNOWN: u16 = 65535;
/// Below this ground speed the course is reported unknown, m/s.
const COG_MIN_SPEED_M_S: f64 = 0.1;

fn f32x3(v: [f64; 3]) -> [f32; 3] {
    v.map(|c| c as f32)
}

/// Rounds and saturates into an integer field (NaN → 0).
fn sat_i16(v: f64) -> i16 {
    v.round().clamp(i16::MIN as f64, i16::MAX as f64) as i16
}

fn sat_u16(v: f64) -> u16 {
    v.round().clamp(0.0, u16::MAX as f64) as u16
}

fn sat_i32(v: f64) -> i32 {
    v.round().clamp(i32::MIN as f64, i32::MAX as f64) as i32
}

/// Mean specific force and rate over the IMU message's interval, body FLU (m/s², rad/s).
pub fn imu_means(imu: &VehicleImu) -> ([f64; 3], [f64; 3]) {
    let t = (imu.integral_dt_ns as f64 * 1e-9).max(f64::MIN_POSITIVE);
    let dv = Vec3::from(imu.delta_velocity_m_s) / t;
    let da = Vec3::from(imu.delta_angle_rad) / t;
    (dv.into(), da.into())
}

/// `HIL_SENSOR` of IMU instance 0 at `time_usec`, with the magnetometer and barometer when
/// they have a new sample (their bits are set only then).
pub fn hil_sensor(
    time_usec: u64,
    imu: &VehicleImu,
    mag: Option<&SensorMag>,
    baro: Option<&SensorBaro>,
) -> HIL_SENSOR_DATA {
    let (accel_flu, gyro_flu) = imu_means(imu);
    let [xacc, yacc, zacc] = f32x3(flu_to_frd(accel_flu));
    let [xgyro, ygyro, zgyro] = f32x3(flu_to_frd(gyro_flu));
    let mut bits = ACCEL | GYRO;
    let [xmag, ymag, zmag] = match mag {
        Some(m) => {
            bits |= MAG;
            f32x3(flu_to_frd(m.field_gauss))
        }
        None => [0.0; 3],
    };
    let (abs_pressure, pressure_alt, temperature) = match baro {
        Some(b) => {
            bits |= BARO;
            (
                (b.pressure_pa * 0.01) as f32,
                altitude_from_pressure(b.pressure_pa) as f32,
                b.temperature_c as f32,
            )
        }
        None => (0.0, 0.0, 0.0),
    };
    HIL_SENSOR_DATA {
        time_usec,
        xacc,
        yacc,
        zacc,
        xgyro,
        ygyro,
        zgyro,
        xmag,
        ymag,
        zmag,
        abs_pressure,
        diff_pressure: 0.0,
        pressure_alt,
        temperature,
        fields_updated: HilSensorUpdatedFlags::from_bits_retain(bits),
        id: 0,
    }
}

/// `HIL_GPS` of a fix (its measurement time `timestamp_sample_ns` on the world clock becomes
/// UTC from [`GPS_EPOCH_UTC_US`]).
pub fn hil_gps(fix: &SensorGps) -> HIL_GPS_DATA {
    let v_ned = enu_to_ned(fix.velocity_enu_m_s);
    let ground = v_ned[0].hypot(v_ned[1]);
    let cog = if ground >= COG_MIN_SPEED_M_S {
        sat_u16(v_ned[1].atan2(v_ned[0]).to_degrees().rem_euclid(360.0) * 100.0) % 36000
    } else {
        COG_UNKNOWN
    };
    HIL_GPS_DATA {
        time_usec: GPS_EPOCH_UTC_US + fix.timestamp_sample_ns / 1000,
        lat: sat_i32(fix.latitude_deg * 1e7),
        lon: sat_i32(fix.longitude_deg * 1e7),
        alt: sat_i32(fix.altitude_m * 1e3),
        // At least 1 cm: a perfect fix still claims some accuracy.
        eph: sat_u16(fix.eph_m * 100.0).max(1),
        epv: sat_u16(fix.epv_m * 100.0).max(1),
        vel: sat_u16(ground * 100.0),
        vn: sat_i16(v_ned[0] * 100.0),
        ve: sat_i16(v_ned[1] * 100.0),
        vd: sat_i16(v_ned[2] * 100.0),
        cog,
        fix_type: fix.fix_type.min(u8::MAX as u32) as u8,
        satellites_visible: fix.satellites_used.min(u8::MAX as u32) as u8,
        id: 0,
        yaw: 0,
    }
}

/// `HIL_STATE_QUATERNION` (ground truth) of the true state at `time_usec`: attitude q_ned←frd,
/// body rates FRD, geodetic position about `home`, NED velocity cm/s and acceleration mG, and
/// the airspeed through `wind_w` (world ENU, m/s).
pub fn hil_state_quaternion(
    time_usec: u64,
    o: &VehicleOdometry,
    home: &Home,
    wind_w: &Vec3,
) -> HIL_STATE_QUATERNION_DATA {
    let q = attitude_to_ned_frd(o.q_wxyz).map(|c| c as f32);
    let [rollspeed, pitchspeed, yawspeed] = f32x3(flu_to_frd(o.angular_velocity_rad_s));
    let (lat, lon, alt) = home.to_geodetic(&Vec3::from(o.position_m));
    let v = enu_to_ned(o.velocity_m_s);
    let a = enu_to_ned(o.acceleration_m_s2);
    let airspeed = (Vec3::from(o.velocity_m_s) - wind_w).norm();
    let mg = |x: f64| sat_i16(x / STANDARD_GRAVITY * 1000.0);
    HIL_STATE_QUATERNION_DATA {
        time_usec,
        attitude_quaternion: q,
        rollspeed,
        pitchspeed,
        yawspeed,
        lat: sat_i32(lat * 1e7),
        lon: sat_i32(lon * 1e7),
        alt: sat_i32(alt * 1e3),
        vx: sat_i16(v[0] * 100.0),
        vy: sat_i16(v[1] * 100.0),
        vz: sat_i16(v[2] * 100.0),
        ind_airspeed: sat_u16(airspeed * 100.0),
        true_airspeed: sat_u16(airspeed * 100.0),
        xacc: mg(a[0]),
        yacc: mg(a[1]),
        zacc: mg(a[2]),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::messages::Stamp;

    #[test]
    fn bits_are_pxs_sensor_sources() {
        let f = HilSensorUpdatedFlags::all().bits();
        assert_eq!(ACCEL | GYRO | MAG | BARO | DIFF_PRESSURE, 0x1FFF);
        assert_eq!(f & 0x1FFF, 0x1FFF);
    }

    #[test]
    fn level_rest_reads_minus_g_and_the_baro_its_altitude() {
        let imu = VehicleImu {
            integral_dt_ns: 4_000_000,
            delta_velocity_m_s: [0.0, 0.0, 9.81 * 0.004],
            delta_angle_rad: [0.0, 0.0, 0.1 * 0.004],
            ..Default::default()
        };
        let baro = SensorBaro {
            stamp: Stamp::default(),
            timestamp_sample_ns: 0,
            pressure_pa: crate::sensors::baro::pressure_at(488.0),
            temperature_c: 11.8,
        };
        let m = hil_sensor(4000, &imu, None, Some(&baro));
        assert!((m.zacc + 9.81).abs() < 1e-5 && m.xacc == 0.0);
        // Yawing left (CCW from above) is a negative FRD z rate.
        assert!((m.zgyro + 0.1).abs() < 1e-6);
        assert_eq!(m.fields_updated.bits(), ACCEL | GYRO | BARO);
        assert!((m.pressure_alt - 488.0).abs() < 1e-3);
        assert!((m.abs_pressure * 100.0 - baro.pressure_pa as f32).abs() < 0.1);
    }

    #[test]
    fn gps_course_and_velocity_are_ned() {
        let fix = SensorGps {
            velocity_enu_m_s: [1.0, 0.0, 0.5],
            latitude_deg: 47.0,
            longitude_deg: 8.0,
            altitude_m: 500.0,
            eph_m: 0.5,
            epv_m: 0.8,
            fix_type: 3,
            satellites_used: 12,
            ..Default::default()
        };
        let m = hil_gps(&fix);
        assert_eq!((m.vn, m.ve, m.vd), (0, 100, -50));
        assert_eq!(m.cog, 9000, "flying east");
        assert_eq!((m.lat, m.lon, m.alt), (470_000_000, 80_000_000, 500_000));
        assert_eq!((m.eph, m.epv), (50, 80));
        let still = hil_gps(&SensorGps::default());
        assert_eq!(still.cog, COG_UNKNOWN);
    }
}
