//! One builder per service, shared by every process (the creator fixes the
//! settings, so all openers must ask for the same ones).

use super::{
    EVENT_NOTIFIER_CREATED, EVENT_NOTIFIER_DEAD, EVENT_NOTIFIER_DROPPED, IpcError, PiperNode, Svc,
    iox,
};
use crate::service::{TRANSITIONS, WEIGHTS};
use crate::transition::Transition;
use crate::weights::WeightsHeader;
use iceoryx2::prelude::*;
use iceoryx2::service::port_factory::{event, publish_subscribe};

/// Transitions the learner holds per actor during a drain: the chunk of its
/// round robin over the actors (see [`super::TransitionSubscriber::drain`]).
pub(crate) const TRANSITION_BORROWS: usize = 16;

/// Transitions: actors → learner, lossless (backpressure, no overflow).
pub(crate) fn transitions(
    node: &PiperNode,
) -> Result<publish_subscribe::PortFactory<Svc, Transition, ()>, IpcError> {
    let c = node.config();
    node.node()
        .service_builder(&node.service_name(TRANSITIONS)?)
        .publish_subscribe::<Transition>()
        .max_publishers(c.max_actors)
        .max_subscribers(c.transition_subscribers)
        .max_nodes(c.max_nodes)
        .subscriber_max_buffer_size(c.transition_buffer)
        .subscriber_max_borrowed_samples(TRANSITION_BORROWS)
        .history_size(0)
        .enable_safe_overflow(false)
        .open_or_create()
        .map_err(iox("transitions service"))
}

/// The transitions event: actors notify (data, hello), the learner listens;
/// iceoryx2 adds notifier created/dropped/dead events.
pub(crate) fn transitions_event(node: &PiperNode) -> Result<event::PortFactory<Svc>, IpcError> {
    let c = node.config();
    node.node()
        .service_builder(&node.service_name(TRANSITIONS)?)
        .event()
        .max_notifiers(c.max_actors + c.max_observers)
        .max_listeners(c.max_observers)
        .max_nodes(c.max_nodes)
        .notifier_created_event(EventId::new(EVENT_NOTIFIER_CREATED))
        .notifier_dropped_event(EventId::new(EVENT_NOTIFIER_DROPPED))
        .notifier_dead_event(EventId::new(EVENT_NOTIFIER_DEAD))
        .open_or_create()
        .map_err(iox("transitions event service"))
}

/// Weights: learner → actors, latest value only (history 1, buffer 1,
/// overwrite), so a slow or late actor only ever sees the newest.
pub(crate) fn weights(
    node: &PiperNode,
) -> Result<publish_subscribe::PortFactory<Svc, [f32], WeightsHeader>, IpcError> {
    let c = node.config();
    node.node()
        .service_builder(&node.service_name(WEIGHTS)?)
        .publish_subscribe::<[f32]>()
        .user_header::<WeightsHeader>()
        .max_publishers(1)
        .max_subscribers(c.max_actors + c.max_observers)
        .max_nodes(c.max_nodes)
        .history_size(1)
        .subscriber_max_buffer_size(1)
        .subscriber_max_borrowed_samples(1)
        .enable_safe_overflow(true)
        .open_or_create()
        .map_err(iox("weights service"))
}

/// The weights event: the learner notifies after each broadcast.
pub(crate) fn weights_event(node: &PiperNode) -> Result<event::PortFactory<Svc>, IpcError> {
    let c = node.config();
    node.node()
        .service_builder(&node.service_name(WEIGHTS)?)
        .event()
        .max_notifiers(2)
        .max_listeners(c.max_actors + c.max_observers)
        .max_nodes(c.max_nodes)
        .open_or_create()
        .map_err(iox("weights event service"))
}

/// A small lossy record service (stats, heartbeat, control).
pub(crate) fn record<T: super::Record>(
    node: &PiperNode,
    leaf: &'static str,
    max_publishers: usize,
    max_subscribers: usize,
) -> Result<publish_subscribe::PortFactory<Svc, T, ()>, IpcError> {
    let c = node.config();
    node.node()
        .service_builder(&node.service_name(leaf)?)
        .publish_subscribe::<T>()
        .max_publishers(max_publishers)
        .max_subscribers(max_subscribers)
        .max_nodes(c.max_nodes)
        .subscriber_max_buffer_size(c.record_buffer)
        .subscriber_max_borrowed_samples(2)
        .history_size(0)
        .enable_safe_overflow(true)
        .open_or_create()
        .map_err(iox("record service"))
}
