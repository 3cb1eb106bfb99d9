//! The transition stream of one actor host: at-least-once on the wire,
//! exactly once into the learner.
//!
//! - [`Outbox`] (actor host): records leave the actors' queues only while
//!   the window of unacknowledged records has room, so a learner host that
//!   stops acknowledging (link down, learner busy) stalls the actors through
//!   their own lossless backpressure. Unacknowledged batches are sent again,
//!   in order, when no acknowledgement arrived for a while.
//! - [`Inbox`] (learner host): per `(host, epoch)` the next expected
//!   sequence number; records before it are duplicates (dropped and
//!   counted), a batch starting after it arrived ahead of a lost one
//!   (dropped and counted; the sender resends from the acknowledged point).

use super::wire::BATCH_RECORDS;
use piper_protocol::transition::Transition;
use std::collections::VecDeque;
use std::time::{Duration, Instant};

/// A batch in flight.
#[derive(Clone, Debug)]
pub struct Sent {
    /// Sequence number of its first record.
    pub first_seq: u64,
    /// Its records.
    pub records: Vec<Transition>,
}

/// The actor host's side of the stream.
#[derive(Debug)]
pub struct Outbox {
    /// The stream's epoch.
    pub epoch: u64,
    next_seq: u64,
    window: VecDeque<Sent>,
    in_flight: usize,
    capacity: usize,
    /// When the oldest unacknowledged batch was (re)sent or last acknowledged.
    last_progress: Instant,
    /// Batches sent again.
    pub resent: u64,
}

impl Outbox {
    /// A stream `epoch` holding at most `capacity` unacknowledged records.
    pub fn new(epoch: u64, capacity: usize) -> Outbox {
        Outbox {
            epoch,
            next_seq: 0,
            window: VecDeque::new(),
            in_flight: 0,
            capacity: capacity.max(1),
            last_progress: Instant::now(),
            resent: 0,
        }
    }

    /// How many more records may be taken from the actors now.
    pub fn room(&self) -> usize {
        self.capacity.saturating_sub(self.in_flight)
    }

    /// Unacknowledged records.
    pub fn in_flight(&self) -> usize {
        self.in_flight
    }

    /// Numbers `records` (at most [`Outbox::room`]) into batches of at most
    /// [`BATCH_RECORDS`], keeps them until acknowledged and returns them to send.
    pub fn push(&mut self, records: &[Transition]) -> impl Iterator<Item = &Sent> {
        let start = self.window.len();
        for chunk in records.chunks(BATCH_RECORDS) {
            if self.window.is_empty() {
                self.last_progress = Instant::now();
            }
            self.window.push_back(Sent {
                first_seq: self.next_seq,
                records: chunk.to_vec(),
            });
            self.next_seq += chunk.len() as u64;
            self.in_flight += chunk.len();
        }
        self.window.range(start..)
    }

    /// Takes an acknowledgement: every record before `next_seq` arrived.
    /// Returns how many records it released.
    pub fn ack(&mut self, epoch: u64, next_seq: u64) -> usize {
        if epoch != self.epoch {
            return 0;
        }
        let mut released = 0;
        while let Some(front) = self.window.front() {
            if front.first_seq + front.records.len() as u64 > next_seq {
                break;
            }
            released += front.records.len();
            self.window.pop_front();
        }
        if released > 0 {
            self.in_flight -= released;
            self.last_progress = Instant::now();
        }
        released
    }

    /// The unacknowledged batches to send again, in order, if nothing was
    /// acknowledged for `after`, or at once with `force` (the link is back).
    pub fn due_again(&mut self, after: Duration, force: bool) -> impl Iterator<Item = &Sent> {
        let due = !self.window.is_empty() && (force || self.last_progress.elapsed() >= after);
        let n = if due { self.window.len() } else { 0 };
        if due {
            self.last_progress = Instant::now();
            self.resent += n as u64;
        }
        self.window.range(..n)
    }
}

/// Counters of one actor host's stream at the learner host.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct InboxCounts {
    /// Records handed on (each exactly once).
    pub delivered: u64,
    /// Records that arrived again (a resend) and were dropped.
    pub duplicates: u64,
    /// Batches that arrived ahead of a missing one (lost on the wire, e.g.
    /// sent before the link was up) and were dropped; the sender resends
    /// from the acknowledged point.
    pub ahead: u64,
    /// Records that failed validation (dropped; still acknowledged).
    pub rejected: u64,
    /// Streams started (relay incarnations of that host).
    pub epochs: u64,
    /// Delivered records that neither continue their (actor, env) episode
    /// nor start a later one: an end-to-end check of exactly-once, in-order
    /// delivery (counted by the learner host's relay).
    pub sequence_breaks: u64,
    /// Records that arrived after the learner's `Shutdown` and that no
    /// learner took (it had gone): dropped, still acknowledged, so the
    /// actor host can finish.
    pub after_shutdown: u64,
}

/// The learner host's side of one actor host's stream.
#[derive(Clone, Debug, Default)]
pub struct Inbox {
    epoch: Option<u64>,
    next_seq: u64,
    /// Counters.
    pub counts: InboxCounts,
}

impl Inbox {
    /// How many leading records of a batch of `len` records were handled
    /// already: the batch's new records are `records[skip..]`, in order
    /// (none, `skip = len`, for a duplicate or a batch ahead of a lost
    /// one). A batch of another epoch starts a new stream.
    pub fn accept(&mut self, epoch: u64, first_seq: u64, len: usize) -> usize {
        if self.epoch != Some(epoch) {
            if first_seq != 0 {
                // The start of a new stream was lost: wait for the resend.
                self.counts.ahead += 1;
                return len;
            }
            self.epoch = Some(epoch);
            self.next_seq = 0;
            self.counts.epochs += 1;
        }
        if first_seq > self.next_seq {
            self.counts.ahead += 1;
            return len;
        }
        let skip = ((self.next_seq - first_seq) as usize).min(len);
        self.counts.duplicates += skip as u64;
        skip
    }

    /// Marks the next record of the stream as handled (delivered or rejected).
    pub fn advance(&mut self) {
        self.next_seq += 1;
    }

    /// The acknowledgement to send: (epoch, next expected sequence number).
    pub fn ack(&self) -> Option<(u64, u64)> {
        self.epoch.map(|e| (e, self.next_seq))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn records(from: u32, n: u32) -> Vec<Transition> {
        (from..from + n)
            .map(|i| {
                let mut t = Transition::zeroed(25, 4);
                t.step = i;
                t
            })
            .collect()
    }

    /// Delivers what the inbox accepts, returning the step numbers.
    fn deliver(inbox: &mut Inbox, epoch: u64, s: &Sent, seen: &mut Vec<u32>) {
        let skip = inbox.accept(epoch, s.first_seq, s.records.len());
        for t in &s.records[skip..] {
            seen.push(t.step);
            inbox.advance();
        }
    }

    #[test]
    fn lost_and_repeated_batches_reach_the_learner_exactly_once_in_order() {
        let mut out = Outbox::new(7, 100);
        let mut inbox = Inbox::default();
        let mut seen = Vec::new();
        let first: Vec<Sent> = out.push(&records(0, 70)).cloned().collect(); // 3 batches: 32, 32, 6
        assert_eq!(first.len(), 3);
        assert_eq!(out.room(), 30);
        // Batch 0 arrives, batch 1 is lost, batch 2 arrives (a gap).
        deliver(&mut inbox, 7, &first[0], &mut seen);
        deliver(&mut inbox, 7, &first[2], &mut seen);
        assert_eq!(inbox.counts.ahead, 1);
        let (e, next) = inbox.ack().expect("ack");
        assert_eq!(out.ack(e, next), 32);
        // No further acknowledgement: everything left is sent again, in order.
        let again: Vec<Sent> = out.due_again(Duration::ZERO, false).cloned().collect();
        assert_eq!(again.len(), 2);
        for s in &again {
            deliver(&mut inbox, 7, s, &mut seen);
        }
        // ... and once more (the acknowledgement was lost): all duplicates.
        for s in &again {
            deliver(&mut inbox, 7, s, &mut seen);
        }
        assert_eq!(seen, (0..70).collect::<Vec<_>>());
        assert_eq!(inbox.counts.duplicates, 38);
        let (e, next) = inbox.ack().expect("ack");
        assert_eq!(out.ack(e, next), 38);
        assert_eq!(out.in_flight(), 0);
        assert_eq!(out.due_again(Duration::ZERO, true).count(), 0);
        // A stale acknowledgement of another stream changes nothing.
        out.push(&records(70, 5)).for_each(drop);
        assert_eq!(out.ack(8, 1000), 0);
        // A restarted sender (new epoch) starts a new stream at 0.
        let mut restarted = Outbox::new(9, 100);
        let s: Vec<Sent> = restarted.push(&records(0, 3)).cloned().collect();
        deliver(&mut inbox, 9, &s[0], &mut seen);
        assert_eq!(inbox.ack(), Some((9, 3)));
        assert_eq!(inbox.counts.epochs, 2);
    }

    #[test]
    fn a_resend_is_due_only_after_the_timeout_without_progress() {
        let mut out = Outbox::new(1, 10);
        assert!(
            out.due_again(Duration::ZERO, true).count() == 0,
            "nothing in flight"
        );
        out.push(&records(0, 10)).for_each(drop);
        assert_eq!(out.room(), 0);
        assert_eq!(out.due_again(Duration::from_secs(60), false).count(), 0);
        assert_eq!(out.due_again(Duration::from_secs(60), true).count(), 1);
        assert_eq!(out.resent, 1);
    }
}
