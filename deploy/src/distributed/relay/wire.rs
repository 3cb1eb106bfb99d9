//! What the two relays of a run say to each other over zenoh: postcard
//! messages on a few key expressions.
//!
//! | key | from → to | message | congestion |
//! |---|---|---|---|
//! | `piper/<run>/up/<host>` | actor host → learner host | [`Up`] | block |
//! | `piper/<run>/down/<host>` | learner host → one actor host | [`Down::Ack`] | block |
//! | `piper/<run>/down/all` | learner host → every actor host | [`Down::Control`], [`Down::Weights`] | block |
//! | `piper/<run>/host/<host>` | liveliness token of an actor host's relay | — | — |
//!
//! Transitions travel in [`Up::Batch`]es: consecutive records of one
//! actor host's stream, numbered from `first_seq`, as the raw
//! little-endian bytes of [`piper_protocol::transition::bytes`]. Each
//! stream is `(host, epoch)`; the epoch is drawn at random when an actor
//! host's relay starts, so a restarted relay starts a new stream. The
//! learner host acknowledges with the next sequence number it expects,
//! cumulatively, once every record before it was delivered into the
//! learner's shared-memory queue.

use anyhow::{Result, anyhow, bail};
use piper_protocol::control::Control;
use piper_protocol::stats::ActorStats;
use piper_protocol::transition::{Transition, bytes};
use piper_protocol::weights::WeightsHeader;
use serde::{Deserialize, Serialize};

/// Version of the relay messages; a relay refuses any other.
pub const WIRE_VERSION: u16 = 1;

/// Most records in one [`Up::Batch`] (≈ 44 kB: one zenoh batch, no fragments).
pub const BATCH_RECORDS: usize = 32;

/// Actor host → learner host.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Up {
    /// Consecutive transitions of the stream `epoch`, the first numbered `first_seq`.
    Batch {
        /// The stream (the sending relay's incarnation).
        epoch: u64,
        /// Sequence number of the first record.
        first_seq: u64,
        /// `n × bytes::BYTES` bytes.
        records: Vec<u8>,
    },
    /// An actor's heartbeat.
    Heartbeat(Control),
    /// An actor's progress record.
    Stats(ActorStats),
}

/// Learner host → actor hosts.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Down {
    /// Every record of stream `epoch` before `next_seq` reached the learner.
    Ack {
        /// The stream.
        epoch: u64,
        /// The next sequence number the learner host expects.
        next_seq: u64,
    },
    /// A learner heartbeat or command.
    Control(Control),
    /// The newest policy weights.
    Weights {
        /// Their header (validated on arrival).
        header: WeightsHeader,
        /// `header.param_count` floats.
        data: Vec<f32>,
        /// When the learner host's relay sent them (Unix ns).
        sent_unix_ns: u64,
    },
}

/// A message with its version in front.
#[derive(Serialize, Deserialize)]
struct Envelope<T> {
    version: u16,
    body: T,
}

/// Encodes a message.
pub fn encode<T: Serialize>(body: &T) -> Result<Vec<u8>> {
    postcard::to_stdvec(&Envelope {
        version: WIRE_VERSION,
        body,
    })
    .map_err(|e| anyhow!("encode a relay message: {e}"))
}

/// Decodes a message from `from` (named in errors), refusing other versions.
pub fn decode<T: for<'de> Deserialize<'de>>(b: &[u8], from: &str) -> Result<T> {
    let version: u16 = postcard::take_from_bytes::<u16>(b)
        .map_err(|e| anyhow!("relay message from {from}: {e}"))?
        .0;
    if version != WIRE_VERSION {
        bail!(
            "relay message from {from} has wire version {version}, this relay speaks {WIRE_VERSION}"
        );
    }
    let e: Envelope<T> =
        postcard::from_bytes(b).map_err(|e| anyhow!("relay message from {from}: {e}"))?;
    Ok(e.body)
}

/// The raw bytes of `records`.
pub fn pack(records: &[Transition]) -> Vec<u8> {
    let mut b = Vec::with_capacity(records.len() * bytes::BYTES);
    for t in records {
        bytes::write(t, &mut b);
    }
    b
}

/// The records of a batch's bytes (`None` if they are not whole records).
pub fn unpack(b: &[u8]) -> Option<Vec<Transition>> {
    if !b.len().is_multiple_of(bytes::BYTES) {
        return None;
    }
    b.chunks_exact(bytes::BYTES).map(bytes::read).collect()
}

/// Key expressions of run `run`.
#[derive(Clone, Debug)]
pub struct Keys {
    run: String,
}

impl Keys {
    /// The keys of `run`.
    pub fn new(run: &str) -> Keys {
        Keys { run: run.into() }
    }

    /// Actor host `host` → learner host.
    pub fn up(&self, host: u32) -> String {
        format!("piper/{}/up/{host}", self.run)
    }

    /// Every actor host → learner host.
    pub fn up_all(&self) -> String {
        format!("piper/{}/up/*", self.run)
    }

    /// Learner host → actor host `host`.
    pub fn down(&self, host: u32) -> String {
        format!("piper/{}/down/{host}", self.run)
    }

    /// Learner host → every actor host.
    pub fn down_all(&self) -> String {
        format!("piper/{}/down/all", self.run)
    }

    /// Liveliness token of actor host `host`.
    pub fn host(&self, host: u32) -> String {
        format!("piper/{}/host/{host}", self.run)
    }

    /// Every actor host's liveliness token.
    pub fn hosts(&self) -> String {
        format!("piper/{}/host/*", self.run)
    }

    /// The host number at the end of an `up/<host>` or `host/<host>` key.
    pub fn host_of(key: &str) -> Option<u32> {
        key.rsplit('/').next()?.parse().ok()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use piper_protocol::control::SenderKind;

    #[test]
    fn messages_round_trip_and_other_versions_are_refused() {
        let mut t = Transition::zeroed(25, 4);
        t.actor = 3;
        t.step = 7;
        t.obs[2] = 0.25;
        let up = Up::Batch {
            epoch: 9,
            first_seq: 40,
            records: pack(&[t, t]),
        };
        let b = encode(&up).expect("encode");
        assert_eq!(decode::<Up>(&b, "test").expect("decode"), up);
        let Up::Batch { records, .. } = up else {
            unreachable!()
        };
        assert_eq!(unpack(&records).expect("records"), vec![t, t]);
        assert!(unpack(&records[1..]).is_none(), "a cut record");
        let hb = Down::Control(Control::heartbeat(SenderKind::Learner, 0, 5));
        let b = encode(&hb).expect("encode");
        assert_eq!(decode::<Down>(&b, "test").expect("decode"), hb);
        let mut other = b.clone();
        other[0] = 2; // postcard's varint of version 2
        let err = decode::<Down>(&other, "host 4").expect_err("version");
        assert!(err.to_string().contains("host 4"), "{err}");
        assert!(err.to_string().contains("wire version 2"), "{err}");
        assert!(decode::<Down>(&[1, 0xff, 0xff], "x").is_err(), "garbage");
    }

    #[test]
    fn keys_name_the_run_and_the_host() {
        let k = Keys::new("exp");
        assert_eq!(k.up(2), "piper/exp/up/2");
        assert_eq!(Keys::host_of(&k.up(2)), Some(2));
        assert_eq!(Keys::host_of(&k.host(11)), Some(11));
        assert_eq!(Keys::host_of(&k.down_all()), None);
    }
}
