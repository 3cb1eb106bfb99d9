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
//! - the **training thread** (the main thread) runs the [`RunLoop`] (the
//!   in-process trainer's: evaluations, checkpoints, metrics, summary) with
//!   the [`SharedMemory`] transport: it ingests at the configured
//!   update-to-data ratio (off-policy: asynchronously, a transition only when
//!   no update is owed), trains, hands weights to the iceoryx2 thread every
//!   `--broadcast-every` updates (PPO: after each rollout; its learner drops
//!   transitions of older versions), measures the policy lag and logs live
//!   stats every `--stats-every` seconds.
//!
//! At the end (or on SIGINT/SIGTERM, or a supervisor `Shutdown`) it writes a
//! checkpoint and `summary.json`, tells the actors to shut down and waits
//! (briefly) for them to leave.

use super::{BACKLOG, HEARTBEAT_EVERY, check_run_name, ipc_config, read_config, seconds};
use crate::train::metrics::{DistSummary, Means, Summary};
use crate::train::run_loop::{RunLoop, Transport};
use anyhow::{Context, Result, anyhow, bail};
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
    // Automatic threads take every core for large updates: actors paced by
    // such an update wait most of the time (`threads::resolve`).
    let threads = piper_learner::threads::init(piper_learner::threads::resolve(&cfg));
    tracing::info!(threads, "learner matrix-product threads");
    let mut run = RunLoop::open(cfg, &out, args.resume, args.actors)?;
    let shared = Arc::new(Shared::default());
    let (tx, rx) = mpsc::channel();
    let (ready_tx, ready_rx) = mpsc::channel();
    let dims = run.dims();
    let setup = IpcSetup {
        run: args.run.clone(),
        obs_dim: dims.obs_dim,
        action_dim: dims.action_dim,
        spec: run.learner().policy_spec(),
        algo: run.cfg().run.algo,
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
            let c = run.cfg();
            tracing::info!(
                run = %args.run,
                task = %c.run.task,
                algo = %c.run.algo,
                steps = c.run.steps,
                env_steps = run.env_steps(),
                resume = args.resume,
                out = %out.display(),
                "learner ready; waiting for actors"
            );
            let mut transport = SharedMemory::new(args, &run, rx, &shared)?;
            run.run(&mut transport)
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
        // notes in the module `distributed`).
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

/// The [`Transport`] of a distributed run: what the iceoryx2 thread
/// forwards, ingested at the update-to-data ratio; weights handed back for
/// broadcast; live stats.
struct SharedMemory<'a> {
    rx: mpsc::Receiver<Inbound>,
    shared: &'a Shared,
    actors_expected: usize,
    broadcast_every: u64,
    stats_every: Duration,
    next_log: Instant,
    pending: VecDeque<Transition>,
    rejects: RejectCounts,
    /// Rejected at the transport by earlier segments of the run.
    rejected_base: u64,
    lag: Lag,
    lag_window: Lag,
    losses_window: Means,
    actors: BTreeMap<u32, ActorView>,
    /// Training episodes and successes (all actors) at the last evaluation.
    episodes_at_eval: [u64; 2],
    died: u64,
    since_broadcast: u64,
    started: Instant,
    idle: Duration,
    window: Window,
    first_ingest: Option<Instant>,
    last_ingest: Option<Instant>,
    ingested_here: u64,
    /// Transitions ingested by this process per actor id.
    ingested_by_actor: BTreeMap<u32, u64>,
    stop: Option<String>,
}

impl<'a> SharedMemory<'a> {
    fn new(
        args: &LearnerArgs,
        run: &RunLoop,
        rx: mpsc::Receiver<Inbound>,
        shared: &'a Shared,
    ) -> Result<SharedMemory<'a>> {
        let now = Instant::now();
        let stats_every = seconds("--stats-every", args.stats_every)?;
        Ok(SharedMemory {
            rejected_base: run.state().rejected_transport,
            window: Window {
                at: now,
                env_steps: run.env_steps(),
                updates: run.learner().counters().updates,
                idle: Duration::ZERO,
            },
            rx,
            shared,
            actors_expected: args.actors,
            broadcast_every: args.broadcast_every,
            stats_every,
            next_log: now + stats_every,
            pending: VecDeque::new(),
            rejects: RejectCounts::default(),
            lag: Lag::default(),
            lag_window: Lag::default(),
            losses_window: Means::default(),
            actors: BTreeMap::new(),
            episodes_at_eval: [0, 0],
            died: 0,
            since_broadcast: 0,
            started: now,
            idle: Duration::ZERO,
            first_ingest: None,
            last_ingest: None,
            ingested_here: 0,
            ingested_by_actor: BTreeMap::new(),
            stop: None,
        })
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
    fn receive(&mut self, run: &RunLoop) -> Result<()> {
        let gone = || anyhow!("the learner's iceoryx2 thread stopped");
        if self.pending.is_empty() && run.learner().updates_due() == 0 {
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

    /// Off-policy: ingests until an update is owed; PPO: everything; never
    /// past `until`, so evaluations and checkpoints happen at exact step
    /// counts.
    fn ingest(&mut self, run: &mut RunLoop, until: u64) {
        let off = !run.learner().on_policy();
        while run.env_steps() < until {
            if off && run.learner().updates_due() > 0 {
                break;
            }
            let Some(t) = self.pending.pop_front() else {
                break;
            };
            self.shared.backlog.fetch_sub(1, Ordering::AcqRel);
            let lag = u64::from(
                run.learner()
                    .policy_version()
                    .saturating_sub(t.policy_version),
            );
            if run.ingest(&t) {
                self.ingested_here += 1;
                *self.ingested_by_actor.entry(t.actor).or_default() += 1;
                self.lag.add(lag);
                self.lag_window.add(lag);
                let now = Instant::now();
                self.first_ingest.get_or_insert(now);
                self.last_ingest = Some(now);
            }
        }
    }

    fn broadcast(&mut self, run: &mut RunLoop) -> Result<()> {
        let (version, w) = run.learner_mut().publish();
        *self
            .shared
            .weights
            .lock()
            .map_err(|_| anyhow!("poisoned"))? = Some((version, Arc::new(w)));
        self.since_broadcast = 0;
        Ok(())
    }

    fn train(&mut self, run: &mut RunLoop) -> Result<()> {
        let due = run.learner().updates_due();
        if due == 0 {
            return Ok(());
        }
        let on_policy = run.learner().on_policy();
        let n = if on_policy {
            due
        } else {
            due.min(UPDATE_CHUNK)
        };
        let before = run.learner().counters().updates;
        if let Some(l) = run.train(n) {
            self.losses_window.add(&l.0);
            if on_policy {
                // A rollout was trained: the next one must come from the new policy.
                return self.broadcast(run);
            }
        }
        self.since_broadcast += run.learner().counters().updates - before;
        if !run.learner().warming_up() && self.since_broadcast >= self.broadcast_every {
            self.broadcast(run)?;
        }
        Ok(())
    }

    /// Transitions ingested by this process per host (an actor's host is
    /// the one its stats records name; 0 until its first record).
    fn ingested_by_host(&self) -> BTreeMap<u32, u64> {
        let mut by_host = BTreeMap::new();
        for (actor, &n) in &self.ingested_by_actor {
            let host = self.actors.get(actor).map_or(0, |v| v.last.host);
            *by_host.entry(host).or_default() += n;
        }
        by_host
    }

    /// Live stats: the learner line, then one line per actor.
    fn log_stats(&mut self, run: &RunLoop) {
        let now = Instant::now();
        let dt = now.duration_since(self.window.at).as_secs_f64().max(1e-9);
        let c = run.learner().counters().clone();
        let env_steps = run.env_steps();
        let steps = env_steps - self.window.env_steps;
        let updates = c.updates - self.window.updates;
        let idle = (self.idle - self.window.idle).as_secs_f64() / dt;
        let undelivered: u64 = self.actors.values().map(|v| v.totals()[3]).sum();
        let losses: Vec<String> = self
            .losses_window
            .iter()
            .map(|(k, v)| format!("{k}={v:.4}"))
            .collect();
        let pct = 100.0 * env_steps as f64 / run.cfg().run.steps.max(1) as f64;
        let lw = self.lag_window;
        let rejected = run.rejected(&*self);
        let hosts: Vec<String> = self
            .ingested_by_host()
            .iter()
            .map(|(h, n)| format!("{h}:{n}"))
            .collect();
        tracing::info!(
            progress = format!("{pct:.0}%"),
            env_steps,
            env_steps_per_s = format!("{:.0}", steps as f64 / dt),
            updates = c.updates,
            updates_per_s = format!("{:.0}", updates as f64 / dt),
            replay = run.learner().replay_len(),
            policy_version = c.policy_version,
            lag_min = lw.min(),
            lag_mean = format!("{:.1}", lw.mean()),
            lag_max = lw.max,
            rejected,
            stale_dropped = c.stale_dropped,
            undelivered,
            idle = format!("{idle:.2}"),
            actors = self.actors.len(),
            hosts = hosts.join(" "),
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
                rejected_transitions: rejected,
                replay_len: run.learner().replay_len() as u64,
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
            env_steps,
            updates: c.updates,
            idle: self.idle,
        };
        self.lag_window = Lag::default();
        self.losses_window.clear();
    }
}

impl Transport for SharedMemory<'_> {
    /// The first broadcast: real weights, or version 0 ("act at random")
    /// while an off-policy learner warms up.
    fn start(&mut self, run: &mut RunLoop) -> Result<()> {
        if run.learner().on_policy() || !run.learner().warming_up() {
            return self.broadcast(run);
        }
        let w = run.learner().policy_weights();
        *self
            .shared
            .weights
            .lock()
            .map_err(|_| anyhow!("poisoned"))? = Some((0, Arc::new(w)));
        Ok(())
    }

    fn advance(&mut self, run: &mut RunLoop, until: u64) -> Result<()> {
        self.receive(run)?;
        self.ingest(run, until);
        self.train(run)
    }

    fn stop_reason(&self) -> Option<String> {
        self.stop.clone()
    }

    /// From the actors' stats records (none before the first arrives).
    fn train_success(&mut self) -> Option<f64> {
        let (e, s) = self.actors.values().fold((0, 0), |(e, s), v| {
            let t = v.totals();
            (e + t[1], s + t[2])
        });
        let [e0, s0] = std::mem::replace(&mut self.episodes_at_eval, [e, s]);
        let episodes = e.saturating_sub(e0);
        (episodes > 0).then(|| s.saturating_sub(s0) as f64 / episodes as f64)
    }

    fn rejected(&self) -> u64 {
        self.rejected_base + self.rejects.total()
    }

    fn tick(&mut self, run: &RunLoop) {
        if Instant::now() >= self.next_log {
            self.log_stats(run);
            self.next_log = Instant::now() + self.stats_every;
        }
    }

    fn finish(&mut self, run: &RunLoop, summary: &mut Summary) {
        self.log_stats(run);
        let c = run.learner().counters();
        let ingest_s = match (self.first_ingest, self.last_ingest) {
            (Some(a), Some(b)) => b.duration_since(a).as_secs_f64(),
            _ => 0.0,
        };
        summary.distributed = Some(DistSummary {
            actors: self.actors_expected,
            policy_lag_min: self.lag.min(),
            policy_lag_mean: self.lag.mean(),
            policy_lag_max: self.lag.max,
            rejected_transport: self.rejected(),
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
            actor_restarts: None,
            transitions_by_host: self.ingested_by_host(),
        });
    }
}
