//! The in-process transport of the [`RunLoop`]: one actor thread (K
//! environments) beside the learner on the calling thread, exchanging the
//! same [`Transition`] records and flat weights the distributed mode sends
//! over iceoryx2.
//!
//! Off-policy rounds are pipelined with a policy lag of one round: the actor
//! steps round i+1 with the weights published after round i was ingested,
//! while the learner runs the updates round i made due. PPO rounds are
//! synchronous (collect a rollout, train, publish). Both orders are fixed,
//! so a run is deterministic for a given seed and build.
//!
//! Between rounds the actor is idle; a checkpoint is taken only when every
//! environment is at an episode boundary, so the actor's state is its
//! episode counters and generator.

use super::metrics::Summary;
use super::run_loop::{RunLoop, RunState, Transport};
use anyhow::{Context, Result, anyhow, bail};
use piper_actor::worker::{ActorWorker, WorkerConfig, WorkerState, WorkerStats};
use piper_learner::config::TrainConfig;
use piper_protocol::policy::PolicySpec;
use piper_protocol::transition::Transition;
use std::path::Path;
use std::sync::Arc;
use std::sync::mpsc;

/// Runs `cfg` in this process into `out` (with `resume`: from its checkpoint).
pub fn train(cfg: TrainConfig, out: &Path, resume: bool) -> Result<Summary> {
    // The actor thread steps one round, then waits for the learner.
    let threads = piper_learner::threads::init(piper_learner::threads::resolve(&cfg));
    tracing::info!(threads, "learner matrix-product threads");
    let mut run = RunLoop::open(cfg, out, resume, 1)?;
    let mut transport = InProcess::new(&mut run)?;
    run.run(&mut transport)
}

enum ToActor {
    Step(Option<(u32, Arc<Vec<f32>>)>),
    State,
    Restore(Box<WorkerState>),
    Stop,
}

enum FromActor {
    /// A round's transitions, the counters, and whether every environment
    /// is now at an episode boundary.
    Steps(Vec<Transition>, WorkerStats, bool),
    State(Box<WorkerState>),
    Error(String),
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
                    Ok(()) => {
                        FromActor::Steps(out, worker.stats().clone(), worker.at_episode_boundary())
                    }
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

/// The actor thread of an in-process run.
pub struct InProcess {
    tx: mpsc::Sender<ToActor>,
    rx: mpsc::Receiver<FromActor>,
    handle: Option<std::thread::JoinHandle<()>>,
    /// The actor's counters, now and at the last evaluation.
    stats: WorkerStats,
    stats_at_eval: WorkerStats,
    /// Every environment is at an episode boundary.
    at_boundary: bool,
}

impl InProcess {
    /// Starts the actor thread for `run` (restoring the actor's state from
    /// the checkpoint `run` resumed, if any).
    pub fn new(run: &mut RunLoop) -> Result<InProcess> {
        let cfg = run.cfg();
        let wcfg = WorkerConfig {
            actor: 0,
            n_envs: cfg.run.n_envs,
            env: run.env().clone(),
            seed: cfg.run.seed,
            action_noise: cfg.td3.action_noise,
            random_eps: cfg.off_policy.random_eps,
            demo_share: cfg.off_policy.demo_share,
            grasped_share: cfg.off_policy.grasped_share,
        };
        let (tx, arx) = mpsc::channel();
        let (atx, rx) = mpsc::channel();
        let spec = run.learner().policy_spec();
        let handle = std::thread::Builder::new()
            .name("actor-0".into())
            .spawn(move || actor_thread(wcfg, spec, arx, atx))
            .context("spawn the actor thread")?;
        let mut t = InProcess {
            tx,
            rx,
            handle: Some(handle),
            stats: WorkerStats::default(),
            stats_at_eval: WorkerStats::default(),
            at_boundary: true,
        };
        if let Some(w) = run.take_worker_state() {
            t.send(ToActor::Restore(Box::new(w)))?;
            t.recv_state()?;
        }
        Ok(t)
    }

    fn send(&self, cmd: ToActor) -> Result<()> {
        self.tx
            .send(cmd)
            .map_err(|_| anyhow!("the actor thread has stopped"))
    }

    fn recv(&mut self) -> Result<Vec<Transition>> {
        match self.rx.recv() {
            Ok(FromActor::Steps(ts, stats, at_boundary)) => {
                self.stats = stats;
                self.at_boundary = at_boundary;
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
}

impl Transport for InProcess {
    /// One round: every environment steps once. The round is ingested whole
    /// (`until` is met at round granularity).
    fn advance(&mut self, run: &mut RunLoop, _until: u64) -> Result<()> {
        // Quiescent point: the actor is idle (a checkpoint resumes here).
        let weights = if run.learner().warming_up() {
            None
        } else {
            let (v, w) = run.learner_mut().publish();
            Some((v, Arc::new(w)))
        };
        self.send(ToActor::Step(weights))?;
        let on_policy = run.learner().on_policy();
        if !on_policy {
            let due = run.learner().updates_due();
            run.train(due);
        }
        for t in self.recv()? {
            run.ingest(&t);
        }
        if on_policy {
            let due = run.learner().updates_due();
            run.train(due);
        }
        Ok(())
    }

    fn can_checkpoint(&self) -> bool {
        self.at_boundary
    }

    fn save(&mut self, state: &mut RunState) -> Result<()> {
        self.send(ToActor::State)?;
        state.worker = Some(self.recv_state()?);
        Ok(())
    }

    fn stop_reason(&self) -> Option<String> {
        crate::process::stop_requested().map(|sig| format!("signal {sig}"))
    }

    fn train_success(&mut self) -> Option<f64> {
        let episodes = self
            .stats
            .episodes
            .saturating_sub(self.stats_at_eval.episodes);
        let successes = self
            .stats
            .successes
            .saturating_sub(self.stats_at_eval.successes);
        self.stats_at_eval = self.stats.clone();
        Some(successes as f64 / episodes.max(1) as f64)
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
