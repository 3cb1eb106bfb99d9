//! Periodic progress records: each actor publishes an [`ActorStats`] every
//! few seconds, the learner a [`LearnerStats`]. Plain `#[repr(C)]` data with
//! cumulative counters (a reader computes rates over any window it likes)
//! plus the sender's own recent rate.

use crate::record::{RecordError, check_rate, check_version};

/// Layout version of [`ActorStats`] and [`LearnerStats`]: bump whenever a field changes.
pub const STATS_LAYOUT_VERSION: u32 = 3;

/// Progress of one actor process (all counters cumulative since its start).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ActorStats {
    /// [`STATS_LAYOUT_VERSION`] of the writer.
    pub layout_version: u32,
    /// Actor id within the run.
    pub actor: u32,
    /// Operating-system process id.
    pub pid: u32,
    /// Environments stepped by this actor.
    pub n_envs: u32,
    /// The host the actor runs on: 0 the learner's, N for the actor host of
    /// `piper relay --host N` (which sets it when it forwards the record).
    pub host: u32,
    /// Padding (zero).
    pub _pad: u32,
    /// Environment steps.
    pub env_steps: u64,
    /// Finished episodes.
    pub episodes: u64,
    /// Finished episodes that ended in success.
    pub successes: u64,
    /// Recent environment steps per second.
    pub steps_per_s: f64,
    /// Policy version currently acting.
    pub policy_version: u64,
    /// Weights messages rejected by validation.
    pub rejected_weights: u64,
    /// Transitions that reached no learner (`send` delivered to 0).
    pub undelivered: u64,
    /// Sends that waited the whole backpressure timeout on the learner's
    /// full queue: expected flow control while the learner evaluates or
    /// catches up (those records are sent again), a fault only if it grows
    /// while the learner is idle.
    pub backpressure_waits: u64,
    /// When the actor started (Unix ns).
    pub start_unix_ns: u64,
    /// When this record was written (Unix ns).
    pub unix_ns: u64,
}

/// Progress of the learner (all counters cumulative since its start).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LearnerStats {
    /// [`STATS_LAYOUT_VERSION`] of the writer.
    pub layout_version: u32,
    /// Operating-system process id.
    pub pid: u32,
    /// Gradient updates.
    pub updates: u64,
    /// Transitions accepted from actors.
    pub transitions: u64,
    /// Transitions rejected by validation.
    pub rejected_transitions: u64,
    /// Transitions currently in the replay buffer.
    pub replay_len: u64,
    /// Recent updates per second.
    pub updates_per_s: f64,
    /// Recent accepted transitions per second.
    pub transitions_per_s: f64,
    /// Last broadcast policy version.
    pub policy_version: u64,
    /// When the learner started (Unix ns).
    pub start_unix_ns: u64,
    /// When this record was written (Unix ns).
    pub unix_ns: u64,
}

impl ActorStats {
    /// An all-zero record of the current layout for `actor`.
    pub fn new(actor: u32) -> ActorStats {
        ActorStats {
            layout_version: STATS_LAYOUT_VERSION,
            actor,
            pid: std::process::id(),
            ..ActorStats::default()
        }
    }

    /// Checks the layout version and that the rate is a finite non-negative number.
    pub fn validate(&self) -> Result<(), RecordError> {
        check_version("ActorStats", STATS_LAYOUT_VERSION, self.layout_version)?;
        check_rate("ActorStats", "steps_per_s", self.steps_per_s)
    }
}

impl LearnerStats {
    /// An all-zero record of the current layout.
    pub fn new() -> LearnerStats {
        LearnerStats {
            layout_version: STATS_LAYOUT_VERSION,
            pid: std::process::id(),
            ..LearnerStats::default()
        }
    }

    /// Checks the layout version and that the rates are finite non-negative numbers.
    pub fn validate(&self) -> Result<(), RecordError> {
        check_version("LearnerStats", STATS_LAYOUT_VERSION, self.layout_version)?;
        check_rate("LearnerStats", "updates_per_s", self.updates_per_s)?;
        check_rate("LearnerStats", "transitions_per_s", self.transitions_per_s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_are_fixed() {
        assert_eq!(std::mem::size_of::<ActorStats>(), 104);
        assert_eq!(std::mem::size_of::<LearnerStats>(), 80);
    }

    #[test]
    fn validation() {
        let mut a = ActorStats::new(3);
        assert_eq!(a.pid, std::process::id());
        assert_eq!(a.validate(), Ok(()));
        a.steps_per_s = f64::NAN;
        assert!(matches!(
            a.validate(),
            Err(RecordError::BadValue {
                field: "steps_per_s",
                ..
            })
        ));
        let mut l = LearnerStats::new();
        assert_eq!(l.validate(), Ok(()));
        l.transitions_per_s = -1.0;
        assert!(l.validate().is_err());
        l = LearnerStats::default();
        assert!(matches!(
            l.validate(),
            Err(RecordError::Version { got: 0, .. })
        ));
    }
}
