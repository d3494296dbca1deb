//! A vehicle's mission from the world file (`[vehicles.mission]`): what the controller's flight
//! modes do — take off, hold, fly waypoints, flip, land. Distances in metres (world ENU).

use serde::{Deserialize, Serialize};

use super::spans::Seg;

/// `[vehicles.mission]` as written.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MissionSection {
    /// Climb this far above the start before anything else (when starting on the ground), m.
    pub takeoff_altitude: Option<f64>,
    /// Hover this long after takeoff and after each step, s. Default 1.
    pub hold: Option<f64>,
    /// Waypoints [x, y, z], world ENU, m.
    #[serde(default)]
    pub waypoints: Vec<[f64; 3]>,
    /// A waypoint counts as reached within this distance, m. Default 0.2.
    pub acceptance_radius: Option<f64>,
    /// The 360° roll after the waypoints.
    pub flip: Option<FlipSection>,
    /// Land at the end (with touchdown detection and disarm). Default false.
    #[serde(default)]
    pub land: bool,
}

/// `[vehicles.mission.flip]`.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FlipSection {
    /// Altitude to climb to before flipping, m (world z). Default: current + 2 m.
    pub altitude: Option<f64>,
    /// Planned flip duration, s. Default 1.0.
    pub duration: Option<f64>,
}

/// The compiled mission.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MissionConfig {
    /// Climb this far above the start first (starting on the ground), m; None: no takeoff.
    pub takeoff_altitude: Option<f64>,
    /// Steady hover after takeoff and after each step, s.
    pub hold_s: f64,
    /// Waypoints [x, y, z] flown in order, world ENU, m.
    pub waypoints: Vec<[f64; 3]>,
    /// A waypoint counts as reached within this distance, m.
    pub acceptance_radius: f64,
    /// The 360° roll after the waypoints; None: no flip.
    pub flip: Option<FlipConfig>,
    /// Land at the end (touchdown detection, disarm).
    pub land: bool,
}

/// The compiled `[vehicles.mission.flip]`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FlipConfig {
    /// Altitude to climb to before flipping, world z, m; None: the current altitude + 2 m.
    pub altitude: Option<f64>,
    /// Planned duration of the rotation, s.
    pub duration_s: f64,
}

impl Default for MissionConfig {
    /// No mission: hold the start point.
    fn default() -> Self {
        MissionConfig {
            takeoff_altitude: None,
            hold_s: 1.0,
            waypoints: Vec::new(),
            acceptance_radius: 0.2,
            flip: None,
            land: false,
        }
    }
}

/// A rejected mission setting: the field path below `mission` and why.
#[derive(Debug, Clone, PartialEq)]
pub struct MissionError {
    /// Keys (and array indices) from `mission` down to the field.
    pub path: Vec<Seg>,
    /// Why the value is refused.
    pub message: String,
}

impl MissionError {
    fn at(path: &[Seg], message: String) -> Self {
        MissionError {
            path: path.to_vec(),
            message,
        }
    }
}

impl std::fmt::Display for MissionError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "mission")?;
        for seg in &self.path {
            match seg {
                Seg::Key(k) => write!(f, ".{k}")?,
                Seg::Field(k) => write!(f, ".{k}")?,
                Seg::Index(i) => write!(f, "[{i}]")?,
            }
        }
        write!(f, " {}", self.message)
    }
}

impl std::error::Error for MissionError {}

impl MissionSection {
    /// Validates; errors name the field below `mission`.
    pub fn compile(&self) -> Result<MissionConfig, MissionError> {
        use Seg::{Index, Key};
        let positive = |path: &[Seg], v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(v)
            } else {
                Err(MissionError::at(path, format!("= {v}: must be finite and positive")))
            }
        };
        if let Some(a) = self.takeoff_altitude {
            positive(&[Key("takeoff_altitude")], a)?;
        }
        for (i, w) in self.waypoints.iter().enumerate() {
            if !w.iter().all(|c| c.is_finite()) {
                return Err(MissionError::at(
                    &[Key("waypoints"), Index(i)],
                    format!("= {w:?}: must be finite"),
                ));
            }
        }
        let flip = match &self.flip {
            Some(f) => {
                if let Some(a) = f.altitude {
                    positive(&[Key("flip"), Key("altitude")], a)?;
                }
                let duration_s = positive(&[Key("flip"), Key("duration")], f.duration.unwrap_or(1.0))?;
                if !(0.5..=3.0).contains(&duration_s) {
                    return Err(MissionError::at(
                        &[Key("flip"), Key("duration")],
                        format!("= {duration_s}: plan a flip of 0.5 to 3 s"),
                    ));
                }
                Some(FlipConfig {
                    altitude: f.altitude,
                    duration_s,
                })
            }
            None => None,
        };
        Ok(MissionConfig {
            takeoff_altitude: self.takeoff_altitude,
            hold_s: self
                .hold
                .map(|h| {
                    if h.is_finite() && h >= 0.0 {
                        Ok(h)
                    } else {
                        Err(MissionError::at(&[Key("hold")], format!("= {h}: must not be negative")))
                    }
                })
                .transpose()?
                .unwrap_or(1.0),
            waypoints: self.waypoints.clone(),
            acceptance_radius: positive(&[Key("acceptance_radius")], self.acceptance_radius.unwrap_or(0.2))?,
            flip,
            land: self.land,
        })
    }
}
