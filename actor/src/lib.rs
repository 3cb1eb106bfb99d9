//! PIPER actors: Fetch environments stepped in rapier3d, built from the same
//! [`piper_oracle::Model`] the oracle reads, and annotated with its dynamics.
//!
//! Not implemented yet (issue: environments). The crate exists so the
//! dependency direction of `DESIGN.md` holds from the start.
