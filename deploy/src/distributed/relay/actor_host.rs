//! The relay on an actor host: the learner, as far as the local actors can
//! tell.
//!
//! Each tick (at most [`TICK`], a sleep on the transitions event) it
//! connects new actors, takes their transitions while the [`Outbox`]
//! window has room and sends them in numbered batches, resends what stays
//! unacknowledged, hands on the learner's weights, heartbeats and commands
//! from the link, and forwards its actors' heartbeats and stats (tagged with
//! this host's number).

use super::stream::{Outbox, Sent};
use super::wire::{Down, Keys, Up, decode, encode, pack};
use super::{RESEND_AFTER, RelayArgs, WINDOW, open_session};
use crate::distributed::{env_dims, ipc_config, policy_spec, read_config, seconds};
use crate::train::run_loop::env_config;
use anyhow::{Context, Result, anyhow, bail};
use piper_protocol::control::{Command, SenderKind};
use piper_protocol::ipc::{
    ActorStatsSubscriber, ControlPublisher, ControlSubscriber, PiperNode, TransitionSubscriber,
    Waiter, WeightsPublisher,
};
use piper_protocol::record::unix_time_ns;
use piper_protocol::weights::WeightsHeader;
use rand::RngExt;
use std::time::{Duration, Instant};
use zenoh::Wait;
use zenoh::handlers::FifoChannel;
use zenoh::qos::{CongestionControl, Priority};

/// The longest sleep of the relay's loop.
pub const TICK: Duration = Duration::from_millis(5);
/// After the learner's `Shutdown`, how long the relay keeps relaying while
/// its actors leave.
const FAREWELL: Duration = Duration::from_secs(10);

/// What the relay counts.
#[derive(Default)]
struct Counts {
    started: Option<Instant>,
    /// Records taken from the local actors.
    taken: u64,
    /// Of which acknowledged by the learner host.
    acked: u64,
    /// Latency of each weights message from the learner host's relay (ms;
    /// the same clock only in the netns test, across hosts it includes the
    /// clocks' offset).
    weights_ms: Vec<f64>,
}

impl Counts {
    fn weights_quantile(&self, q: f64) -> f64 {
        if self.weights_ms.is_empty() {
            return f64::NAN;
        }
        let mut v = self.weights_ms.clone();
        v.sort_by(f64::total_cmp);
        v[((v.len() - 1) as f64 * q).round() as usize]
    }

    fn log(&self, host: u32, outbox: &Outbox, actors: usize, what: &str) {
        let secs = self.started.map_or(0.0, |t| t.elapsed().as_secs_f64());
        tracing::info!(
            host,
            taken = self.taken,
            acked = self.acked,
            in_flight = outbox.in_flight(),
            resent = outbox.resent,
            actors,
            transitions_per_s = format!("{:.0}", self.acked as f64 / secs.max(1e-9)),
            weights = self.weights_ms.len(),
            weights_ms_p50 = format!("{:.2}", self.weights_quantile(0.5)),
            weights_ms_p99 = format!("{:.2}", self.weights_quantile(0.99)),
            "{what}"
        );
    }
}

/// Runs `piper relay --side actor`.
pub fn run(args: &RelayArgs) -> Result<()> {
    let host = args.host.context("--host")?;
    let cfg = read_config(&args.config)?;
    let dims = env_dims(&env_config(&cfg)?)?;
    let spec = policy_spec(&cfg, dims);
    let layout = WeightsHeader::for_spec(cfg.run.algo, &spec, 0)
        .map_err(|e| anyhow!("policy of {}: {e}", args.config.display()))?
        .layout_hash;
    let learner_timeout = seconds("--learner-timeout", args.learner_timeout)?;
    let stats_every = seconds("--stats-every", args.stats_every)?;
    let keys = Keys::new(&args.run);
    let z = |what: &'static str| move |e: zenoh::Error| anyhow!("relay host {host}: {what}: {e}");

    let session = open_session(args)?;
    let up = session
        .declare_publisher(keys.up(host))
        .congestion_control(CongestionControl::Block)
        .priority(Priority::DataHigh)
        .wait()
        .map_err(z("declare the up publisher"))?;
    // Whether the learner host's relay is reachable: sends are held back
    // while it is not, and everything unacknowledged goes again when it is.
    let matching = up
        .matching_listener()
        .with(FifoChannel::new(16))
        .wait()
        .map_err(z("declare the matching listener"))?;
    let mut reachable = up
        .matching_status()
        .wait()
        .map_err(z("matching status"))?
        .matching();
    let acks = session
        .declare_subscriber(keys.down(host))
        .with(FifoChannel::new(256))
        .wait()
        .map_err(z("declare the ack subscriber"))?;
    let broadcast = session
        .declare_subscriber(keys.down_all())
        .with(FifoChannel::new(64))
        .wait()
        .map_err(z("declare the broadcast subscriber"))?;
    // Declared last: the learner host answers our token with the weights.
    let _token = session
        .liveliness()
        .declare_token(keys.host(host))
        .wait()
        .map_err(z("declare the liveliness token"))?;

    let node = PiperNode::new(&args.run, &format!("relay-{host}"), &ipc_config())?;
    let mut transitions = TransitionSubscriber::new(&node, dims.obs_dim, dims.action_dim)?;
    let waiter = Waiter::new(&node)?;
    let mut weights = WeightsPublisher::new(&node, spec.flat_len()).map_err(|e| {
        anyhow!(
            "{e} (one learner or relay per run and host: is another running for run '{}'?)",
            args.run
        )
    })?;
    let control = ControlPublisher::control(&node)?;
    let mut heartbeats = ControlSubscriber::heartbeat(&node)?;
    let mut actor_stats = ActorStatsSubscriber::actor_stats(&node)?;
    transitions.connect()?;
    tracing::info!(host, run = %args.run, "relay (actor host) connected");

    let put = |m: &Up| -> Result<()> { up.put(encode(m)?).wait().map_err(z("send")) };
    // Sends `batches` of stream `epoch`; returns how many.
    let send_batches = |batches: &mut dyn Iterator<Item = &Sent>, epoch: u64| -> Result<usize> {
        let mut n = 0;
        for s in batches {
            put(&Up::Batch {
                epoch,
                first_seq: s.first_seq,
                records: pack(&s.records),
            })?;
            n += 1;
        }
        Ok(n)
    };

    let mut outbox = Outbox::new(rand::rng().random(), WINDOW);
    let mut batch = Vec::new();
    let mut learner_seen = Instant::now();
    let mut farewell: Option<Instant> = None;
    let mut counts = Counts {
        started: Some(Instant::now()),
        ..Counts::default()
    };
    let mut next_log = Instant::now() + stats_every;
    let stop = loop {
        let wake = waiter.wait(TICK)?;
        if let Some(sig) = wake.signal {
            break format!("{sig:?} signal");
        }
        if wake.needs_connect() {
            transitions.connect()?;
            weights.update_connections()?;
        }
        while let Some(s) = acks.try_recv().map_err(z("receive"))? {
            if let Down::Ack { epoch, next_seq } =
                decode(&s.payload().to_bytes(), "the learner host")?
            {
                counts.acked += outbox.ack(epoch, next_seq) as u64;
            }
        }
        while let Some(s) = broadcast.try_recv().map_err(z("receive"))? {
            match decode::<Down>(&s.payload().to_bytes(), "the learner host") {
                Ok(Down::Control(c)) => {
                    if c.validate().is_err() || c.sender() != Some(SenderKind::Learner) {
                        continue;
                    }
                    learner_seen = Instant::now();
                    if c.command() == Some(Command::Shutdown) {
                        farewell.get_or_insert_with(Instant::now);
                    }
                    control.publish(&c)?;
                }
                Ok(Down::Weights {
                    header,
                    data,
                    sent_unix_ns,
                }) => {
                    if header.layout_hash != layout {
                        tracing::warn!(host, "weights of another policy layout; ignored");
                        continue;
                    }
                    if let Err(e) = header.validate_message(&data) {
                        tracing::warn!(host, "rejected weights: {e}");
                        continue;
                    }
                    counts
                        .weights_ms
                        .push(unix_time_ns().saturating_sub(sent_unix_ns) as f64 * 1e-6);
                    weights.publish(&header, &data)?;
                }
                Ok(Down::Ack { .. }) => {}
                Err(e) => tracing::warn!(host, "{e:#}"),
            }
        }
        let mut back = false;
        while let Some(m) = matching.try_recv().map_err(z("matching status"))? {
            back |= m.matching() && !reachable;
            reachable = m.matching();
            tracing::info!(host, reachable, "learner host reachability");
        }
        let epoch = outbox.epoch;
        let room = outbox.room();
        if room > 0 {
            batch.clear();
            let d = transitions.drain_into(&mut batch, room)?;
            counts.taken += d.accepted as u64;
            // Kept in the window either way; sent now only if reachable.
            let mut new = outbox.push(&batch);
            if reachable {
                send_batches(&mut new, epoch)?;
            }
        }
        if reachable {
            let resent = send_batches(&mut outbox.due_again(RESEND_AFTER, back), epoch)?;
            if resent > 0 {
                tracing::debug!(host, batches = resent, "resent unacknowledged batches");
            }
        }
        let mut ups = Vec::new();
        heartbeats.drain(|c| {
            if c.sender() == Some(SenderKind::Actor) {
                ups.push(Up::Heartbeat(c));
            }
        })?;
        actor_stats.drain(|mut s| {
            s.host = host;
            ups.push(Up::Stats(s));
        })?;
        for m in &ups {
            put(m)?;
        }
        let now = Instant::now();
        if now.duration_since(learner_seen) > learner_timeout {
            bail!(
                "relay host {host}: no heartbeat from the learner of run '{}' for {:.0} s",
                args.run,
                now.duration_since(learner_seen).as_secs_f64()
            );
        }
        if now >= next_log {
            next_log = now + stats_every;
            counts.log(host, &outbox, transitions.publishers(), "relay stats");
        }
        if let Some(since) = farewell
            && ((transitions.publishers() == 0 && outbox.in_flight() == 0)
                || now.duration_since(since) > FAREWELL)
        {
            break "shutdown by the learner".to_string();
        }
    };
    counts.log(
        host,
        &outbox,
        transitions.publishers(),
        &format!("relay stopped: {stop}"),
    );
    Ok(())
}
