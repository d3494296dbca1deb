//! The second XML pass over a URDF: urdf-rs drops every element it does not know, so the
//! Gazebo motor-model plugin blocks (RotorS / PX4 `gazebo_motor_model`, gz-sim
//! `MulticopterMotorModel`) and the rotorsim extension block are read here with roxmltree,
//! keeping line numbers for error messages.
//!
//! # The rotorsim extension block
//!
//! Parameters with no URDF or Gazebo tag, as one optional top-level element:
//!
//! ```xml
//! <rotorsim>
//!   <!-- J_r of each rotor's spinning parts about its axis, kg m^2. Without it, the rotor
//!        link's inertial about the spin axis divided by the plugin's
//!        rotorVelocitySlowdownSim (default 10), as Gazebo simulates it; else 0. -->
//!   <rotor_inertia value="6.56e-6"/>
//!   <!-- Body drag F = -linear ⊙ v_air (N/(m/s)) and angular damping
//!        M = -angular ⊙ ‖ω‖ ω (N m/(rad/s)^2), body axes x y z. -->
//!   <body_drag linear="0.1 0.1 0.1" angular="0.003 0.003 0.003"/>
//!   <!-- Effect switches, all default true; axial_thrust_loss_speed (m/s) enables
//!        Gazebo's thrust × clamp(1 − v∥/v0, 0, 1) and is off when absent. -->
//!   <effects motor_lag="true" rotor_drag="true" rolling_moment="true"
//!            rotor_gyroscopic="true" body_drag="true" angular_drag="true"
//!            axial_thrust_loss_speed="25"/>
//! </rotorsim>
//! ```
//! Unknown elements or attributes inside it are errors (a typo must not silently change physics).

use roxmltree::{Document, Node};

use super::error::Invalid;

/// One motor-model plugin block, fields as written (strings) with their lines.
#[derive(Debug, Clone)]
pub struct MotorPlugin {
    /// File the block is written in.
    pub file: String,
    pub name: String,
    pub line: u32,
    pub fields: Vec<PluginField>,
}

#[derive(Debug, Clone)]
pub struct PluginField {
    pub tag: String,
    pub text: String,
    pub line: u32,
}

impl MotorPlugin {
    pub fn field(&self, tag: &str) -> Option<&PluginField> {
        self.fields.iter().find(|f| f.tag == tag)
    }

    pub fn element(&self) -> String {
        format!("<plugin name=\"{}\">", self.name)
    }
}

/// `rotorVelocitySlowdownSim` when a motor plugin does not give it: the default of RotorS's
/// `gazebo_motor_model`, PX4's classic `gazebo_motor_model` and gz-sim's
/// `MulticopterMotorModel` alike.
pub const DEFAULT_ROTOR_VELOCITY_SLOWDOWN: f64 = 10.0;

/// Fields of the motor plugin that rotorsim uses.
pub const USED_FIELDS: [&str; 12] = [
    "jointName",
    "linkName",
    "turningDirection",
    "timeConstantUp",
    "timeConstantDown",
    "maxRotVelocity",
    "motorConstant",
    "momentConstant",
    "rotorDragCoefficient",
    "rollingMomentCoefficient",
    "motorNumber",
    "rotorVelocitySlowdownSim",
];

/// Fields of RotorS / PX4 / gz-sim motor plugins that only concern Gazebo's transport or are
/// not modelled; accepted silently so such files load unchanged.
pub const TRANSPORT_FIELDS: [&str; 8] = [
    "robotNamespace",
    "commandSubTopic",
    "motorSpeedPubTopic",
    "motorType",
    "reversible",
    "namespace",
    "actuator_number",
    "motorSpeedPubTopicName",
];

pub fn line_of(doc: &Document, node: Node) -> u32 {
    doc.text_pos_at(node.range().start).row
}

/// Finds the motor-model plugin blocks: `<robot><gazebo><plugin filename="...motor_model...">`
/// in a URDF, `<model><plugin ...>` in an SDF (file `file`).
pub fn motor_plugins(doc: &Document, file: &str) -> Vec<MotorPlugin> {
    let root = doc.root_element();
    let mut out = Vec::new();
    let holders = root
        .children()
        .filter(|n| n.has_tag_name("gazebo") || n.has_tag_name("model"));
    for holder in holders {
        for plugin in holder.children().filter(|n| n.has_tag_name("plugin")) {
            let filename = plugin.attribute("filename").unwrap_or("");
            let name = plugin.attribute("name").unwrap_or("");
            let is_motor = [filename, name].iter().any(|s| {
                let s = s.to_ascii_lowercase();
                s.contains("motor_model") || s.contains("motormodel") || s.contains("motor-model")
            });
            if !is_motor {
                continue;
            }
            let fields = plugin
                .children()
                .filter(|n| n.is_element())
                .map(|n| PluginField {
                    tag: n.tag_name().name().to_string(),
                    text: n.text().unwrap_or("").trim().to_string(),
                    line: line_of(doc, n),
                })
                .collect();
            out.push(MotorPlugin {
                file: file.to_string(),
                name: name.to_string(),
                line: line_of(doc, plugin),
                fields,
            });
        }
    }
    out
}

/// Parsed `<rotorsim>` block; `None` fields were not given.
#[derive(Debug, Clone, Default)]
pub struct Extension {
    pub rotor_inertia: Option<f64>,
    pub linear_drag: Option<[f64; 3]>,
    pub angular_drag: Option<[f64; 3]>,
    /// Line of `<body_drag>`, for messages about its values.
    pub body_drag_line: u32,
    pub effects: Vec<(String, String, u32)>,
}

/// Reads the optional `<rotorsim>` extension block among the children of `parent` (URDF:
/// `<robot>`, SDF: `<model>`), strictly.
pub fn extension(parent: Node, doc: &Document, file: &str) -> Result<Extension, Invalid> {
    let mut ext = Extension::default();
    let blocks: Vec<Node> = parent.children().filter(|n| n.has_tag_name("rotorsim")).collect();
    if blocks.len() > 1 {
        return Err(invalid(
            file,
            line_of(doc, blocks[1]),
            "<rotorsim>",
            "",
            "given more than once",
        ));
    }
    let Some(block) = blocks.first() else {
        return Ok(ext);
    };
    for node in block.children().filter(|n| n.is_element()) {
        let tag = node.tag_name().name();
        let line = line_of(doc, node);
        let element = format!("<rotorsim><{tag}>");
        let allowed: &[&str] = match tag {
            "rotor_inertia" => &["value"],
            "body_drag" => &["linear", "angular"],
            "effects" => &[
                "motor_lag",
                "rotor_drag",
                "rolling_moment",
                "rotor_gyroscopic",
                "body_drag",
                "angular_drag",
                "axial_thrust_loss_speed",
            ],
            _ => {
                return Err(invalid(
                    file,
                    line,
                    &element,
                    "",
                    "unknown element (expected rotor_inertia, body_drag or effects)",
                ))
            }
        };
        for attr in node.attributes() {
            if !allowed.contains(&attr.name()) {
                return Err(invalid(
                    file,
                    line,
                    &element,
                    attr.name(),
                    format!("unknown attribute (expected one of {})", allowed.join(", ")),
                ));
            }
        }
        match tag {
            "rotor_inertia" => {
                let v = node
                    .attribute("value")
                    .ok_or_else(|| invalid(file, line, &element, "value", "missing"))?;
                let j = parse_number(v).map_err(|m| invalid(file, line, &element, "value", m))?;
                if !(j.is_finite() && j >= 0.0) {
                    return Err(invalid(
                        file,
                        line,
                        &element,
                        "value",
                        format!("= {j}: must be finite and not negative"),
                    ));
                }
                ext.rotor_inertia = Some(j);
            }
            "body_drag" => {
                ext.body_drag_line = line;
                for (attr, slot) in [("linear", &mut ext.linear_drag), ("angular", &mut ext.angular_drag)] {
                    if let Some(v) = node.attribute(attr) {
                        *slot = Some(parse_triple(v).map_err(|m| invalid(file, line, &element, attr, m))?);
                    }
                }
            }
            _ => {
                for attr in node.attributes() {
                    ext.effects
                        .push((attr.name().to_string(), attr.value().to_string(), line));
                }
            }
        }
    }
    Ok(ext)
}

pub fn invalid(file: &str, line: u32, element: &str, field: &str, message: impl std::fmt::Display) -> Invalid {
    Invalid {
        file: file.to_string(),
        line: Some(line),
        element: element.to_string(),
        field: field.to_string(),
        message: message.to_string(),
    }
}

/// A number in an XML attribute or element that does not read as one.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum NumberError {
    #[error("= {text:?}: not a number")]
    NotANumber { text: String },
    /// `word` of `text` is not a number.
    #[error("= {text:?}: {word:?} is not a number")]
    BadWord { text: String, word: String },
    #[error("= {text:?}: expected {}", if *.count == 1 { "one number".to_string() } else { format!("{} numbers", .count) })]
    Count { text: String, count: usize },
    #[error("= {text:?}: expected three numbers (x y z)")]
    Triple { text: String },
}

pub fn parse_number(text: &str) -> Result<f64, NumberError> {
    text.trim()
        .parse::<f64>()
        .map_err(|_| NumberError::NotANumber { text: text.to_string() })
}

fn parse_triple(text: &str) -> Result<[f64; 3], NumberError> {
    let parts: Vec<&str> = text.split_whitespace().collect();
    if parts.len() != 3 {
        return Err(NumberError::Triple { text: text.to_string() });
    }
    let mut out = [0.0; 3];
    for (o, p) in out.iter_mut().zip(parts) {
        *o = parse_number(p)?;
    }
    Ok(out)
}
