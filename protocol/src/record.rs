//! What the small plain records ([`crate::stats`], [`crate::control`]) share:
//! the validation error and the wall clock their timestamps use.

/// Why a stats or control record was rejected.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RecordError {
    /// Written with another layout.
    #[error("{record} layout_version {got}, expected {expected}")]
    Version {
        /// The record type.
        record: &'static str,
        /// Ours.
        expected: u32,
        /// Theirs.
        got: u32,
    },
    /// An unknown enum code.
    #[error("{record} {field} code {got} is unknown")]
    UnknownCode {
        /// The record type.
        record: &'static str,
        /// The field.
        field: &'static str,
        /// The code.
        got: u32,
    },
    /// A NaN, infinite or negative rate.
    #[error("{record} {field} = {value} is not a finite non-negative number")]
    BadValue {
        /// The record type.
        record: &'static str,
        /// The field.
        field: &'static str,
        /// The value.
        value: f64,
    },
}

/// Nanoseconds since the Unix epoch (0 if the clock is before it). Wall
/// clock, so comparable across processes and hosts (up to clock sync).
pub fn unix_time_ns() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_nanos() as u64)
        .unwrap_or(0)
}

/// `Ok` if `value` is finite and non-negative.
pub(crate) fn check_rate(
    record: &'static str,
    field: &'static str,
    value: f64,
) -> Result<(), RecordError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(RecordError::BadValue {
            record,
            field,
            value,
        })
    }
}

/// `Ok` if `got` is `expected`.
pub(crate) fn check_version(
    record: &'static str,
    expected: u32,
    got: u32,
) -> Result<(), RecordError> {
    if got == expected {
        Ok(())
    } else {
        Err(RecordError::Version {
            record,
            expected,
            got,
        })
    }
}
