use std::fmt;

use thiserror::Error;

use crate::model::ModelError;

/// Why a world file could not be loaded. Messages start with `file:line:` where the line is
/// known and name the field as a path (`vehicles[0].position`).
#[derive(Debug, Error)]
pub enum WorldError {
    #[error("{file}: cannot read: {source}")]
    Io {
        file: String,
        #[source]
        source: std::io::Error,
    },
    #[error("{file}:{line}:{col}: {message}")]
    Parse {
        file: String,
        line: u32,
        col: u32,
        message: String,
    },
    #[error("{0}")]
    Invalid(InvalidField),
    #[error("{context}: {source}")]
    Model {
        context: InvalidField,
        #[source]
        source: Box<ModelError>,
    },
}

/// A field of the world file with a bad value.
#[derive(Debug, Clone, PartialEq)]
pub struct InvalidField {
    pub file: String,
    pub line: Option<u32>,
    /// Path of the field, e.g. `physics.dt` or `vehicles[1].overrides.mass`.
    pub field: String,
    pub message: String,
}

impl fmt::Display for InvalidField {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.line {
            Some(l) => write!(f, "{}:{}: {}", self.file, l, self.field)?,
            None => write!(f, "{}: {}", self.file, self.field)?,
        }
        if !self.message.is_empty() {
            let sep = if self.message.starts_with("= ") { " " } else { ": " };
            write!(f, "{sep}{}", self.message)?;
        }
        Ok(())
    }
}

impl WorldError {
    /// The field path this error is about, when it is about one.
    pub fn field(&self) -> Option<&str> {
        match self {
            WorldError::Invalid(i) | WorldError::Model { context: i, .. } => Some(&i.field),
            _ => None,
        }
    }
}
