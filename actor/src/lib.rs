//! PIPER actors: Fetch environments stepped in rapier3d, built from the same
//! [`piper_oracle::Model`] the oracle reads, and annotated with its dynamics;
//! the actor loop ([`worker`]) and deterministic evaluation ([`eval`]).

pub mod env;
pub mod eval;
pub mod record;
pub mod worker;
