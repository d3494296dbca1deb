//! The numeric attributes of a URDF's links and joints, checked on the XML (with its lines)
//! before urdf-rs reads them: urdf-rs reports a bad or missing number as "invalid float
//! literal" or "missing field `value`", without file position or element.

use roxmltree::{Document, Node};

use super::error::Invalid;
use super::plugins::{invalid, line_of, NumberError};

/// (element, attribute, count of numbers, required).
const NUMERIC: &[(&str, &str, usize, bool)] = &[
    ("mass", "value", 1, true),
    ("inertia", "ixx", 1, true),
    ("inertia", "ixy", 1, true),
    ("inertia", "ixz", 1, true),
    ("inertia", "iyy", 1, true),
    ("inertia", "iyz", 1, true),
    ("inertia", "izz", 1, true),
    ("origin", "xyz", 3, false),
    ("origin", "rpy", 3, false),
    ("axis", "xyz", 3, false),
    ("box", "size", 3, true),
    ("cylinder", "radius", 1, true),
    ("cylinder", "length", 1, true),
    ("sphere", "radius", 1, true),
    ("mesh", "scale", 3, false),
    ("limit", "lower", 1, false),
    ("limit", "upper", 1, false),
    ("limit", "effort", 1, false),
    ("limit", "velocity", 1, false),
];

/// The first bad numeric attribute inside a `<link>` or `<joint>`, located.
pub fn check(doc: &Document, file: &str) -> Result<(), Invalid> {
    for owner in doc
        .root_element()
        .children()
        .filter(|n| n.has_tag_name("link") || n.has_tag_name("joint"))
    {
        let element = format!(
            "<{} name=\"{}\">",
            owner.tag_name().name(),
            owner.attribute("name").unwrap_or("")
        );
        for node in owner.descendants().filter(|n| n.is_element() && *n != owner) {
            let tag = node.tag_name().name();
            for &(_, attr, count, required) in NUMERIC.iter().filter(|e| e.0 == tag) {
                let field = format!("{} {attr}", path_below(owner, node));
                let line = line_of(doc, node);
                match node.attribute(attr) {
                    None if required => return Err(invalid(file, line, &element, &field, "missing")),
                    None => {}
                    Some(text) => {
                        numbers(text, count).map_err(|m| invalid(file, line, &element, &field, m))?;
                    }
                }
            }
        }
    }
    Ok(())
}

/// `inertial/mass` for a node below `owner`.
fn path_below(owner: Node, node: Node) -> String {
    let mut tags: Vec<&str> = node
        .ancestors()
        .take_while(|a| *a != owner)
        .filter(|a| a.is_element())
        .map(|a| a.tag_name().name())
        .collect();
    tags.reverse();
    tags.join("/")
}

fn numbers(text: &str, count: usize) -> Result<(), NumberError> {
    let parts: Vec<&str> = text.split_whitespace().collect();
    if parts.len() != count {
        return Err(NumberError::Count {
            text: text.to_string(),
            count,
        });
    }
    match parts.iter().find(|p| p.parse::<f64>().is_err()) {
        Some(bad) => Err(NumberError::BadWord {
            text: text.to_string(),
            word: bad.to_string(),
        }),
        None => Ok(()),
    }
}
