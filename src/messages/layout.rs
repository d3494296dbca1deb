//! The byte layout of every message, generated from the types themselves (`offset_of!`), so
//! `docs/messages.md` cannot drift from the code (a test compares them). For processes written
//! in other languages: all fields little-endian, `#[repr(C)]`, no padding.

use std::fmt::Write;
use std::mem::{offset_of, size_of};

use super::*;

struct Field {
    name: &'static str,
    offset: usize,
    ty: &'static str,
    unit: &'static str,
    meaning: &'static str,
}

macro_rules! f {
    ($t:ty, $name:ident, $ty:expr, $unit:expr, $meaning:expr) => {
        Field {
            name: stringify!($name),
            offset: offset_of!($t, $name),
            ty: $ty,
            unit: $unit,
            meaning: $meaning,
        }
    };
}

fn stamp_fields<T>(offset: usize) -> Vec<Field> {
    let _ = size_of::<T>();
    vec![
        Field {
            name: "stamp.tick",
            offset,
            ty: "u64",
            unit: "",
            meaning: "control tick k",
        },
        Field {
            name: "stamp.time_ns",
            offset: offset + 8,
            ty: "u64",
            unit: "ns",
            meaning: "simulation time of tick k",
        },
    ]
}

fn table(out: &mut String, name: &str, type_name: &str, topic: &str, size: usize, about: &str, mut fields: Vec<Field>) {
    let _ = writeln!(out, "### {name}\n");
    let _ = writeln!(
        out,
        "Topic `{topic}`, iceoryx2 type name `{type_name}`, {size} bytes. {about}\n"
    );
    let _ = writeln!(out, "| offset | field | type | unit | meaning |");
    let _ = writeln!(out, "|---:|---|---|---|---|");
    fields.sort_by_key(|f| f.offset);
    for f in fields {
        let _ = writeln!(
            out,
            "| {} | `{}` | {} | {} | {} |",
            f.offset, f.name, f.ty, f.unit, f.meaning
        );
    }
    let _ = writeln!(out);
}

/// The message reference as Markdown (the body of `docs/messages.md` after its introduction):
/// the process contract, then every message's layout.
pub fn layout_markdown() -> String {
    let mut o = super::contract::contract_markdown();
    o.push_str("## Layout\n\nEvery field little-endian, `#[repr(C)]`, no padding.\n\n");
    let mut fs = stamp_fields::<Clock>(offset_of!(Clock, stamp));
    fs.extend([
        f!(Clock, physics_dt_ns, "u64", "ns", "physics step"),
        f!(Clock, control_period_ns, "u64", "ns", "control period"),
        f!(
            Clock,
            sensors,
            "u32",
            "bits",
            "sensor messages published for this tick: 1 IMU, 2 baro, 4 mag, 8 GPS, 16 range, 32 ESC, 64 odometry"
        ),
        f!(Clock, flags, "u32", "bits", "1 = END: last tick, finish and exit"),
    ]);
    table(
        &mut o,
        "Clock",
        "rotorsim::Clock",
        "clock",
        size_of::<Clock>(),
        "Published last, after the tick's sensors.",
        fs,
    );

    let mut fs = stamp_fields::<VehicleImu>(offset_of!(VehicleImu, stamp));
    fs.extend([
        f!(
            VehicleImu,
            timestamp_sample_ns,
            "u64",
            "ns",
            "time of the last integrated sample"
        ),
        f!(VehicleImu, integral_dt_ns, "u64", "ns", "integration interval"),
        f!(VehicleImu, delta_angle_rad, "f64[3]", "rad", "∫ gyro dt, body FLU"),
        f!(
            VehicleImu,
            delta_velocity_m_s,
            "f64[3]",
            "m/s",
            "∫ specific force dt, body FLU (+g up at rest)"
        ),
        f!(VehicleImu, gyro_rad_s, "f64[3]", "rad/s", "last gyro sample, body FLU"),
        f!(
            VehicleImu,
            accel_m_s2,
            "f64[3]",
            "m/s²",
            "last accelerometer sample, body FLU"
        ),
        f!(VehicleImu, samples, "u32", "", "samples integrated"),
        f!(
            VehicleImu,
            clipping,
            "u32",
            "bits",
            "axes that saturated: 0–2 accel, 3–5 gyro"
        ),
    ]);
    table(
        &mut o,
        "VehicleImu",
        "rotorsim::VehicleImu",
        "vehicle_imu",
        size_of::<VehicleImu>(),
        "Like PX4's vehicle_imu.",
        fs,
    );

    let mut fs = stamp_fields::<SensorBaro>(offset_of!(SensorBaro, stamp));
    fs.extend([
        f!(SensorBaro, timestamp_sample_ns, "u64", "ns", "sample time"),
        f!(SensorBaro, pressure_pa, "f64", "Pa", "static pressure (ISA)"),
        f!(SensorBaro, temperature_c, "f64", "°C", "air temperature"),
    ]);
    table(
        &mut o,
        "SensorBaro",
        "rotorsim::SensorBaro",
        "sensor_baro",
        size_of::<SensorBaro>(),
        "",
        fs,
    );

    let mut fs = stamp_fields::<SensorMag>(offset_of!(SensorMag, stamp));
    fs.extend([
        f!(SensorMag, timestamp_sample_ns, "u64", "ns", "sample time"),
        f!(SensorMag, field_gauss, "f64[3]", "Gauss", "magnetic field, body FLU"),
    ]);
    table(
        &mut o,
        "SensorMag",
        "rotorsim::SensorMag",
        "sensor_mag",
        size_of::<SensorMag>(),
        "",
        fs,
    );

    let mut fs = stamp_fields::<SensorGps>(offset_of!(SensorGps, stamp));
    fs.extend([
        f!(
            SensorGps,
            timestamp_sample_ns,
            "u64",
            "ns",
            "measurement time (the message arrives `delay` later)"
        ),
        f!(SensorGps, latitude_deg, "f64", "deg", "WGS84 latitude"),
        f!(SensorGps, longitude_deg, "f64", "deg", "WGS84 longitude"),
        f!(SensorGps, altitude_m, "f64", "m", "altitude above mean sea level"),
        f!(SensorGps, velocity_enu_m_s, "f64[3]", "m/s", "velocity, world ENU"),
        f!(SensorGps, eph_m, "f64", "m", "horizontal accuracy (1σ)"),
        f!(SensorGps, epv_m, "f64", "m", "vertical accuracy (1σ)"),
        f!(SensorGps, speed_accuracy_m_s, "f64", "m/s", "speed accuracy (1σ)"),
        f!(SensorGps, fix_type, "u32", "", "3 = 3D fix"),
        f!(SensorGps, satellites_used, "u32", "", "satellites"),
    ]);
    table(
        &mut o,
        "SensorGps",
        "rotorsim::SensorGps",
        "sensor_gps",
        size_of::<SensorGps>(),
        "",
        fs,
    );

    let mut fs = stamp_fields::<SensorRange>(offset_of!(SensorRange, stamp));
    fs.extend([
        f!(SensorRange, timestamp_sample_ns, "u64", "ns", "sample time"),
        f!(
            SensorRange,
            distance_m,
            "f64",
            "m",
            "distance along the ray (valid when signal_quality > 0)"
        ),
        f!(SensorRange, min_distance_m, "f64", "m", "range limit"),
        f!(SensorRange, max_distance_m, "f64", "m", "range limit"),
        f!(SensorRange, signal_quality, "i32", "", "0 nothing in range, 100 valid"),
        f!(SensorRange, _reserved, "u32", "", "padding, 0"),
    ]);
    table(
        &mut o,
        "SensorRange",
        "rotorsim::SensorRange",
        "distance_sensor",
        size_of::<SensorRange>(),
        "",
        fs,
    );

    let mut fs = stamp_fields::<EscStatus>(offset_of!(EscStatus, stamp));
    fs.extend([
        f!(
            EscStatus,
            rotor_speed_rad_s,
            "f64[8]",
            "rad/s",
            "rotor speeds, motor order"
        ),
        f!(EscStatus, count, "u32", "", "rotors"),
        f!(EscStatus, failed, "u32", "bits", "bit i: rotor i failed"),
    ]);
    table(
        &mut o,
        "EscStatus",
        "rotorsim::EscStatus",
        "esc_status",
        size_of::<EscStatus>(),
        "",
        fs,
    );

    let mut fs = stamp_fields::<VehicleOdometry>(offset_of!(VehicleOdometry, stamp));
    fs.extend([
        f!(
            VehicleOdometry,
            position_m,
            "f64[3]",
            "m",
            "base link origin, world ENU"
        ),
        f!(VehicleOdometry, velocity_m_s, "f64[3]", "m/s", "world ENU"),
        f!(VehicleOdometry, q_wxyz, "f64[4]", "", "attitude body → world, w x y z"),
        f!(VehicleOdometry, angular_velocity_rad_s, "f64[3]", "rad/s", "body FLU"),
        f!(
            VehicleOdometry,
            acceleration_m_s2,
            "f64[3]",
            "m/s²",
            "mean acceleration of the centre of mass over the last step, world"
        ),
    ]);
    table(
        &mut o,
        "VehicleOdometry",
        "rotorsim::VehicleOdometry",
        "vehicle_odometry",
        size_of::<VehicleOdometry>(),
        "Ground truth.",
        fs,
    );

    let mut fs = stamp_fields::<VehicleStateEstimate>(offset_of!(VehicleStateEstimate, stamp));
    fs.extend([
        f!(VehicleStateEstimate, position_m, "f64[3]", "m", "world ENU"),
        f!(VehicleStateEstimate, velocity_m_s, "f64[3]", "m/s", "world ENU"),
        f!(
            VehicleStateEstimate,
            q_wxyz,
            "f64[4]",
            "",
            "attitude body → world, w x y z"
        ),
        f!(
            VehicleStateEstimate,
            angular_velocity_rad_s,
            "f64[3]",
            "rad/s",
            "bias-corrected body rates, FLU"
        ),
        f!(
            VehicleStateEstimate,
            gyro_bias_rad_s,
            "f64[3]",
            "rad/s",
            "estimated gyro bias"
        ),
        f!(
            VehicleStateEstimate,
            accel_bias_m_s2,
            "f64[3]",
            "m/s²",
            "estimated accelerometer bias"
        ),
        f!(
            VehicleStateEstimate,
            variance,
            "f64[15]",
            "",
            "error variances: position m², velocity m²/s², attitude rad², gyro bias, accel bias"
        ),
        f!(
            VehicleStateEstimate,
            health,
            "u32",
            "bits",
            "1 valid, 2 aligned, 4 degraded, 8 reset, 16 position aided"
        ),
        f!(
            VehicleStateEstimate,
            source,
            "u32",
            "",
            "0 ground truth, 1 EKF, 2 dead reckoning"
        ),
    ]);
    table(
        &mut o,
        "VehicleStateEstimate",
        "rotorsim::VehicleStateEstimate",
        "vehicle_state_estimate",
        size_of::<VehicleStateEstimate>(),
        "The estimator's answer to a tick.",
        fs,
    );

    let mut fs = stamp_fields::<ActuatorMotors>(offset_of!(ActuatorMotors, stamp));
    fs.extend([
        f!(
            ActuatorMotors,
            control_rad_s,
            "f64[8]",
            "rad/s",
            "rotor speed commands, motor order"
        ),
        f!(ActuatorMotors, count, "u32", "", "rotors commanded"),
        f!(
            ActuatorMotors,
            flags,
            "u32",
            "bits",
            "1 armed: without it the world commands every rotor to zero"
        ),
    ]);
    table(
        &mut o,
        "ActuatorMotors",
        "rotorsim::ActuatorMotors",
        "actuator_motors",
        size_of::<ActuatorMotors>(),
        "The controller's answer to a tick.",
        fs,
    );

    let mut fs = stamp_fields::<FlightPhase>(offset_of!(FlightPhase, stamp));
    fs.extend([
        f!(
            FlightPhase,
            cumulative_roll_rad,
            "f64",
            "rad",
            "unwrapped roll since the flip began (estimate)"
        ),
        f!(
            FlightPhase,
            adaptive_gain,
            "f64",
            "",
            "the flip's adaptive gain, 0 outside it"
        ),
        f!(
            FlightPhase,
            solve_time_us,
            "f64",
            "µs",
            "wall time of the optimiser's solve this tick, 0 if none"
        ),
        f!(FlightPhase, target_m, "f64[3]", "m", "position target, world ENU"),
        f!(
            FlightPhase,
            phase,
            "u32",
            "",
            "0 idle, 1 takeoff, 2 hold, 3 waypoint, 4 flip-prepare, 5 flip, 6 recovery, 7 land, 8 disarmed"
        ),
        f!(
            FlightPhase,
            waypoint,
            "u32",
            "",
            "waypoint index while flying a mission"
        ),
        f!(FlightPhase, iterations, "u32", "", "optimiser iterations this tick"),
        f!(FlightPhase, flags, "u32", "bits", "1: a rotor command hit its limit"),
    ]);
    table(
        &mut o,
        "FlightPhase",
        "rotorsim::FlightPhase",
        "flight_phase",
        size_of::<FlightPhase>(),
        "Optional, published by the controller before its command: the log's phase columns. A controller of your own may leave it out.",
        fs,
    );

    let mut fs = stamp_fields::<ObserverAck>(offset_of!(ObserverAck, stamp));
    fs.extend([
        f!(ObserverAck, pid, "u32", "", "the observer's process id"),
        f!(ObserverAck, _reserved, "u32", "", "padding, 0"),
    ]);
    table(
        &mut o,
        "ObserverAck",
        "rotorsim::ObserverAck",
        "_world/observer_ack",
        size_of::<ObserverAck>(),
        "A lossless observer's acknowledgement of tick `stamp.tick` (`--observers N --lossless`).",
        fs,
    );
    o
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_have_no_hidden_padding() {
        // Sizes equal the sum of their fields' sizes (8-byte fields first, 4-byte ones in pairs).
        assert_eq!(size_of::<Clock>(), 16 + 8 + 8 + 4 + 4);
        assert_eq!(size_of::<VehicleImu>(), 16 + 8 + 8 + 4 * 24 + 4 + 4);
        assert_eq!(size_of::<SensorBaro>(), 16 + 8 * 3);
        assert_eq!(size_of::<SensorMag>(), 16 + 8 + 24);
        assert_eq!(size_of::<SensorGps>(), 16 + 8 * 4 + 24 + 24 + 8);
        assert_eq!(size_of::<SensorRange>(), 16 + 8 * 4 + 8);
        assert_eq!(size_of::<EscStatus>(), 16 + 64 + 8);
        assert_eq!(size_of::<VehicleOdometry>(), 16 + 8 * 16);
        assert_eq!(
            size_of::<VehicleStateEstimate>(),
            16 + 8 * (3 + 3 + 4 + 3 + 3 + 3 + 15) + 8
        );
        assert_eq!(size_of::<ActuatorMotors>(), 16 + 64 + 8);
        assert_eq!(size_of::<FlightPhase>(), 16 + 8 * 6 + 16);
        assert_eq!(size_of::<ObserverAck>(), 16 + 8);
    }
}
