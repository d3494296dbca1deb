//! Errors of loading a vehicle model: I/O, XML syntax, URDF structure, a bad field.

use std::fmt;

use thiserror::Error;

/// Why a vehicle model could not be loaded. Every variant names the file; validation errors
/// also name the line, element and field, e.g.
/// `models/x.urdf:57: <plugin name="rotor_0_model"> motorConstant = "-1": must be finite and positive`.
#[derive(Debug, Error)]
pub enum ModelError {
    /// The model file could not be read.
    #[error("{file}: cannot read: {source}")]
    Io {
        /// The model file.
        file: String,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// The file is not well-formed XML.
    #[error("{file}:{line}:{col}: not well-formed XML: {message}")]
    Xml {
        /// The model file.
        file: String,
        /// 1-based line of the error.
        line: u32,
        /// 1-based column of the error.
        col: u32,
        /// The XML parser's message.
        message: String,
    },
    /// The XML is not a URDF robot the URDF parser accepts.
    #[error("{file}: not a valid URDF: {message}")]
    Urdf {
        /// The model file.
        file: String,
        /// The URDF parser's message.
        message: String,
    },
    /// A field has a bad value.
    #[error("{0}")]
    Invalid(Invalid),
}

/// A field with a bad value, located in the file.
#[derive(Debug, Clone, PartialEq)]
pub struct Invalid {
    /// The model file.
    pub file: String,
    /// 1-based line of the element, when known.
    pub line: Option<u32>,
    /// Element, as written in the file, e.g. `<joint name="rotor_0_joint">`.
    pub element: String,
    /// Attribute or child path within the element, e.g. `motorConstant` (may be empty).
    pub field: String,
    /// Why the value is refused (starting `= value` when it quotes it).
    pub message: String,
}

impl fmt::Display for Invalid {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.line {
            Some(line) => write!(f, "{}:{}: ", self.file, line)?,
            None => write!(f, "{}: ", self.file)?,
        }
        write!(f, "{}", self.element)?;
        if !self.field.is_empty() {
            write!(f, " {}", self.field)?;
        }
        // "field = value: why" reads better than "field: = value: why".
        let sep = if self.message.starts_with("= ") { " " } else { ": " };
        write!(f, "{sep}{}", self.message)
    }
}

impl ModelError {
    /// The validation detail, when this is a validation error (tests match on it).
    pub fn invalid(&self) -> Option<&Invalid> {
        match self {
            ModelError::Invalid(i) => Some(i),
            _ => None,
        }
    }
}
