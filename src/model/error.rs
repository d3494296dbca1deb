use std::fmt;

use thiserror::Error;

/// Why a vehicle model could not be loaded. Every variant names the file; validation errors
/// also name the line, element and field, e.g.
/// `models/x.urdf:57: <plugin name="rotor_0_model"> motorConstant = "-1": must be finite and positive`.
#[derive(Debug, Error)]
pub enum ModelError {
    #[error("{file}: cannot read: {source}")]
    Io {
        file: String,
        #[source]
        source: std::io::Error,
    },
    #[error("{file}:{line}:{col}: not well-formed XML: {message}")]
    Xml {
        file: String,
        line: u32,
        col: u32,
        message: String,
    },
    #[error("{file}: not a valid URDF: {message}")]
    Urdf { file: String, message: String },
    #[error("{0}")]
    Invalid(Invalid),
}

/// A field with a bad value, located in the file.
#[derive(Debug, Clone, PartialEq)]
pub struct Invalid {
    pub file: String,
    pub line: Option<u32>,
    /// Element, as written in the file, e.g. `<joint name="rotor_0_joint">`.
    pub element: String,
    pub field: String,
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
