//! burn networks and parameter utilities.

pub mod critic;
pub mod mlp;
pub mod params;
pub mod policy;
