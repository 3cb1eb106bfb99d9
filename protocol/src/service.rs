//! Service names. Every iceoryx2 service of a run is `piper/<run>/<service>`;
//! an event service shares the name of the publish–subscribe service it
//! signals (iceoryx2 keeps the messaging patterns apart).
//!
//! | service | pattern | writers → readers | record |
//! |---|---|---|---|
//! | [`TRANSITIONS`] | pub/sub, lossless | actors → learner | `Transition` |
//! | [`TRANSITIONS`] | event | actors → learner (data, hello) | — |
//! | [`WEIGHTS`] | pub/sub, latest only | learner → actors | `WeightsHeader` + `[f32]` |
//! | [`WEIGHTS`] | event | learner → actors (new weights) | — |
//! | [`ACTOR_STATS`] | pub/sub, lossy | actors → learner, supervisor | `ActorStats` |
//! | [`LEARNER_STATS`] | pub/sub, lossy | learner → supervisor | `LearnerStats` |
//! | [`HEARTBEAT`] | pub/sub, lossy | everyone → learner, supervisor | `Control` |
//! | [`CONTROL`] | pub/sub, lossy | learner, supervisor → everyone | `Control` |

/// Prefix of every iceoryx2 service of a run: `piper/<run>/<service>`.
pub const SERVICE_PREFIX: &str = "piper";
/// Transitions, actors → learner (and its event service).
pub const TRANSITIONS: &str = "transitions";
/// Policy weights, learner → actors (and its event service).
pub const WEIGHTS: &str = "weights";
/// Actor progress records.
pub const ACTOR_STATS: &str = "actor_stats";
/// Learner progress records.
pub const LEARNER_STATS: &str = "learner_stats";
/// Heartbeats of every process.
pub const HEARTBEAT: &str = "heartbeat";
/// Commands (shutdown) to every process.
pub const CONTROL: &str = "control";
/// Every service leaf name of a run.
pub const ALL_SERVICES: [&str; 6] = [
    TRANSITIONS,
    WEIGHTS,
    ACTOR_STATS,
    LEARNER_STATS,
    HEARTBEAT,
    CONTROL,
];
/// Longest accepted run name (iceoryx2 service names are at most 255 bytes).
pub const MAX_RUN_NAME: usize = 128;

/// Why a run name cannot be used.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum RunNameError {
    /// Empty.
    #[error("run name is empty")]
    Empty,
    /// Longer than [`MAX_RUN_NAME`].
    #[error("run name is {0} bytes, at most {MAX_RUN_NAME} allowed")]
    TooLong(usize),
    /// A character other than ASCII letters, digits, `-`, `_` and `.`.
    #[error("run name {name:?} contains {bad:?}; use ASCII letters, digits, '-', '_' or '.'")]
    BadChar {
        /// The name.
        name: String,
        /// The first bad character.
        bad: char,
    },
}

/// Checks that `run` can be a path segment of a service name.
pub fn validate_run_name(run: &str) -> Result<(), RunNameError> {
    if run.is_empty() {
        return Err(RunNameError::Empty);
    }
    if run.len() > MAX_RUN_NAME {
        return Err(RunNameError::TooLong(run.len()));
    }
    if let Some(bad) = run
        .chars()
        .find(|c| !(c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.')))
    {
        return Err(RunNameError::BadChar {
            name: run.to_string(),
            bad,
        });
    }
    Ok(())
}

/// The service name of `service` in run `run`, e.g. `piper/exp1/transitions`.
pub fn service_name(run: &str, service: &str) -> String {
    format!("{SERVICE_PREFIX}/{run}/{service}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn service_names_are_namespaced_by_run() {
        assert_eq!(service_name("a", WEIGHTS), "piper/a/weights");
        assert_ne!(service_name("a", WEIGHTS), service_name("b", WEIGHTS));
        let names: std::collections::HashSet<_> = ALL_SERVICES.iter().collect();
        assert_eq!(names.len(), ALL_SERVICES.len());
    }

    #[test]
    fn run_names_are_checked() {
        assert_eq!(validate_run_name("exp-1_a.b"), Ok(()));
        assert_eq!(validate_run_name(""), Err(RunNameError::Empty));
        assert!(matches!(
            validate_run_name("a/b"),
            Err(RunNameError::BadChar { bad: '/', .. })
        ));
        assert!(matches!(
            validate_run_name("a b"),
            Err(RunNameError::BadChar { .. })
        ));
        assert_eq!(
            validate_run_name(&"x".repeat(MAX_RUN_NAME + 1)),
            Err(RunNameError::TooLong(MAX_RUN_NAME + 1))
        );
    }
}
