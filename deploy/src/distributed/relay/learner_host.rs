//! The relay on the learner's host: the remote actors, as far as the
//! learner can tell. Two threads, one per direction, so that a learner
//! whose queues are full (it is training) never holds up its weights:
//!
//! - **uplink** (the calling thread): each actor host's stream is checked
//!   ([`Inbox`]: exactly once, in order; every record validated like a
//!   local one), published through one transition publisher per remote
//!   actor id (sending again while the learner is alive whenever its queue
//!   stays full: the actors' own rule), and only then acknowledged. Actor
//!   hosts' heartbeats and stats are republished here (the stats carry
//!   their host number).
//! - **downlink** ([`downlink`]): the learner's newest weights (at most one
//!   message per `--weights-every`), heartbeats and commands go to every
//!   actor host; a host that joins gets the newest weights at once; a host
//!   whose liveliness token expires (the link lease) is reported lost, and
//!   its stream resumes where it stopped if it comes back. After the
//!   learner's `Shutdown` the relay keeps relaying for [`FAREWELL`], sends the
//!   `Shutdown` again every [`SHUTDOWN_AGAIN`] and to every host that joins
//!   (one whose link was down at the end), and acknowledges what arrives
//!   without waiting for a learner that has gone.

use super::stream::Inbox;
use super::wire::{Down, Keys, Up, decode, encode, unpack};
use super::{RelayArgs, open_session};
use crate::distributed::{env_dims, ipc_config, policy_spec, read_config, seconds};
use crate::train::run_loop::env_config;
use anyhow::{Result, anyhow, bail};
use piper_protocol::control::{Command, SenderKind};
use piper_protocol::ipc::{
    ActorStatsPublisher, ControlPublisher, ControlSubscriber, PiperNode, TransitionPublisher,
    WeightsSubscriber, WeightsUpdate,
};
use piper_protocol::record::unix_time_ns;
use piper_protocol::transition::Transition;
use std::collections::BTreeMap;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant};
use zenoh::Wait;
use zenoh::handlers::FifoChannel;
use zenoh::pubsub::Publisher;
use zenoh::qos::{CongestionControl, Priority};
use zenoh::sample::SampleKind;

/// The longest sleep of either loop.
const TICK: Duration = Duration::from_millis(5);
/// After the learner's `Shutdown`, how long the relay keeps relaying.
const FAREWELL: Duration = Duration::from_secs(10);
/// Between two hellos of a remote actor's publisher the learner has not connected yet.
const HELLO_EVERY: Duration = Duration::from_millis(20);
/// During the farewell, how often the learner's `Shutdown` goes out again:
/// a host whose link was down when it was first sent still gets it.
const SHUTDOWN_AGAIN: Duration = Duration::from_secs(1);

fn z(what: &'static str) -> impl Fn(zenoh::Error) -> anyhow::Error {
    move |e| anyhow!("relay (learner host): {what}: {e}")
}

/// What the two threads share.
struct Shared {
    /// When the learner was last heard (Unix ns).
    learner_seen_ns: AtomicU64,
    /// The downlink saw the learner's `Shutdown` (Unix ns, 0 = not yet).
    shutdown_ns: AtomicU64,
    /// Either thread stopped (the other follows).
    stop: AtomicBool,
}

impl Shared {
    fn learner_silent(&self) -> Duration {
        Duration::from_nanos(
            unix_time_ns().saturating_sub(self.learner_seen_ns.load(Ordering::Relaxed)),
        )
    }
}

/// One remote actor's publisher on this host.
struct Port {
    publisher: TransitionPublisher,
    host: u32,
}

struct Uplink {
    run: String,
    node: PiperNode,
    obs_dim: usize,
    action_dim: usize,
    keys: Keys,
    session: zenoh::Session,
    heartbeats: ControlPublisher,
    stats: ActorStatsPublisher,
    ports: BTreeMap<u32, Port>,
    inboxes: BTreeMap<u32, Inbox>,
    acks: BTreeMap<u32, Publisher<'static>>,
    /// The last delivered (episode, step) of each (actor, env).
    last_step: BTreeMap<(u32, u32), (u64, u32)>,
    learner_timeout: Duration,
    shared: Arc<Shared>,
}

impl Uplink {
    fn check_learner(&self) -> Result<()> {
        let silent = self.shared.learner_silent();
        if silent > self.learner_timeout {
            bail!(
                "relay (learner host): no heartbeat from the learner of run '{}' for {:.0} s",
                self.run,
                silent.as_secs_f64()
            );
        }
        Ok(())
    }

    /// Publishes `t` for the learner, sending again while the learner is
    /// alive (its queue full: it is busy) or not yet connected to this
    /// remote actor's publisher (say hello again). Returns false when the
    /// learner has shut down and nobody took `t`.
    fn deliver(&mut self, host: u32, t: &Transition) -> Result<bool> {
        if !self.ports.contains_key(&t.actor) {
            let publisher = TransitionPublisher::new(&self.node)?;
            publisher.hello()?;
            tracing::info!(host, actor = t.actor, "remote actor joined");
            self.ports.insert(t.actor, Port { publisher, host });
        }
        loop {
            let port = self.ports.get_mut(&t.actor).expect("inserted above");
            if port.host != host {
                bail!(
                    "actor id {} arrives from host {host} but is already host {}'s: give every actor of a run its own --actor-id",
                    t.actor,
                    port.host
                );
            }
            let before = port.publisher.counts().gave_up;
            if port.publisher.send(t)? > 0 {
                return Ok(true);
            }
            if self.shared.shutdown_ns.load(Ordering::Relaxed) > 0 {
                return Ok(false);
            }
            if port.publisher.counts().gave_up == before {
                // Reached nobody: the learner has not connected this publisher yet.
                port.publisher.hello()?;
                std::thread::sleep(HELLO_EVERY);
            }
            self.check_learner()?;
        }
    }

    fn on_batch(&mut self, host: u32, epoch: u64, first_seq: u64, records: &[u8]) -> Result<()> {
        let Some(records) = unpack(records) else {
            tracing::warn!(host, "a batch of cut records; ignored");
            return Ok(());
        };
        let skip = self.inbox(host).accept(epoch, first_seq, records.len());
        for t in &records[skip..] {
            match t.validate(self.obs_dim, self.action_dim) {
                Ok(()) => {
                    if self.deliver(host, t)? {
                        self.check_sequence(host, t);
                        self.inbox(host).counts.delivered += 1;
                    } else {
                        self.inbox(host).counts.after_shutdown += 1;
                    }
                }
                Err(e) => {
                    self.inbox(host).counts.rejected += 1;
                    tracing::warn!(host, actor = t.actor, "rejected relayed transition: {e}");
                }
            }
            self.inbox(host).advance();
        }
        for port in self.ports.values_mut() {
            port.publisher.flush()?;
        }
        if !self.acks.contains_key(&host) {
            let p = self
                .session
                .declare_publisher(self.keys.down(host))
                .congestion_control(CongestionControl::Block)
                .priority(Priority::InteractiveHigh)
                .wait()
                .map_err(z("declare an ack publisher"))?;
            self.acks.insert(host, p);
        }
        if let (Some((epoch, next_seq)), Some(ack)) = (self.inbox(host).ack(), self.acks.get(&host))
        {
            ack.put(encode(&Down::Ack { epoch, next_seq })?)
                .wait()
                .map_err(z("ack"))?;
        }
        Ok(())
    }

    fn inbox(&mut self, host: u32) -> &mut Inbox {
        self.inboxes.entry(host).or_default()
    }

    fn check_sequence(&mut self, host: u32, t: &Transition) {
        let key = (t.actor, t.env);
        if let Some(&(episode, step)) = self.last_step.get(&key) {
            let continues = t.episode == episode && t.step == step + 1;
            let next = t.episode > episode && t.step == 0;
            if !(continues || next) {
                self.inbox(host).counts.sequence_breaks += 1;
                tracing::warn!(
                    host,
                    actor = t.actor,
                    env = t.env,
                    "relayed step (episode {}, step {}) after (episode {episode}, step {step})",
                    t.episode,
                    t.step
                );
            }
        }
        self.last_step.insert(key, (t.episode, t.step));
    }

    fn on_up(&mut self, key: &str, payload: &[u8]) -> Result<()> {
        let Some(host) = Keys::host_of(key) else {
            return Ok(());
        };
        match decode::<Up>(payload, &format!("host {host}")) {
            Ok(Up::Batch {
                epoch,
                first_seq,
                records,
            }) => self.on_batch(host, epoch, first_seq, &records)?,
            Ok(Up::Heartbeat(c)) => {
                if c.validate().is_ok() && c.sender() == Some(SenderKind::Actor) {
                    self.heartbeats.publish(&c)?;
                }
            }
            Ok(Up::Stats(mut s)) => {
                if s.validate().is_ok() {
                    s.host = host;
                    self.stats.publish(&s)?;
                }
            }
            Err(e) => tracing::warn!(host, "{e:#}"),
        }
        Ok(())
    }

    fn log(&self, what: &str) {
        for (host, inbox) in &self.inboxes {
            let c = inbox.counts;
            tracing::info!(
                host,
                delivered = c.delivered,
                duplicates = c.duplicates,
                ahead = c.ahead,
                rejected = c.rejected,
                streams = c.epochs,
                sequence_breaks = c.sequence_breaks,
                after_shutdown = c.after_shutdown,
                "{what}"
            );
        }
    }
}

/// The downlink thread: the learner's weights, heartbeats and commands to
/// every actor host; actor hosts joining and leaving.
fn downlink(
    run: &str,
    layout: u64,
    keys: &Keys,
    session: &zenoh::Session,
    weights_every: Duration,
    shared: &Shared,
) -> Result<()> {
    let node = PiperNode::new(run, "relay-learner-host-down", &ipc_config())?;
    let mut weights = WeightsSubscriber::new(&node, Some(layout))?;
    let mut commands = ControlSubscriber::control(&node)?;
    let broadcast = session
        .declare_publisher(keys.down_all())
        .congestion_control(CongestionControl::Block)
        .wait()
        .map_err(z("declare the broadcast publisher"))?;
    let liveliness = session
        .liveliness()
        .declare_subscriber(keys.hosts())
        .history(true)
        .with(FifoChannel::new(64))
        .wait()
        .map_err(z("declare the liveliness subscriber"))?;
    let put = |m: &Down| -> Result<()> { broadcast.put(encode(m)?).wait().map_err(z("broadcast")) };
    let send_weights =
        |latest: &Option<(piper_protocol::weights::WeightsHeader, Vec<f32>)>| match latest {
            Some((header, data)) => put(&Down::Weights {
                header: *header,
                data: data.clone(),
                sent_unix_ns: unix_time_ns(),
            }),
            None => Ok(()),
        };
    let mut latest = None;
    let mut flat = Vec::new();
    let (mut next_weights, mut unsent) = (Instant::now(), false);
    let mut next_hello = Instant::now();
    let mut lost: BTreeMap<u32, u64> = BTreeMap::new();
    // The learner's `Shutdown`, once seen, and when it next goes out again.
    let mut shutdown: Option<(piper_protocol::control::Control, Instant)> = None;
    while !shared.stop.load(Ordering::Relaxed) {
        if latest.is_none() && Instant::now() >= next_hello {
            // A hello makes the learner connect its weights publisher to our
            // subscriber (which then gets the newest weights, its history);
            // again until the first weights come (the learner may start later).
            next_hello = Instant::now() + Duration::from_secs(1);
            TransitionPublisher::new(&node)?.hello()?;
        }
        match weights.wait_latest(&mut flat, TICK) {
            Ok(WeightsUpdate::New(h)) => {
                latest = Some((h, flat.clone()));
                unsent = true;
            }
            Ok(_) => {}
            Err(piper_protocol::ipc::IpcError::Interrupted) => break,
            Err(e) => return Err(e.into()),
        }
        if unsent && Instant::now() >= next_weights {
            send_weights(&latest)?;
            unsent = false;
            next_weights = Instant::now() + weights_every;
        }
        let mut out = Vec::new();
        commands.drain(|c| {
            if c.sender() == Some(SenderKind::Learner) {
                out.push(c);
            }
        })?;
        for c in out {
            shared
                .learner_seen_ns
                .store(unix_time_ns(), Ordering::Relaxed);
            if c.command() == Some(Command::Shutdown) {
                let _ = shared.shutdown_ns.compare_exchange(
                    0,
                    unix_time_ns(),
                    Ordering::Relaxed,
                    Ordering::Relaxed,
                );
                shutdown.get_or_insert((c, Instant::now() + SHUTDOWN_AGAIN));
            }
            put(&Down::Control(c))?;
        }
        if let Some((c, next)) = &mut shutdown
            && Instant::now() >= *next
        {
            *next = Instant::now() + SHUTDOWN_AGAIN;
            put(&Down::Control(*c))?;
        }
        while let Some(s) = liveliness.try_recv().map_err(z("receive"))? {
            let Some(host) = Keys::host_of(s.key_expr().as_str()) else {
                continue;
            };
            match s.kind() {
                SampleKind::Put => {
                    tracing::info!(host, "actor host joined");
                    send_weights(&latest)?;
                    if let Some((c, _)) = &shutdown {
                        // It joined after the run ended: it is told at once.
                        put(&Down::Control(*c))?;
                    }
                }
                SampleKind::Delete => {
                    let n = lost.entry(host).or_default();
                    *n += 1;
                    tracing::warn!(
                        host,
                        times = *n,
                        "actor host lost: no word from its relay for the link lease"
                    );
                }
            }
        }
    }
    Ok(())
}

/// Runs `piper relay --side learner`.
pub fn run(args: &RelayArgs) -> Result<()> {
    let cfg = read_config(&args.config)?;
    let dims = env_dims(&env_config(&cfg)?)?;
    let spec = policy_spec(&cfg, dims);
    let layout = piper_protocol::weights::WeightsHeader::for_spec(cfg.run.algo, &spec, 0)
        .map_err(|e| anyhow!("policy of {}: {e}", args.config.display()))?
        .layout_hash;
    let stats_every = seconds("--stats-every", args.stats_every)?;
    let weights_every = seconds("--weights-every", args.weights_every)?;
    let learner_timeout = seconds("--learner-timeout", args.learner_timeout)?;
    let keys = Keys::new(&args.run);
    let session = open_session(args)?;
    let up = session
        .declare_subscriber(keys.up_all())
        .with(FifoChannel::new(64))
        .wait()
        .map_err(z("declare the up subscriber"))?;
    let shared = Arc::new(Shared {
        learner_seen_ns: AtomicU64::new(unix_time_ns()),
        shutdown_ns: AtomicU64::new(0),
        stop: AtomicBool::new(false),
    });
    let down = {
        let (run, keys, session, shared) = (
            args.run.clone(),
            keys.clone(),
            session.clone(),
            Arc::clone(&shared),
        );
        std::thread::Builder::new()
            .name("relay-downlink".into())
            .spawn(move || {
                let r = downlink(&run, layout, &keys, &session, weights_every, &shared);
                shared.stop.store(true, Ordering::Relaxed);
                r
            })?
    };
    let node = PiperNode::new(&args.run, "relay-learner-host", &ipc_config())?;
    let mut uplink = Uplink {
        run: args.run.clone(),
        obs_dim: dims.obs_dim,
        action_dim: dims.action_dim,
        heartbeats: ControlPublisher::heartbeat(&node)?,
        stats: ActorStatsPublisher::actor_stats(&node)?,
        node,
        keys,
        session,
        ports: BTreeMap::new(),
        inboxes: BTreeMap::new(),
        acks: BTreeMap::new(),
        last_step: BTreeMap::new(),
        learner_timeout,
        shared: Arc::clone(&shared),
    };
    tracing::info!(run = %args.run, listen = ?args.listen, "relay (learner host) listening");
    let mut next_log = Instant::now() + stats_every;
    let result = (|| -> Result<&'static str> {
        loop {
            if shared.stop.load(Ordering::Relaxed) {
                return Ok("the downlink stopped");
            }
            if uplink.node.termination_requested() {
                return Ok("termination signal");
            }
            if let Some(s) = up.recv_timeout(TICK).map_err(z("receive"))? {
                uplink.on_up(s.key_expr().as_str(), &s.payload().to_bytes())?;
            }
            uplink.check_learner()?;
            let now = Instant::now();
            if now >= next_log {
                next_log = now + stats_every;
                uplink.log("relay stats");
            }
            let shutdown = shared.shutdown_ns.load(Ordering::Relaxed);
            if shutdown > 0
                && Duration::from_nanos(unix_time_ns().saturating_sub(shutdown)) > FAREWELL
            {
                return Ok("shutdown by the learner");
            }
        }
    })();
    shared.stop.store(true, Ordering::Relaxed);
    let down = down
        .join()
        .map_err(|_| anyhow!("relay (learner host): the downlink thread panicked"))?;
    let stop = result?;
    down?;
    uplink.log(&format!("relay stopped: {stop}"));
    Ok(())
}
