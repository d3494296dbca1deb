//! The physics reply ArduPilot's JSON backend reads. Its reader is not a JSON parser: it takes
//! the text between the last two newlines of what it received, finds each key with `strstr`,
//! skips the key, its closing quote and the colon (so nothing may stand between them) and reads
//! vectors with `sscanf("[%f, %f, %f]")`. Hence the strict framing written here:
//! `\n{"timestamp":…,"imu":{"gyro":[x,y,z],"accel_body":[x,y,z]},"position":[n,e,d],
//! "velocity":[n,e,d],"quaternion":[w,x,y,z]}\n` — no whitespace anywhere, numbers in shortest
//! round-trip form (`ryu`, which C's `atof`/`%f` read back exactly to float precision).

use std::fmt::Write;

/// Everything one reply carries, already in ArduPilot's frames (see `frames`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reply {
    /// Simulation time, s (absolute; ArduPilot derives its time step from the differences).
    pub timestamp_s: f64,
    /// Body rates, FRD, rad/s.
    pub gyro_frd: [f64; 3],
    /// Specific force, FRD, m/s² (≈ (0, 0, −9.81) at rest).
    pub accel_body_frd: [f64; 3],
    /// Position relative to home, NED, m.
    pub position_ned: [f64; 3],
    /// Velocity, NED, m/s.
    pub velocity_ned: [f64; 3],
    /// Attitude body FRD → NED, w x y z.
    pub quaternion: [f64; 4],
    /// Rangefinder distance (`rng_1`), m, −1 when nothing is in range; None: no rangefinder.
    pub rangefinder_m: Option<f64>,
}

impl Reply {
    /// Every number is finite (a reply with NaN would derail ArduPilot's EKF silently).
    pub fn is_finite(&self) -> bool {
        let all = [self.timestamp_s]
            .iter()
            .chain(&self.gyro_frd)
            .chain(&self.accel_body_frd)
            .chain(&self.position_ned)
            .chain(&self.velocity_ned)
            .chain(&self.quaternion)
            .chain(self.rangefinder_m.iter())
            .all(|v| v.is_finite());
        all
    }

    /// The datagram text: `\n{…}\n`.
    pub fn to_text(&self) -> String {
        let mut s = String::with_capacity(320);
        let mut num = ryu::Buffer::new();
        let mut vector = |s: &mut String, key: &str, v: &[f64]| {
            let _ = write!(s, "\"{key}\":[");
            for (i, x) in v.iter().enumerate() {
                if i > 0 {
                    s.push(',');
                }
                s.push_str(num.format(*x));
            }
            s.push(']');
        };
        s.push_str("\n{\"timestamp\":");
        s.push_str(ryu::Buffer::new().format(self.timestamp_s));
        s.push_str(",\"imu\":{");
        vector(&mut s, "gyro", &self.gyro_frd);
        s.push(',');
        vector(&mut s, "accel_body", &self.accel_body_frd);
        s.push_str("},");
        vector(&mut s, "position", &self.position_ned);
        s.push(',');
        vector(&mut s, "velocity", &self.velocity_ned);
        s.push(',');
        vector(&mut s, "quaternion", &self.quaternion);
        if let Some(r) = self.rangefinder_m {
            s.push_str(",\"rng_1\":");
            s.push_str(ryu::Buffer::new().format(r));
        }
        s.push_str("}\n");
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_text() {
        let r = Reply {
            timestamp_s: 0.001,
            gyro_frd: [0.0, -0.5, 1e-7],
            accel_body_frd: [0.0, 0.0, -9.80665],
            position_ned: [1.0, 2.0, -3.5],
            velocity_ned: [0.0; 3],
            quaternion: [0.5, -0.5, 0.25, 0.625],
            rangefinder_m: None,
        };
        assert_eq!(
            r.to_text(),
            "\n{\"timestamp\":0.001,\"imu\":{\"gyro\":[0.0,-0.5,1e-7],\"accel_body\":[0.0,0.0,-9.80665]},\
             \"position\":[1.0,2.0,-3.5],\"velocity\":[0.0,0.0,0.0],\
             \"quaternion\":[0.5,-0.5,0.25,0.625]}\n"
        );
        assert!(r.is_finite());
        let with_range = Reply {
            rangefinder_m: Some(0.25),
            ..r
        };
        assert!(with_range.to_text().ends_with(",\"rng_1\":0.25}\n"));
        assert!(!Reply {
            timestamp_s: f64::NAN,
            ..r
        }
        .is_finite());
    }
}
