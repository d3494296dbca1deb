//! Errors of loading a world file: I/O, TOML syntax, a bad field, a bad vehicle model.

use std::fmt;

use thiserror::Error;

use crate::model::ModelError;

/// Why a world file could not be loaded. Messages start with `file:line:` where the line is
/// known and name the field as a path (`vehicles[0].position`).
#[derive(Debug, Error)]
pub enum WorldError {
    /// The world file could not be read.
    #[error("{file}: cannot read: {source}")]
    Io {
        /// The world file.
        file: String,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// The file is not valid TOML or does not match the world file's schema.
    #[error("{file}:{line}:{col}: {message}")]
    Parse {
        /// The world file.
        file: String,
        /// 1-based line of the error (0: unknown).
        line: u32,
        /// 1-based column of the error (0: unknown).
        col: u32,
        /// The parser's message, prefixed with the field path when known.
        message: String,
    },
    /// A field has a bad value.
    #[error("{0}")]
    Invalid(InvalidField),
    /// A vehicle's model file (named by the field that refers to it) could not be loaded.
    #[error("{context}: {source}")]
    Model {
        /// The world file field naming the model.
        context: InvalidField,
        /// Why the model failed.
        #[source]
        source: Box<ModelError>,
    },
}

/// A field of the world file with a bad value.
#[derive(Debug, Clone, PartialEq)]
pub struct InvalidField {
    /// The world file.
    pub file: String,
    /// 1-based line of the field, when known.
    pub line: Option<u32>,
    /// Path of the field, e.g. `physics.dt` or `vehicles[1].overrides.mass`.
    pub field: String,
    /// Why the value is refused (starting `= value` when it quotes it); may be empty.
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
