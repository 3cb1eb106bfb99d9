//! The in-process trainer: one actor thread (K environments) and the learner
//! on the calling thread, exchanging the same [`Transition`] records and
//! flat weights the distributed mode sends over iceoryx2.
//!
//! Off-policy rounds are pipelined with a policy lag of one round: the actor
//! steps round i+1 with the weights published after round i was ingested,
//! while the learner runs the updates round i made due. PPO rounds are
//! synchronous (collect a rollout, train, publish). Both orders are fixed,
//! so a run is deterministic for a given seed and build.
//!
//! Evaluation and checkpoints happen between rounds, when the actor is idle;
//! checkpoints only at episode boundaries, so the actor's state is its
//! episode counters and generator.

use super::checkpoint;
use super::metrics::{
    EvalPoint, Means, MetricsCsv, Summary, evaluate_policy, metric_columns, record_eval,
};
use anyhow::{Context, Result, anyhow, bail};
use piper_actor::env::control::ControlMode;
use piper_actor::env::fetch::{EnvConfig, FetchEnv, Preset};
use piper_actor::env::reward::compute_reward;
use piper_actor::env::task::TaskId;
use piper_actor::worker::{ActorWorker, WorkerConfig, WorkerState, WorkerStats};
use piper_learner::config::TrainConfig;
use piper_learner::learner::{EnvDims, Learner};
use piper_protocol::policy::PolicySpec;
use piper_protocol::transition::Transition;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::mpsc;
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
    let learner = Learner::new(cfg, dims, reward);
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

enum ToActor {
    Step(Option<(u32, Arc<Vec<f32>>)>),
    State,
    Restore(Box<WorkerState>),
    Stop,
}

enum FromActor {
    Steps(Vec<Transition>, WorkerStats),
    State(Box<WorkerState>),
    Error(String),
}

/// The trainer's own resumable state.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
struct TrainerState {
    env_steps: u64,
    wall_s: f64,
    next_eval: u64,
    next_checkpoint: u64,
    summary: Summary,
    worker: Option<WorkerState>,
}

fn actor_thread(
    cfg: WorkerConfig,
    spec: PolicySpec,
    rx: mpsc::Receiver<ToActor>,
    tx: mpsc::Sender<FromActor>,
) {
    let mut worker = match ActorWorker::new(cfg) {
        Ok(w) => w,
        Err(e) => {
            let _ = tx.send(FromActor::Error(format!("actor: {e}")));
            return;
        }
    };
    while let Ok(cmd) = rx.recv() {
        let reply = match cmd {
            ToActor::Step(weights) => {
                let res = weights
                    .map(|(v, w)| worker.set_policy(&spec, v, &w))
                    .transpose()
                    .map_err(|e| format!("actor: {e}"));
                let mut out = Vec::new();
                match res.and_then(|_| worker.step(&mut out).map_err(|e| format!("actor: {e}"))) {
                    Ok(()) => FromActor::Steps(out, worker.stats().clone()),
                    Err(e) => FromActor::Error(e),
                }
            }
            ToActor::State => FromActor::State(Box::new(worker.state())),
            ToActor::Restore(s) => match worker.restore(&s) {
                Ok(()) => FromActor::State(s),
                Err(e) => FromActor::Error(format!("actor restore: {e}")),
            },
            ToActor::Stop => return,
        };
        if tx.send(reply).is_err() {
            return;
        }
    }
}

/// A run in progress.
pub struct InProcess {
    cfg: TrainConfig,
    out: PathBuf,
    learner: Learner,
    eval_env: FetchEnv,
    tx: mpsc::Sender<ToActor>,
    rx: mpsc::Receiver<FromActor>,
    handle: Option<std::thread::JoinHandle<()>>,
    state: TrainerState,
    metrics: MetricsCsv,
    means: Means,
    started: Instant,
    /// The actor's counters, now and at the last evaluation.
    stats: WorkerStats,
    stats_at_eval: WorkerStats,
}

impl InProcess {
    /// Sets up a run writing into `out`; with `resume`, continues from
    /// `out/checkpoint`.
    pub fn new(cfg: TrainConfig, out: &Path, resume: bool) -> Result<InProcess> {
        let env = env_config(&cfg)?;
        let (mut learner, _) = new_learner(&cfg, &env)?;
        let mut state = TrainerState {
            next_eval: 0,
            next_checkpoint: cfg.run.checkpoint_every,
            ..TrainerState::default()
        };
        if resume {
            let ckpt = checkpoint::dir_to_load(out)
                .with_context(|| format!("--resume: {} holds no checkpoint", out.display()))?;
            learner
                .load(&ckpt)
                .with_context(|| format!("resume from {}", ckpt.display()))?;
            let path = ckpt.join("trainer.json");
            let text = std::fs::read_to_string(&path)
                .with_context(|| format!("read {}", path.display()))?;
            state =
                serde_json::from_str(&text).with_context(|| format!("parse {}", path.display()))?;
        }
        let (tx, arx) = mpsc::channel();
        let (atx, rx) = mpsc::channel();
        let wcfg = WorkerConfig {
            actor: 0,
            n_envs: cfg.run.n_envs,
            env: env.clone(),
            seed: cfg.run.seed,
            action_noise: cfg.td3.action_noise,
            random_eps: cfg.off_policy.random_eps,
            demo_share: cfg.off_policy.demo_share,
        };
        let aspec = learner.policy_spec();
        let handle = std::thread::Builder::new()
            .name("actor-0".into())
            .spawn(move || actor_thread(wcfg, aspec, arx, atx))
            .context("spawn the actor thread")?;
        let metrics =
            MetricsCsv::open(out, metric_columns(&cfg), resume.then_some(state.next_eval))?;
        let mut run = InProcess {
            eval_env: FetchEnv::new(&env).context("build the evaluation environment")?,
            cfg,
            out: out.to_path_buf(),
            learner,
            tx,
            rx,
            handle: Some(handle),
            state,
            metrics,
            means: Means::default(),
            started: Instant::now(),
            stats: WorkerStats::default(),
            stats_at_eval: WorkerStats::default(),
        };
        if let Some(w) = run.state.worker.take() {
            run.send(ToActor::Restore(Box::new(w)))?;
            run.recv_state()?;
        }
        Ok(run)
    }

    fn send(&self, cmd: ToActor) -> Result<()> {
        self.tx
            .send(cmd)
            .map_err(|_| anyhow!("the actor thread has stopped"))
    }

    fn recv(&mut self) -> Result<Vec<Transition>> {
        match self.rx.recv() {
            Ok(FromActor::Steps(ts, stats)) => {
                self.stats = stats;
                Ok(ts)
            }
            Ok(FromActor::Error(e)) => bail!("{e}"),
            Ok(FromActor::State(_)) => bail!("actor thread: unexpected reply"),
            Err(_) => bail!("the actor thread has stopped"),
        }
    }

    fn recv_state(&mut self) -> Result<WorkerState> {
        match self.rx.recv() {
            Ok(FromActor::State(s)) => Ok(*s),
            Ok(FromActor::Error(e)) => bail!("{e}"),
            _ => bail!("the actor thread has stopped"),
        }
    }

    fn weights(&mut self) -> Option<(u32, Arc<Vec<f32>>)> {
        if self.learner.warming_up() {
            return None;
        }
        let (v, w) = self.learner.publish();
        Some((v, Arc::new(w)))
    }

    fn ingest(&mut self, ts: &[Transition]) {
        for t in ts {
            if let Err(e) = self.learner.ingest(t) {
                tracing::warn!(actor = t.actor, env = t.env, error = %e, "rejected transition");
            }
        }
        self.state.env_steps += ts.len() as u64;
    }

    fn train(&mut self) {
        let due = self.learner.updates_due();
        if let Some(mut l) = self.learner.train(due) {
            // λ·L_phys relative to the RL actor loss.
            if let (Some(p), Some(a)) = (
                l.get("lambda_l_phys"),
                l.get("actor_loss").or(l.get("policy_loss")),
            ) {
                l.push("phys_ratio", p / a.abs().max(1e-12));
            }
            self.means.add(&l.0);
        }
    }

    fn wall(&self) -> f64 {
        self.state.wall_s + self.started.elapsed().as_secs_f64()
    }

    fn eval_and_log(&mut self) -> Result<()> {
        let eval = evaluate_policy(
            &self.learner,
            &mut self.eval_env,
            self.cfg.run.eval_episodes,
        )?;
        let episodes = self
            .stats
            .episodes
            .saturating_sub(self.stats_at_eval.episodes);
        let successes = self
            .stats
            .successes
            .saturating_sub(self.stats_at_eval.successes);
        self.stats_at_eval = self.stats.clone();
        let c = self.learner.counters();
        let at = EvalPoint {
            env_steps: self.state.env_steps,
            wall_s: self.wall(),
            rejected: c.rejected_layout + c.rejected_nonfinite,
            total_steps: self.cfg.run.steps,
            train_success: Some(successes as f64 / episodes.max(1) as f64),
        };
        record_eval(
            at,
            eval,
            &self.learner,
            &mut self.metrics,
            &mut self.state.summary,
            &mut self.means,
        )
    }

    /// Saves a checkpoint (the actor must be idle and at an episode boundary).
    fn checkpoint(&mut self) -> Result<()> {
        self.send(ToActor::State)?;
        let worker = self.recv_state()?;
        let mut st = self.state.clone();
        st.wall_s = self.wall();
        st.worker = Some(worker);
        let dst = checkpoint::write(&self.out, &self.learner, &st)?;
        tracing::info!(env_steps = self.state.env_steps, dir = %dst.display(), "checkpoint");
        Ok(())
    }

    fn at_boundary(&self) -> bool {
        let ep = (self.eval_env.params().max_episode_steps * self.cfg.run.n_envs) as u64;
        self.state.env_steps.is_multiple_of(ep)
    }

    /// Runs until `run.steps` transitions (or `stop_at`, for tests) and
    /// writes the summary.
    pub fn run(&mut self, stop_at: Option<u64>) -> Result<Summary> {
        let total = stop_at
            .unwrap_or(self.cfg.run.steps)
            .min(self.cfg.run.steps);
        let on_policy = self.learner.on_policy();
        if self.state.env_steps == 0 {
            self.eval_and_log()?;
            self.state.next_eval = self.cfg.run.eval_every;
        }
        while self.state.env_steps < total {
            // SIGINT/SIGTERM: stop at the next episode boundary with a
            // checkpoint (`--resume` continues from it exactly).
            if let Some(sig) = crate::process::stop_requested()
                && self.at_boundary()
            {
                self.checkpoint()?;
                tracing::info!(
                    signal = sig,
                    env_steps = self.state.env_steps,
                    "stopped by a signal; `piper train --out DIR --resume` continues"
                );
                self.state.summary.env_steps = self.state.env_steps;
                return Ok(self.state.summary.clone());
            }
            // Quiescent point: the actor is idle (a checkpoint resumes here).
            let w = self.weights();
            self.send(ToActor::Step(w))?;
            if !on_policy {
                self.train();
            }
            let ts = self.recv()?;
            self.ingest(&ts);
            if on_policy {
                self.train();
            }
            if self.state.env_steps >= self.state.next_eval || self.state.env_steps >= total {
                self.eval_and_log()?;
                while self.state.next_eval <= self.state.env_steps {
                    self.state.next_eval += self.cfg.run.eval_every;
                }
            }
            let ck = self.cfg.run.checkpoint_every;
            if ck > 0 && self.state.env_steps >= self.state.next_checkpoint && self.at_boundary() {
                self.checkpoint()?;
                while self.state.next_checkpoint <= self.state.env_steps {
                    self.state.next_checkpoint += ck;
                }
            }
        }
        let c = self.learner.counters().clone();
        self.state.summary.env_steps = self.state.env_steps;
        self.state.summary.updates = c.updates;
        self.state.summary.rejected = c.rejected_layout + c.rejected_nonfinite;
        self.state.summary.wall_s = self.wall();
        if self.at_boundary() {
            self.checkpoint()?;
        }
        self.state.summary.write(&self.out)?;
        Ok(self.state.summary.clone())
    }
}

impl Drop for InProcess {
    fn drop(&mut self) {
        let _ = self.tx.send(ToActor::Stop);
        if let Some(h) = self.handle.take() {
            let _ = h.join();
        }
    }
}
