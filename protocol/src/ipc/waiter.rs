//! The learner's sleep: a WaitSet on the transitions event listener.

use super::{
    EVENT_DATA, EVENT_HELLO, EVENT_NOTIFIER_CREATED, EVENT_NOTIFIER_DEAD, EVENT_NOTIFIER_DROPPED,
    IpcError, PiperNode, Svc, iox, latch_signal, latched_signal, services,
};
use core::time::Duration;
use iceoryx2::port::listener::Listener;
use iceoryx2::prelude::*;
use iceoryx2::waitset::WaitSetRunResult;
use std::rc::Rc;

/// A termination signal iceoryx2 caught.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Signal {
    /// SIGINT (Ctrl-C).
    Interrupt,
    /// SIGTERM.
    Terminate,
}

/// Why [`Waiter::wait`] returned: the events it collected (counts of
/// notifications, which coalesce) or the timeout, or a signal.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Wake {
    /// "New transitions" notifications.
    pub data: u64,
    /// Hellos: connect the subscriber and update the weights publisher.
    pub hello: u64,
    /// Actor notifiers created.
    pub joined: u64,
    /// Actor notifiers dropped (clean exit).
    pub left: u64,
    /// Dead actors found by a dead-node cleanup.
    pub died: u64,
    /// Events with other ids.
    pub other: u64,
    /// Nothing arrived within the timeout.
    pub timed_out: bool,
    /// iceoryx2 caught SIGINT/SIGTERM: the learner should stop.
    pub signal: Option<Signal>,
}

impl Wake {
    /// Whether a hello or a new actor asks the learner to connect.
    pub fn needs_connect(&self) -> bool {
        self.hello > 0 || self.joined > 0
    }
}

/// Sleeps until actors notify, a timeout passes or a termination signal
/// arrives; never busy-polls. `!Send`.
pub struct Waiter {
    waitset: WaitSet<Svc>,
    listener: Listener<Svc>,
    signal_handling: bool,
    node: Rc<Node<Svc>>,
}

impl Waiter {
    /// A waiter on `node`'s run's transitions event.
    pub fn new(node: &PiperNode) -> Result<Waiter, IpcError> {
        let event = services::transitions_event(node)?;
        let listener = event
            .listener_builder()
            .create()
            .map_err(iox("transitions listener"))?;
        let waitset = WaitSetBuilder::new()
            .signal_handling_mode(node.config().signal_mode())
            .create::<Svc>()
            .map_err(iox("waitset"))?;
        Ok(Waiter {
            waitset,
            listener,
            signal_handling: node.config().signal_handling,
            node: Rc::clone(node.node()),
        })
    }

    /// Blocks for at most `timeout` until an event arrives, then collects
    /// every pending event (so the next wait sleeps again). Events that were
    /// already pending return at once. A termination signal wakes the wait
    /// when this thread receives it; one that another thread of the process
    /// handled is noticed when the wait ends (within `timeout`), so keep
    /// timeouts short (≈ 100 ms). Once seen, the signal is reported by every
    /// later wait, without sleeping.
    pub fn wait(&self, timeout: Duration) -> Result<Wake, IpcError> {
        // A signal seen earlier (by any thread) is reported without sleeping.
        let timeout = if latched_signal().is_some() {
            Duration::ZERO
        } else {
            timeout
        };
        let mut woke = false;
        let result = {
            // The guard borrows both the waitset and the listener, so it is
            // attached per wait (one epoll_ctl each way) rather than stored.
            let guard = self
                .waitset
                .attach_notification(&self.listener)
                .map_err(iox("waitset attach"))?;
            self.waitset
                .wait_and_process_once_with_timeout(
                    |id| {
                        if id.has_event_from(&guard) {
                            woke = true;
                        }
                        CallbackProgression::Continue
                    },
                    timeout,
                )
                .map_err(iox("waitset wait"))?
        };
        match result {
            WaitSetRunResult::Interrupt => latch_signal(Signal::Interrupt),
            WaitSetRunResult::TerminationRequest => latch_signal(Signal::Terminate),
            WaitSetRunResult::StopRequest | WaitSetRunResult::AllEventsHandled => {
                // A signal handled by another thread does not interrupt our
                // epoll; iceoryx2 only looks at its flag when a wait starts.
                if self.signal_handling && self.node.wait(Duration::ZERO).is_err() {
                    latch_signal(Signal::Terminate);
                }
            }
        }
        let mut wake = Wake {
            signal: latched_signal(),
            ..Wake::default()
        };
        self.listener
            .try_wait(|e| {
                let slot = match e.id.as_value() {
                    EVENT_DATA => &mut wake.data,
                    EVENT_HELLO => &mut wake.hello,
                    EVENT_NOTIFIER_CREATED => &mut wake.joined,
                    EVENT_NOTIFIER_DROPPED => &mut wake.left,
                    EVENT_NOTIFIER_DEAD => &mut wake.died,
                    _ => &mut wake.other,
                };
                *slot += e.count;
            })
            .map_err(iox("listener drain"))?;
        let any = wake.data + wake.hello + wake.joined + wake.left + wake.died + wake.other > 0;
        wake.timed_out = !woke && !any && wake.signal.is_none();
        Ok(wake)
    }
}
