//! The distributed mode: one learner process and N actor processes of a run
//! exchanging transitions, weights, stats and control records over iceoryx2
//! shared memory (`piper_protocol::ipc`, services `piper/<run>/…`).
//!
//! - [`learner`]: `piper learner`, an iceoryx2 thread (WaitSet) feeding the
//!   training thread through a channel.
//! - [`actor`]: `piper actor`, an [`piper_actor::worker::ActorWorker`]
//!   publishing every transition as it happens.
//! - [`launcher`]: `piper train --actors N`, which starts and supervises both.
//! - [`relay`]: `piper relay`, which carries a run's records between hosts
//!   over zenoh (actors on other hosts).
//!
//! Every process of a run must use the same run name, the same
//! `config.toml` and the same [`ipc_config`] (the process that creates a
//! service fixes its limits).
//!
//! # Flow control
//!
//! Off-policy learners keep the configured update-to-data ratio: the training
//! thread ingests a transition only when no update is owed
//! ([`piper_learner::learner::Learner::updates_due`]). The iceoryx2 thread
//! drains the transition queues only while fewer than [`BACKLOG`]
//! transitions wait undigested, and then drains every queue completely, in
//! a round robin over the actors
//! ([`piper_protocol::ipc::TransitionSubscriber::drain`]: iceoryx2 itself
//! serves the first connected publisher that has data). Each actor's queue holds
//! [`TRANSITION_QUEUE`] records; when it is full the actor blocks in `send`
//! (lossless backpressure; after [`BACKPRESSURE_TIMEOUT`] it checks that the
//! learner is alive and sends again, which covers the learner's pauses for
//! evaluations and checkpoints) until the learner catches up. The policy
//! lag is therefore bounded by about `2 × (BACKLOG + actors ×
//! TRANSITION_QUEUE)` updates (a record waits in its queue, then behind the
//! ones drained with it): about 190 with two actors.

pub mod actor;
pub mod launcher;
pub mod learner;
pub mod relay;

use anyhow::{Context, Result, anyhow, bail};
use piper_actor::env::fetch::{EnvConfig, FetchEnv};
use piper_learner::config::TrainConfig;
use piper_learner::learner::EnvDims;
use piper_protocol::ipc::IpcConfig;
use piper_protocol::policy::{self, PolicySpec};
use piper_protocol::service::{MAX_RUN_NAME, validate_run_name};
use std::path::Path;
use std::time::Duration;

/// Records each actor's transition queue holds (per learner subscriber).
pub const TRANSITION_QUEUE: usize = 32;
/// The learner's iceoryx2 thread drains the actors' queues only while
/// fewer transitions than this wait for the training thread.
pub const BACKLOG: usize = 32;
/// How often the learner and every actor publish a heartbeat.
pub const HEARTBEAT_EVERY: Duration = Duration::from_secs(1);
/// How long an actor's transition send blocks on a full queue before it
/// gives up and checks the learner's heartbeat: then it sends the record
/// again (the learner is alive but busy: evaluating, checkpointing) or stops
/// (the learner is gone).
pub const BACKPRESSURE_TIMEOUT: Duration = Duration::from_secs(2);

/// The iceoryx2 settings of every PIPER process of a distributed run.
pub fn ipc_config() -> IpcConfig {
    IpcConfig {
        transition_buffer: TRANSITION_QUEUE,
        notify_every: 8,
        backpressure_timeout: BACKPRESSURE_TIMEOUT,
        ..IpcConfig::default()
    }
}

/// Reads and checks a run's resolved `config.toml`.
pub fn read_config(path: &Path) -> Result<TrainConfig> {
    let text = std::fs::read_to_string(path).with_context(|| format!("read {}", path.display()))?;
    Ok(TrainConfig::from_toml(&text, &path.display().to_string())?)
}

/// Checks a run name (it becomes part of every service name).
pub fn check_run_name(run: &str) -> Result<()> {
    validate_run_name(run).map_err(|e| anyhow!("--run: {e}"))
}

/// The dimensions of `env`'s task (builds one environment to read them).
pub fn env_dims(env: &EnvConfig) -> Result<EnvDims> {
    let probe = FetchEnv::new(env).context("build the environment")?;
    let p = probe.params();
    Ok(EnvDims {
        obs_dim: p.obs_dim,
        action_dim: probe.action_dim(),
        max_episode_steps: p.max_episode_steps,
        free_dofs: p.free_dofs(),
    })
}

/// The policy layout the learner of `cfg` broadcasts: the same as
/// [`piper_learner::learner::Learner::policy_spec`] (tested), computed
/// without building networks.
pub fn policy_spec(cfg: &TrainConfig, dims: EnvDims) -> PolicySpec {
    PolicySpec {
        kind: cfg.run.algo.policy_kind(),
        input_dim: policy::input_dim(dims.obs_dim, cfg.net.goal_error),
        goal_error: cfg.net.goal_error,
        hidden: cfg.net.actor_hidden.clone(),
        action_dim: dims.action_dim,
        obs_clip: if cfg.net.normalize {
            cfg.net.obs_clip
        } else {
            f32::MAX
        },
    }
}

/// A run name unique to this launch: the run directory's name (characters
/// a service name cannot hold replaced by `_`) and the launcher's pid, so two
/// runs never share services.
pub fn default_run_name(out: &Path) -> String {
    let base: String = out
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "run".into())
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.') {
                c
            } else {
                '_'
            }
        })
        .take(MAX_RUN_NAME - 12)
        .collect();
    let base = if base.is_empty() { "run".into() } else { base };
    format!("{base}-{}", std::process::id())
}

/// Actor processes by default: one per core but one (for the learner), at least one.
pub fn default_actors() -> usize {
    std::thread::available_parallelism()
        .map_or(2, |n| n.get())
        .saturating_sub(1)
        .max(1)
}

/// A duration in seconds from a command-line value.
pub fn seconds(name: &str, s: f64) -> Result<Duration> {
    if !(s.is_finite() && s > 0.0) {
        bail!("{name}: {s} is not a positive number of seconds");
    }
    Ok(Duration::from_secs_f64(s))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::train::run_loop::{env_config, new_learner};
    use piper_learner::config::Algo;

    #[test]
    fn policy_spec_matches_the_learners() {
        for algo in Algo::ALL {
            for (normalize, goal_error) in [(true, false), (false, false), (true, true)] {
                let mut cfg = TrainConfig::default();
                cfg.run.algo = algo;
                cfg.net.normalize = normalize;
                cfg.net.goal_error = goal_error;
                cfg.off_policy.buffer_size = 1000;
                let env = env_config(&cfg).expect("env");
                let (learner, dims) = new_learner(&cfg, &env).expect("learner");
                assert_eq!(env_dims(&env).expect("dims"), dims);
                assert_eq!(policy_spec(&cfg, dims), learner.policy_spec(), "{algo}");
            }
        }
    }

    #[test]
    fn default_run_names_are_valid_and_distinct_per_directory() {
        let a = default_run_name(Path::new("runs/FetchReach-v4-sac-0"));
        assert!(a.starts_with("FetchReach-v4-sac-0-"), "{a}");
        check_run_name(&a).expect("valid");
        let b = default_run_name(Path::new("/tmp/my run/é x"));
        check_run_name(&b).expect("sanitised");
        assert_ne!(a, b);
        check_run_name(&default_run_name(Path::new("/"))).expect("root");
        check_run_name(&default_run_name(Path::new(&"x".repeat(300)))).expect("long");
    }
}
