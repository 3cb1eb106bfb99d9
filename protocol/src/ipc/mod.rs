//! The iceoryx2 transport of the distributed mode (feature `ipc`): typed
//! ports over the services of [`crate::service`], following
//! `docs/notes/iceoryx2.md`.
//!
//! # Threads
//!
//! iceoryx2 ports of `ipc::Service` are `!Send`, and so is everything here:
//! create a [`PiperNode`] **in the thread that uses it** and build that
//! thread's ports from it. One node per thread (a node is one entry of
//! [`IpcConfig::max_nodes`]).
//!
//! # Settings
//!
//! The process that creates a service fixes its settings; a later open with
//! larger limits or another overflow mode fails. Every process of a run must
//! therefore use the same [`IpcConfig`] (the one builder per service lives in
//! `services.rs`).
//!
//! # The handshake (no lost first records)
//!
//! 1. The learner creates its [`TransitionSubscriber`], [`WeightsPublisher`]
//!    and [`Waiter`], and publishes initial weights (version 0).
//! 2. An actor creates its [`TransitionPublisher`] and [`WeightsSubscriber`],
//!    calls [`TransitionPublisher::hello`] and blocks in
//!    [`WeightsSubscriber::wait_latest`].
//! 3. The learner's [`Waiter::wait`] reports `hello`; the learner calls
//!    [`TransitionSubscriber::connect`] and [`WeightsPublisher::update_connections`],
//!    which delivers the newest weights (history) to the new actor.
//! 4. The actor got weights, so the learner is connected to it: it sends.
//!
//! A `send` that reached no subscriber returns 0 and is counted
//! ([`PublisherCounts::undelivered`]); an actor seeing that should re-handshake.
//!
//! # Signals
//!
//! With [`IpcConfig::signal_handling`] on (the default), iceoryx2 installs
//! SIGINT/SIGTERM handlers at the first wait ([`Waiter::wait`],
//! [`WeightsSubscriber::wait_latest`] or [`PiperNode::termination_requested`]),
//! after which those signals no longer kill the process: [`Wake::signal`]
//! reports them and [`PiperNode::termination_requested`] can be polled. The
//! signal is latched for the whole process, so once it was seen every
//! [`Waiter::wait`] returns at once with `signal` set: the learner must stop
//! (or at least stop waiting) when it is. Before the first wait the
//! signals keep their default action (the process dies; the next node
//! creation cleans up after it).
//!
//! # Logging
//!
//! iceoryx2 logs through `tracing` (target `iceoryx2_bb_loggers::tracing`);
//! the binary installs the subscriber and may set iceoryx2's own level gate
//! (`iceoryx2::prelude::set_log_level_from_env_or`, `IOX2_LOG_LEVEL`).

mod records;
mod services;
mod transitions;
mod waiter;
mod weights;

pub use records::{Record, RecordPublisher, RecordSubscriber};
pub use transitions::{
    Drained, PublisherCounts, RejectCounts, TransitionPublisher, TransitionSubscriber,
};
pub use waiter::{Signal, Waiter, Wake};
pub use weights::{WeightsPublisher, WeightsSubscriber, WeightsUpdate};

use crate::service::{RunNameError, validate_run_name};
use core::time::Duration;
use iceoryx2::prelude::*;
use std::rc::Rc;
use std::sync::atomic::{AtomicU8, Ordering};

/// The iceoryx2 service variant PIPER uses (inter-process, `!Send` ports).
pub type Svc = ipc::Service;

/// Publisher of [`crate::stats::ActorStats`].
pub type ActorStatsPublisher = RecordPublisher<crate::stats::ActorStats>;
/// Subscriber of [`crate::stats::ActorStats`].
pub type ActorStatsSubscriber = RecordSubscriber<crate::stats::ActorStats>;
/// Publisher of [`crate::stats::LearnerStats`].
pub type LearnerStatsPublisher = RecordPublisher<crate::stats::LearnerStats>;
/// Subscriber of [`crate::stats::LearnerStats`].
pub type LearnerStatsSubscriber = RecordSubscriber<crate::stats::LearnerStats>;
/// Publisher of heartbeat or control [`crate::control::Control`] records.
pub type ControlPublisher = RecordPublisher<crate::control::Control>;
/// Subscriber of heartbeat or control [`crate::control::Control`] records.
pub type ControlSubscriber = RecordSubscriber<crate::control::Control>;

/// Event id of "new transitions" (the notifiers' default).
pub const EVENT_DATA: usize = 0;
/// Event id of an actor's hello (asks the learner to connect, see the module docs).
pub const EVENT_HELLO: usize = 1;
/// Event id iceoryx2 emits when a notifier (an actor) joins the transitions event.
pub const EVENT_NOTIFIER_CREATED: usize = 10;
/// Event id iceoryx2 emits when a notifier is dropped (clean exit).
pub const EVENT_NOTIFIER_DROPPED: usize = 11;
/// Event id iceoryx2 emits when a dead notifier's node was cleaned up (crash).
pub const EVENT_NOTIFIER_DEAD: usize = 12;

/// Limits and buffer sizes of a run's services. Every process of a run must
/// use the same values (see the module docs).
///
/// Shared memory: each transition publisher preallocates
/// `transition_subscribers × (transition_buffer + 16) + 2` records (11 MB
/// with the defaults), the weights publisher
/// `(max_actors + max_observers) × 2 + 3` weight vectors (about 300 MB
/// apparent for a 544k-float TQC policy with 64 actors). These are tmpfs
/// files; only touched pages use memory.
#[derive(Clone, Debug, PartialEq)]
pub struct IpcConfig {
    /// Most actor publishers (processes or threads) of a run.
    pub max_actors: usize,
    /// Most non-actor participants per service (learner, supervisor, tools).
    pub max_observers: usize,
    /// Most iceoryx2 nodes (≈ threads with ports) that may open a service.
    pub max_nodes: usize,
    /// Transition queue per publisher–subscriber connection (records).
    pub transition_buffer: usize,
    /// Subscribers of the transitions service (the learner, plus a tap).
    pub transition_subscribers: usize,
    /// An actor notifies the learner once per this many records (and on flush).
    pub notify_every: usize,
    /// A transition send blocked on a full queue gives up on that receiver
    /// after this long (a dead or wedged learner), then cleans dead nodes.
    pub backpressure_timeout: Duration,
    /// Queue per subscriber of the stats, heartbeat and control services
    /// (lossy: the oldest record is overwritten).
    pub record_buffer: usize,
    /// iceoryx2 resource prefix; `Some` isolates runs completely (tests).
    pub prefix: Option<String>,
    /// Let iceoryx2 catch SIGINT/SIGTERM and report them (see the module docs).
    pub signal_handling: bool,
}

impl Default for IpcConfig {
    fn default() -> IpcConfig {
        IpcConfig {
            max_actors: 64,
            max_observers: 4,
            max_nodes: 96,
            transition_buffer: 4096,
            transition_subscribers: 2,
            notify_every: 64,
            backpressure_timeout: Duration::from_millis(500),
            record_buffer: 64,
            prefix: None,
            signal_handling: true,
        }
    }
}

impl IpcConfig {
    fn signal_mode(&self) -> SignalHandlingMode {
        if self.signal_handling {
            SignalHandlingMode::HandleTerminationRequests
        } else {
            SignalHandlingMode::Disabled
        }
    }
}

/// Why an IPC call failed.
#[derive(Debug, thiserror::Error)]
pub enum IpcError {
    /// The run name cannot be part of a service name.
    #[error(transparent)]
    RunName(#[from] RunNameError),
    /// An iceoryx2 call failed (the reason is logged by iceoryx2 at DEBUG).
    #[error("iceoryx2 {op} failed: {detail}")]
    Iceoryx {
        /// What we were doing.
        op: &'static str,
        /// iceoryx2's error value.
        detail: String,
    },
    /// The weights to publish are invalid.
    #[error(transparent)]
    Weights(#[from] crate::weights::WeightsError),
    /// The weights are longer than the publisher was created for.
    #[error("weights of {got} floats exceed the publisher's {max}")]
    TooLarge {
        /// The publisher's maximum.
        max: usize,
        /// The message's length.
        got: usize,
    },
    /// A blocking wait was interrupted by SIGINT/SIGTERM.
    #[error("interrupted by a termination signal")]
    Interrupted,
}

/// Maps an iceoryx2 error into [`IpcError::Iceoryx`].
pub(crate) fn iox<E: core::fmt::Debug>(op: &'static str) -> impl FnOnce(E) -> IpcError {
    move |e| IpcError::Iceoryx {
        op,
        detail: format!("{e:?}"),
    }
}

// iceoryx2's signal flag is consumed by the first query (the WaitSet's or a
// node's); this latch keeps it for every thread of the process.
static SIGNAL_SEEN: AtomicU8 = AtomicU8::new(0);

pub(crate) fn latch_signal(s: Signal) {
    let code = match s {
        Signal::Interrupt => 1,
        Signal::Terminate => 2,
    };
    let _ = SIGNAL_SEEN.compare_exchange(0, code, Ordering::Relaxed, Ordering::Relaxed);
}

pub(crate) fn latched_signal() -> Option<Signal> {
    match SIGNAL_SEEN.load(Ordering::Relaxed) {
        1 => Some(Signal::Interrupt),
        2 => Some(Signal::Terminate),
        _ => None,
    }
}

/// What [`PiperNode::cleanup_dead_nodes`] did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct CleanupReport {
    /// Dead nodes whose resources were removed.
    pub cleaned: u64,
    /// Dead nodes that could not be cleaned (permissions, or being cleaned elsewhere).
    pub failed: u64,
}

/// One iceoryx2 node of a run: the thing ports are created from. `!Send`:
/// create it in the thread that uses it (see the module docs).
pub struct PiperNode {
    run: String,
    config: IpcConfig,
    node: Rc<Node<Svc>>,
}

impl PiperNode {
    /// A node of run `run` named `name` (e.g. `learner`, `actor-3`; shown by
    /// iceoryx2 tools). Creating a node also cleans up nodes of dead processes.
    pub fn new(run: &str, name: &str, config: &IpcConfig) -> Result<PiperNode, IpcError> {
        validate_run_name(run)?;
        let mut cfg = Config::default();
        if let Some(prefix) = &config.prefix {
            cfg.global.prefix = FileName::new(prefix.as_bytes()).map_err(iox("config prefix"))?;
        }
        let node_name = NodeName::new(name).map_err(iox("node name"))?;
        let node = NodeBuilder::new()
            .name(&node_name)
            .config(&cfg)
            .signal_handling_mode(config.signal_mode())
            .create::<Svc>()
            .map_err(iox("node creation"))?;
        Ok(PiperNode {
            run: run.to_string(),
            config: config.clone(),
            node: Rc::new(node),
        })
    }

    /// The run name.
    pub fn run(&self) -> &str {
        &self.run
    }

    /// The settings.
    pub fn config(&self) -> &IpcConfig {
        &self.config
    }

    /// Removes the resources of nodes whose process died (SIGKILL, abort) and
    /// their ports from every service, without blocking. The learner calls
    /// this on its housekeeping tick; dead actors then show up as
    /// [`Wake::died`].
    pub fn cleanup_dead_nodes(&self) -> CleanupReport {
        let s = self.node.try_cleanup_dead_nodes();
        CleanupReport {
            cleaned: s.cleanups,
            failed: s.failed_cleanups,
        }
    }

    /// Whether iceoryx2 caught SIGINT or SIGTERM in this process (only once
    /// its handler is installed, i.e. after a first wait, and with signal
    /// handling on). Sticky: stays true once seen by any thread.
    pub fn termination_requested(&self) -> bool {
        if latched_signal().is_some() {
            return true;
        }
        if self.config.signal_handling && self.node.wait(Duration::ZERO).is_err() {
            latch_signal(Signal::Terminate);
            return true;
        }
        false
    }

    pub(crate) fn node(&self) -> &Rc<Node<Svc>> {
        &self.node
    }

    pub(crate) fn service_name(&self, leaf: &str) -> Result<ServiceName, IpcError> {
        ServiceName::new(&crate::service::service_name(&self.run, leaf))
            .map_err(iox("service name"))
    }
}

impl core::fmt::Debug for PiperNode {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("PiperNode")
            .field("run", &self.run)
            .field("name", self.node.name())
            .finish()
    }
}

#[cfg(test)]
mod tests;
