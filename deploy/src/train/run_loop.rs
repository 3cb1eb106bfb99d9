//! The run loop, one for both transports: run state, evaluation and
//! checkpoint timing, `metrics.csv`, `summary.json` and the checkpoint.
//!
//! A [`RunLoop`] owns the [`Learner`], the evaluation environment and what
//! `checkpoint/trainer.json` holds ([`RunState`]). How transitions reach the
//! learner is a [`Transport`]:
//!
//! - [`super::inproc::InProcess`]: one actor thread in this process, in
//!   lock-step rounds (deterministic for a seed and build);
//! - [`crate::distributed::learner`]'s iceoryx2 transport: actor processes
//!   publishing over shared memory.
//!
//! ```text
//! evaluate at 0
//! while env_steps < run.steps:
//!     stop requested (signal, supervisor) and a checkpoint possible → stop
//!     transport.advance(until = next evaluation / checkpoint / end)
//!     env_steps ≥ next evaluation → evaluate (100 episodes), a metrics.csv row
//!     env_steps ≥ next checkpoint and a checkpoint possible → checkpoint
//! summary, a final checkpoint, summary.json
//! ```
//!
//! Either transport resumes the other's checkpoint (the in-process actor's
//! state is then started afresh).

use super::checkpoint;
use super::metrics::{Means, MetricsCsv, Row, Summary, evaluate_policy, log_eval, metric_columns};
use anyhow::{Context, Result, anyhow, bail};
use piper_actor::env::PHYSICS_REVISION;
use piper_actor::env::control::ControlMode;
use piper_actor::env::fetch::{EnvConfig, FetchEnv, Preset};
use piper_actor::env::reward::compute_reward;
use piper_actor::env::task::TaskId;
use piper_actor::worker::WorkerState;
use piper_learner::algo::Losses;
use piper_learner::config::TrainConfig;
use piper_learner::learner::{EnvDims, Learner};
use piper_protocol::transition::Transition;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The environment of a configuration.
pub fn env_config(cfg: &TrainConfig) -> Result<EnvConfig> {
    let task: TaskId = cfg
        .run
        .task
        .parse()
        .map_err(|e| anyhow!("config run.task: {e:?}"))?;
    let preset: Preset = cfg
        .run
        .env_preset
        .parse()
        .map_err(|e: String| anyhow!("config run.env_preset: {e}"))?;
    Ok(EnvConfig {
        task,
        control: ControlMode::Cartesian,
        preset,
    })
}

/// A learner for `cfg` on `env`'s task (dimensions and reward function).
pub fn new_learner(cfg: &TrainConfig, env: &EnvConfig) -> Result<(Learner, EnvDims)> {
    let probe = FetchEnv::new(env).context("build the environment")?;
    let p = probe.params().clone();
    let dims = EnvDims {
        obs_dim: p.obs_dim,
        action_dim: probe.action_dim(),
        max_episode_steps: p.max_episode_steps,
        free_dofs: p.free_dofs(),
    };
    let (reward_type, threshold) = (p.reward_type, p.distance_threshold);
    let reward = Box::new(move |a: &[[f64; 3]], d: &[[f64; 3]], out: &mut [f32]| {
        compute_reward(a, d, reward_type, threshold, out)
    });
    let learner = Learner::new(cfg, dims, reward)?;
    if let Some(ph) = learner.physics() {
        let (pinn_every, penalty_every) = ph.cadence();
        tracing::info!(
            pinn_every,
            penalty_every,
            batch_rows = cfg.physics.batch_rows,
            "PIPER cadence (physics.pinn_every / penalty_every; default from the cost model)"
        );
    }
    Ok((learner, dims))
}

/// Fails if `out` already holds a run and this is not a resume.
pub fn check_fresh(out: &Path, resume: bool) -> Result<()> {
    if !resume && out.join("checkpoint").exists() {
        bail!(
            "{} already holds a run; pass --resume to continue it or choose another --out",
            out.display()
        );
    }
    Ok(())
}

/// Refuses to resume a checkpoint (`path`) trained on other env physics
/// than this binary's; one that recorded none (it predates the record) is
/// resumed with a warning.
fn check_physics_revision(recorded: Option<u32>, path: &Path) -> Result<()> {
    match recorded {
        Some(r) if r == PHYSICS_REVISION => Ok(()),
        Some(r) => bail!(
            "--resume: {} was trained on env physics revision {r}, this binary simulates \
             revision {PHYSICS_REVISION} (piper_actor::env::PHYSICS_REVISION): resume it with \
             the binary it was started with, or start a new run",
            path.display()
        ),
        None => {
            tracing::warn!(
                checkpoint = %path.display(),
                revision = PHYSICS_REVISION,
                "--resume: the checkpoint records no env physics revision (it predates the \
                 record); resuming under this binary's revision"
            );
            Ok(())
        }
    }
}

/// What `checkpoint/trainer.json` holds: the run loop's state.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct RunState {
    /// Transitions ingested.
    pub env_steps: u64,
    /// Wall time of the earlier segments of the run (s).
    pub wall_s: f64,
    /// Env steps of the next evaluation.
    pub next_eval: u64,
    /// Env steps of the next checkpoint.
    pub next_checkpoint: u64,
    /// The summary so far.
    pub summary: Summary,
    /// The in-process actor's state (none in a distributed run).
    pub worker: Option<WorkerState>,
    /// Transitions the transport rejected before they reached the learner.
    #[serde(default)]
    pub rejected_transport: u64,
}

/// How transitions reach the learner of a [`RunLoop`].
pub trait Transport {
    /// Called once before the first [`Transport::advance`] (the first
    /// weights broadcast).
    fn start(&mut self, _run: &mut RunLoop) -> Result<()> {
        Ok(())
    }

    /// Brings in transitions ([`RunLoop::ingest`]) and trains
    /// ([`RunLoop::train`]); ingests no further than `until` env steps where
    /// the transport can stop exactly, and returns after a bounded wait.
    fn advance(&mut self, run: &mut RunLoop, until: u64) -> Result<()>;

    /// A checkpoint taken now resumes exactly (the in-process actor: at an
    /// episode boundary).
    fn can_checkpoint(&self) -> bool {
        true
    }

    /// Adds the transport's part to a checkpoint's state.
    fn save(&mut self, _state: &mut RunState) -> Result<()> {
        Ok(())
    }

    /// Why the run must stop early (signal, supervisor), if it must.
    fn stop_reason(&self) -> Option<String>;

    /// Success of the training episodes since the last call, if known.
    fn train_success(&mut self) -> Option<f64> {
        None
    }

    /// Transitions rejected before they reached the learner (whole run).
    fn rejected(&self) -> u64 {
        0
    }

    /// Called after every step of the loop (live stats).
    fn tick(&mut self, _run: &RunLoop) {}

    /// Adds the transport's part to the summary at the end of the run.
    fn finish(&mut self, _run: &RunLoop, _summary: &mut Summary) {}
}

/// A run in progress: learner, evaluation, run state and run directory.
pub struct RunLoop {
    cfg: TrainConfig,
    out: PathBuf,
    learner: Learner,
    dims: EnvDims,
    env: EnvConfig,
    eval_env: FetchEnv,
    state: RunState,
    metrics: MetricsCsv,
    means: Means,
    started: Instant,
    /// Env steps of the last checkpoint this process wrote.
    checkpointed_at: Option<u64>,
}

impl RunLoop {
    /// Sets up a run of `cfg` writing into `out`, for `actors` actors of
    /// `run.n_envs` environments each; with `resume`, continues from
    /// `out/checkpoint` (or `checkpoint.old` if a crash hit the swap).
    pub fn open(cfg: TrainConfig, out: &Path, resume: bool, actors: usize) -> Result<RunLoop> {
        check_fresh(out, resume)?;
        std::fs::create_dir_all(out).with_context(|| format!("create {}", out.display()))?;
        let env = env_config(&cfg)?;
        // PPO: one rollout spans every actor's environments.
        let mut lcfg = cfg.clone();
        lcfg.run.n_envs = cfg.run.n_envs * actors.max(1);
        let (mut learner, dims) = new_learner(&lcfg, &env)?;
        let state = if resume {
            let Some(dir) = checkpoint::dir_to_load(out) else {
                bail!(
                    "--resume: {} holds no checkpoint (the first one is written after run.checkpoint_every env steps)",
                    out.display()
                );
            };
            learner
                .load(&dir)
                .with_context(|| format!("resume from {}", dir.display()))?;
            let path = dir.join("trainer.json");
            let text = std::fs::read_to_string(&path)
                .with_context(|| format!("read {}", path.display()))?;
            let state: RunState =
                serde_json::from_str(&text).with_context(|| format!("parse {}", path.display()))?;
            check_physics_revision(state.summary.env_physics, &path)?;
            state
        } else {
            let mut state = RunState {
                next_checkpoint: cfg.run.checkpoint_every,
                ..RunState::default()
            };
            state.summary.env_physics = Some(PHYSICS_REVISION);
            state
        };
        let metrics =
            MetricsCsv::open(out, metric_columns(&cfg), resume.then_some(state.next_eval))?;
        Ok(RunLoop {
            eval_env: FetchEnv::new(&env).context("build the evaluation environment")?,
            env,
            cfg,
            out: out.to_path_buf(),
            learner,
            dims,
            state,
            metrics,
            means: Means::default(),
            started: Instant::now(),
            checkpointed_at: None,
        })
    }

    /// The run's configuration.
    pub fn cfg(&self) -> &TrainConfig {
        &self.cfg
    }

    /// The environment every actor of the run steps.
    pub fn env(&self) -> &EnvConfig {
        &self.env
    }

    /// Observation and action sizes of the task.
    pub fn dims(&self) -> EnvDims {
        self.dims
    }

    /// The learner.
    pub fn learner(&self) -> &Learner {
        &self.learner
    }

    /// The learner, mutably (weights to publish).
    pub fn learner_mut(&mut self) -> &mut Learner {
        &mut self.learner
    }

    /// The run state (as the last checkpoint or resume left it, plus progress).
    pub fn state(&self) -> &RunState {
        &self.state
    }

    /// The in-process actor's state of the checkpoint resumed from, once.
    pub fn take_worker_state(&mut self) -> Option<WorkerState> {
        self.state.worker.take()
    }

    /// Transitions ingested.
    pub fn env_steps(&self) -> u64 {
        self.state.env_steps
    }

    /// Wall time of the run (s, over resumed segments).
    pub fn wall(&self) -> f64 {
        self.state.wall_s + self.started.elapsed().as_secs_f64()
    }

    /// Ingests one transition; false (and a warning) if the learner rejects it.
    pub fn ingest(&mut self, t: &Transition) -> bool {
        match self.learner.ingest(t) {
            Ok(()) => {
                self.state.env_steps += 1;
                true
            }
            Err(e) => {
                tracing::warn!(actor = t.actor, env = t.env, error = %e, "rejected transition");
                false
            }
        }
    }

    /// Runs up to `n` updates; their losses (with `phys_ratio`, λ·L_phys
    /// relative to the RL actor loss) go into the evaluation's means and are
    /// returned.
    pub fn train(&mut self, n: u64) -> Option<Losses> {
        let mut l = self.learner.train(n)?;
        if let (Some(p), Some(a)) = (
            l.get("lambda_l_phys"),
            l.get("actor_loss").or(l.get("policy_loss")),
        ) {
            l.push("phys_ratio", p / a.abs().max(1e-12));
        }
        self.means.add(&l.0);
        Some(l)
    }

    /// Transitions rejected so far: by the learner (layout, non-finite) and
    /// by the transport `t`.
    pub fn rejected(&self, t: &dyn Transport) -> u64 {
        let c = self.learner.counters();
        c.rejected_layout + c.rejected_nonfinite + t.rejected()
    }

    /// The deterministic evaluation: a metrics.csv row, the summary, the
    /// tracing line.
    fn evaluate(&mut self, t: &mut dyn Transport) -> Result<()> {
        let eval = evaluate_policy(
            &self.learner,
            &mut self.eval_env,
            self.cfg.run.eval_episodes,
        )?;
        let train_success = t.train_success();
        let c = self.learner.counters();
        self.means.add(&[
            ("rejected", self.rejected(t) as f32),
            ("policy_version", c.policy_version as f32),
        ]);
        let row = Row {
            env_steps: self.state.env_steps,
            updates: c.updates,
            wall_s: self.wall(),
            eval,
            replay_size: self.learner.replay_len(),
        };
        self.metrics.write(&row, &self.means)?;
        self.state.summary.observe(row.env_steps, &eval);
        log_eval(&row, self.cfg.run.steps, &self.means, train_success);
        self.means.clear();
        Ok(())
    }

    fn checkpoint(&mut self, t: &mut dyn Transport) -> Result<()> {
        let mut st = self.state.clone();
        st.wall_s = self.wall();
        st.rejected_transport = t.rejected();
        st.summary.rejected = self.rejected(t);
        t.save(&mut st)?;
        let dir = checkpoint::write(&self.out, &self.learner, &st)?;
        self.checkpointed_at = Some(self.state.env_steps);
        tracing::info!(env_steps = self.state.env_steps, dir = %dir.display(), "checkpoint");
        Ok(())
    }

    /// Runs until `run.steps` transitions (or an early stop) with transitions
    /// from `t`; writes the final checkpoint and `summary.json`.
    pub fn run(&mut self, t: &mut dyn Transport) -> Result<Summary> {
        let total = self.cfg.run.steps;
        let (eval_every, ck) = (self.cfg.run.eval_every, self.cfg.run.checkpoint_every);
        if self.state.env_steps == 0 {
            self.evaluate(t)?;
            self.state.next_eval = eval_every;
        }
        t.start(self)?;
        let mut stop = None;
        while self.state.env_steps < total {
            if let Some(reason) = t.stop_reason()
                && t.can_checkpoint()
            {
                stop = Some(reason);
                break;
            }
            let mut until = total.min(self.state.next_eval);
            if ck > 0 {
                until = until.min(self.state.next_checkpoint);
            }
            t.advance(self, until)?;
            if self.state.env_steps >= self.state.next_eval || self.state.env_steps >= total {
                self.evaluate(t)?;
                while self.state.next_eval <= self.state.env_steps {
                    self.state.next_eval += eval_every;
                }
            }
            if ck > 0 && self.state.env_steps >= self.state.next_checkpoint && t.can_checkpoint() {
                while self.state.next_checkpoint <= self.state.env_steps {
                    self.state.next_checkpoint += ck;
                }
                self.checkpoint(t)?;
            }
            t.tick(self);
        }
        if let Some(reason) = &stop {
            tracing::info!(
                env_steps = self.state.env_steps,
                "stopping early: {reason}; saving a checkpoint (`--resume` continues)"
            );
        }
        let mut summary = self.state.summary.clone();
        summary.env_steps = self.state.env_steps;
        summary.updates = self.learner.counters().updates;
        summary.wall_s = self.wall();
        summary.rejected = self.rejected(t);
        summary.interrupted = stop;
        t.finish(self, &mut summary);
        self.state.summary = summary;
        if self.checkpointed_at != Some(self.state.env_steps) {
            if t.can_checkpoint() {
                self.checkpoint(t)?;
            } else {
                tracing::warn!(
                    env_steps = self.state.env_steps,
                    "no final checkpoint: the run did not end at an episode boundary"
                );
            }
        }
        self.state.summary.write(&self.out)?;
        Ok(self.state.summary.clone())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_checkpoint_of_other_physics_is_not_resumed() {
        let path = Path::new("run/checkpoint/trainer.json");
        assert!(check_physics_revision(Some(PHYSICS_REVISION), path).is_ok());
        assert!(
            check_physics_revision(None, path).is_ok(),
            "unrecorded: a warning"
        );
        let e =
            check_physics_revision(Some(PHYSICS_REVISION + 1), path).expect_err("another revision");
        let msg = e.to_string();
        assert!(
            msg.contains("run/checkpoint/trainer.json") && msg.contains("revision"),
            "{msg}"
        );
    }
}
