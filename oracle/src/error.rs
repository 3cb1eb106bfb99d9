//! Errors of the oracle: every one names the file, element, line or field at fault.

use crate::model::Location;
use std::path::PathBuf;

/// Anything that can go wrong reading a model or evaluating it.
#[derive(Debug, thiserror::Error)]
pub enum OracleError {
    /// A file could not be read.
    #[error("{}: cannot read: {reason}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error (part of the message, so not a separate source).
        reason: std::io::Error,
    },
    /// A file is not well-formed XML.
    #[error("{}: malformed XML: {message}", path.display())]
    Xml {
        /// The file.
        path: PathBuf,
        /// The parser's message (with line and column).
        message: String,
    },
    /// An element is invalid or unsupported.
    #[error("{loc}: <{element}>: {message}")]
    Element {
        /// Where.
        loc: Location,
        /// The element's tag.
        element: String,
        /// What is wrong.
        message: String,
    },
    /// A model-level inconsistency found after parsing.
    #[error("{}: {message}", path.display())]
    Model {
        /// The model file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// An input vector has the wrong length.
    #[error("{field}: expected {expected} values, got {got}")]
    Dimension {
        /// The input (e.g. `qpos`).
        field: &'static str,
        /// Expected length.
        expected: usize,
        /// Actual length.
        got: usize,
    },
    /// An input value is NaN or infinite.
    #[error("{field}[{index}] is not finite ({value})")]
    NonFinite {
        /// The input (e.g. `qvel`).
        field: &'static str,
        /// Index of the first bad value.
        index: usize,
        /// The value.
        value: f64,
    },
    /// A name or index that the model does not have.
    #[error("no {kind} {name} in the model")]
    NotFound {
        /// What was looked for (body, site, ...).
        kind: &'static str,
        /// Its name or index.
        name: String,
    },
}

/// Result alias of the oracle.
pub type Result<T, E = OracleError> = std::result::Result<T, E>;

/// Checks that `v` has `expected` finite values.
pub fn check_vector(field: &'static str, v: &[f64], expected: usize) -> Result<()> {
    if v.len() != expected {
        return Err(OracleError::Dimension {
            field,
            expected,
            got: v.len(),
        });
    }
    if let Some((index, &value)) = v.iter().enumerate().find(|(_, x)| !x.is_finite()) {
        return Err(OracleError::NonFinite {
            field,
            index,
            value,
        });
    }
    Ok(())
}
