//! Small lossy record services: actor and learner stats, heartbeats and
//! control commands. A full queue overwrites its oldest record, so a
//! publisher never blocks; readers poll (no event service).

use super::{IpcError, PiperNode, Svc, iox, services};
use crate::control::Control;
use crate::record::RecordError;
use crate::service::{ACTOR_STATS, CONTROL, HEARTBEAT, LEARNER_STATS};
use crate::stats::{ActorStats, LearnerStats};
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use iceoryx2_bb_elementary_traits::zero_copy_send::ZeroCopySend;
use std::rc::Rc;

mod sealed {
    pub trait Sealed {}
    impl Sealed for crate::stats::ActorStats {}
    impl Sealed for crate::stats::LearnerStats {}
    impl Sealed for crate::control::Control {}
}

/// A plain record that travels on a record service (sealed: the three
/// record types of this crate).
pub trait Record: sealed::Sealed + ZeroCopySend + Copy + core::fmt::Debug + 'static {
    /// The record's boundary check.
    fn check(&self) -> Result<(), RecordError>;
}

impl Record for ActorStats {
    fn check(&self) -> Result<(), RecordError> {
        self.validate()
    }
}
impl Record for LearnerStats {
    fn check(&self) -> Result<(), RecordError> {
        self.validate()
    }
}
impl Record for Control {
    fn check(&self) -> Result<(), RecordError> {
        self.validate()
    }
}

/// Sends records of type `T` on one record service. `!Send`.
pub struct RecordPublisher<T: Record> {
    publisher: Publisher<Svc, T, ()>,
    _node: Rc<Node<Svc>>,
}

/// Receives records of type `T` from one record service, dropping (and
/// counting) invalid ones. `!Send`.
pub struct RecordSubscriber<T: Record> {
    subscriber: Subscriber<Svc, T, ()>,
    rejected: u64,
    last_reject: Option<RecordError>,
    _node: Rc<Node<Svc>>,
}

/// (max publishers, max subscribers) of each record service.
fn limits(node: &PiperNode, leaf: &'static str) -> (usize, usize) {
    let c = node.config();
    let (actors, observers) = (c.max_actors, c.max_observers);
    match leaf {
        ACTOR_STATS => (actors, observers),
        LEARNER_STATS => (observers, observers),
        HEARTBEAT => (actors + observers, observers),
        // CONTROL: commands from the learner and tools to everyone.
        _ => (observers, actors + observers),
    }
}

impl<T: Record> RecordPublisher<T> {
    fn open(node: &PiperNode, leaf: &'static str) -> Result<RecordPublisher<T>, IpcError> {
        let (p, s) = limits(node, leaf);
        let service = services::record::<T>(node, leaf, p, s)?;
        let publisher = service
            .publisher_builder()
            .max_loaned_samples(1)
            .create()
            .map_err(iox("record publisher"))?;
        Ok(RecordPublisher {
            publisher,
            _node: Rc::clone(node.node()),
        })
    }

    /// Sends a copy of `record`; returns the number of subscribers reached.
    pub fn publish(&self, record: &T) -> Result<usize, IpcError> {
        self.publisher
            .send_copy(*record)
            .map_err(iox("record send"))
    }
}

impl<T: Record> RecordSubscriber<T> {
    fn open(node: &PiperNode, leaf: &'static str) -> Result<RecordSubscriber<T>, IpcError> {
        let (p, s) = limits(node, leaf);
        let service = services::record::<T>(node, leaf, p, s)?;
        let subscriber = service
            .subscriber_builder()
            .create()
            .map_err(iox("record subscriber"))?;
        Ok(RecordSubscriber {
            subscriber,
            rejected: 0,
            last_reject: None,
            _node: Rc::clone(node.node()),
        })
    }

    /// The next valid record, if any (never blocks; invalid ones are skipped).
    pub fn try_receive(&mut self) -> Result<Option<T>, IpcError> {
        while let Some(sample) = self.subscriber.receive().map_err(iox("record receive"))? {
            let r: T = *sample.payload();
            drop(sample);
            match r.check() {
                Ok(()) => return Ok(Some(r)),
                Err(e) => {
                    self.rejected += 1;
                    if self.rejected.is_power_of_two() {
                        tracing::warn!(rejected = self.rejected, "rejected record: {e}");
                    }
                    self.last_reject = Some(e);
                }
            }
        }
        Ok(None)
    }

    /// Calls `f` with every valid record that arrived; returns how many.
    pub fn drain<F: FnMut(T)>(&mut self, mut f: F) -> Result<usize, IpcError> {
        let mut n = 0;
        while let Some(r) = self.try_receive()? {
            f(r);
            n += 1;
        }
        Ok(n)
    }

    /// Invalid records dropped so far.
    pub fn rejected(&self) -> u64 {
        self.rejected
    }

    /// The most recent rejection.
    pub fn last_reject(&self) -> Option<&RecordError> {
        self.last_reject.as_ref()
    }
}

impl RecordPublisher<ActorStats> {
    /// An actor's stats publisher.
    pub fn actor_stats(node: &PiperNode) -> Result<Self, IpcError> {
        Self::open(node, ACTOR_STATS)
    }
}
impl RecordSubscriber<ActorStats> {
    /// A reader of every actor's stats (learner, supervisor).
    pub fn actor_stats(node: &PiperNode) -> Result<Self, IpcError> {
        Self::open(node, ACTOR_STATS)
    }
}
impl RecordPublisher<LearnerStats> {
    /// The learner's stats publisher.
    pub fn learner_stats(node: &PiperNode) -> Result<Self, IpcError> {
        Self::open(node, LEARNER_STATS)
    }
}
impl RecordSubscriber<LearnerStats> {
    /// A reader of the learner's stats (supervisor).
    pub fn learner_stats(node: &PiperNode) -> Result<Self, IpcError> {
        Self::open(node, LEARNER_STATS)
    }
}
impl RecordPublisher<Control> {
    /// A heartbeat publisher (every process).
    pub fn heartbeat(node: &PiperNode) -> Result<Self, IpcError> {
        Self::open(node, HEARTBEAT)
    }

    /// A command publisher (learner, supervisor).
    pub fn control(node: &PiperNode) -> Result<Self, IpcError> {
        Self::open(node, CONTROL)
    }
}
impl RecordSubscriber<Control> {
    /// A heartbeat reader (learner, supervisor).
    pub fn heartbeat(node: &PiperNode) -> Result<Self, IpcError> {
        Self::open(node, HEARTBEAT)
    }

    /// A command reader (every process; actors poll it at step boundaries).
    pub fn control(node: &PiperNode) -> Result<Self, IpcError> {
        Self::open(node, CONTROL)
    }
}
