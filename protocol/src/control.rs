//! The heartbeat and control record. Every process publishes a heartbeat
//! ([`Command::None`]) every second or so on the `heartbeat` service; the
//! learner or the supervisor publishes commands (e.g. [`Command::Shutdown`])
//! on the `control` service, which actors check at step boundaries.
//!
//! Codes are `u32` fields with accessor methods, never Rust enums inside the
//! record, so any byte pattern from shared memory is a valid value.

use crate::record::{RecordError, check_version, unix_time_ns};

/// Layout version of [`Control`]: bump whenever a field changes.
pub const CONTROL_LAYOUT_VERSION: u32 = 1;

/// Who sent a [`Control`] record.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u32)]
pub enum SenderKind {
    /// An actor process.
    Actor = 1,
    /// The learner process.
    Learner = 2,
    /// The `piper` supervisor or another tool.
    Supervisor = 3,
}

impl SenderKind {
    /// From the wire code.
    pub fn from_code(code: u32) -> Option<SenderKind> {
        match code {
            1 => Some(SenderKind::Actor),
            2 => Some(SenderKind::Learner),
            3 => Some(SenderKind::Supervisor),
            _ => None,
        }
    }
}

/// What a [`Control`] record asks for.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u32)]
pub enum Command {
    /// Nothing: a heartbeat.
    None = 0,
    /// Finish the current step, flush, and exit.
    Shutdown = 1,
}

impl Command {
    /// From the wire code.
    pub fn from_code(code: u32) -> Option<Command> {
        match code {
            0 => Some(Command::None),
            1 => Some(Command::Shutdown),
            _ => None,
        }
    }
}

/// A heartbeat or a command.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Control {
    /// [`CONTROL_LAYOUT_VERSION`] of the writer.
    pub layout_version: u32,
    /// [`SenderKind`] code.
    pub sender_kind: u32,
    /// Sender id (actor id; 0 for the learner and supervisor).
    pub id: u32,
    /// Sender's operating-system process id.
    pub pid: u32,
    /// Sender's record counter (gaps mean lost records).
    pub seq: u64,
    /// [`Command`] code.
    pub command: u32,
    /// Padding (zero).
    pub _pad: u32,
    /// When the record was written (Unix ns).
    pub unix_ns: u64,
}

impl Control {
    /// A record from this process, stamped now.
    pub fn new(sender: SenderKind, id: u32, seq: u64, command: Command) -> Control {
        Control {
            layout_version: CONTROL_LAYOUT_VERSION,
            sender_kind: sender as u32,
            id,
            pid: std::process::id(),
            seq,
            command: command as u32,
            _pad: 0,
            unix_ns: unix_time_ns(),
        }
    }

    /// A heartbeat ([`Command::None`]) from this process.
    pub fn heartbeat(sender: SenderKind, id: u32, seq: u64) -> Control {
        Control::new(sender, id, seq, Command::None)
    }

    /// The sender kind, `None` for an unknown code.
    pub fn sender(&self) -> Option<SenderKind> {
        SenderKind::from_code(self.sender_kind)
    }

    /// The command, `None` for an unknown code.
    pub fn command(&self) -> Option<Command> {
        Command::from_code(self.command)
    }

    /// Checks the layout version and both codes.
    pub fn validate(&self) -> Result<(), RecordError> {
        check_version("Control", CONTROL_LAYOUT_VERSION, self.layout_version)?;
        if self.sender().is_none() {
            return Err(RecordError::UnknownCode {
                record: "Control",
                field: "sender_kind",
                got: self.sender_kind,
            });
        }
        if self.command().is_none() {
            return Err(RecordError::UnknownCode {
                record: "Control",
                field: "command",
                got: self.command,
            });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn size_is_fixed() {
        assert_eq!(std::mem::size_of::<Control>(), 40);
    }

    #[test]
    fn validation_and_codes() {
        let c = Control::new(SenderKind::Learner, 0, 5, Command::Shutdown);
        assert_eq!(c.validate(), Ok(()));
        assert_eq!(c.sender(), Some(SenderKind::Learner));
        assert_eq!(c.command(), Some(Command::Shutdown));
        assert_eq!(c.pid, std::process::id());
        let h = Control::heartbeat(SenderKind::Actor, 3, 1);
        assert_eq!(h.command(), Some(Command::None));
        assert!(h.unix_ns > 0);
        let mut bad = h;
        bad.command = 7;
        assert_eq!(
            bad.validate().map_err(|e| e.to_string()),
            Err("Control command code 7 is unknown".to_string())
        );
        bad = h;
        bad.sender_kind = 0;
        assert!(matches!(
            bad.validate(),
            Err(RecordError::UnknownCode {
                field: "sender_kind",
                ..
            })
        ));
        assert!(matches!(
            Control::default().validate(),
            Err(RecordError::Version { .. })
        ));
    }
}
