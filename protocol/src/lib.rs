//! What crosses a PIPER process boundary.
//!
//! - [`transition::Transition`]: the fixed-size annotated step record.
//! - [`weights::WeightsHeader`]: the header of the weights broadcast (the
//!   payload is the flat vector of [`policy`]).
//! - [`stats`] and [`control`]: progress, heartbeat and shutdown records.
//! - [`service`]: the service naming scheme `piper/<run>/<service>`.
//! - [`fetch`]: the Fetch facts every crate shares (dofs, effort limits,
//!   control period, observation layout).
//! - With the `ipc` feature, [`ipc`]: the iceoryx2 ports over all of them.
//!
//! Every shared-memory record is `#[repr(C)]` plain data with a manual
//! `ZeroCopySend` impl (from the dependency-free
//! `iceoryx2-bb-elementary-traits`), so without `ipc` this crate does not
//! depend on iceoryx2.

pub mod control;
pub mod fetch;
#[cfg(feature = "ipc")]
pub mod ipc;
pub mod policy;
pub mod record;
pub mod service;
pub mod stats;
pub mod transition;
pub mod weights;
mod zero_copy;

pub use service::{SERVICE_PREFIX, service_name};
