//! Transition ports: actors publish, the learner drains and validates.

use super::{EVENT_HELLO, IpcError, PiperNode, Svc, iox, services};
use crate::transition::{Transition, TransitionError};
use core::time::Duration;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::port::update_connections::UpdateConnections;
use iceoryx2::port::{BackpressureAction, ReceiveError};
use iceoryx2::prelude::*;
use iceoryx2::sample::Sample;
use iceoryx2::service::port_factory::publish_subscribe::PortFactory as PubSub;
use std::rc::Rc;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

/// Counters of a [`TransitionPublisher`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PublisherCounts {
    /// Records sent (delivered or not).
    pub sent: u64,
    /// Records that reached no subscriber (no learner connected).
    pub undelivered: u64,
    /// Deliveries abandoned after [`super::IpcConfig::backpressure_timeout`]
    /// on a full queue (dead or wedged learner); the record is lost for that receiver.
    pub gave_up: u64,
    /// Sends that took at least the backpressure timeout (each triggers a
    /// dead-node cleanup).
    pub slow_sends: u64,
}

/// Actor side of the transitions service: loan, write, send, and notify the
/// learner every [`super::IpcConfig::notify_every`] records. Lossless while
/// the learner keeps up: a full queue blocks `send` (backpressure) for at
/// most the backpressure timeout, never forever. `!Send`.
pub struct TransitionPublisher {
    publisher: Publisher<Svc, Transition, ()>,
    notifier: Notifier<Svc>,
    service: PubSub<Svc, Transition, ()>,
    gave_up: Arc<AtomicU64>,
    timeout: Duration,
    notify_every: usize,
    pending: usize,
    counts: PublisherCounts,
    node: Rc<Node<Svc>>,
}

impl TransitionPublisher {
    /// The publisher of this thread's actor on `node`'s run.
    pub fn new(node: &PiperNode) -> Result<TransitionPublisher, IpcError> {
        let service = services::transitions(node)?;
        let event = services::transitions_event(node)?;
        let timeout = node.config().backpressure_timeout;
        let gave_up = Arc::new(AtomicU64::new(0));
        let counter = Arc::clone(&gave_up);
        let publisher = service
            .publisher_builder()
            .max_loaned_samples(2)
            .backpressure_strategy(BackpressureStrategy::RetryUntilDelivered)
            .set_backpressure_handler(move |info| {
                if info.elapsed_time >= timeout {
                    counter.fetch_add(1, Ordering::Relaxed);
                    BackpressureAction::DiscardData
                } else {
                    BackpressureAction::Retry
                }
            })
            .create()
            .map_err(iox("transition publisher"))?;
        let notifier = event
            .notifier_builder()
            .create()
            .map_err(iox("transition notifier"))?;
        Ok(TransitionPublisher {
            publisher,
            notifier,
            service,
            gave_up,
            timeout,
            notify_every: node.config().notify_every.max(1),
            pending: 0,
            counts: PublisherCounts::default(),
            node: Rc::clone(node.node()),
        })
    }

    /// Asks the learner to connect to this publisher (and to hand out the
    /// latest weights); see the handshake in the module docs.
    pub fn hello(&self) -> Result<(), IpcError> {
        self.notifier
            .notify_with_custom_event_id(EventId::new(EVENT_HELLO))
            .map(|_| ())
            .map_err(iox("hello notify"))
    }

    /// Sends one record; returns the number of subscribers it reached (0:
    /// no learner connected, counted in [`PublisherCounts::undelivered`]).
    /// Notifies the learner every `notify_every` records.
    pub fn send(&mut self, t: &Transition) -> Result<usize, IpcError> {
        let start = Instant::now();
        let sample = self
            .publisher
            .loan_uninit()
            .map_err(iox("transition loan"))?;
        let delivered = sample
            .write_payload(*t)
            .send()
            .map_err(iox("transition send"))?;
        self.counts.sent += 1;
        if delivered == 0 {
            self.counts.undelivered += 1;
        }
        if start.elapsed() >= self.timeout {
            // A receiver's queue stayed full for the whole timeout: probably a
            // dead learner. Cleaning its node removes the connection, so the
            // next sends run at full speed instead of paying the timeout each.
            self.counts.slow_sends += 1;
            let c = self.node.try_cleanup_dead_nodes();
            // Expected flow control (the learner evaluating or catching up):
            // counted in the actor's stats (`backpressure_waits`), not warned.
            tracing::debug!(
                elapsed_ms = start.elapsed().as_millis() as u64,
                cleaned = c.cleanups,
                "transition send waited the backpressure timeout"
            );
        }
        self.pending += 1;
        if self.pending >= self.notify_every {
            self.flush()?;
        }
        Ok(delivered)
    }

    /// Notifies the learner of records sent since the last notification.
    pub fn flush(&mut self) -> Result<(), IpcError> {
        if self.pending > 0 {
            self.pending = 0;
            self.notifier.notify().map_err(iox("transition notify"))?;
        }
        Ok(())
    }

    /// Whether a subscriber (the learner) exists on the service. It may not
    /// be connected yet: use the hello/weights handshake before relying on it.
    pub fn learner_present(&self) -> bool {
        self.service.dynamic_config().number_of_subscribers() > 0
    }

    /// The counters.
    pub fn counts(&self) -> PublisherCounts {
        PublisherCounts {
            gave_up: self.gave_up.load(Ordering::Relaxed),
            ..self.counts
        }
    }
}

impl Drop for TransitionPublisher {
    fn drop(&mut self) {
        // Best effort: wake the learner for the last partial batch.
        let _ = self.flush();
    }
}

/// Rejected transitions by reason.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RejectCounts {
    /// Another layout version.
    pub version: u64,
    /// Wrong `obs_dim`/`action_dim`.
    pub dimension: u64,
    /// A NaN or infinite value.
    pub non_finite: u64,
}

impl RejectCounts {
    /// All rejects.
    pub fn total(&self) -> u64 {
        self.version + self.dimension + self.non_finite
    }

    fn count(&mut self, e: &TransitionError) -> u64 {
        let c = match e {
            TransitionError::Version { .. } => &mut self.version,
            TransitionError::Dimension { .. } => &mut self.dimension,
            TransitionError::NonFinite { .. } => &mut self.non_finite,
        };
        *c += 1;
        *c
    }
}

/// What one [`TransitionSubscriber::drain`] did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Drained {
    /// Valid records handed to the caller.
    pub accepted: usize,
    /// Invalid records dropped (and counted).
    pub rejected: usize,
}

impl Drained {
    /// Records taken off the queue.
    pub fn total(&self) -> usize {
        self.accepted + self.rejected
    }
}

/// Learner side of the transitions service: drains what is there, copies
/// each record out of shared memory, validates the copy with
/// [`Transition::validate`] and hands only valid ones on. `!Send`.
pub struct TransitionSubscriber {
    subscriber: Subscriber<Svc, Transition, ()>,
    service: PubSub<Svc, Transition, ()>,
    obs_dim: usize,
    action_dim: usize,
    accepted: u64,
    rejects: RejectCounts,
    last_reject: Option<TransitionError>,
    /// Samples held during a drain (see [`TransitionSubscriber::drain`]).
    held: Vec<Sample<Svc, Transition, ()>>,
    _node: Rc<Node<Svc>>,
}

impl TransitionSubscriber {
    /// The learner's subscriber for a run whose records have `obs_dim` and `action_dim`.
    pub fn new(
        node: &PiperNode,
        obs_dim: usize,
        action_dim: usize,
    ) -> Result<TransitionSubscriber, IpcError> {
        let service = services::transitions(node)?;
        let subscriber = service
            .subscriber_builder()
            .create()
            .map_err(iox("transition subscriber"))?;
        Ok(TransitionSubscriber {
            subscriber,
            service,
            obs_dim,
            action_dim,
            accepted: 0,
            rejects: RejectCounts::default(),
            last_reject: None,
            held: Vec::with_capacity(4),
            _node: Rc::clone(node.node()),
        })
    }

    /// Connects to publishers that appeared since the last receive (call on
    /// a hello; draining does it too).
    pub fn connect(&self) -> Result<(), IpcError> {
        self.subscriber
            .update_connections()
            .map_err(iox("transition subscriber connect"))
    }

    /// Takes up to `limit` records off the queues, calling `f` with each
    /// valid one (a copy, not shared memory) and counting the invalid ones.
    /// Returns early when the queues are empty; never blocks.
    pub fn drain<F: FnMut(&Transition)>(
        &mut self,
        limit: usize,
        mut f: F,
    ) -> Result<Drained, IpcError> {
        let mut d = Drained::default();
        // Fairness: iceoryx2's `receive` serves the first connected publisher
        // that has data, so an actor that refills its queue as fast as this
        // loop empties it would starve the others until their sends time out.
        // Holding the samples taken (up to the service's
        // `subscriber_max_borrowed_samples` per publisher) makes `receive`
        // skip a publisher at its borrow limit; when every publisher with
        // data is at the limit, the held samples are released and the
        // round starts again: a round robin in chunks of that size.
        while d.total() < limit {
            let sample = match self.subscriber.receive() {
                Ok(Some(sample)) => sample,
                Ok(None) => break,
                Err(ReceiveError::ExceedsMaxBorrows) => {
                    self.held.clear();
                    continue;
                }
                Err(e) => return Err(iox("transition receive")(e)),
            };
            let t: Transition = *sample.payload();
            self.held.push(sample);
            match t.validate(self.obs_dim, self.action_dim) {
                Ok(()) => {
                    d.accepted += 1;
                    f(&t);
                }
                Err(e) => {
                    d.rejected += 1;
                    let n = self.rejects.count(&e);
                    if n.is_power_of_two() {
                        tracing::warn!(actor = t.actor, count = n, "rejected transition: {e}");
                    }
                    self.last_reject = Some(e);
                }
            }
        }
        self.held.clear();
        self.accepted += d.accepted as u64;
        Ok(d)
    }

    /// [`TransitionSubscriber::drain`] appending the valid records to `out`.
    pub fn drain_into(
        &mut self,
        out: &mut Vec<Transition>,
        limit: usize,
    ) -> Result<Drained, IpcError> {
        self.drain(limit, |t| out.push(*t))
    }

    /// Valid records handed on so far.
    pub fn accepted(&self) -> u64 {
        self.accepted
    }

    /// Invalid records dropped so far, by reason.
    pub fn rejects(&self) -> RejectCounts {
        self.rejects
    }

    /// The most recent rejection.
    pub fn last_reject(&self) -> Option<&TransitionError> {
        self.last_reject.as_ref()
    }

    /// Publishers (actors) on the service.
    pub fn publishers(&self) -> usize {
        self.service.dynamic_config().number_of_publishers()
    }
}
