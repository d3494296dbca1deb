//! SDF → [`VehicleModel`]: Gazebo's model format (PX4's x500 family for the current Gazebo, the
//! classic iris), read with roxmltree beside the URDF reader and handed to the same loader, so
//! both formats give the same immutable model and the same `file:line: element field` errors.
//!
//! Read: the `<model>`'s links (pose, `<inertial>` with its pose, mass and inertia, collisions:
//! box, sphere, cylinder, capsule, `.obj`/`.stl` meshes), joints (type, parent, child, pose,
//! axis), `<include>`d models (`model://` URIs, merged or nested), the Gazebo motor-model
//! plugins (`libgazebo_motor_model.so`, `gz-sim-multicopter-motor-model-system`) and the
//! rotorsim extension block. Poses follow SDF: a link's `<pose>` is relative to the model frame
//! (or the link named by `relative_to`), a joint's to its child link, an axis is expressed in
//! the joint frame unless `use_parent_model_frame` (SDF < 1.7) or `expressed_in` says otherwise.
//! Everything else (visuals, sensors, other plugins, the model's own placement) is ignored.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use roxmltree::{Document, Node};

use super::error::ModelError;
use super::plugins::{self, invalid, line_of, parse_number, Extension, MotorPlugin};
use super::urdf::{Lines, Loader};
use super::VehicleModel;
use crate::math::{Quat, Transform, Vec3};

/// Environment variables Gazebo resolves `model://NAME` against (colon-separated directories).
const MODEL_PATH_VARIABLES: [&str; 4] = [
    "GZ_SIM_RESOURCE_PATH",
    "IGN_GAZEBO_RESOURCE_PATH",
    "GAZEBO_MODEL_PATH",
    "SDF_PATH",
];

/// Deepest `<include>` chain followed (a model including itself is an error before that).
const MAX_INCLUDE_DEPTH: usize = 8;

/// Whether `path` is read as SDF: a `.sdf` file or a Gazebo model directory (with `model.config`).
pub fn is_sdf(path: &Path) -> bool {
    path.is_dir() || path.extension().is_some_and(|e| e.eq_ignore_ascii_case("sdf"))
}

/// Loads an SDF model file or a model directory; `check_inertia` false leaves the composite
/// inertia unchecked (a world replaces it).
pub(super) fn load(path: &Path, check_inertia: bool) -> Result<VehicleModel, ModelError> {
    let file_path = if path.is_dir() {
        model_config_sdf(path)?
    } else {
        path.to_path_buf()
    };
    let mut reader = Reader::default();
    let top = reader.read_model_file(&file_path, 0)?;
    let file = file_path.display().to_string();
    let robot = reader.robot(&top, &file)?;
    Loader {
        file: &file,
        path: &file_path,
        robot: &robot,
        dir: file_path.parent().unwrap_or(Path::new(".")),
        lines: &reader.lines,
        plugins: reader.plugins,
        ext: reader.ext.unwrap_or_default(),
        warnings: reader.warnings,
    }
    .build(check_inertia)
    .map_err(ModelError::Invalid)
}

/// The SDF file a model directory's `model.config` names (its highest `<sdf version>`).
fn model_config_sdf(dir: &Path) -> Result<PathBuf, ModelError> {
    let config = dir.join("model.config");
    let file = config.display().to_string();
    let text = std::fs::read_to_string(&config).map_err(|source| ModelError::Io {
        file: file.clone(),
        source,
    })?;
    let doc = parse_xml(&text, &file)?;
    let best = doc
        .descendants()
        .filter(|n| n.has_tag_name("sdf"))
        .max_by(|a, b| version(a.attribute("version")).total_cmp(&version(b.attribute("version"))));
    match best.and_then(|n| n.text()).map(str::trim).filter(|t| !t.is_empty()) {
        Some(name) => Ok(dir.join(name)),
        None => Err(ModelError::Invalid(invalid(
            &file,
            1,
            "<model>",
            "sdf",
            "missing: model.config must name the model's SDF file in <sdf>",
        ))),
    }
}

fn version(v: Option<&str>) -> f64 {
    v.and_then(|v| v.trim().parse().ok()).unwrap_or(0.0)
}

fn parse_xml<'t>(text: &'t str, file: &str) -> Result<Document<'t>, ModelError> {
    Document::parse(text).map_err(|e| {
        let (line, col) = match e {
            roxmltree::Error::UnexpectedEndOfStream => (text.lines().count().max(1) as u32, 1),
            _ => (e.pos().row, e.pos().col),
        };
        ModelError::Xml {
            file: file.to_string(),
            line,
            col,
            message: e.to_string(),
        }
    })
}

/// A link as read: its frame in the top model's frame, inertial (mass, frame, moments) and
/// collisions.
struct SdfLink {
    name: String,
    pose_m: Transform,
    inertial: urdf_rs::Inertial,
    collisions: Vec<urdf_rs::Collision>,
}

/// A joint as read; `axis_m` in the top model's frame.
struct SdfJoint {
    name: String,
    kind: urdf_rs::JointType,
    parent: String,
    child: String,
    axis_m: Vec3,
}

#[derive(Default)]
struct Model {
    name: String,
    links: Vec<SdfLink>,
    joints: Vec<SdfJoint>,
}

#[derive(Default)]
struct Reader {
    lines: Lines,
    plugins: Vec<MotorPlugin>,
    ext: Option<Extension>,
    warnings: Vec<String>,
    /// Files being read (include cycle detection).
    stack: Vec<PathBuf>,
}

/// Where the numbers of one element are, for messages.
struct At<'a> {
    file: &'a str,
    doc: &'a Document<'a>,
    element: String,
}

impl At<'_> {
    fn err(&self, node: Node, field: &str, message: impl Into<String>) -> ModelError {
        let message: String = message.into();
        ModelError::Invalid(invalid(
            self.file,
            line_of(self.doc, node),
            &self.element,
            field,
            message,
        ))
    }

    /// The numbers of `node`'s text (exactly `count`), each finite.
    fn numbers(&self, node: Node, field: &str, count: usize) -> Result<Vec<f64>, ModelError> {
        let text = node.text().unwrap_or("").trim();
        let parts: Vec<&str> = text.split_whitespace().collect();
        if parts.len() != count {
            let want = if count == 1 {
                "one number".to_string()
            } else {
                format!("{count} numbers")
            };
            return Err(self.err(node, field, format!("= {text:?}: expected {want}")));
        }
        parts
            .iter()
            .map(|p| match parse_number(p) {
                Ok(v) if v.is_finite() => Ok(v),
                Ok(_) => Err(self.err(node, field, format!("= {text:?}: must be finite"))),
                Err(_) => Err(self.err(node, field, format!("= {text:?}: {p:?} is not a number"))),
            })
            .collect()
    }

    /// The number in child `tag` of `parent`, or `default` when it is absent.
    fn child_number(&self, parent: Node, path: &str, tag: &str, default: Option<f64>) -> Result<f64, ModelError> {
        match child(parent, tag) {
            Some(n) => Ok(self.numbers(n, &format!("{path}/{tag}"), 1)?[0]),
            None => default.ok_or_else(|| self.err(parent, &format!("{path}/{tag}"), "missing")),
        }
    }

    /// An SDF `<pose>`: `x y z roll pitch yaw` (radians, or degrees with `degrees="true"`) or,
    /// with `rotation_format="quat_xyzw"`, `x y z qx qy qz qw`.
    fn pose(&self, node: Node, field: &str) -> Result<Transform, ModelError> {
        if node.attribute("rotation_format") == Some("quat_xyzw") {
            let v = self.numbers(node, field, 7)?;
            let q = nalgebra::Quaternion::new(v[6], v[3], v[4], v[5]);
            if q.norm() < 1e-9 {
                return Err(self.err(node, field, "is a zero quaternion"));
            }
            return Ok(Transform {
                translation: Vec3::new(v[0], v[1], v[2]),
                rotation: Quat::from_quaternion(q),
            });
        }
        let mut v = self.numbers(node, field, 6)?;
        if matches!(node.attribute("degrees"), Some("true") | Some("1")) {
            for a in &mut v[3..] {
                *a = a.to_radians();
            }
        }
        Ok(Transform::from_xyz_rpy([v[0], v[1], v[2]], [v[3], v[4], v[5]]))
    }
}

fn child<'a, 'i>(node: Node<'a, 'i>, tag: &str) -> Option<Node<'a, 'i>> {
    node.children().find(|n| n.has_tag_name(tag))
}

impl Reader {
    /// Reads the `<model>` of an SDF file (and, recursively, what it includes), poses in its
    /// own model frame.
    fn read_model_file(&mut self, path: &Path, depth: usize) -> Result<Model, ModelError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| ModelError::Io {
            file: file.clone(),
            source,
        })?;
        let doc = parse_xml(&text, &file)?;
        let root = doc.root_element();
        let model = if root.has_tag_name("sdf") {
            child(root, "model")
        } else if root.has_tag_name("model") {
            Some(root)
        } else {
            None
        };
        let Some(model) = model else {
            return Err(ModelError::Invalid(invalid(
                &file,
                line_of(&doc, root),
                &format!("<{}>", root.tag_name().name()),
                "",
                "an SDF vehicle file must hold <sdf><model> (worlds and actors are not vehicles)",
            )));
        };
        let sdf_version = version(root.attribute("version"));
        self.stack.push(path.to_path_buf());
        let m = self.read_model(model, &doc, &file, path, sdf_version, depth);
        self.stack.pop();
        m
    }

    fn read_model(
        &mut self,
        model: Node,
        doc: &Document,
        file: &str,
        path: &Path,
        sdf_version: f64,
        depth: usize,
    ) -> Result<Model, ModelError> {
        let name = model.attribute("name").unwrap_or("").to_string();
        let lines = Lines::of_document(doc, file);
        for (k, v) in lines.elements {
            self.lines.elements.entry(k).or_insert(v);
        }
        for (k, v) in lines.inertia {
            self.lines.inertia.entry(k).or_insert(v);
        }
        self.plugins.extend(plugins::motor_plugins(doc, file));
        if self.ext.is_none() && depth == 0 {
            self.ext = Some(plugins::extension(model, doc, file).map_err(ModelError::Invalid)?);
        }
        let mut out = Model {
            name,
            ..Default::default()
        };
        for inc in model.children().filter(|n| n.has_tag_name("include")) {
            out = self.include(out, inc, doc, file, path, depth)?;
        }
        if let Some(nested) = model.children().find(|n| n.has_tag_name("model")) {
            return Err(ModelError::Invalid(invalid(
                file,
                line_of(doc, nested),
                &format!("<model name=\"{}\">", nested.attribute("name").unwrap_or("")),
                "",
                "nested <model> elements are not supported: <include> the model, or merge its links",
            )));
        }
        // Link poses: relative to the model frame or to another link (`relative_to`).
        let link_nodes: Vec<Node> = model.children().filter(|n| n.has_tag_name("link")).collect();
        let mut poses: BTreeMap<String, Transform> = out.links.iter().map(|l| (l.name.clone(), l.pose_m)).collect();
        let mut pending: Vec<Node> = link_nodes.clone();
        while !pending.is_empty() {
            let before = pending.len();
            let mut next = Vec::new();
            for n in pending {
                let lname = n.attribute("name").unwrap_or("").to_string();
                let at = At {
                    file,
                    doc,
                    element: format!("<link name=\"{lname}\">"),
                };
                let pose_node = child(n, "pose");
                let local = match pose_node {
                    Some(p) => at.pose(p, "pose")?,
                    None => Transform::IDENTITY,
                };
                let base = match pose_node
                    .and_then(|p| p.attribute("relative_to"))
                    .filter(|r| *r != "__model__")
                {
                    None => Some(Transform::IDENTITY),
                    Some(r) => poses.get(r).copied(),
                };
                match base {
                    Some(b) => {
                        poses.insert(lname, b.compose(&local));
                    }
                    None => next.push(n),
                }
            }
            if next.len() == before {
                let n = next[0];
                let at = At {
                    file,
                    doc,
                    element: format!("<link name=\"{}\">", n.attribute("name").unwrap_or("")),
                };
                let p = child(n, "pose").expect("only poses relative to something stay pending");
                return Err(at.err(
                    p,
                    "pose relative_to",
                    format!(
                        "= {:?}: names no link of this model (or the links' poses refer to each other in a cycle)",
                        p.attribute("relative_to").unwrap_or("")
                    ),
                ));
            }
            pending = next;
        }
        for n in link_nodes {
            let lname = n.attribute("name").unwrap_or("").to_string();
            let link = self.link(n, doc, file, path, poses[&lname], sdf_version)?;
            out.links.push(link);
        }
        for n in model.children().filter(|n| n.has_tag_name("joint")) {
            let joint = self.joint(n, doc, file, &poses, sdf_version)?;
            out.joints.push(joint);
        }
        Ok(out)
    }

    /// Merges the model an `<include>` names: its links and joints, placed by the include's
    /// `<pose>` (else the included model's own), names prefixed `NAME::` unless `merge="true"`.
    fn include(
        &mut self,
        mut out: Model,
        inc: Node,
        doc: &Document,
        file: &str,
        path: &Path,
        depth: usize,
    ) -> Result<Model, ModelError> {
        let at = At {
            file,
            doc,
            element: "<include>".into(),
        };
        let uri_node = child(inc, "uri").ok_or_else(|| at.err(inc, "uri", "missing"))?;
        let uri = uri_node.text().unwrap_or("").trim();
        let target = resolve_model_uri(uri, path).ok_or_else(|| {
            at.err(
                uri_node,
                "uri",
                format!(
                    "= {uri:?}: no such model (looked beside {} and in {})",
                    path.parent().and_then(Path::parent).unwrap_or(Path::new(".")).display(),
                    MODEL_PATH_VARIABLES.join(", ")
                ),
            )
        })?;
        let target_file = if target.is_dir() {
            model_config_sdf(&target)?
        } else {
            target
        };
        if depth + 1 > MAX_INCLUDE_DEPTH || self.stack.contains(&target_file) {
            return Err(at.err(
                uri_node,
                "uri",
                format!("= {uri:?}: includes itself (an include cycle)"),
            ));
        }
        let included = self.read_model_file(&target_file, depth + 1)?;
        let placement = match child(inc, "pose") {
            Some(p) => at.pose(p, "pose")?,
            None => Transform::IDENTITY,
        };
        let merge = matches!(inc.attribute("merge"), Some("true") | Some("1"));
        let prefix = if merge {
            String::new()
        } else {
            let name = child(inc, "name")
                .and_then(|n| n.text())
                .map(str::trim)
                .unwrap_or(&included.name);
            format!("{name}::")
        };
        let rotation = placement.rotation;
        for mut l in included.links {
            l.name = format!("{prefix}{}", l.name);
            l.pose_m = placement.compose(&l.pose_m);
            out.links.push(l);
        }
        for mut j in included.joints {
            j.name = format!("{prefix}{}", j.name);
            j.parent = format!("{prefix}{}", j.parent);
            j.child = format!("{prefix}{}", j.child);
            j.axis_m = rotation * j.axis_m;
            out.joints.push(j);
        }
        Ok(out)
    }

    fn link(
        &mut self,
        n: Node,
        doc: &Document,
        file: &str,
        path: &Path,
        pose_m: Transform,
        sdf_version: f64,
    ) -> Result<SdfLink, ModelError> {
        let name = n.attribute("name").unwrap_or("").to_string();
        let at = At {
            file,
            doc,
            element: format!("<link name=\"{name}\">"),
        };
        let _ = sdf_version;
        let inertial = match child(n, "inertial") {
            None => {
                self.warnings.push(format!(
                    "{file}:{}: <link name=\"{name}\"> has no <inertial>: SDF's default (1 kg, unit inertia) is used, as Gazebo does",
                    line_of(doc, n)
                ));
                urdf_rs::Inertial {
                    mass: urdf_rs::Mass { value: 1.0 },
                    inertia: urdf_rs::Inertia {
                        ixx: 1.0,
                        iyy: 1.0,
                        izz: 1.0,
                        ..Default::default()
                    },
                    ..Default::default()
                }
            }
            Some(i) => {
                let frame = match child(i, "pose") {
                    Some(p) => at.pose(p, "inertial/pose")?,
                    None => Transform::IDENTITY,
                };
                let mass = at.child_number(i, "inertial", "mass", Some(1.0))?;
                let m = child(i, "inertia");
                let get = |tag: &str, default: f64| match m {
                    Some(m) => at.child_number(m, "inertial/inertia", tag, Some(default)),
                    None => Ok(default),
                };
                let (roll, pitch, yaw) = frame.rotation.euler_angles();
                urdf_rs::Inertial {
                    origin: urdf_rs::Pose {
                        xyz: urdf_rs::Vec3(frame.translation.into()),
                        rpy: urdf_rs::Vec3([roll, pitch, yaw]),
                    },
                    mass: urdf_rs::Mass { value: mass },
                    inertia: urdf_rs::Inertia {
                        ixx: get("ixx", 1.0)?,
                        ixy: get("ixy", 0.0)?,
                        ixz: get("ixz", 0.0)?,
                        iyy: get("iyy", 1.0)?,
                        iyz: get("iyz", 0.0)?,
                        izz: get("izz", 1.0)?,
                    },
                }
            }
        };
        let mut collisions = Vec::new();
        for (k, c) in n.children().filter(|c| c.has_tag_name("collision")).enumerate() {
            let cname = c
                .attribute("name")
                .map(str::to_string)
                .unwrap_or_else(|| format!("{name}/collision{k}"));
            let pose = match child(c, "pose") {
                Some(p) => at.pose(p, "collision/pose")?,
                None => Transform::IDENTITY,
            };
            let Some(g) = child(c, "geometry").and_then(|g| g.children().find(|n| n.is_element())) else {
                return Err(at.err(c, "collision/geometry", "missing"));
            };
            let field = format!("collision/geometry/{}", g.tag_name().name());
            let num = |tag: &str| at.child_number(g, &field, tag, None);
            let geometry = match g.tag_name().name() {
                "box" => {
                    let s = child(g, "size").ok_or_else(|| at.err(g, &format!("{field}/size"), "missing"))?;
                    let v = at.numbers(s, &format!("{field}/size"), 3)?;
                    urdf_rs::Geometry::Box {
                        size: urdf_rs::Vec3([v[0], v[1], v[2]]),
                    }
                }
                "sphere" => urdf_rs::Geometry::Sphere { radius: num("radius")? },
                "cylinder" => urdf_rs::Geometry::Cylinder {
                    radius: num("radius")?,
                    length: num("length")?,
                },
                "capsule" => urdf_rs::Geometry::Capsule {
                    radius: num("radius")?,
                    length: num("length")?,
                },
                "mesh" => {
                    let uri = child(g, "uri").and_then(|u| u.text()).unwrap_or("").trim();
                    let scale = match child(g, "scale") {
                        Some(s) => {
                            let v = at.numbers(s, &format!("{field}/scale"), 3)?;
                            Some(urdf_rs::Vec3([v[0], v[1], v[2]]))
                        }
                        None => None,
                    };
                    let resolved = resolve_mesh_uri(uri, path);
                    let readable = resolved.as_ref().is_some_and(|p| {
                        p.extension()
                            .and_then(|e| e.to_str())
                            .is_some_and(|e| e.eq_ignore_ascii_case("obj") || e.eq_ignore_ascii_case("stl"))
                    });
                    match resolved {
                        Some(p) if readable => urdf_rs::Geometry::Mesh {
                            filename: p.display().to_string(),
                            scale,
                        },
                        _ => {
                            self.warnings.push(format!(
                                "{file}:{}: <link name=\"{name}\"> collision mesh {uri:?} is not an .obj/.stl file rotorsim can find; that collision shape is skipped",
                                line_of(doc, g)
                            ));
                            continue;
                        }
                    }
                }
                "plane" | "heightmap" | "polyline" | "ellipsoid" | "empty" => {
                    self.warnings.push(format!(
                        "{file}:{}: <link name=\"{name}\"> collision <{}> is not supported on a vehicle; that collision shape is skipped",
                        line_of(doc, g),
                        g.tag_name().name()
                    ));
                    continue;
                }
                other => return Err(at.err(g, "collision/geometry", format!("<{other}> is not an SDF geometry"))),
            };
            let (roll, pitch, yaw) = pose.rotation.euler_angles();
            collisions.push(urdf_rs::Collision {
                name: Some(cname),
                origin: urdf_rs::Pose {
                    xyz: urdf_rs::Vec3(pose.translation.into()),
                    rpy: urdf_rs::Vec3([roll, pitch, yaw]),
                },
                geometry,
            });
        }
        Ok(SdfLink {
            name,
            pose_m,
            inertial,
            collisions,
        })
    }

    fn joint(
        &mut self,
        n: Node,
        doc: &Document,
        file: &str,
        poses: &BTreeMap<String, Transform>,
        sdf_version: f64,
    ) -> Result<SdfJoint, ModelError> {
        let name = n.attribute("name").unwrap_or("").to_string();
        let at = At {
            file,
            doc,
            element: format!("<joint name=\"{name}\">"),
        };
        use urdf_rs::JointType::*;
        let kind = match n.attribute("type").unwrap_or("") {
            "revolute" => Revolute,
            "continuous" => Continuous,
            "fixed" => Fixed,
            "prismatic" => Prismatic,
            "ball" | "universal" | "revolute2" | "screw" | "gearbox" => Spherical,
            other => return Err(at.err(n, "type", format!("= {other:?}: not an SDF joint type"))),
        };
        let text_of = |tag: &str| -> Result<String, ModelError> {
            child(n, tag)
                .and_then(|c| c.text())
                .map(|t| t.trim().to_string())
                .filter(|t| !t.is_empty())
                .ok_or_else(|| at.err(n, tag, "missing"))
        };
        let parent = text_of("parent")?;
        let child_link = text_of("child")?;
        if parent == "world" {
            return Err(at.err(
                n,
                "parent",
                "= \"world\": a vehicle must not be attached to the world (remove the joint)",
            ));
        }
        // The joint frame: its pose relative to the child link (SDF's default) or `relative_to`.
        let child_pose = poses.get(&child_link).copied().unwrap_or(Transform::IDENTITY);
        let joint_frame = match child(n, "pose") {
            Some(p) => {
                let local = at.pose(p, "pose")?;
                let base = match p.attribute("relative_to") {
                    None => child_pose,
                    Some("__model__") => Transform::IDENTITY,
                    Some(r) => *poses.get(r).ok_or_else(|| {
                        at.err(p, "pose relative_to", format!("= {r:?}: names no link of this model"))
                    })?,
                };
                base.compose(&local)
            }
            None => child_pose,
        };
        let axis_m = match child(n, "axis") {
            None => Vec3::z(),
            Some(a) => {
                let xyz_node = child(a, "xyz");
                let xyz = match xyz_node {
                    Some(x) => {
                        let v = at.numbers(x, "axis/xyz", 3)?;
                        Vec3::new(v[0], v[1], v[2])
                    }
                    None => Vec3::z(),
                };
                if xyz.norm() < 1e-9 {
                    return Err(at.err(xyz_node.unwrap_or(a), "axis/xyz", "is zero"));
                }
                let in_model = child(a, "use_parent_model_frame")
                    .and_then(|u| u.text())
                    .is_some_and(|t| matches!(t.trim(), "1" | "true"))
                    && sdf_version < 1.7;
                match xyz_node.and_then(|x| x.attribute("expressed_in")) {
                    _ if in_model => xyz,
                    Some("__model__") => xyz,
                    Some(frame) => match poses.get(frame) {
                        Some(p) => p.rotation * xyz,
                        None => {
                            return Err(at.err(
                                xyz_node.expect("has the attribute"),
                                "axis/xyz expressed_in",
                                format!("= {frame:?}: names no link of this model"),
                            ))
                        }
                    },
                    None => joint_frame.rotation * xyz,
                }
            }
        };
        Ok(SdfJoint {
            name,
            kind,
            parent,
            child: child_link,
            axis_m,
        })
    }

    /// The model in URDF terms: joint origins from the links' model-frame poses, axes in the
    /// child link's frame (URDF's joint frame).
    fn robot(&self, top: &Model, file: &str) -> Result<urdf_rs::Robot, ModelError> {
        let pose_of = |name: &str| top.links.iter().find(|l| l.name == name).map(|l| l.pose_m);
        let mut joints = Vec::new();
        for j in &top.joints {
            let (origin, axis) = match (pose_of(&j.parent), pose_of(&j.child)) {
                (Some(p), Some(c)) => {
                    let rel = p.inverse().compose(&c);
                    (rel, c.rotation.inverse() * j.axis_m)
                }
                // The loader names the missing link, with the joint's line.
                _ => (Transform::IDENTITY, j.axis_m),
            };
            let (roll, pitch, yaw) = origin.rotation.euler_angles();
            joints.push(urdf_rs::Joint {
                name: j.name.clone(),
                joint_type: j.kind.clone(),
                origin: urdf_rs::Pose {
                    xyz: urdf_rs::Vec3(origin.translation.into()),
                    rpy: urdf_rs::Vec3([roll, pitch, yaw]),
                },
                parent: urdf_rs::LinkName { link: j.parent.clone() },
                child: urdf_rs::LinkName { link: j.child.clone() },
                axis: urdf_rs::Axis {
                    xyz: urdf_rs::Vec3(axis.into()),
                },
                limit: Default::default(),
                calibration: None,
                dynamics: None,
                mimic: None,
                safety_controller: None,
            });
        }
        if top.links.is_empty() {
            return Err(ModelError::Invalid(invalid(
                file,
                1,
                &format!("<model name=\"{}\">", top.name),
                "",
                "has no <link>",
            )));
        }
        Ok(urdf_rs::Robot {
            name: top.name.clone(),
            version: None,
            links: top
                .links
                .iter()
                .map(|l| urdf_rs::Link {
                    name: l.name.clone(),
                    inertial: l.inertial.clone(),
                    visual: Vec::new(),
                    collision: l.collisions.clone(),
                })
                .collect(),
            joints,
            materials: Vec::new(),
        })
    }
}

/// `model://NAME[/rest]` → a directory (or file) beside the including model's directory or on
/// Gazebo's model paths; plain and `file://` paths relative to the including file.
fn resolve_model_uri(uri: &str, including: &Path) -> Option<PathBuf> {
    let dir = including.parent().unwrap_or(Path::new("."));
    if let Some(rest) = uri.strip_prefix("model://") {
        let mut roots: Vec<PathBuf> = vec![dir.parent().unwrap_or(Path::new(".")).to_path_buf(), dir.to_path_buf()];
        for var in MODEL_PATH_VARIABLES {
            if let Some(v) = std::env::var_os(var) {
                roots.extend(std::env::split_paths(&v));
            }
        }
        return roots.into_iter().map(|r| r.join(rest)).find(|p| p.exists());
    }
    let p = uri.strip_prefix("file://").unwrap_or(uri);
    if uri.contains("://") && !uri.starts_with("file://") {
        return None;
    }
    let p = dir.join(p);
    p.exists().then_some(p)
}

/// A collision mesh URI as a readable path, if it resolves.
fn resolve_mesh_uri(uri: &str, including: &Path) -> Option<PathBuf> {
    resolve_model_uri(uri, including).filter(|p| p.is_file())
}
