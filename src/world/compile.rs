//! The world file compiler: TOML text → [`WorldModel`]. Every value is checked where its
//! line is known, so an error names `file:line: field`; the result is checked once more as a
//! whole by the same validation a world built in code gets ([`super::builder`]).

use std::path::Path;

use super::file::{EventSection, ShapeSection};
use super::spans::{self, path_string, Seg};
use super::*;
use crate::math::all_finite;
use crate::model::load_vehicle;
use crate::shape::{load_mesh, Geometry};
use crate::time::{step_at_or_after, step_ns};

/// Parses and compiles world text; `path` names it and anchors relative paths.
pub(super) fn compile(text: &str, path: &Path) -> Result<WorldModel, WorldError> {
    let file = path.display().to_string();
    let parse_error = |e: toml::de::Error, path: String| {
        let (line, col) = match e.span() {
            Some(s) => {
                let line = spans::line_at(text, s.start);
                let line_start = text[..s.start].rfind('\n').map(|p| p + 1).unwrap_or(0);
                (line, (s.start - line_start) as u32 + 1)
            }
            None => (0, 0),
        };
        let message = e.message().trim();
        // The field's path too: a wrong type's message ("invalid type: string, expected f64")
        // names no field.
        let message = if path.is_empty() || path == "." {
            message.to_string()
        } else {
            format!("{path}: {message}")
        };
        WorldError::Parse {
            file: file.clone(),
            line,
            col,
            message,
        }
    };
    let de = toml::Deserializer::parse(text).map_err(|e| parse_error(e, String::new()))?;
    let parsed: WorldFile = serde_path_to_error::deserialize(de).map_err(|e| {
        let path = e.path().to_string();
        parse_error(e.into_inner(), path)
    })?;
    Compiler {
        text,
        file: &file,
        dir: path.parent().unwrap_or(Path::new(".")),
    }
    .compile(path, &parsed)
}

/// Longest scenario, s (a day; logs and timing keep every tick).
pub(super) const MAX_DURATION_S: f64 = 86_400.0;
/// Longest a SITL process waits for a peer's message, s.
pub(super) const MAX_COMMAND_TIMEOUT_S: f64 = 3_600.0;
/// Shortest command timeout, s: a process's wake-up on a loaded machine takes milliseconds, and
/// a shorter timeout reports healthy peers as stalled at the first tick.
pub(super) const MIN_COMMAND_TIMEOUT_S: f64 = 0.05;
/// Shortest physics step, ns (10 µs): the rotor, motor-lag and contact models gain nothing
/// below it, and a simulated second already takes 10⁵ steps (a 1 ns step ran for hours).
pub(super) const MIN_DT_NS: u64 = 10_000;

/// A setting outside the range the models and the SITL processes work with (shown as the rest
/// of a field's message: `physics.dt = 1e-9 s: must be …`).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub(super) enum OutOfRange {
    /// The physics step is below [`MIN_DT_NS`].
    #[error(
        "= {} s: must be at least {} s (finer steps add nothing to the models, and a simulated second would take over 10^5 steps)",
        *dt_ns as f64 * 1e-9,
        MIN_DT_NS as f64 * 1e-9
    )]
    Dt {
        /// The step given, ns.
        dt_ns: u64,
    },
    /// The command timeout is not within [`MIN_COMMAND_TIMEOUT_S`, `MAX_COMMAND_TIMEOUT_S`].
    #[error(
        "= {}: must be at least {MIN_COMMAND_TIMEOUT_S} s (a process's wake-up on a loaded machine takes milliseconds: less reports healthy peers as stalled) and at most {MAX_COMMAND_TIMEOUT_S} s",
        shown(*timeout_s)
    )]
    CommandTimeout {
        /// The timeout given, s.
        timeout_s: f64,
    },
}

/// A number as the message quotes it: huge ones in exponent form.
fn shown(v: f64) -> String {
    if v.abs() >= 1e6 {
        format!("{v:e}")
    } else {
        v.to_string()
    }
}

/// Whether a physics step is long enough.
pub(super) fn check_dt(dt_ns: u64) -> Result<(), OutOfRange> {
    if dt_ns < MIN_DT_NS {
        return Err(OutOfRange::Dt { dt_ns });
    }
    Ok(())
}

/// Whether a command timeout is in range.
pub(super) fn check_command_timeout(timeout_s: f64) -> Result<(), OutOfRange> {
    if !(timeout_s.is_finite() && (MIN_COMMAND_TIMEOUT_S..=MAX_COMMAND_TIMEOUT_S).contains(&timeout_s)) {
        return Err(OutOfRange::CommandTimeout { timeout_s });
    }
    Ok(())
}

struct Compiler<'a> {
    text: &'a str,
    file: &'a str,
    dir: &'a Path,
}

impl<'a> Compiler<'a> {
    fn invalid(&self, path: &[Seg], message: impl Into<String>) -> WorldError {
        WorldError::Invalid(self.field(path, message))
    }

    fn field(&self, path: &[Seg], message: impl Into<String>) -> InvalidField {
        InvalidField {
            file: self.file.to_string(),
            line: spans::line_of(self.text, path),
            field: path_string(path),
            message: message.into(),
        }
    }

    fn finite(&self, path: &[Seg], v: &[f64]) -> Result<(), WorldError> {
        if all_finite(v) {
            Ok(())
        } else {
            Err(self.invalid(path, format!("= {v:?}: must be finite")))
        }
    }

    fn positive_up_to(&self, path: &[Seg], v: f64, max: f64) -> Result<f64, WorldError> {
        if v.is_finite() && v > 0.0 && v <= max {
            Ok(v)
        } else {
            let shown = if v.abs() >= 1e6 {
                format!("{v:e}")
            } else {
                v.to_string()
            };
            Err(self.invalid(path, format!("= {shown}: must be positive and at most {max}")))
        }
    }

    /// Gravity along −z (ENU, SPEC.md): the estimators align on it and hover from it.
    fn gravity(&self, path: &[Seg], g: &[f64; 3]) -> Result<(), WorldError> {
        self.finite(path, g)?;
        if g[2] < 0.0 && g[0] == 0.0 && g[1] == 0.0 {
            Ok(())
        } else {
            Err(self.invalid(
                path,
                format!("= {g:?}: must point down, [0, 0, -g] with g > 0 (the world is ENU)"),
            ))
        }
    }

    fn non_negative(&self, path: &[Seg], v: f64) -> Result<f64, WorldError> {
        if v.is_finite() && v >= 0.0 {
            Ok(v)
        } else {
            Err(self.invalid(path, format!("= {v}: must be finite and not negative")))
        }
    }

    fn compile(&self, path: &Path, w: &WorldFile) -> Result<WorldModel, WorldError> {
        use Seg::*;
        let dt_ns = step_ns(w.physics.dt).map_err(|e| self.invalid(&[Key("physics"), Key("dt")], e.to_string()))?;
        check_dt(dt_ns).map_err(|e| self.invalid(&[Key("physics"), Key("dt")], e.to_string()))?;
        self.gravity(&[Key("physics"), Key("gravity")], &w.physics.gravity)?;
        let control_steps = crate::time::steps_per_period(dt_ns, w.sitl.control_rate)
            .map_err(|e| self.invalid(&[Key("sitl"), Key("control_rate")], e.to_string()))?;
        let command_timeout_s = w.sitl.command_timeout;
        check_command_timeout(command_timeout_s)
            .map_err(|e| self.invalid(&[Key("sitl"), Key("command_timeout")], e.to_string()))?;
        let duration = w.scenario.duration.unwrap_or(10.0);
        self.positive_up_to(&[Key("scenario"), Key("duration")], duration, MAX_DURATION_S)?;

        let ground = if w.ground.enabled {
            self.finite(&[Key("ground"), Key("height")], &[w.ground.height])?;
            Some(Ground {
                height: w.ground.height,
                friction: self.non_negative(&[Key("ground"), Key("friction")], w.ground.friction)?,
                restitution: self.restitution(&[Key("ground"), Key("restitution")], w.ground.restitution)?,
            })
        } else {
            None
        };
        self.finite(&[Key("wind"), Key("velocity")], &w.wind.velocity)?;

        let mut obstacles = Vec::new();
        for (i, o) in w.obstacles.iter().enumerate() {
            let at = |k| [Key("obstacles"), Index(i), Key(k)];
            if o.name.is_empty() || obstacles.iter().any(|x: &Obstacle| x.shape.name == o.name) {
                return Err(self.invalid(
                    &at("name"),
                    format!("{:?}: obstacle names must be unique and not empty", o.name),
                ));
            }
            self.finite(&at("position"), &o.position)?;
            self.finite(&at("rpy"), &o.rpy)?;
            let geometry = self.geometry(&at("shape"), &o.shape)?;
            obstacles.push(Obstacle {
                shape: PlacedShape {
                    name: o.name.clone(),
                    pose: Transform::from_xyz_rpy(o.position, o.rpy),
                    geometry,
                },
                friction: self.non_negative(&at("friction"), o.friction)?,
                restitution: self.restitution(&at("restitution"), o.restitution)?,
                movable: false,
            });
        }

        let gravity = Vec3::from(w.physics.gravity).norm();
        let mut vehicles: Vec<VehicleSpec> = Vec::new();
        if w.vehicles.is_empty() {
            return Err(self.invalid(
                &[Key("vehicles")],
                "the world has no vehicle (add a [[vehicles]] table)",
            ));
        }
        for (i, v) in w.vehicles.iter().enumerate() {
            vehicles.push(self.vehicle(i, v, gravity, &vehicles, dt_ns, control_steps)?);
            if let Some(g) = ground.as_ref().filter(|g| v.position[2] < g.height) {
                return Err(self.invalid(
                    &[Key("vehicles"), Index(i), Key("position")],
                    format!("z = {} is below the ground (height {})", v.position[2], g.height),
                ));
            }
        }

        let mut events = Vec::new();
        for (i, e) in w.events.iter().enumerate() {
            events.push(self.event(i, e, dt_ns, &vehicles, &mut obstacles)?);
        }
        events.sort_by_key(|e: &ScheduledEvent| e.tick);

        if let Some(n) = &w.scenario.name {
            let path_like =
                n.is_empty() || n.starts_with('.') || n.chars().any(|c| c == '/' || c == '\\' || c.is_control());
            if path_like {
                return Err(self.invalid(
                    &[Key("scenario"), Key("name")],
                    format!("{n:?}: names the run directory, so it must not be empty, start with '.' or hold a path separator"),
                ));
            }
        }
        let name = w.scenario.name.clone().unwrap_or_else(|| {
            path.file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "world".into())
        });
        let world = WorldModel {
            source: path.to_path_buf(),
            name,
            description: w.scenario.description.clone().unwrap_or_default(),
            dt_ns,
            dt_s: dt_ns as f64 * 1e-9,
            gravity_w: Vec3::from(w.physics.gravity),
            seed: w.physics.seed,
            duration_ticks: step_at_or_after(dt_ns, duration),
            ground,
            wind_w: Vec3::from(w.wind.velocity),
            obstacles,
            vehicles,
            events,
            sitl: SitlSettings {
                control_steps,
                command_timeout_s,
            },
        };
        super::builder::validate(&world)?;
        Ok(world)
    }

    fn restitution(&self, path: &[Seg], v: f64) -> Result<f64, WorldError> {
        if (0.0..=1.0).contains(&v) {
            Ok(v)
        } else {
            Err(self.invalid(path, format!("= {v}: must lie in [0, 1]")))
        }
    }

    fn geometry(&self, path: &[Seg], s: &ShapeSection) -> Result<Geometry, WorldError> {
        let g = match s {
            ShapeSection::Box { size } => Geometry::Box {
                half_extents: Vec3::from(*size) * 0.5,
            },
            ShapeSection::Sphere { radius } => Geometry::Sphere { radius: *radius },
            ShapeSection::Cylinder { radius, length } => Geometry::Cylinder {
                radius: *radius,
                half_length: length * 0.5,
            },
            ShapeSection::Capsule { radius, length } => Geometry::Capsule {
                radius: *radius,
                half_length: length * 0.5,
            },
            ShapeSection::Mesh { file, scale } => {
                let mut p = path.to_vec();
                p.push(Seg::Key("scale"));
                self.finite(&p, scale)?;
                p.pop();
                p.push(Seg::Key("file"));
                load_mesh(&self.dir.join(file), Vec3::from(*scale)).map_err(|m| self.invalid(&p, m.to_string()))?
            }
        };
        g.validate().map_err(|m| self.invalid(path, m.to_string()))?;
        Ok(g)
    }

    fn vehicle(
        &self,
        i: usize,
        v: &file::VehicleSection,
        gravity: f64,
        earlier: &[VehicleSpec],
        dt_ns: u64,
        control_steps: u64,
    ) -> Result<VehicleSpec, WorldError> {
        use Seg::*;
        let at = |k| [Key("vehicles"), Index(i), Key(k)];
        if v.name.is_empty() || earlier.iter().any(|x| x.name == v.name) {
            return Err(self.invalid(
                &at("name"),
                format!("{:?}: vehicle names must be unique and not empty", v.name),
            ));
        }
        if !v
            .name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
        {
            return Err(self.invalid(
                &at("name"),
                format!(
                    "{:?}: use letters, digits, '_' or '-' (it becomes part of topic names)",
                    v.name
                ),
            ));
        }
        let model_path = self.dir.join(&v.model);
        let model_dir = model_path.is_dir() && model_path.join("model.config").is_file();
        if !model_path.is_file() && !model_dir {
            let what = if model_path.is_dir() {
                "a directory without a model.config, not a URDF or SDF file"
            } else {
                "no such file"
            };
            return Err(self.invalid(
                &at("model"),
                format!("{:?}: {what} ({})", v.model, model_path.display()),
            ));
        }
        // An inertia override replaces the file's inertia before it is checked.
        let load = if v.overrides.inertia.is_some() {
            crate::model::load_vehicle_replacing_inertia
        } else {
            load_vehicle
        };
        let base = load(&model_path).map_err(|source| WorldError::Model {
            context: self.field(&at("model"), ""),
            source: Box::new(source),
        })?;
        let nominal = v.overrides.apply(&base).map_err(|e| {
            let path = [Key("vehicles"), Index(i), Key("overrides"), Key(e.field)];
            self.invalid(&path, e.message)
        })?;
        let model = v.mismatch.apply(&nominal).map_err(|e| {
            let path = [Key("vehicles"), Index(i), Key("mismatch"), Key(e.field)];
            self.invalid(&path, e.message)
        })?;
        for (k, val) in [
            ("position", &v.position),
            ("rpy", &v.rpy),
            ("velocity", &v.velocity),
            ("angular_velocity", &v.angular_velocity),
        ] {
            self.finite(&at(k), val)?;
        }
        let n = model.rotors.len();
        let rotor_speeds = match (&v.rotor_speeds, v.hover) {
            (Some(_), true) => {
                return Err(self.invalid(
                    &at("rotor_speeds"),
                    "give either hover = true or rotor_speeds, not both",
                ))
            }
            (Some(speeds), false) => {
                if speeds.len() != n {
                    return Err(self.invalid(
                        &at("rotor_speeds"),
                        format!("has {} values but {} has {n} rotors", speeds.len(), model.name),
                    ));
                }
                for (r, &w) in model.rotors.iter().zip(speeds) {
                    if !(w.is_finite() && (0.0..=r.max_speed_rad_s).contains(&w)) {
                        return Err(self.invalid(
                            &at("rotor_speeds"),
                            format!("= {w}: must lie in [0, {}] rad/s", r.max_speed_rad_s),
                        ));
                    }
                }
                speeds.clone()
            }
            (None, true) => {
                let w = model.hover_speed(gravity);
                if model.rotors.iter().any(|r| w > r.max_speed_rad_s) {
                    return Err(self.invalid(
                        &at("hover"),
                        format!("hover speed {w:.0} rad/s exceeds the rotor speed limit: the vehicle cannot hover"),
                    ));
                }
                vec![w; n]
            }
            (None, false) => vec![0.0; n],
        };
        let pose = Transform::from_xyz_rpy(v.position, v.rpy);
        let sensors = v
            .sensors
            .resolve()
            .and_then(|s| crate::sensors::check_timing(&s, dt_ns, control_steps).map(|_| s))
            .map_err(|e| {
                let mut path = vec![Key("vehicles"), Index(i), Key("sensors")];
                path.extend(e.path.into_iter().map(Seg::Field));
                self.invalid(&path, e.message)
            })?;
        let mission = v.mission.compile().map_err(|e| {
            let mut path = vec![Key("vehicles"), Index(i), Key("mission")];
            path.extend(e.path);
            self.invalid(&path, e.message)
        })?;
        let autopilot = v.autopilot.compile(n).map_err(|(field, message)| {
            self.invalid(&[Key("vehicles"), Index(i), Key("autopilot"), Key(field)], message)
        })?;
        Ok(VehicleSpec {
            name: v.name.clone(),
            model,
            nominal,
            pose,
            velocity_w: Vec3::from(v.velocity),
            omega_b: Vec3::from(v.angular_velocity),
            rotor_speeds,
            sensors,
            mission,
            autopilot,
        })
    }

    fn event(
        &self,
        i: usize,
        e: &EventSection,
        dt_ns: u64,
        vehicles: &[VehicleSpec],
        obstacles: &mut [Obstacle],
    ) -> Result<ScheduledEvent, WorldError> {
        use Seg::*;
        let at = |k| [Key("events"), Index(i), Key(k)];
        let t = match e {
            EventSection::Gust { t, .. }
            | EventSection::SetWind { t, .. }
            | EventSection::Push { t, .. }
            | EventSection::MotorFailure { t, .. }
            | EventSection::MoveObstacle { t, .. } => *t,
        };
        let tick = step_at_or_after(dt_ns, self.non_negative(&at("t"), t)?);
        let end = |duration: f64| -> Result<u64, WorldError> {
            Ok(step_at_or_after(
                dt_ns,
                t + self.non_negative(&at("duration"), duration)?,
            ))
        };
        let vehicle = |name: &str| {
            vehicles
                .iter()
                .position(|v| v.name == name)
                .ok_or_else(|| self.invalid(&at("vehicle"), format!("{name:?}: no vehicle of that name")))
        };
        let kind = match e {
            EventSection::Gust {
                velocity,
                duration,
                profile,
                ..
            } => {
                self.finite(&at("velocity"), velocity)?;
                EventKind::Gust {
                    delta_w: Vec3::from(*velocity),
                    end_tick: end(*duration)?,
                    profile: *profile,
                }
            }
            EventSection::SetWind { velocity, .. } => {
                self.finite(&at("velocity"), velocity)?;
                EventKind::SetWind {
                    wind_w: Vec3::from(*velocity),
                }
            }
            EventSection::Push {
                vehicle: name,
                force,
                duration,
                ..
            } => {
                self.finite(&at("force"), force)?;
                EventKind::Push {
                    vehicle: vehicle(name)?,
                    force_w: Vec3::from(*force),
                    end_tick: end(*duration)?,
                }
            }
            EventSection::MotorFailure {
                vehicle: name, rotor, ..
            } => {
                let v = vehicle(name)?;
                let n = vehicles[v].model.rotors.len();
                if *rotor >= n {
                    return Err(self.invalid(&at("rotor"), format!("= {rotor}: {name:?} has motors 0..{}", n - 1)));
                }
                EventKind::MotorFailure {
                    vehicle: v,
                    rotor: *rotor,
                }
            }
            EventSection::MoveObstacle {
                obstacle,
                position,
                rpy,
                duration,
                ..
            } => {
                self.finite(&at("position"), position)?;
                self.finite(&at("rpy"), rpy)?;
                let o = obstacles
                    .iter()
                    .position(|o| o.shape.name == *obstacle)
                    .ok_or_else(|| self.invalid(&at("obstacle"), format!("{obstacle:?}: no obstacle of that name")))?;
                obstacles[o].movable = true;
                EventKind::MoveObstacle {
                    obstacle: o,
                    target: Transform::from_xyz_rpy(*position, *rpy),
                    end_tick: end(*duration)?,
                }
            }
        };
        Ok(ScheduledEvent { tick, kind })
    }
}
