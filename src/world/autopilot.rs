//! A vehicle's external-autopilot settings from the world file (`[vehicles.autopilot]`): how the
//! servo outputs of an autopilot flying it through a bridge (`rotorsim ardupilot`) become rotor
//! speed commands. Only validated here; the bridge (`bridge::ardupilot`) derives what is left
//! out (the servo → rotor assignment) from the vehicle's rotor table.
//!
//! ```toml
//! [vehicles.autopilot]
//! channels = [1, 2, 3, 4]   # per rotor in motor order: the 1-based servo output driving it
//! pwm_min = 1000            # µs: rotor stopped
//! pwm_max = 2000            # µs: rotor at its speed limit
//! curve = "linear_speed"    # or "linear_thrust"
//! bind = "127.0.0.1:9002"   # UDP address the bridge listens on
//! ```

use std::net::SocketAddr;

use serde::{Deserialize, Serialize};

/// Most servo outputs an ArduPilot servo packet carries (the 32-channel packet).
pub const MAX_SERVO_CHANNELS: usize = 32;

/// How the normalised throttle t = (pwm − pwm_min)/(pwm_max − pwm_min) ∈ [0, 1] becomes a rotor
/// speed command.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ThrottleCurve {
    /// ω = t ω_max, so thrust ∝ t² (an ESC regulating speed; ArduPilot's Gazebo plugin). ArduPilot's
    /// thrust linearisation matches it with MOT_THST_EXPO near 1.
    #[default]
    LinearSpeed,
    /// ω = √t ω_max, so thrust ∝ t (an ideally linearised ESC); MOT_THST_EXPO near 0.
    LinearThrust,
}

/// `[vehicles.autopilot]` as written.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AutopilotSection {
    /// Per rotor in motor order (`motorNumber` 0, 1, …): the 1-based servo output driving it.
    /// Default: matched to the ArduCopter quad X motor order by rotor position and spin.
    pub channels: Option<Vec<i64>>,
    /// PWM at which a rotor is commanded to stop, µs. Default 1000.
    pub pwm_min: Option<f64>,
    /// PWM at which a rotor is commanded to its speed limit, µs. Default 2000.
    pub pwm_max: Option<f64>,
    /// Throttle → rotor speed curve. Default `linear_speed`.
    pub curve: Option<ThrottleCurve>,
    /// UDP address the bridge listens on, `ip:port`. Default 127.0.0.1:9002 (ArduPilot's).
    pub bind: Option<String>,
}

/// The validated section.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AutopilotConfig {
    /// 1-based servo output per rotor in motor order; None: derive from the rotor table.
    pub channels: Option<Vec<usize>>,
    /// PWM at which a rotor is commanded to stop, µs.
    pub pwm_min_us: f64,
    /// PWM at which a rotor is commanded to its speed limit, µs (above `pwm_min_us`).
    pub pwm_max_us: f64,
    /// Throttle → rotor speed curve.
    pub curve: ThrottleCurve,
    /// UDP address the ArduPilot bridge listens on; None: the bridge's default.
    pub bind: Option<SocketAddr>,
}

impl Default for AutopilotConfig {
    fn default() -> Self {
        AutopilotConfig {
            channels: None,
            pwm_min_us: 1000.0,
            pwm_max_us: 2000.0,
            curve: ThrottleCurve::default(),
            bind: None,
        }
    }
}

impl AutopilotSection {
    /// Validates for a vehicle with `rotors` rotors; errors name the field below `autopilot`.
    pub fn compile(&self, rotors: usize) -> Result<AutopilotConfig, (&'static str, String)> {
        let d = AutopilotConfig::default();
        let channels = match &self.channels {
            None => None,
            Some(list) => {
                if list.len() != rotors {
                    return Err((
                        "channels",
                        format!(
                            "has {} values but the vehicle has {rotors} rotors (one servo output per rotor)",
                            list.len()
                        ),
                    ));
                }
                let mut out = Vec::with_capacity(list.len());
                for (rotor, &c) in list.iter().enumerate() {
                    if !(1..=MAX_SERVO_CHANNELS as i64).contains(&c) {
                        return Err((
                            "channels",
                            format!("= {c} (rotor {rotor}): servo outputs are numbered 1 to {MAX_SERVO_CHANNELS}"),
                        ));
                    }
                    if let Some(other) = out.iter().position(|&o| o == c as usize) {
                        return Err((
                            "channels",
                            format!("= {c}: servo output {c} drives both rotor {other} and rotor {rotor}"),
                        ));
                    }
                    out.push(c as usize);
                }
                Some(out)
            }
        };
        let pwm = |field: &'static str, v: Option<f64>, default: f64| -> Result<f64, (&'static str, String)> {
            let v = v.unwrap_or(default);
            if v.is_finite() && (0.0..=u16::MAX as f64).contains(&v) {
                Ok(v)
            } else {
                Err((field, format!("= {v}: must be a pulse width in µs, 0 to {}", u16::MAX)))
            }
        };
        let pwm_min_us = pwm("pwm_min", self.pwm_min, d.pwm_min_us)?;
        let pwm_max_us = pwm("pwm_max", self.pwm_max, d.pwm_max_us)?;
        if pwm_max_us <= pwm_min_us {
            return Err((
                "pwm_max",
                format!("= {pwm_max_us}: must be greater than pwm_min = {pwm_min_us}"),
            ));
        }
        let bind = match &self.bind {
            None => None,
            Some(text) => Some(text.parse::<SocketAddr>().map_err(|_| {
                (
                    "bind",
                    format!("= {text:?}: not an address of the form ip:port (e.g. \"127.0.0.1:9002\")"),
                )
            })?),
        };
        Ok(AutopilotConfig {
            channels,
            pwm_min_us,
            pwm_max_us,
            curve: self.curve.unwrap_or_default(),
            bind,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_and_errors() {
        let c = AutopilotSection::default().compile(4).unwrap();
        assert_eq!(c, AutopilotConfig::default());
        let bad = |s: AutopilotSection| s.compile(4).unwrap_err();
        assert_eq!(
            bad(AutopilotSection {
                channels: Some(vec![1, 2, 3]),
                ..Default::default()
            })
            .0,
            "channels"
        );
        assert!(bad(AutopilotSection {
            channels: Some(vec![1, 2, 3, 33]),
            ..Default::default()
        })
        .1
        .contains("1 to 32"));
        assert!(bad(AutopilotSection {
            channels: Some(vec![1, 2, 2, 4]),
            ..Default::default()
        })
        .1
        .contains("both"));
        assert_eq!(
            bad(AutopilotSection {
                pwm_min: Some(2000.0),
                ..Default::default()
            })
            .0,
            "pwm_max"
        );
        assert_eq!(
            bad(AutopilotSection {
                pwm_min: Some(f64::NAN),
                ..Default::default()
            })
            .0,
            "pwm_min"
        );
        assert_eq!(
            bad(AutopilotSection {
                bind: Some("localhost".into()),
                ..Default::default()
            })
            .0,
            "bind"
        );
        let ok = AutopilotSection {
            channels: Some(vec![3, 1, 4, 2]),
            bind: Some("0.0.0.0:9012".into()),
            ..Default::default()
        }
        .compile(4)
        .unwrap();
        assert_eq!(ok.channels, Some(vec![3, 1, 4, 2]));
        assert_eq!(ok.bind.unwrap().port(), 9012);
    }
}
