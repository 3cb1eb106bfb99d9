//! Errors of building and driving a [`super::Scene`].

use piper_oracle::OracleError;

/// Anything that can go wrong building a scene from a model or feeding it a state.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    /// The model uses something the scene cannot simulate.
    #[error("unsupported model: {0}")]
    Unsupported(String),
    /// A body's mass properties cannot be simulated (a moving body without mass or inertia).
    #[error("body '{body}': {message}")]
    MassProperties {
        /// The body's name (or index).
        body: String,
        /// What is wrong.
        message: String,
    },
    /// An option is out of range.
    #[error("invalid scene option: {0}")]
    Options(String),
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
    /// An input value is NaN or infinite (or a zero quaternion).
    #[error("{field}[{index}] is not valid ({value})")]
    NonFinite {
        /// The input (e.g. `qvel`).
        field: &'static str,
        /// Index of the first bad value.
        index: usize,
        /// The value.
        value: f64,
    },
    /// rapier refused a construction step (should not happen for a valid tree).
    #[error("rapier: {0}")]
    Rapier(String),
    /// The oracle failed (forward kinematics of the reference configuration).
    #[error(transparent)]
    Oracle(#[from] OracleError),
}

/// `Err(Dimension)` unless `v.len() == n`, `Err(NonFinite)` on the first NaN/∞
/// (the oracle's [`piper_oracle::error::check_vector`], as scene errors).
pub(crate) fn check_input(field: &'static str, v: &[f64], n: usize) -> Result<(), SceneError> {
    piper_oracle::error::check_vector(field, v, n).map_err(|e| match e {
        OracleError::Dimension {
            field,
            expected,
            got,
        } => SceneError::Dimension {
            field,
            expected,
            got,
        },
        OracleError::NonFinite {
            field,
            index,
            value,
        } => SceneError::NonFinite {
            field,
            index,
            value,
        },
        other => SceneError::Oracle(other),
    })
}
