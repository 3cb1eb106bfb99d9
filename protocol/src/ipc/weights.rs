//! Weights ports: the learner broadcasts, each actor takes the newest.

use super::{IpcError, PiperNode, Svc, iox, services};
use crate::weights::{WeightsError, WeightsHeader, first_non_finite};
use core::time::Duration;
use iceoryx2::port::listener::{Listener, ListenerWaitError};
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::port::update_connections::UpdateConnections;
use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::publish_subscribe::PortFactory as PubSub;
use std::rc::Rc;
use std::time::Instant;

/// Learner side of the weights service: one `[f32]` sample with a
/// [`WeightsHeader`] user header per broadcast, kept as history for actors
/// that join later. `!Send`.
pub struct WeightsPublisher {
    publisher: Publisher<Svc, [f32], WeightsHeader>,
    notifier: Notifier<Svc>,
    service: PubSub<Svc, [f32], WeightsHeader>,
    max_floats: usize,
    _node: Rc<Node<Svc>>,
}

impl WeightsPublisher {
    /// The run's weights publisher for vectors of up to `max_floats` floats
    /// (the policy's `flat_len`; fixed for the publisher's life). At most one
    /// per run.
    pub fn new(node: &PiperNode, max_floats: usize) -> Result<WeightsPublisher, IpcError> {
        let service = services::weights(node)?;
        let event = services::weights_event(node)?;
        let publisher = service
            .publisher_builder()
            .initial_max_slice_len(max_floats.max(1))
            .max_loaned_samples(1)
            .create()
            .map_err(iox("weights publisher"))?;
        let notifier = event
            .notifier_builder()
            .create()
            .map_err(iox("weights notifier"))?;
        Ok(WeightsPublisher {
            publisher,
            notifier,
            service,
            max_floats,
            _node: Rc::clone(node.node()),
        })
    }

    /// Validates `header` against `weights` (fields, length, finiteness),
    /// then loans a sample, copies the weights in, sends it and wakes the
    /// actors that block on the weights event. Returns the number of
    /// subscribers reached.
    pub fn publish(&mut self, header: &WeightsHeader, weights: &[f32]) -> Result<usize, IpcError> {
        if weights.len() > self.max_floats {
            return Err(IpcError::TooLarge {
                max: self.max_floats,
                got: weights.len(),
            });
        }
        header.validate_message(weights)?;
        let mut sample = self
            .publisher
            .loan_slice_uninit(weights.len())
            .map_err(iox("weights loan"))?;
        *sample.user_header_mut() = *header;
        let delivered = sample
            .write_from_slice(weights)
            .send()
            .map_err(iox("weights send"))?;
        self.notifier.notify().map_err(iox("weights notify"))?;
        Ok(delivered)
    }

    /// Connects new subscribers, delivers the newest weights to them
    /// (history) and wakes actors blocked in [`WeightsSubscriber::wait_latest`];
    /// call when an actor says hello. `publish` connects too.
    pub fn update_connections(&self) -> Result<(), IpcError> {
        self.publisher
            .update_connections()
            .map_err(iox("weights update_connections"))?;
        self.notifier.notify().map_err(iox("weights notify"))?;
        Ok(())
    }

    /// Subscribers (actors and observers) on the service.
    pub fn subscribers(&self) -> usize {
        self.service.dynamic_config().number_of_subscribers()
    }

    /// The largest vector this publisher can send.
    pub fn max_floats(&self) -> usize {
        self.max_floats
    }
}

/// The outcome of [`WeightsSubscriber::try_latest`].
#[derive(Clone, Debug, PartialEq)]
pub enum WeightsUpdate {
    /// Nothing new since the last call; the caller's vector is untouched.
    Unchanged,
    /// New weights were copied into the caller's vector.
    New(WeightsHeader),
    /// Only invalid weights arrived; the caller's vector is untouched.
    Rejected(WeightsError),
}

/// Actor side of the weights service. `!Send`.
pub struct WeightsSubscriber {
    subscriber: Subscriber<Svc, [f32], WeightsHeader>,
    listener: Listener<Svc>,
    expected_layout: Option<u64>,
    scratch: Vec<f32>,
    rejected: u64,
    _node: Rc<Node<Svc>>,
}

impl WeightsSubscriber {
    /// A subscriber; with `expected_layout` (a [`WeightsHeader::layout_hash`])
    /// messages of any other layout are rejected.
    pub fn new(
        node: &PiperNode,
        expected_layout: Option<u64>,
    ) -> Result<WeightsSubscriber, IpcError> {
        let service = services::weights(node)?;
        let event = services::weights_event(node)?;
        let subscriber = service
            .subscriber_builder()
            .create()
            .map_err(iox("weights subscriber"))?;
        let listener = event
            .listener_builder()
            .create()
            .map_err(iox("weights listener"))?;
        Ok(WeightsSubscriber {
            subscriber,
            listener,
            expected_layout,
            scratch: Vec::new(),
            rejected: 0,
            _node: Rc::clone(node.node()),
        })
    }

    /// Never blocks. Takes everything that arrived and keeps the newest
    /// valid message: its payload replaces `out` (copied out of shared memory
    /// first, then checked, so `out` never holds a partial or invalid vector).
    /// Cheap when nothing is new (one shared-memory queue check).
    pub fn try_latest(&mut self, out: &mut Vec<f32>) -> Result<WeightsUpdate, IpcError> {
        let mut result = WeightsUpdate::Unchanged;
        while let Some(sample) = self.subscriber.receive().map_err(iox("weights receive"))? {
            let header = *sample.user_header();
            let checked = check_into(
                &header,
                sample.payload(),
                self.expected_layout,
                &mut self.scratch,
            );
            drop(sample);
            match checked {
                Ok(()) => {
                    std::mem::swap(out, &mut self.scratch);
                    result = WeightsUpdate::New(header);
                }
                Err(e) => {
                    self.rejected += 1;
                    tracing::warn!(
                        policy_version = header.policy_version,
                        rejected = self.rejected,
                        "rejected weights: {e}"
                    );
                    if !matches!(result, WeightsUpdate::New(_)) {
                        result = WeightsUpdate::Rejected(e);
                    }
                }
            }
        }
        Ok(result)
    }

    /// Like [`WeightsSubscriber::try_latest`], but sleeps on the weights
    /// event (no busy wait) until something arrives or `timeout` passes
    /// (then `Unchanged`). For an actor's start; `Err(Interrupted)` on SIGINT/SIGTERM.
    pub fn wait_latest(
        &mut self,
        out: &mut Vec<f32>,
        timeout: Duration,
    ) -> Result<WeightsUpdate, IpcError> {
        let deadline = Instant::now() + timeout;
        loop {
            let update = self.try_latest(out)?;
            let now = Instant::now();
            if update != WeightsUpdate::Unchanged || now >= deadline {
                return Ok(update);
            }
            if super::latched_signal().is_some() {
                return Err(IpcError::Interrupted);
            }
            match self.listener.timed_wait(|_| {}, deadline - now) {
                Ok(_) => {}
                Err(ListenerWaitError::InterruptSignal) => {
                    super::latch_signal(super::Signal::Interrupt);
                    return Err(IpcError::Interrupted);
                }
                Err(e) => return Err(iox("weights wait")(e)),
            }
        }
    }

    /// Messages rejected so far.
    pub fn rejected(&self) -> u64 {
        self.rejected
    }
}

/// Validates a received message: header fields against the payload length,
/// the expected layout, then the values of the copy in `scratch` (checked
/// after copying, so a writer cannot change them between check and use).
fn check_into(
    header: &WeightsHeader,
    payload: &[f32],
    expected_layout: Option<u64>,
    scratch: &mut Vec<f32>,
) -> Result<(), WeightsError> {
    header.validate(payload.len())?;
    if let Some(expected) = expected_layout
        && expected != header.layout_hash
    {
        return Err(WeightsError::LayoutHash {
            expected,
            got: header.layout_hash,
        });
    }
    scratch.clear();
    scratch.extend_from_slice(payload);
    match first_non_finite(scratch) {
        Some((index, value)) => Err(WeightsError::NonFinite { index, value }),
        None => Ok(()),
    }
}
