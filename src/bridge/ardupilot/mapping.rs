//! ArduPilot servo outputs → rotor speed commands: which servo drives which rotor, and the PWM →
//! throttle → speed curve.
//!
//! Without an explicit `[vehicles.autopilot] channels` list, rotors are matched to ArduCopter's
//! quad X motors (`FRAME_CLASS 1`, `FRAME_TYPE 1`, servo n = motor n) by where they sit and
//! which way they turn, read from the vehicle's rotor table — never by rotorsim's motor numbers:
//!
//! | servo | position | spin (seen from above) |
//! |---|---|---|
//! | 1 | front right (45°) | CCW |
//! | 2 | rear left (−135°) | CCW |
//! | 3 | front left (−45°) | CW |
//! | 4 | rear right (135°) | CW |
//!
//! (angles as ArduPilot draws them: from the nose, clockwise seen from above).

use crate::model::{Spin, VehicleModel};
use crate::world::{AutopilotConfig, ThrottleCurve};

/// ArduCopter's quad X motors: servo, angle from the nose clockwise seen from above (deg), spin.
pub const ARDUCOPTER_QUAD_X: [(usize, f64, Spin); 4] = [
    (1, 45.0, Spin::Ccw),
    (2, -135.0, Spin::Ccw),
    (3, -45.0, Spin::Cw),
    (4, 135.0, Spin::Cw),
];

/// A rotor may sit this far (deg) from its ArduPilot motor's nominal direction and still match.
const MATCH_TOLERANCE_DEG: f64 = 30.0;

/// The servo → rotor assignment and PWM curve of one vehicle.
#[derive(Debug, Clone, PartialEq)]
pub struct MotorMap {
    /// Per rotor in motor order: the 1-based servo output driving it.
    pub servo_of_rotor: Vec<usize>,
    /// PWM at which a rotor is commanded to stop, µs (`pwm_min` of `[vehicles.autopilot]`).
    pub pwm_min_us: f64,
    /// PWM at which a rotor is commanded to its speed limit, µs (`pwm_max`).
    pub pwm_max_us: f64,
    /// How the normalised throttle between the two becomes a rotor speed.
    pub curve: ThrottleCurve,
    /// Per rotor: its speed limit ω_max, rad/s.
    max_speed_rad_s: Vec<f64>,
}

/// The world file setting that gives the servo of each rotor by hand, named by every error that
/// a derived mapping cannot resolve.
const CHANNELS_HINT: &str =
    "set [vehicles.autopilot] channels = [servo of rotor 0, servo of rotor 1, ...] in the world file";

/// Why a vehicle's rotors cannot be mapped to an autopilot's motor outputs.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MappingError {
    /// The default mapping is a quad X, and the vehicle has another rotor count.
    #[error(
        "{model} has {rotors} rotors; the default servo mapping is ArduCopter's quad X (4 rotors): {CHANNELS_HINT}"
    )]
    NotFourRotors {
        /// The model's name.
        model: String,
        /// Rotors it has.
        rotors: usize,
    },
    /// A rotor is tilted: the vehicle is not a flat quad X.
    #[error("{model}: rotor {motor_number} ({joint}) does not thrust along body +z, so it is not a flat quad X: {CHANNELS_HINT}")]
    NotFlat {
        /// The model's name.
        model: String,
        /// The rotor's motor number.
        motor_number: usize,
        /// Its joint in the model file.
        joint: String,
    },
    /// No rotor near a quad X motor's place.
    #[error("{model}: no rotor sits {place} (ArduCopter servo {servo}); the nearest, rotor {nearest}, is {off_deg:.0} deg off: {CHANNELS_HINT}")]
    NoRotorAt {
        /// The model's name.
        model: String,
        /// "front-right", "rear-left", ...
        place: &'static str,
        /// ArduCopter's servo for that place.
        servo: usize,
        /// The nearest rotor.
        nearest: usize,
        /// How far off its bearing is, degrees.
        off_deg: f64,
    },
    /// The rotor at a motor's place turns the other way.
    #[error("{model}: rotor {rotor} sits {place} but turns {turns}, while ArduCopter's servo {servo} motor turns {expected}: {CHANNELS_HINT}")]
    WrongSpin {
        /// The model's name.
        model: String,
        /// The rotor.
        rotor: usize,
        /// Its place.
        place: &'static str,
        /// "ccw" or "cw": how it turns.
        turns: &'static str,
        /// ArduCopter's servo for that place.
        servo: usize,
        /// How that servo's motor turns.
        expected: &'static str,
    },
    /// One rotor is the nearest to two motor places.
    #[error("{model}: rotor {rotor} is the nearest to both servo {first} and servo {second}: {CHANNELS_HINT}")]
    Ambiguous {
        /// The model's name.
        model: String,
        /// The rotor.
        rotor: usize,
        /// The servo it was given first.
        first: usize,
        /// The other servo it is nearest to.
        second: usize,
    },
    /// Parameter files are estimated for quad X vehicles only.
    #[error("{model} has {rotors} rotors: parameter files are estimated for quad X vehicles only")]
    ParamsNeedQuad {
        /// The model's name.
        model: String,
        /// Rotors it has.
        rotors: usize,
    },
    /// PX4's default output order is ArduCopter's quad X, which this vehicle cannot take.
    #[error("PX4's quad X motor order (ArduCopter's): {0}")]
    Px4QuadX(Box<MappingError>),
    /// A PX4 output beyond those HIL_ACTUATOR_CONTROLS carries.
    #[error("output {output}: HIL_ACTUATOR_CONTROLS carries outputs 1 to {outputs}")]
    Px4Output {
        /// The output given.
        output: usize,
        /// Outputs the message carries.
        outputs: usize,
    },
    /// The world has no vehicle with this index.
    #[error("no vehicle with index {0}")]
    NoVehicle(usize),
}

/// Where a rotor sits: front/rear, left/right (for messages).
pub fn describe_position(model: &VehicleModel, rotor: usize) -> String {
    let r = &model.rotors[rotor];
    let p = r.position_b - model.com_b;
    let fore = if p.x >= 0.0 { "front" } else { "rear" };
    let side = if p.y >= 0.0 { "left" } else { "right" };
    format!("{fore}-{side} {}", spin_name(r.spin))
}

/// "ccw" or "cw".
fn spin_name(spin: Spin) -> &'static str {
    match spin {
        Spin::Ccw => "ccw",
        Spin::Cw => "cw",
    }
}

/// Assigns ArduCopter's quad X servos to the model's rotors by position and spin.
pub fn quad_x_channels(model: &VehicleModel) -> Result<Vec<usize>, MappingError> {
    let name = &model.name;
    if model.rotors.len() != 4 {
        return Err(MappingError::NotFourRotors {
            model: name.clone(),
            rotors: model.rotors.len(),
        });
    }
    if let Some(r) = model.rotors.iter().find(|r| r.axis_b.z < 0.9) {
        return Err(MappingError::NotFlat {
            model: name.clone(),
            motor_number: r.motor_number,
            joint: r.joint.clone(),
        });
    }
    let mut servo_of_rotor = vec![0; 4];
    for (servo, angle_deg, spin) in ARDUCOPTER_QUAD_X {
        // ArduPilot's angle is clockwise from the nose seen from above; in FLU that direction
        // is (cos a, −sin a).
        let a = angle_deg.to_radians();
        let (best, off_deg) = model
            .rotors
            .iter()
            .enumerate()
            .map(|(i, r)| {
                let p = r.position_b - model.com_b;
                let dot = p.x * a.cos() - p.y * a.sin();
                let cross = p.x * (-a.sin()) - p.y * a.cos();
                (i, cross.atan2(dot).to_degrees().abs())
            })
            .min_by(|x, y| x.1.total_cmp(&y.1))
            .expect("four rotors");
        let place = ["front-right", "rear-left", "front-left", "rear-right"][servo - 1];
        if off_deg > MATCH_TOLERANCE_DEG {
            return Err(MappingError::NoRotorAt {
                model: name.clone(),
                place,
                servo,
                nearest: best,
                off_deg,
            });
        }
        if model.rotors[best].spin != spin {
            return Err(MappingError::WrongSpin {
                model: name.clone(),
                rotor: best,
                place,
                turns: spin_name(model.rotors[best].spin),
                servo,
                expected: spin_name(spin),
            });
        }
        if servo_of_rotor[best] != 0 {
            return Err(MappingError::Ambiguous {
                model: name.clone(),
                rotor: best,
                first: servo_of_rotor[best],
                second: servo,
            });
        }
        servo_of_rotor[best] = servo;
    }
    Ok(servo_of_rotor)
}

impl MotorMap {
    /// The map of a vehicle from its world-file settings (channels derived when not given).
    pub fn new(model: &VehicleModel, cfg: &AutopilotConfig) -> Result<MotorMap, MappingError> {
        let servo_of_rotor = match &cfg.channels {
            Some(c) => c.clone(),
            None => quad_x_channels(model)?,
        };
        Ok(MotorMap {
            servo_of_rotor,
            pwm_min_us: cfg.pwm_min_us,
            pwm_max_us: cfg.pwm_max_us,
            curve: cfg.curve,
            max_speed_rad_s: model.rotors.iter().map(|r| r.max_speed_rad_s).collect(),
        })
    }

    /// Normalised throttle of a pulse width, clamped to [0, 1].
    pub fn throttle(&self, pwm_us: f64) -> f64 {
        ((pwm_us - self.pwm_min_us) / (self.pwm_max_us - self.pwm_min_us)).clamp(0.0, 1.0)
    }

    /// Fraction of ω_max for a throttle.
    pub fn speed_fraction(&self, throttle: f64) -> f64 {
        match self.curve {
            ThrottleCurve::LinearSpeed => throttle,
            ThrottleCurve::LinearThrust => throttle.sqrt(),
        }
    }

    /// Throttle for a fraction of ω_max (inverse of [`MotorMap::speed_fraction`]).
    pub fn throttle_for_speed_fraction(&self, fraction: f64) -> f64 {
        match self.curve {
            ThrottleCurve::LinearSpeed => fraction,
            ThrottleCurve::LinearThrust => fraction * fraction,
        }
    }

    /// Rotor speed commands (rad/s, motor order) from a packet's servo outputs. A rotor whose
    /// servo the packet does not carry (e.g. servo 20 in a 16-channel packet) gets 0.
    pub fn rotor_commands(&self, pwm: &[u16]) -> Vec<f64> {
        self.servo_of_rotor
            .iter()
            .zip(&self.max_speed_rad_s)
            .map(|(&servo, &w_max)| {
                let t = pwm.get(servo - 1).map(|&p| self.throttle(p as f64)).unwrap_or(0.0);
                self.speed_fraction(t) * w_max
            })
            .collect()
    }

    /// One line per rotor for the start-up report.
    pub fn describe(&self, model: &VehicleModel) -> Vec<String> {
        self.servo_of_rotor
            .iter()
            .enumerate()
            .map(|(i, s)| {
                format!(
                    "servo {s} -> rotor {i} ({}, {})",
                    model.rotors[i].joint,
                    describe_position(model, i)
                )
            })
            .collect()
    }

    /// The highest servo number used.
    pub fn max_servo(&self) -> usize {
        self.servo_of_rotor.iter().copied().max().unwrap_or(0)
    }
}
