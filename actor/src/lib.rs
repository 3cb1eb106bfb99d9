//! PIPER actors: Fetch environments stepped in rapier3d, built from the same
//! [`piper_oracle::Model`] the oracle reads, and annotated with its dynamics.

pub mod env;
pub mod record;
