//! URDF → [`VehicleModel`]: one boundary where every unit and frame is converted and every
//! value validated. urdf-rs reads the standard part (links, joints, inertials, collisions);
//! `plugins` reads the Gazebo motor-model blocks and the rotorsim extension from the same text.
//!
//! All joints are frozen at their zero position: the vehicle is one rigid body whose mass and
//! inertia are the composite of every link (rotor links included, as Gazebo sums them).

use std::collections::BTreeMap;
use std::path::Path;

use roxmltree::Document;

use super::attributes;
use super::error::{Invalid, ModelError};
use super::plugins::{self, invalid, parse_number, Extension, MotorPlugin};
use super::{BodyAero, Effects, Rotor, Spin, VehicleModel};
use crate::math::{Mat3, Transform, Vec3};
use crate::shape::{load_mesh, Geometry, PlacedShape};

/// Loads and validates a multirotor: a URDF file, or an SDF file / Gazebo model directory
/// (`model.config`), read as docs/sdf.md describes.
pub fn load_vehicle(path: &Path) -> Result<VehicleModel, ModelError> {
    load(path, true)
}

/// Reads the file; `check_inertia` false skips the composite inertia's physical check (the
/// caller replaces that inertia and checks its own).
pub(super) fn load(path: &Path, check_inertia: bool) -> Result<VehicleModel, ModelError> {
    if super::sdf::is_sdf(path) {
        return super::sdf::load(path, check_inertia);
    }
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|source| ModelError::Io {
        file: file.clone(),
        source,
    })?;
    load_str(&text, path, check_inertia)
}

fn load_str(text: &str, path: &Path, check_inertia: bool) -> Result<VehicleModel, ModelError> {
    let file = path.display().to_string();
    let doc = Document::parse(text).map_err(|e| {
        let pos = e.pos();
        // roxmltree reports a truncated file at 1:1; the end of the text is more useful.
        let (line, col) = match e {
            roxmltree::Error::UnexpectedEndOfStream => (text.lines().count().max(1) as u32, 1),
            _ => (pos.row, pos.col),
        };
        ModelError::Xml {
            file: file.clone(),
            line,
            col,
            message: e.to_string(),
        }
    })?;
    if !doc.root_element().has_tag_name("robot") {
        return Err(ModelError::Invalid(invalid(
            &file,
            1,
            &format!("<{}>", doc.root_element().tag_name().name()),
            "",
            "the root element must be <robot>",
        )));
    }
    attributes::check(&doc, &file).map_err(ModelError::Invalid)?;
    let robot = urdf_rs::read_from_string(text).map_err(|e| ModelError::Urdf {
        file: file.clone(),
        message: e.to_string(),
    })?;
    let ext = plugins::extension(doc.root_element(), &doc, &file).map_err(ModelError::Invalid)?;
    Loader {
        file: &file,
        path,
        robot: &robot,
        dir: path.parent().unwrap_or(Path::new(".")),
        lines: &Lines::of_document(&doc, &file),
        plugins: plugins::motor_plugins(&doc, &file),
        ext,
        warnings: Vec::new(),
    }
    .build(check_inertia)
    .map_err(ModelError::Invalid)
}

/// Where the elements the messages point at are written: `(tag, name)` of links and joints,
/// and each link's `<inertia>`, as (file, line). Both formats fill it (an SDF model's included
/// models live in other files).
#[derive(Debug, Default)]
pub(super) struct Lines {
    pub elements: BTreeMap<(String, String), (String, u32)>,
    pub inertia: BTreeMap<String, (String, u32)>,
}

impl Lines {
    /// The lines of every `<link>` and `<joint>` of `doc` (and their `<inertia>`), named `file`.
    pub fn of_document(doc: &Document, file: &str) -> Lines {
        let mut lines = Lines::default();
        for n in doc
            .descendants()
            .filter(|n| n.has_tag_name("link") || n.has_tag_name("joint"))
        {
            let Some(name) = n.attribute("name") else { continue };
            let key = (n.tag_name().name().to_string(), name.to_string());
            lines
                .elements
                .entry(key)
                .or_insert((file.to_string(), plugins::line_of(doc, n)));
            if n.has_tag_name("link") {
                if let Some(i) = n.descendants().find(|c| c.has_tag_name("inertia")) {
                    lines
                        .inertia
                        .entry(name.to_string())
                        .or_insert((file.to_string(), plugins::line_of(doc, i)));
                }
            }
        }
        lines
    }
}

/// A vehicle description in URDF terms, whichever format it was read from: the part urdf-rs
/// (or the SDF reader) gives, the motor plugins and the extension block, and where things are.
pub(super) struct Loader<'a> {
    /// The file named in messages about the vehicle as a whole, the plugins and the extension.
    pub file: &'a str,
    pub path: &'a Path,
    pub robot: &'a urdf_rs::Robot,
    /// Relative mesh paths are resolved against it.
    pub dir: &'a Path,
    pub lines: &'a Lines,
    pub plugins: Vec<MotorPlugin>,
    pub ext: Extension,
    /// What the format's reader accepted but wants the user to know.
    pub warnings: Vec<String>,
}

/// Link frames relative to the root link, in URDF document order.
struct Tree {
    root: String,
    frames: BTreeMap<String, Transform>,
}

impl<'a> Loader<'a> {
    fn line(&self, tag: &str, name: &str) -> (String, Option<u32>) {
        match self.lines.elements.get(&(tag.to_string(), name.to_string())) {
            Some((file, line)) => (file.clone(), Some(*line)),
            None => (self.file.to_string(), None),
        }
    }

    fn err(&self, tag: &str, name: &str, field: &str, message: impl Into<String>) -> Invalid {
        let (file, line) = self.line(tag, name);
        Invalid {
            file,
            line,
            element: format!("<{tag} name=\"{name}\">"),
            field: field.to_string(),
            message: message.into(),
        }
    }

    pub fn build(&self, check_inertia: bool) -> Result<VehicleModel, Invalid> {
        let mut warnings = self.warnings.clone();
        let tree = self.tree()?;
        let (mass_kg, com_b, inertia_b) = self.mass_properties(&tree, check_inertia)?;
        let ext = &self.ext;
        let rotors = self.rotors(&tree, ext, &mut warnings)?;
        let effects = self.effects(ext)?;
        let aero = self.aero(ext)?;
        let collision = self.collision(&tree, &mut warnings)?;
        let model = VehicleModel {
            name: self.robot.name.clone(),
            source: self.path.to_path_buf(),
            mass_kg,
            com_b,
            inertia_b,
            rotors,
            aero,
            effects,
            collision,
            warnings,
        };
        self.check_flyable(&model)?;
        Ok(model)
    }

    /// What a multirotor needs to hover and be steered: every rotor pushing up, and rotors
    /// that together command thrust, roll, pitch and yaw independently (the allocation's
    /// [F_z, τ_x, τ_y, τ_z] rows of full rank). Three rotors, one spin direction for all or
    /// rotors on one line fail the second.
    fn check_flyable(&self, model: &VehicleModel) -> Result<(), Invalid> {
        for r in &model.rotors {
            if r.axis_b.z <= 0.0 {
                return Err(self.err(
                    "joint",
                    &r.joint,
                    "axis",
                    format!(
                        "is {:.3?} in the body frame: a rotor's thrust must have an upward (+z) part",
                        r.axis_b.as_slice()
                    ),
                ));
            }
        }
        let mut a = super::allocation::AllocationMatrix::from_model(model).thrust_and_torques();
        // Rows in their own units (N, N m): scaled to a largest entry of 1 before the rank test.
        for mut row in a.row_iter_mut() {
            let max = row.amax();
            if max > 0.0 {
                row /= max;
            }
        }
        let sv = a.singular_values();
        let rank = sv.iter().filter(|s| **s > 1e-6 * sv.max()).count();
        if rank < 4 {
            return Err(Invalid {
                file: self.file.into(),
                line: None,
                element: format!("<robot name=\"{}\">", self.robot.name),
                field: "rotors".into(),
                message: format!(
                    "{} rotors cannot command thrust, roll, pitch and yaw independently (allocation rank {rank} < 4): \
                     check the rotor positions and spin directions",
                    model.rotors.len()
                ),
            });
        }
        Ok(())
    }

    fn tree(&self) -> Result<Tree, Invalid> {
        let mut seen = BTreeMap::new();
        for link in &self.robot.links {
            if seen.insert(link.name.clone(), ()).is_some() {
                return Err(self.err("link", &link.name, "name", "defined more than once"));
            }
        }
        let mut parent_of: BTreeMap<&str, &urdf_rs::Joint> = BTreeMap::new();
        for joint in &self.robot.joints {
            for (field, link) in [("parent", &joint.parent.link), ("child", &joint.child.link)] {
                if !seen.contains_key(link) {
                    return Err(self.err(
                        "joint",
                        &joint.name,
                        field,
                        format!("names link {link:?}, which does not exist"),
                    ));
                }
            }
            if parent_of.insert(joint.child.link.as_str(), joint).is_some() {
                return Err(self.err(
                    "joint",
                    &joint.name,
                    "child",
                    format!("link {:?} has two parent joints", joint.child.link),
                ));
            }
            use urdf_rs::JointType::*;
            if matches!(joint.joint_type, Floating | Planar | Spherical) {
                return Err(self.err(
                    "joint",
                    &joint.name,
                    "type",
                    "a multirotor is one rigid body: use fixed, continuous, revolute or prismatic joints",
                ));
            }
            let all = joint
                .origin
                .xyz
                .iter()
                .chain(joint.origin.rpy.iter())
                .chain(joint.axis.xyz.iter());
            if all.copied().any(|v| !v.is_finite()) {
                return Err(self.err("joint", &joint.name, "origin/axis", "non-finite value"));
            }
        }
        let roots: Vec<&str> = self
            .robot
            .links
            .iter()
            .map(|l| l.name.as_str())
            .filter(|l| !parent_of.contains_key(l))
            .collect();
        let root = match roots.as_slice() {
            [root] => root.to_string(),
            [] => {
                return Err(Invalid {
                    file: self.file.into(),
                    line: None,
                    element: "<robot>".into(),
                    field: "".into(),
                    message: "has no root link (no links, or the joints form a cycle)".into(),
                })
            }
            many => {
                return Err(Invalid {
                    file: self.file.into(),
                    line: None,
                    element: "<robot>".into(),
                    field: "".into(),
                    message: format!("has several root links {many:?}; connect them with joints"),
                })
            }
        };
        let mut frames = BTreeMap::new();
        frames.insert(root.clone(), Transform::IDENTITY);
        // Resolve each link's frame by walking up to an already-resolved ancestor.
        for link in &self.robot.links {
            let mut chain = Vec::new();
            let mut cur = link.name.as_str();
            while !frames.contains_key(cur) {
                let joint = parent_of[cur];
                chain.push(joint);
                cur = joint.parent.link.as_str();
                if chain.len() > self.robot.links.len() {
                    return Err(self.err("link", &link.name, "", "is part of a joint cycle"));
                }
            }
            for joint in chain.into_iter().rev() {
                let parent = frames[joint.parent.link.as_str()];
                let local = Transform::from_xyz_rpy(joint.origin.xyz.0, joint.origin.rpy.0);
                frames.insert(joint.child.link.clone(), parent.compose(&local));
            }
        }
        Ok(Tree { root, frames })
    }

    /// Inertia tensor of a link's `<inertial>` in root axes, with its centre of mass.
    fn link_inertia(&self, tree: &Tree, link: &urdf_rs::Link) -> Result<Option<(f64, Vec3, Mat3)>, Invalid> {
        let inertial = &link.inertial;
        let m = inertial.mass.value;
        let i = &inertial.inertia;
        let values = [m, i.ixx, i.ixy, i.ixz, i.iyy, i.iyz, i.izz];
        if values.iter().any(|v| !v.is_finite()) {
            return Err(self.err("link", &link.name, "inertial", "non-finite mass or inertia"));
        }
        if m < 0.0 {
            return Err(self.err(
                "link",
                &link.name,
                "inertial/mass",
                format!("= {m}: must not be negative"),
            ));
        }
        if m == 0.0 {
            return Ok(None);
        }
        let frame =
            tree.frames[&link.name].compose(&Transform::from_xyz_rpy(inertial.origin.xyz.0, inertial.origin.rpy.0));
        let local = Mat3::new(i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz);
        let r = frame.rotation.to_rotation_matrix().into_inner();
        Ok(Some((m, frame.translation, r * local * r.transpose())))
    }

    /// Composite mass, centre of mass and inertia of every link. The inertia is checked unless
    /// `check_inertia` is false (a world that replaces it checks its own instead).
    fn mass_properties(&self, tree: &Tree, check_inertia: bool) -> Result<(f64, Vec3, Mat3), Invalid> {
        let mut parts = Vec::new();
        for link in &self.robot.links {
            if let Some(p) = self.link_inertia(tree, link)? {
                parts.push((link, p));
            }
        }
        let mass: f64 = parts.iter().map(|(_, p)| p.0).sum();
        if mass <= 0.0 {
            return Err(self.err(
                "link",
                &tree.root,
                "inertial/mass",
                "the vehicle has no mass (every link's mass is 0 or missing)",
            ));
        }
        let com = parts.iter().map(|(_, p)| p.1 * p.0).sum::<Vec3>() / mass;
        let mut inertia = Mat3::zeros();
        for (_, (m, c, i)) in &parts {
            let d = c - com;
            inertia += i + (Mat3::identity() * d.norm_squared() - d * d.transpose()) * *m;
        }
        if !check_inertia {
            return Ok((mass, com, inertia));
        }
        super::check_inertia(&inertia).map_err(|m| {
            // The numbers live in the link with the largest own inertia (RotorS: base_link_inertia,
            // not the empty base_link): point at its <inertia> line, in its axes.
            let (link, _) = parts
                .iter()
                .max_by(|a, b| a.1 .2.trace().total_cmp(&b.1 .2.trace()))
                .expect("mass > 0");
            let (file, line) = match self.lines.inertia.get(&link.name) {
                Some((file, line)) => (file.clone(), Some(*line)),
                None => self.line("link", &link.name),
            };
            let r = Transform::from_xyz_rpy(link.inertial.origin.xyz.0, link.inertial.origin.rpy.0)
                .rotation
                .to_rotation_matrix()
                .into_inner();
            let i = &link.inertial.inertia;
            let local = Mat3::new(i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz);
            let root_to_local = tree.frames[&link.name].rotation.to_rotation_matrix().into_inner() * r;
            let hint = super::describe_inertia_fix(&inertia, &root_to_local, &local, ["ixx", "iyy", "izz"]);
            Invalid {
                file,
                line,
                element: format!("<link name=\"{}\">", link.name),
                field: "inertial/inertia".into(),
                message: format!("composite inertia: {m}{hint}"),
            }
        })?;
        Ok((mass, com, inertia))
    }

    fn rotors(&self, tree: &Tree, ext: &Extension, warnings: &mut Vec<String>) -> Result<Vec<Rotor>, Invalid> {
        let plugins = &self.plugins;
        let mut rotors: Vec<Rotor> = Vec::new();
        for p in plugins {
            let rotor = self.rotor(tree, ext, p, warnings)?;
            if let Some(other) = rotors.iter().find(|r| r.motor_number == rotor.motor_number) {
                let f = p.field("motorNumber").expect("parsed above");
                return Err(invalid(
                    &p.file,
                    f.line,
                    &p.element(),
                    "motorNumber",
                    format!(
                        "= {} is also used by the plugin of joint {:?}",
                        rotor.motor_number, other.joint
                    ),
                ));
            }
            if let Some(other) = rotors.iter().find(|r| r.joint == rotor.joint) {
                return Err(invalid(
                    &p.file,
                    p.line,
                    &p.element(),
                    "jointName",
                    format!(
                        "joint {:?} already has a motor plugin (motor {})",
                        other.joint, other.motor_number
                    ),
                ));
            }
            rotors.push(rotor);
        }
        if rotors.len() < 2 {
            return Err(Invalid {
                file: self.file.into(),
                line: None,
                element: "<robot>".into(),
                field: "<gazebo><plugin>".into(),
                message: format!(
                    "found {} motor-model plugin block(s); a multirotor needs at least 2",
                    rotors.len()
                ),
            });
        }
        rotors.sort_by_key(|r| r.motor_number);
        for (i, r) in rotors.iter().enumerate() {
            if r.motor_number != i {
                let p = plugins
                    .iter()
                    .find(|p| p.field("jointName").map(|f| f.text.as_str()) == Some(r.joint.as_str()))
                    .expect("rotor came from a plugin");
                return Err(invalid(
                    &p.file,
                    p.line,
                    &p.element(),
                    "motorNumber",
                    format!(
                        "motor numbers must be 0..{} without gaps; {} is missing",
                        rotors.len() - 1,
                        i
                    ),
                ));
            }
        }
        Ok(rotors)
    }

    fn rotor(
        &self,
        tree: &Tree,
        ext: &Extension,
        p: &MotorPlugin,
        warnings: &mut Vec<String>,
    ) -> Result<Rotor, Invalid> {
        let element = p.element();
        let require = |tag: &str| {
            p.field(tag)
                .ok_or_else(|| invalid(&p.file, p.line, &element, tag, "missing"))
        };
        let number = |tag: &str, allow_zero: bool, default: Option<f64>| -> Result<f64, Invalid> {
            let f = match (p.field(tag), default) {
                (Some(f), _) => f,
                (None, Some(d)) => return Ok(d),
                (None, None) => return Err(invalid(&p.file, p.line, &element, tag, "missing")),
            };
            let v = parse_number(&f.text).map_err(|m| invalid(&p.file, f.line, &element, tag, m))?;
            let ok = v.is_finite() && (v > 0.0 || (allow_zero && v == 0.0));
            if !ok {
                let what = if allow_zero {
                    "finite and not negative"
                } else {
                    "finite and positive"
                };
                return Err(invalid(
                    &p.file,
                    f.line,
                    &element,
                    tag,
                    format!("= {:?}: must be {what}", f.text),
                ));
            }
            Ok(v)
        };
        for f in &p.fields {
            let known =
                plugins::USED_FIELDS.contains(&f.tag.as_str()) || plugins::TRANSPORT_FIELDS.contains(&f.tag.as_str());
            if !known {
                warnings.push(format!(
                    "{}:{}: {} field <{}> is not used by rotorsim",
                    p.file, f.line, element, f.tag
                ));
            }
        }
        let joint_field = require("jointName")?;
        let joint = self
            .robot
            .joints
            .iter()
            .find(|j| j.name == joint_field.text)
            .ok_or_else(|| {
                invalid(
                    &p.file,
                    joint_field.line,
                    &element,
                    "jointName",
                    format!("= {:?}: no such joint", joint_field.text),
                )
            })?;
        if !matches!(
            joint.joint_type,
            urdf_rs::JointType::Continuous | urdf_rs::JointType::Revolute
        ) {
            return Err(invalid(
                &p.file,
                joint_field.line,
                &element,
                "jointName",
                format!("joint {:?} must be continuous (or revolute)", joint.name),
            ));
        }
        let link_field = require("linkName")?;
        if !self.robot.links.iter().any(|l| l.name == link_field.text) {
            return Err(invalid(
                &p.file,
                link_field.line,
                &element,
                "linkName",
                format!("= {:?}: no such link", link_field.text),
            ));
        }
        if joint.child.link != link_field.text {
            return Err(invalid(
                &p.file,
                link_field.line,
                &element,
                "linkName",
                format!(
                    "= {:?} but joint {:?} moves link {:?}",
                    link_field.text, joint.name, joint.child.link
                ),
            ));
        }
        let dir_field = require("turningDirection")?;
        let spin = match dir_field.text.to_ascii_lowercase().as_str() {
            "ccw" => Spin::Ccw,
            "cw" => Spin::Cw,
            _ => {
                return Err(invalid(
                    &p.file,
                    dir_field.line,
                    &element,
                    "turningDirection",
                    format!("= {:?}: expected cw or ccw", dir_field.text),
                ))
            }
        };
        let num_field = require("motorNumber")?;
        let motor_number: usize = num_field.text.parse().map_err(|_| {
            invalid(
                &p.file,
                num_field.line,
                &element,
                "motorNumber",
                format!("= {:?}: expected a whole number ≥ 0", num_field.text),
            )
        })?;

        let parent = tree.frames[&joint.parent.link];
        let joint_rot = crate::math::quat_from_rpy(joint.origin.rpy.0);
        let axis_local = Vec3::from(joint.axis.xyz.0);
        if axis_local.norm() < 1e-9 {
            return Err(self.err("joint", &joint.name, "axis", "is zero"));
        }
        let axis_b = (parent.rotation * joint_rot * axis_local).normalize();
        let position_b = tree.frames[&joint.child.link].translation;

        // Gazebo's motor plugins spin the rotor link at ω / rotorVelocitySlowdownSim, so the
        // angular momentum they simulate is the link's moment about the axis / slowdown (RotorS
        // scales the rotor link's inertia up by that factor for the solver's sake).
        let slowdown = number(
            "rotorVelocitySlowdownSim",
            false,
            Some(plugins::DEFAULT_ROTOR_VELOCITY_SLOWDOWN),
        )?;
        let inertia_kg_m2 = match ext.rotor_inertia {
            // Checked where it is read, with its line.
            Some(j) => j,
            None => {
                let link = self
                    .robot
                    .links
                    .iter()
                    .find(|l| l.name == joint.child.link)
                    .expect("checked");
                self.link_inertia(tree, link)?
                    .map(|(_, _, i)| axis_b.dot(&(i * axis_b)) / slowdown)
                    .unwrap_or(0.0)
            }
        };
        Ok(Rotor {
            joint: joint.name.clone(),
            link: link_field.text.clone(),
            motor_number,
            position_b,
            axis_b,
            spin,
            motor_constant: number("motorConstant", false, None)?,
            moment_constant: number("momentConstant", false, None)?,
            time_constant_up_s: number("timeConstantUp", false, None)?,
            time_constant_down_s: number("timeConstantDown", false, None)?,
            max_speed_rad_s: number("maxRotVelocity", false, None)?,
            rotor_drag_coefficient: number("rotorDragCoefficient", true, Some(0.0))?,
            rolling_moment_coefficient: number("rollingMomentCoefficient", true, Some(0.0))?,
            inertia_kg_m2,
        })
    }

    fn effects(&self, ext: &Extension) -> Result<Effects, Invalid> {
        let mut e = Effects::default();
        for (name, value, line) in &ext.effects {
            let element = "<rotorsim><effects>";
            if name == "axial_thrust_loss_speed" {
                let v = parse_number(value).map_err(|m| invalid(self.file, *line, element, name, m))?;
                if !(v.is_finite() && v > 0.0) {
                    return Err(invalid(
                        self.file,
                        *line,
                        element,
                        name,
                        format!("= {value:?}: must be finite and positive (m/s)"),
                    ));
                }
                e.axial_thrust_loss_speed = Some(v);
                continue;
            }
            let on = match value.as_str() {
                "true" | "1" => true,
                "false" | "0" => false,
                _ => {
                    return Err(invalid(
                        self.file,
                        *line,
                        element,
                        name,
                        format!("= {value:?}: expected true or false"),
                    ))
                }
            };
            match name.as_str() {
                "motor_lag" => e.motor_lag = on,
                "rotor_drag" => e.rotor_drag = on,
                "rolling_moment" => e.rolling_moment = on,
                "rotor_gyroscopic" => e.rotor_gyroscopic = on,
                "body_drag" => e.body_drag = on,
                "angular_drag" => e.angular_drag = on,
                _ => unreachable!("attribute names are checked by plugins::extension"),
            }
        }
        Ok(e)
    }

    fn aero(&self, ext: &Extension) -> Result<BodyAero, Invalid> {
        let check = |attr: &str, v: Option<[f64; 3]>| -> Result<Vec3, Invalid> {
            let v = v.unwrap_or([0.0; 3]);
            if v.iter().any(|c| !(c.is_finite() && *c >= 0.0)) {
                return Err(invalid(
                    self.file,
                    ext.body_drag_line,
                    "<rotorsim><body_drag>",
                    attr,
                    format!("= {v:?}: must be finite and not negative"),
                ));
            }
            Ok(Vec3::from(v))
        };
        Ok(BodyAero {
            linear_drag_b: check("linear", ext.linear_drag)?,
            angular_drag_b: check("angular", ext.angular_drag)?,
        })
    }

    fn collision(&self, tree: &Tree, warnings: &mut Vec<String>) -> Result<Vec<PlacedShape>, Invalid> {
        let mut out = Vec::new();
        for link in &self.robot.links {
            for (k, c) in link.collision.iter().enumerate() {
                let pose = tree.frames[&link.name].compose(&Transform::from_xyz_rpy(c.origin.xyz.0, c.origin.rpy.0));
                let name = c
                    .name
                    .clone()
                    .unwrap_or_else(|| format!("{}/collision{}", link.name, k));
                let geometry = match &c.geometry {
                    urdf_rs::Geometry::Box { size } => Geometry::Box {
                        half_extents: Vec3::from(size.0) * 0.5,
                    },
                    urdf_rs::Geometry::Sphere { radius } => Geometry::Sphere { radius: *radius },
                    urdf_rs::Geometry::Cylinder { radius, length } => Geometry::Cylinder {
                        radius: *radius,
                        half_length: length * 0.5,
                    },
                    urdf_rs::Geometry::Capsule { radius, length } => Geometry::Capsule {
                        radius: *radius,
                        half_length: length * 0.5,
                    },
                    urdf_rs::Geometry::Mesh { filename, scale } => {
                        let Some(rel) = local_path(filename) else {
                            warnings.push(format!("{}: <link name=\"{}\"> collision mesh {filename:?} uses a ROS/Gazebo URI rotorsim cannot resolve; that collision shape is skipped", self.file, link.name));
                            continue;
                        };
                        let scale = scale.map(|s| Vec3::from(s.0)).unwrap_or(Vec3::new(1.0, 1.0, 1.0));
                        load_mesh(&self.dir.join(rel), scale)
                            .map_err(|m| self.err("link", &link.name, "collision/geometry/mesh", m.to_string()))?
                    }
                };
                geometry
                    .validate()
                    .map_err(|m| self.err("link", &link.name, "collision/geometry", m.to_string()))?;
                out.push(PlacedShape { name, pose, geometry });
            }
        }
        Ok(out)
    }
}

/// A mesh filename that is a plain or `file://` path; None for `package://` / `model://` URIs.
fn local_path(filename: &str) -> Option<&str> {
    if let Some(p) = filename.strip_prefix("file://") {
        return Some(p);
    }
    if filename.contains("://") {
        return None;
    }
    Some(filename)
}
