//! `piper learner`: the learner process of a distributed run.
//!
//! Two threads:
//!
//! - the **iceoryx2 thread** owns every port (they are `!Send`) and sleeps
//!   in the [`Waiter`] (a WaitSet on the transitions event, with a short
//!   tick). On each wake it connects new actors (hello → subscriber
//!   connect + weights history), drains transitions (validated by the
//!   subscriber; malformed ones are counted and dropped), forwards them, the
//!   actors' stats and the supervisor's commands to the training thread
//!   through a channel, broadcasts the newest weights the training thread
//!   left in a slot, publishes the learner heartbeat (on the control service,
//!   which every actor reads) and cleans up dead nodes.
//! - the **training thread** (the main thread) owns the [`Learner`]: ingests
//!   at the configured update-to-data ratio (off-policy: asynchronously, a
//!   transition only when no update is owed), trains, hands weights to the
//!   iceoryx2 thread every `--broadcast-every` updates (PPO: after each
//!   rollout; its learner drops transitions of older versions), measures the
//!   policy lag, evaluates every `run.eval_every` env steps into
//!   `metrics.csv` (the in-process trainer's columns), checkpoints, and logs
//!   live stats every `--stats-every` seconds.
//!
//! At the end (or on SIGINT/SIGTERM, or a supervisor `Shutdown`) it writes a
//! checkpoint and `summary.json`, tells the actors to shut down and waits
//! (briefly) for them to leave.

use super::{BACKLOG, HEARTBEAT_EVERY, check_run_name, ipc_config, read_config, seconds};
use crate::train::checkpoint;
use crate::train::inproc::{env_config, new_learner};
use crate::train::metrics::{DistSummary, Means, MetricsCsv, Summary};
use crate::train::metrics::{EvalPoint, evaluate_policy, metric_columns, record_eval};
use anyhow::{Context, Result, anyhow, bail};
use piper_actor::env::fetch::FetchEnv;
use piper_learner::config::TrainConfig;
use piper_learner::learner::Learner;
use piper_protocol::control::{Command, Control, SenderKind};
use piper_protocol::ipc::{
    ActorStatsSubscriber, ControlPublisher, ControlSubscriber, LearnerStatsPublisher, PiperNode,
    RejectCounts, TransitionSubscriber, Waiter, WeightsPublisher,
};
use piper_protocol::policy::PolicySpec;
use piper_protocol::record::unix_time_ns;
use piper_protocol::stats::{ActorStats, LearnerStats};
use piper_protocol::transition::Transition;
use piper_protocol::weights::{Algo, WeightsHeader};
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, VecDeque};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::mpsc::{self, RecvTimeoutError, TryRecvError};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// The iceoryx2 thread's longest sleep (bounds the latency of a weights
/// broadcast and of resuming a throttled drain).
const TICK: Duration = Duration::from_millis(5);
/// The training thread's longest sleep while it waits for transitions.
const IDLE_WAIT: Duration = Duration::from_millis(250);
/// Off-policy updates run at most this many at a time between ingest checks.
const UPDATE_CHUNK: u64 = 64;
/// After the run, how long the learner keeps telling actors to shut down.
const FAREWELL: Duration = Duration::from_secs(5);

/// Arguments of `piper learner`.
#[derive(clap::Args, Debug, Clone)]
pub struct LearnerArgs {
    /// Run name: the iceoryx2 services are `piper/<run>/…`; actors pass the same.
    #[arg(long)]
    pub run: String,
    /// The run's resolved configuration (`RUN_DIR/config.toml`, written by
    /// `piper train`, e.g. with `--prepare`).
    #[arg(long)]
    pub config: PathBuf,
    /// Run directory for metrics.csv, summary.json and checkpoint/
    /// (default: the directory of `--config`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Continue from `OUT/checkpoint`.
    #[arg(long)]
    pub resume: bool,
    /// Actor processes of the run (PPO: a rollout is `ppo.n_steps ×
    /// run.n_envs × actors` transitions of one policy version).
    #[arg(long, default_value_t = 1)]
    pub actors: usize,
    /// Off-policy: broadcast the weights every this many updates.
    #[arg(long, default_value_t = 1)]
    pub broadcast_every: u64,
    /// Live stats every this many seconds.
    #[arg(long, default_value_t = 5.0)]
    pub stats_every: f64,
}

/// The trainer state in `checkpoint/trainer.json` (the in-process trainer's
/// shape, so either mode can resume the other's checkpoint).
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
struct DistState {
    env_steps: u64,
    wall_s: f64,
    next_eval: u64,
    next_checkpoint: u64,
    summary: Summary,
    /// The in-process trainer's actor state (always null here).
    worker: Option<serde_json::Value>,
    /// Transitions rejected at the shared-memory boundary so far.
    #[serde(default)]
    rejected_transport: u64,
}

/// Loads `out/checkpoint` (or `checkpoint.old` if a crash hit the swap).
fn load_checkpoint(out: &Path, learner: &mut Learner) -> Result<DistState> {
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
    let text =
        std::fs::read_to_string(&path).with_context(|| format!("read {}", path.display()))?;
    serde_json::from_str(&text).with_context(|| format!("parse {}", path.display()))
}

/// Runs `piper learner`; prints the summary as one JSON line on stdout.
pub fn run(args: &LearnerArgs) -> Result<()> {
    check_run_name(&args.run)?;
    if args.actors == 0 {
        bail!("--actors must be at least 1");
    }
    if args.broadcast_every == 0 {
        bail!("--broadcast-every must be at least 1");
    }
    let cfg = read_config(&args.config)?;
    let out = match &args.out {
        Some(o) => o.clone(),
        None => args
            .config
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_default(),
    };
    if !args.resume && out.join("checkpoint").exists() {
        bail!(
            "{} already holds a run; pass --resume to continue it",
            out.display()
        );
    }
    std::fs::create_dir_all(&out).with_context(|| format!("create {}", out.display()))?;
    let env = env_config(&cfg)?;
    // PPO: one rollout spans every actor's environments.
    let mut lcfg = cfg.clone();
    lcfg.run.n_envs = cfg.run.n_envs * args.actors;
    let (mut learner, dims) = new_learner(&lcfg, &env)?;
    let state = if args.resume {
        load_checkpoint(&out, &mut learner)?
    } else {
        DistState {
            next_checkpoint: cfg.run.checkpoint_every,
            ..DistState::default()
        }
    };
    let shared = Arc::new(Shared::default());
    let (tx, rx) = mpsc::channel();
    let (ready_tx, ready_rx) = mpsc::channel();
    let setup = IpcSetup {
        run: args.run.clone(),
        obs_dim: dims.obs_dim,
        action_dim: dims.action_dim,
        spec: learner.policy_spec(),
        algo: cfg.run.algo,
    };
    let ipc_shared = Arc::clone(&shared);
    let ipc = std::thread::Builder::new()
        .name("learner-ipc".into())
        .spawn(move || ipc_main(setup, &ipc_shared, &tx, &ready_tx))
        .context("spawn the learner's iceoryx2 thread")?;
    let ready = ready_rx
        .recv()
        .unwrap_or_else(|_| Err("the iceoryx2 thread stopped".into()));
    let result = ready
        .map_err(|e| anyhow!("learner on run '{}': {e}", args.run))
        .and_then(|()| {
            tracing::info!(
                run = %args.run,
                task = %cfg.run.task,
                algo = %cfg.run.algo,
                steps = cfg.run.steps,
                env_steps = state.env_steps,
                resume = args.resume,
                out = %out.display(),
                "learner ready; waiting for actors"
            );
            let mut trainer = Trainer::new(cfg, args, out, learner, state, rx, &shared)?;
            trainer.run()
        });
    // Whatever happened: tell the actors and let the iceoryx2 thread finish.
    shared.finished.store(true, Ordering::Release);
    let _ = ipc.join();
    let summary = result?;
    println!("{}", serde_json::to_string(&summary)?);
    Ok(())
}

/// What the two threads share besides the channel.
#[derive(Default)]
struct Shared {
    /// Transitions forwarded but not yet ingested.
    backlog: AtomicUsize,
    /// The training thread is done: say goodbye to the actors and stop.
    finished: AtomicBool,
    /// The newest weights to broadcast (taken by the iceoryx2 thread).
    weights: Mutex<Option<(u32, Arc<Vec<f32>>)>>,
    /// The newest learner stats record to publish.
    stats: Mutex<Option<LearnerStats>>,
}

/// iceoryx2 thread → training thread.
enum Inbound {
    /// Valid transitions, and the subscriber's reject counters so far.
    Batch(Vec<Transition>, RejectCounts),
    /// An actor's progress record.
    Actor(ActorStats),
    /// Dead actor processes found by a dead-node cleanup.
    Died(u64),
    /// Stop early (signal, supervisor).
    Stop(String),
    /// The iceoryx2 thread failed.
    Failed(String),
}

struct IpcSetup {
    run: String,
    obs_dim: usize,
    action_dim: usize,
    spec: PolicySpec,
    algo: Algo,
}

fn ipc_main(
    setup: IpcSetup,
    shared: &Shared,
    tx: &mpsc::Sender<Inbound>,
    ready: &mpsc::Sender<Result<(), String>>,
) {
    if let Err(e) = ipc_loop(&setup, shared, tx, ready) {
        let msg = format!("{e:#}");
        let _ = ready.send(Err(msg.clone()));
        let _ = tx.send(Inbound::Failed(msg));
    }
}

fn ipc_loop(
    s: &IpcSetup,
    shared: &Shared,
    tx: &mpsc::Sender<Inbound>,
    ready: &mpsc::Sender<Result<(), String>>,
) -> Result<()> {
    let node = PiperNode::new(&s.run, "learner", &ipc_config())?;
    let mut sub = TransitionSubscriber::new(&node, s.obs_dim, s.action_dim)?;
    let waiter = Waiter::new(&node)?;
    let mut wpub = WeightsPublisher::new(&node, s.spec.flat_len()).map_err(|e| {
        anyhow!(
            "{e} (only one learner per run: is another `piper learner --run {}` running?)",
            s.run
        )
    })?;
    let control = ControlPublisher::control(&node)?;
    let mut commands = ControlSubscriber::control(&node)?;
    let mut actor_stats = ActorStatsSubscriber::actor_stats(&node)?;
    let learner_stats = LearnerStatsPublisher::learner_stats(&node)?;
    sub.connect()?;
    let _ = ready.send(Ok(()));
    // A training thread that stopped sets `finished` right after: until this
    // loop sees it (and says goodbye to the actors), messages are dropped.
    let send = |m: Inbound| -> Result<()> {
        let _ = tx.send(m);
        Ok(())
    };
    let mut signal_seen = false;
    let mut seq = 0u64;
    let mut next_beat = Instant::now();
    let mut next_stats = Instant::now();
    let mut farewell: Option<(Instant, Instant)> = None;
    let mut batch = Vec::new();
    loop {
        let wake = if signal_seen {
            // A latched signal makes every wait return at once: tick by sleeping.
            std::thread::sleep(TICK);
            None
        } else {
            Some(waiter.wait(TICK)?)
        };
        if let Some(w) = wake {
            if let Some(sig) = w.signal {
                signal_seen = true;
                tracing::info!(signal = ?sig, "learner: termination signal");
                send(Inbound::Stop(format!("{sig:?} signal")))?;
            }
            if w.needs_connect() {
                sub.connect()?;
                wpub.update_connections()?;
            }
            if w.joined > 0 {
                tracing::debug!(count = w.joined, "actor joined");
            }
            if w.died > 0 {
                send(Inbound::Died(w.died))?;
            }
        }
        let taken = shared
            .weights
            .lock()
            .map_err(|_| anyhow!("poisoned"))?
            .take();
        if let Some((version, w)) = taken {
            let header = WeightsHeader::for_spec(s.algo, &s.spec, u64::from(version))?;
            let reached = wpub.publish(&header, &w)?;
            tracing::trace!(policy_version = version, reached, "weights broadcast");
        }
        let finished = shared.finished.load(Ordering::Acquire);
        // Drain every queue completely, or not at all (see the flow control
        // notes in the module `dist`).
        if finished || shared.backlog.load(Ordering::Acquire) < BACKLOG {
            batch.clear();
            let d = sub.drain_into(&mut batch, usize::MAX)?;
            if d.total() > 0 && !finished {
                shared.backlog.fetch_add(d.accepted, Ordering::AcqRel);
                send(Inbound::Batch(std::mem::take(&mut batch), sub.rejects()))?;
            }
        }
        let mut stop = None;
        commands.drain(|c| {
            if c.sender() == Some(SenderKind::Supervisor) && c.command() == Some(Command::Shutdown)
            {
                stop = Some(format!(
                    "shutdown requested by the supervisor (pid {})",
                    c.pid
                ));
            }
        })?;
        if let Some(reason) = stop
            && !finished
        {
            send(Inbound::Stop(reason))?;
        }
        let mut records = Vec::new();
        actor_stats.drain(|a| records.push(a))?;
        for a in records {
            if !finished {
                send(Inbound::Actor(a))?;
            }
        }
        let now = Instant::now();
        if now >= next_beat {
            next_beat = now + HEARTBEAT_EVERY;
            seq += 1;
            control.publish(&Control::heartbeat(SenderKind::Learner, 0, seq))?;
            let c = node.cleanup_dead_nodes();
            if c.cleaned > 0 {
                tracing::info!(
                    cleaned = c.cleaned,
                    "learner: removed dead nodes' resources"
                );
            }
        }
        if now >= next_stats {
            next_stats = now + Duration::from_secs(2);
            let record = *shared.stats.lock().map_err(|_| anyhow!("poisoned"))?;
            if let Some(r) = record {
                learner_stats.publish(&r)?;
            }
        }
        if finished {
            let (since, next) = farewell.get_or_insert((now, now));
            if now >= *next {
                *next = now + Duration::from_millis(200);
                seq += 1;
                control.publish(&Control::new(
                    SenderKind::Learner,
                    0,
                    seq,
                    Command::Shutdown,
                ))?;
            }
            if sub.publishers() == 0 || now.duration_since(*since) > FAREWELL {
                return Ok(());
            }
        }
    }
}

/// Policy lag statistics.
#[derive(Clone, Copy, Debug)]
struct Lag {
    min: u64,
    max: u64,
    sum: u64,
    n: u64,
}

impl Default for Lag {
    fn default() -> Lag {
        Lag {
            min: u64::MAX,
            max: 0,
            sum: 0,
            n: 0,
        }
    }
}

impl Lag {
    fn add(&mut self, lag: u64) {
        self.min = self.min.min(lag);
        self.max = self.max.max(lag);
        self.sum += lag;
        self.n += 1;
    }

    fn min(&self) -> u64 {
        if self.n == 0 { 0 } else { self.min }
    }

    fn mean(&self) -> f64 {
        self.sum as f64 / self.n.max(1) as f64
    }
}

/// What the learner knows of one actor id (over its restarts).
#[derive(Clone, Debug, Default)]
struct ActorView {
    last: ActorStats,
    /// Totals of earlier processes of this id (steps, episodes, successes, undelivered).
    base: [u64; 4],
    /// Episodes and successes at the last stats line.
    at_log: [u64; 2],
    /// Time stamp of the record shown in the last stats line.
    logged_ns: u64,
    processes: u64,
}

impl ActorView {
    fn totals(&self) -> [u64; 4] {
        [
            self.base[0] + self.last.env_steps,
            self.base[1] + self.last.episodes,
            self.base[2] + self.last.successes,
            self.base[3] + self.last.undelivered,
        ]
    }

    fn update(&mut self, s: ActorStats) {
        if self.processes > 0 && s.pid != self.last.pid {
            let t = self.totals();
            self.base = t;
        }
        if self.processes == 0 || s.pid != self.last.pid {
            self.processes += 1;
        }
        self.last = s;
    }
}

/// Counters of one stats window.
#[derive(Clone, Copy, Debug)]
struct Window {
    at: Instant,
    env_steps: u64,
    updates: u64,
    idle: Duration,
}

struct Trainer<'a> {
    cfg: TrainConfig,
    out: PathBuf,
    learner: Learner,
    eval_env: FetchEnv,
    state: DistState,
    metrics: MetricsCsv,
    means: Means,
    rx: mpsc::Receiver<Inbound>,
    shared: &'a Shared,
    actors_expected: usize,
    broadcast_every: u64,
    stats_every: Duration,
    pending: VecDeque<Transition>,
    rejects: RejectCounts,
    rejected_base: u64,
    lag: Lag,
    lag_window: Lag,
    losses_window: Means,
    actors: BTreeMap<u32, ActorView>,
    died: u64,
    since_broadcast: u64,
    started: Instant,
    idle: Duration,
    window: Window,
    first_ingest: Option<Instant>,
    last_ingest: Option<Instant>,
    ingested_here: u64,
    stop: Option<String>,
    /// Env steps of the last checkpoint written by this process.
    checkpointed_at: Option<u64>,
}

impl<'a> Trainer<'a> {
    fn new(
        cfg: TrainConfig,
        args: &LearnerArgs,
        out: PathBuf,
        learner: Learner,
        state: DistState,
        rx: mpsc::Receiver<Inbound>,
        shared: &'a Shared,
    ) -> Result<Trainer<'a>> {
        let env = env_config(&cfg)?;
        let metrics = MetricsCsv::open(
            &out,
            metric_columns(&cfg),
            args.resume.then_some(state.next_eval),
        )?;
        let now = Instant::now();
        Ok(Trainer {
            eval_env: FetchEnv::new(&env).context("build the evaluation environment")?,
            rejected_base: state.rejected_transport,
            window: Window {
                at: now,
                env_steps: state.env_steps,
                updates: learner.counters().updates,
                idle: Duration::ZERO,
            },
            cfg,
            out,
            learner,
            state,
            metrics,
            means: Means::default(),
            rx,
            shared,
            actors_expected: args.actors,
            broadcast_every: args.broadcast_every,
            stats_every: seconds("--stats-every", args.stats_every)?,
            pending: VecDeque::new(),
            rejects: RejectCounts::default(),
            lag: Lag::default(),
            lag_window: Lag::default(),
            losses_window: Means::default(),
            actors: BTreeMap::new(),
            died: 0,
            since_broadcast: 0,
            started: now,
            idle: Duration::ZERO,
            first_ingest: None,
            last_ingest: None,
            ingested_here: 0,
            stop: None,
            checkpointed_at: None,
        })
    }

    fn wall(&self) -> f64 {
        self.state.wall_s + self.started.elapsed().as_secs_f64()
    }

    fn rejected_transport(&self) -> u64 {
        self.rejected_base + self.rejects.total()
    }

    fn rejected(&self) -> u64 {
        let c = self.learner.counters();
        c.rejected_layout + c.rejected_nonfinite + self.rejected_transport()
    }

    fn handle(&mut self, m: Inbound) -> Result<()> {
        match m {
            Inbound::Batch(ts, rejects) => {
                self.pending.extend(ts);
                self.rejects = rejects;
            }
            Inbound::Actor(s) => {
                let view = self.actors.entry(s.actor).or_default();
                if view.processes > 0 && view.last.pid != s.pid {
                    tracing::info!(actor = s.actor, pid = s.pid, "actor process replaced");
                }
                view.update(s);
            }
            Inbound::Died(n) => {
                self.died += n;
                tracing::warn!(count = n, "learner: actor process(es) died");
            }
            Inbound::Stop(reason) => {
                if self.stop.is_none() {
                    self.stop = Some(reason);
                }
            }
            Inbound::Failed(e) => bail!("learner iceoryx2 thread: {e}"),
        }
        Ok(())
    }

    /// Takes what arrived; sleeps (counted as idle) only when there is
    /// nothing to ingest and no update due.
    fn receive(&mut self) -> Result<()> {
        let gone = || anyhow!("the learner's iceoryx2 thread stopped");
        if self.pending.is_empty() && self.learner.updates_due() == 0 {
            let t0 = Instant::now();
            let r = self.rx.recv_timeout(IDLE_WAIT);
            self.idle += t0.elapsed();
            match r {
                Ok(m) => self.handle(m)?,
                Err(RecvTimeoutError::Timeout) => {}
                Err(RecvTimeoutError::Disconnected) => return Err(gone()),
            }
        }
        loop {
            match self.rx.try_recv() {
                Ok(m) => self.handle(m)?,
                Err(TryRecvError::Empty) => return Ok(()),
                Err(TryRecvError::Disconnected) => return Err(gone()),
            }
        }
    }

    /// Off-policy: ingests until an update is owed; PPO: everything. Stops
    /// at the next evaluation or checkpoint, so they happen at exact step
    /// counts (as in the in-process trainer).
    fn ingest(&mut self, total: u64) {
        let off = !self.learner.on_policy();
        let mut until = total.min(self.state.next_eval);
        if self.cfg.run.checkpoint_every > 0 {
            until = until.min(self.state.next_checkpoint);
        }
        while self.state.env_steps < until {
            if off && self.learner.updates_due() > 0 {
                break;
            }
            let Some(t) = self.pending.pop_front() else {
                break;
            };
            self.shared.backlog.fetch_sub(1, Ordering::AcqRel);
            let lag = u64::from(
                self.learner
                    .policy_version()
                    .saturating_sub(t.policy_version),
            );
            match self.learner.ingest(&t) {
                Ok(()) => {
                    self.state.env_steps += 1;
                    self.ingested_here += 1;
                    self.lag.add(lag);
                    self.lag_window.add(lag);
                    let now = Instant::now();
                    self.first_ingest.get_or_insert(now);
                    self.last_ingest = Some(now);
                }
                Err(e) => {
                    tracing::warn!(actor = t.actor, env = t.env, error = %e, "rejected transition");
                }
            }
        }
    }

    fn broadcast(&mut self) -> Result<()> {
        let (version, w) = self.learner.publish();
        *self
            .shared
            .weights
            .lock()
            .map_err(|_| anyhow!("poisoned"))? = Some((version, Arc::new(w)));
        self.since_broadcast = 0;
        Ok(())
    }

    /// The first broadcast: real weights, or version 0 ("act at random")
    /// while an off-policy learner warms up.
    fn broadcast_initial(&mut self) -> Result<()> {
        if self.learner.on_policy() || !self.learner.warming_up() {
            return self.broadcast();
        }
        let w = self.learner.policy_weights();
        *self
            .shared
            .weights
            .lock()
            .map_err(|_| anyhow!("poisoned"))? = Some((0, Arc::new(w)));
        Ok(())
    }

    fn train(&mut self) -> Result<()> {
        let due = self.learner.updates_due();
        if due == 0 {
            return Ok(());
        }
        let on_policy = self.learner.on_policy();
        let n = if on_policy {
            due
        } else {
            due.min(UPDATE_CHUNK)
        };
        let before = self.learner.counters().updates;
        if let Some(mut l) = self.learner.train(n) {
            if let (Some(p), Some(a)) = (
                l.get("lambda_l_phys"),
                l.get("actor_loss").or(l.get("policy_loss")),
            ) {
                l.push("phys_ratio", p / a.abs().max(1e-12));
            }
            self.means.add(&l.0);
            self.losses_window.add(&l.0);
            if on_policy {
                // A rollout was trained: the next one must come from the new policy.
                return self.broadcast();
            }
        }
        self.since_broadcast += self.learner.counters().updates - before;
        if !self.learner.warming_up() && self.since_broadcast >= self.broadcast_every {
            self.broadcast()?;
        }
        Ok(())
    }

    fn eval_and_log(&mut self) -> Result<()> {
        let eval = evaluate_policy(
            &self.learner,
            &mut self.eval_env,
            self.cfg.run.eval_episodes,
        )?;
        let at = EvalPoint {
            env_steps: self.state.env_steps,
            wall_s: self.wall(),
            rejected: self.rejected(),
            total_steps: self.cfg.run.steps,
            train_success: None,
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

    fn checkpoint(&mut self) -> Result<()> {
        let mut st = self.state.clone();
        st.wall_s = self.wall();
        st.rejected_transport = self.rejected_transport();
        st.summary.rejected = self.rejected();
        let dir = checkpoint::write(&self.out, &self.learner, &st)?;
        self.checkpointed_at = Some(self.state.env_steps);
        tracing::info!(env_steps = self.state.env_steps, dir = %dir.display(), "checkpoint");
        Ok(())
    }

    /// Live stats: the learner line, then one line per actor.
    fn log_stats(&mut self) {
        let now = Instant::now();
        let dt = now.duration_since(self.window.at).as_secs_f64().max(1e-9);
        let c = self.learner.counters().clone();
        let steps = self.state.env_steps - self.window.env_steps;
        let updates = c.updates - self.window.updates;
        let idle = (self.idle - self.window.idle).as_secs_f64() / dt;
        let undelivered: u64 = self.actors.values().map(|v| v.totals()[3]).sum();
        let losses: Vec<String> = self
            .losses_window
            .iter()
            .map(|(k, v)| format!("{k}={v:.4}"))
            .collect();
        let pct = 100.0 * self.state.env_steps as f64 / self.cfg.run.steps.max(1) as f64;
        let lw = self.lag_window;
        tracing::info!(
            progress = format!("{pct:.0}%"),
            env_steps = self.state.env_steps,
            env_steps_per_s = format!("{:.0}", steps as f64 / dt),
            updates = c.updates,
            updates_per_s = format!("{:.0}", updates as f64 / dt),
            replay = self.learner.replay_len(),
            policy_version = c.policy_version,
            lag_min = lw.min(),
            lag_mean = format!("{:.1}", lw.mean()),
            lag_max = lw.max,
            rejected = self.rejected(),
            stale_dropped = c.stale_dropped,
            undelivered,
            idle = format!("{idle:.2}"),
            actors = self.actors.len(),
            losses = losses.join(" "),
            "learner stats"
        );
        for (id, v) in &mut self.actors {
            if v.last.unix_ns == v.logged_ns {
                continue; // nothing new from this actor since the last line
            }
            v.logged_ns = v.last.unix_ns;
            let t = v.totals();
            let (e, s) = (t[1] - v.at_log[0].min(t[1]), t[2] - v.at_log[1].min(t[2]));
            let success = if e > 0 {
                format!("{:.2}", s as f64 / e as f64)
            } else {
                "-".into()
            };
            tracing::info!(
                actor = id,
                pid = v.last.pid,
                env_steps = t[0],
                steps_per_s = format!("{:.0}", v.last.steps_per_s),
                episodes = t[1],
                success,
                policy_version = v.last.policy_version,
                backpressure_waits = v.last.backpressure_waits,
                processes = v.processes,
                "actor stats"
            );
            v.at_log = [t[1], t[2]];
        }
        if let Ok(mut slot) = self.shared.stats.lock() {
            *slot = Some(LearnerStats {
                updates: c.updates,
                transitions: c.transitions,
                rejected_transitions: self.rejected(),
                replay_len: self.learner.replay_len() as u64,
                updates_per_s: updates as f64 / dt,
                transitions_per_s: steps as f64 / dt,
                policy_version: u64::from(c.policy_version),
                start_unix_ns: unix_time_ns()
                    .saturating_sub(self.started.elapsed().as_nanos() as u64),
                unix_ns: unix_time_ns(),
                ..LearnerStats::new()
            });
        }
        self.window = Window {
            at: now,
            env_steps: self.state.env_steps,
            updates: c.updates,
            idle: self.idle,
        };
        self.lag_window = Lag::default();
        self.losses_window.clear();
    }

    fn run(&mut self) -> Result<Summary> {
        let total = self.cfg.run.steps;
        if self.state.env_steps == 0 {
            self.eval_and_log()?;
            self.state.next_eval = self.cfg.run.eval_every;
        }
        self.broadcast_initial()?;
        let mut next_log = Instant::now() + self.stats_every;
        while self.state.env_steps < total && self.stop.is_none() {
            self.receive()?;
            self.ingest(total);
            self.train()?;
            if self.state.env_steps >= self.state.next_eval || self.state.env_steps >= total {
                self.eval_and_log()?;
                while self.state.next_eval <= self.state.env_steps {
                    self.state.next_eval += self.cfg.run.eval_every;
                }
            }
            let ck = self.cfg.run.checkpoint_every;
            if ck > 0 && self.state.env_steps >= self.state.next_checkpoint {
                while self.state.next_checkpoint <= self.state.env_steps {
                    self.state.next_checkpoint += ck;
                }
                self.checkpoint()?;
            }
            if Instant::now() >= next_log {
                self.log_stats();
                next_log = Instant::now() + self.stats_every;
            }
        }
        if let Some(reason) = &self.stop {
            tracing::info!(
                env_steps = self.state.env_steps,
                "learner stopping early: {reason}; saving a checkpoint (continue with --resume)"
            );
        }
        self.log_stats();
        let c = self.learner.counters().clone();
        let wall = self.wall();
        let ingest_s = match (self.first_ingest, self.last_ingest) {
            (Some(a), Some(b)) => b.duration_since(a).as_secs_f64(),
            _ => 0.0,
        };
        let summary = &mut self.state.summary;
        summary.env_steps = self.state.env_steps;
        summary.updates = c.updates;
        summary.wall_s = wall;
        summary.distributed = Some(DistSummary {
            actors: self.actors_expected,
            policy_lag_min: self.lag.min(),
            policy_lag_mean: self.lag.mean(),
            policy_lag_max: self.lag.max,
            rejected_transport: self.rejected_base + self.rejects.total(),
            rejected_version: self.rejects.version,
            rejected_dimension: self.rejects.dimension,
            rejected_non_finite: self.rejects.non_finite,
            stale_dropped: c.stale_dropped,
            undelivered: self.actors.values().map(|v| v.totals()[3]).sum(),
            learner_idle_fraction: self.idle.as_secs_f64()
                / self.started.elapsed().as_secs_f64().max(1e-9),
            ingest_steps_per_s: if ingest_s > 0.0 {
                self.ingested_here as f64 / ingest_s
            } else {
                0.0
            },
            interrupted: self.stop.clone(),
            actor_restarts: None,
        });
        self.state.summary.rejected = self.rejected();
        if self.checkpointed_at != Some(self.state.env_steps) {
            self.checkpoint()?;
        }
        self.state.summary.write(&self.out)?;
        Ok(self.state.summary.clone())
    }
}
