//! `piper actor`: one actor process of a distributed run.
//!
//! K environments ([`ActorWorker`]) stepped with the newest policy the
//! learner broadcast; every transition is published as it happens, tagged
//! with the policy version that chose its action.
//!
//! - **Start**: says hello to the learner and sleeps on the weights event
//!   until the learner's first weights arrive (the handshake of
//!   `piper_protocol::ipc`: after it the learner is connected, so no record
//!   is lost). An off-policy learner that is still warming up broadcasts
//!   version 0, which means "act uniformly at random".
//! - **Weights**: a non-blocking check of the weights subscriber before every
//!   step (one shared-memory queue look when nothing is new). PPO actors stop
//!   after `ppo.n_steps` steps of a version and sleep on the weights event
//!   until the learner broadcasts the next one.
//! - **Control**: every ~20 ms it polls the control service (a `Shutdown` from
//!   the learner or the supervisor ends the process cleanly, exit 0) and
//!   SIGINT/SIGTERM (caught by iceoryx2, same clean exit); it publishes a
//!   heartbeat every second and [`ActorStats`] every `--stats-every` seconds.
//! - **Learner loss**: no learner heartbeat for `--learner-timeout` seconds,
//!   or no learner to reconnect to after a send reached nobody, ends the
//!   process with an error (non-zero exit) naming the run.

use super::{check_run_name, env_dims, ipc_config, policy_spec, read_config, seconds};
use crate::train::run_loop::env_config;
use anyhow::{Context, Result, anyhow, bail};
use piper_actor::worker::{ActorWorker, WorkerConfig, WorkerState, WorkerStats, actor_seed};
use piper_protocol::control::{Command, Control, SenderKind};
use piper_protocol::ipc::{
    ActorStatsPublisher, ControlPublisher, ControlSubscriber, IpcError, PiperNode,
    TransitionPublisher, WeightsSubscriber, WeightsUpdate,
};
use piper_protocol::policy::PolicySpec;
use piper_protocol::record::unix_time_ns;
use piper_protocol::stats::ActorStats;
use piper_protocol::transition::Transition;
use piper_protocol::weights::WeightsHeader;
use rand::SeedableRng;
use std::path::PathBuf;
use std::time::{Duration, Instant};

/// Housekeeping (control, signals, heartbeats, stats) runs at most this often.
const HOUSEKEEPING_EVERY: Duration = Duration::from_millis(20);
/// One sleep on the weights event while waiting for weights.
const WAIT_SLICE: Duration = Duration::from_millis(250);

/// Arguments of `piper actor`.
#[derive(clap::Args, Debug, Clone)]
pub struct ActorArgs {
    /// Run name (the learner's `--run`): services are `piper/<run>/…`.
    #[arg(long)]
    pub run: String,
    /// The run's resolved configuration (`RUN_DIR/config.toml`).
    #[arg(long)]
    pub config: PathBuf,
    /// This actor's id within the run (goes into every transition).
    #[arg(long, default_value_t = 0)]
    pub actor_id: u32,
    /// Environments stepped by this actor (default: the config's `run.n_envs`;
    /// PPO runs need every actor at the config's value).
    #[arg(long)]
    pub n_envs: Option<usize>,
    /// Restart count (the launcher sets it): shifts this actor's episode
    /// numbers and noise so a restarted actor neither repeats its episodes nor
    /// continues the dead one's half-finished episodes in the replay.
    #[arg(long, default_value_t = 0)]
    pub incarnation: u32,
    /// Exit with an error after this many seconds without a learner heartbeat.
    #[arg(long, default_value_t = 10.0)]
    pub learner_timeout: f64,
    /// At start, wait this many seconds for the learner's first weights.
    #[arg(long, default_value_t = 120.0)]
    pub connect_timeout: f64,
    /// Publish progress records every this many seconds.
    #[arg(long, default_value_t = 2.0)]
    pub stats_every: f64,
    /// Testing: besides the real transitions, publish this many malformed
    /// records (alternately a NaN observation and a wrong `obs_dim`).
    #[arg(long, default_value_t = 0, hide = true)]
    pub inject_bad: u64,
    /// Benchmarking the transport: after one real step, publish copies of
    /// its records (renumbered as consecutive 50-step episodes) as fast as
    /// the transport takes them, without stepping the environments.
    #[arg(long, hide = true)]
    pub synthetic: bool,
}

/// Why an actor stopped cleanly.
type Stop = &'static str;

/// Runs `piper actor`.
pub fn run(args: &ActorArgs) -> Result<()> {
    check_run_name(&args.run)?;
    let cfg = read_config(&args.config)?;
    let env = env_config(&cfg)?;
    let dims = env_dims(&env)?;
    let n_envs = args.n_envs.unwrap_or(cfg.run.n_envs);
    if n_envs == 0 {
        bail!("--n-envs must be at least 1");
    }
    let spec = policy_spec(&cfg, dims);
    let layout = WeightsHeader::for_spec(cfg.run.algo, &spec, 0)
        .map_err(|e| anyhow!("policy of {}: {e}", args.config.display()))?
        .layout_hash;
    let mut worker = ActorWorker::new(WorkerConfig {
        actor: args.actor_id,
        n_envs,
        env,
        seed: cfg.run.seed,
        action_noise: cfg.td3.action_noise,
        random_eps: cfg.off_policy.random_eps,
        demo_share: cfg.off_policy.demo_share,
        grasped_share: cfg.off_policy.grasped_share,
    })
    .with_context(|| format!("actor {}: build the environments", args.actor_id))?;
    if args.incarnation > 0 {
        let inc = u64::from(args.incarnation);
        worker
            .restore(&WorkerState {
                episodes: vec![inc << 32; n_envs],
                rng: rand_pcg::Pcg64::seed_from_u64(
                    actor_seed(cfg.run.seed, args.actor_id)
                        ^ inc.wrapping_mul(0x9E37_79B9_7F4A_7C15),
                ),
                stats: WorkerStats::default(),
            })
            .with_context(|| format!("actor {}: reset for incarnation {inc}", args.actor_id))?;
    }
    let node = PiperNode::new(
        &args.run,
        &format!("actor-{}", args.actor_id),
        &ipc_config(),
    )?;
    let ipc = |e: IpcError| anyhow!("actor {} on run '{}': {e}", args.actor_id, args.run);
    let mut actor = Actor {
        id: args.actor_id,
        run: args.run.clone(),
        n_envs,
        on_policy: cfg.run.algo == piper_learner::config::Algo::Ppo,
        rollout_steps: cfg.ppo.n_steps as u64,
        spec,
        worker,
        out: Vec::with_capacity(n_envs),
        flat: Vec::new(),
        transitions: TransitionPublisher::new(&node).map_err(ipc)?,
        weights: WeightsSubscriber::new(&node, Some(layout)).map_err(ipc)?,
        control: ControlSubscriber::control(&node).map_err(ipc)?,
        heartbeat: ControlPublisher::heartbeat(&node).map_err(ipc)?,
        stats: ActorStatsPublisher::actor_stats(&node).map_err(ipc)?,
        version: 0,
        steps_on_version: 0,
        learner_seen: Instant::now(),
        learner_timeout: seconds("--learner-timeout", args.learner_timeout)?,
        stats_every: seconds("--stats-every", args.stats_every)?,
        next_housekeeping: Instant::now(),
        next_heartbeat: Instant::now(),
        next_stats: Instant::now(),
        heartbeat_seq: 0,
        last_stats: (Instant::now(), 0),
        start_unix_ns: unix_time_ns(),
        inject_left: args.inject_bad,
        synthetic: args.synthetic.then(Vec::new),
        synthetic_steps: 0,
        node,
    };
    let connect = seconds("--connect-timeout", args.connect_timeout)?;
    let result = actor.run(connect);
    let _ = actor.transitions.flush();
    let _ = actor.publish_stats();
    let stop = result?;
    let s = actor.worker.stats();
    tracing::info!(
        actor = actor.id,
        env_steps = s.steps,
        episodes = s.episodes,
        successes = s.successes,
        undelivered = actor.transitions.counts().undelivered,
        "actor stopped: {stop}"
    );
    Ok(())
}

struct Actor {
    id: u32,
    run: String,
    n_envs: usize,
    on_policy: bool,
    rollout_steps: u64,
    spec: PolicySpec,
    worker: ActorWorker,
    out: Vec<Transition>,
    flat: Vec<f32>,
    transitions: TransitionPublisher,
    weights: WeightsSubscriber,
    control: ControlSubscriber,
    heartbeat: ControlPublisher,
    stats: ActorStatsPublisher,
    /// The version of the newest weights received (0 before any, or an
    /// off-policy learner's warm-up marker).
    version: u32,
    /// Steps (of all envs at once) taken with `version`.
    steps_on_version: u64,
    learner_seen: Instant,
    learner_timeout: Duration,
    stats_every: Duration,
    next_housekeeping: Instant,
    next_heartbeat: Instant,
    next_stats: Instant,
    heartbeat_seq: u64,
    last_stats: (Instant, u64),
    start_unix_ns: u64,
    inject_left: u64,
    /// `--synthetic`: the records of the one real step, copied from then on.
    synthetic: Option<Vec<Transition>>,
    synthetic_steps: u64,
    node: PiperNode,
}

impl Actor {
    fn err(&self, e: impl std::fmt::Display) -> anyhow::Error {
        anyhow!("actor {} on run '{}': {e}", self.id, self.run)
    }

    fn run(&mut self, connect_timeout: Duration) -> Result<Stop> {
        // Installs iceoryx2's SIGINT/SIGTERM handlers (they latch a flag we poll).
        if self.node.termination_requested() {
            return Ok("termination signal");
        }
        tracing::info!(actor = self.id, run = %self.run, n_envs = self.n_envs, "actor waiting for the learner");
        if let Some(stop) = self.handshake(connect_timeout)? {
            return Ok(stop);
        }
        tracing::info!(
            actor = self.id,
            policy_version = self.version,
            random = !self.on_policy && self.version == 0,
            "actor connected to the learner"
        );
        loop {
            if let Some(stop) = self.housekeeping(true)? {
                return Ok(stop);
            }
            match self
                .weights
                .try_latest(&mut self.flat)
                .map_err(|e| self.err(e))?
            {
                WeightsUpdate::New(h) => self.install(&h)?,
                WeightsUpdate::Unchanged | WeightsUpdate::Rejected(_) => {}
            }
            if self.on_policy
                && self.steps_on_version >= self.rollout_steps
                && let Some(stop) = self.wait_for_next_version()?
            {
                return Ok(stop);
            }
            self.next_records()?;
            self.steps_on_version += 1;
            let out = std::mem::take(&mut self.out);
            for t in &out {
                if let Some(stop) = self.send(t)? {
                    return Ok(stop);
                }
                self.maybe_inject(t)?;
            }
            self.out = out;
            self.out.clear();
        }
    }

    /// Says hello until the learner's weights arrive (then it is connected).
    fn handshake(&mut self, timeout: Duration) -> Result<Option<Stop>> {
        let deadline = Instant::now() + timeout;
        loop {
            self.transitions.hello().map_err(|e| self.err(e))?;
            match self.weights.wait_latest(&mut self.flat, WAIT_SLICE) {
                Ok(WeightsUpdate::New(h)) => {
                    self.install(&h)?;
                    return Ok(None);
                }
                Ok(_) => {}
                Err(IpcError::Interrupted) => return Ok(Some("termination signal")),
                Err(e) => return Err(self.err(e)),
            }
            if let Some(stop) = self.housekeeping(false)? {
                return Ok(Some(stop));
            }
            if Instant::now() >= deadline {
                bail!(
                    "actor {}: no weights from a learner on run '{}' within {:.0} s; is `piper learner --run {}` running?",
                    self.id,
                    self.run,
                    timeout.as_secs_f64(),
                    self.run
                );
            }
        }
    }

    /// PPO: sleeps on the weights event until a version other than the
    /// current one arrives.
    fn wait_for_next_version(&mut self) -> Result<Option<Stop>> {
        let current = self.version;
        self.transitions.flush().map_err(|e| self.err(e))?;
        loop {
            match self.weights.wait_latest(&mut self.flat, WAIT_SLICE) {
                Ok(WeightsUpdate::New(h)) => self.install(&h)?,
                Ok(_) => {}
                Err(IpcError::Interrupted) => return Ok(Some("termination signal")),
                Err(e) => return Err(self.err(e)),
            }
            if self.version != current {
                return Ok(None);
            }
            if let Some(stop) = self.housekeeping(true)? {
                return Ok(Some(stop));
            }
        }
    }

    /// Takes validated weights (in `self.flat`) into use.
    fn install(&mut self, h: &WeightsHeader) -> Result<()> {
        let version = u32::try_from(h.policy_version)
            .map_err(|_| self.err(format!("policy version {} out of range", h.policy_version)))?;
        // Version 0 of an off-policy learner: still warming up, act at random.
        if self.on_policy || version > 0 {
            self.worker
                .set_policy(&self.spec, version, &self.flat)
                .map_err(|e| self.err(e))?;
        }
        if version != self.version {
            self.steps_on_version = 0;
            tracing::trace!(actor = self.id, policy_version = version, "new weights");
        }
        self.version = version;
        self.learner_seen = Instant::now();
        Ok(())
    }

    /// Publishes one transition, losslessly while the learner lives:
    ///
    /// - delivered: done;
    /// - given up after the backpressure timeout (the learner's queue stayed
    ///   full: it is evaluating, checkpointing, or gone): if the learner's
    ///   heartbeat is still fresh the record is sent again, otherwise the
    ///   actor stops with an error;
    /// - reached nobody (no learner connected): reconnect (handshake), resend.
    fn send(&mut self, t: &Transition) -> Result<Option<Stop>> {
        loop {
            let gave_up = self.transitions.counts().gave_up;
            if self.transitions.send(t).map_err(|e| self.err(e))? > 0 {
                return Ok(None);
            }
            if self.transitions.counts().gave_up > gave_up {
                if let Some(stop) = self.housekeeping(true)? {
                    return Ok(Some(stop));
                }
                continue;
            }
            tracing::warn!(
                actor = self.id,
                "a transition reached no learner; reconnecting"
            );
            let reconnected = self
                .handshake(self.learner_timeout)
                .map_err(|e| e.context("lost the learner"))?;
            if let Some(stop) = reconnected {
                return Ok(Some(stop));
            }
        }
    }

    /// The next step's records: the environments' (or, with `--synthetic`,
    /// copies of the first step's, renumbered).
    fn next_records(&mut self) -> Result<()> {
        let Some(template) = self.synthetic.as_mut() else {
            return self.worker.step(&mut self.out).map_err(|e| self.err(e));
        };
        if template.is_empty() {
            self.worker
                .step(template)
                .map_err(|e| anyhow!("actor {} on run '{}': {e}", self.id, self.run))?;
        }
        let k = self.synthetic_steps;
        self.synthetic_steps += 1;
        for t in template.iter() {
            let mut r = *t;
            r.episode = k / 50;
            r.step = (k % 50) as u32;
            r.truncated = u8::from(k % 50 == 49);
            r.policy_version = self.version;
            self.out.push(r);
        }
        Ok(())
    }

    fn maybe_inject(&mut self, t: &Transition) -> Result<()> {
        if self.inject_left == 0 {
            return Ok(());
        }
        let mut bad = *t;
        if self.inject_left.is_multiple_of(2) {
            bad.obs[0] = f32::NAN;
        } else {
            bad.obs_dim += 1;
        }
        self.inject_left -= 1;
        self.transitions.send(&bad).map_err(|e| self.err(e))?;
        Ok(())
    }

    /// Signals, control commands, learner liveness, heartbeats and stats
    /// (at most every [`HOUSEKEEPING_EVERY`]).
    fn housekeeping(&mut self, check_learner: bool) -> Result<Option<Stop>> {
        let now = Instant::now();
        if now < self.next_housekeeping {
            return Ok(None);
        }
        self.next_housekeeping = now + HOUSEKEEPING_EVERY;
        if self.node.termination_requested() {
            return Ok(Some("termination signal"));
        }
        let mut shutdown = None;
        let mut learner_alive = false;
        self.control
            .drain(|c| match (c.sender(), c.command()) {
                (_, Some(Command::Shutdown)) => {
                    shutdown = Some(match c.sender() {
                        Some(SenderKind::Learner) => "shutdown by the learner",
                        _ => "shutdown requested",
                    });
                }
                (Some(SenderKind::Learner), Some(Command::None)) => learner_alive = true,
                _ => {}
            })
            .map_err(|e| self.err(e))?;
        if let Some(stop) = shutdown {
            return Ok(Some(stop));
        }
        if learner_alive {
            self.learner_seen = now;
        }
        if check_learner && now.duration_since(self.learner_seen) > self.learner_timeout {
            bail!(
                "actor {}: no heartbeat from the learner of run '{}' for {:.0} s; the learner is gone",
                self.id,
                self.run,
                now.duration_since(self.learner_seen).as_secs_f64()
            );
        }
        if now >= self.next_heartbeat {
            self.next_heartbeat = now + super::HEARTBEAT_EVERY;
            self.heartbeat_seq += 1;
            self.heartbeat
                .publish(&Control::heartbeat(
                    SenderKind::Actor,
                    self.id,
                    self.heartbeat_seq,
                ))
                .map_err(|e| self.err(e))?;
        }
        if now >= self.next_stats {
            self.next_stats = now + self.stats_every;
            self.publish_stats()?;
        }
        Ok(None)
    }

    fn publish_stats(&mut self) -> Result<()> {
        let now = Instant::now();
        let s = self.worker.stats();
        let (t0, steps0) = self.last_stats;
        let dt = now.duration_since(t0).as_secs_f64();
        let c = self.transitions.counts();
        let record = ActorStats {
            n_envs: self.n_envs as u32,
            env_steps: s.steps,
            episodes: s.episodes,
            successes: s.successes,
            steps_per_s: if dt > 0.0 {
                s.steps.saturating_sub(steps0) as f64 / dt
            } else {
                0.0
            },
            policy_version: u64::from(self.version),
            rejected_weights: self.weights.rejected(),
            undelivered: c.undelivered + c.gave_up,
            backpressure_waits: c.slow_sends,
            start_unix_ns: self.start_unix_ns,
            unix_ns: unix_time_ns(),
            ..ActorStats::new(self.id)
        };
        self.last_stats = (now, s.steps);
        self.stats.publish(&record).map_err(|e| self.err(e))?;
        Ok(())
    }
}
