//! Networks (burn 0.22, `flex` backend): the MLP the actors and critics are
//! made of, and the parameter utilities every algorithm uses (flat weight
//! vectors for the actors, Polyak target updates).

pub mod mlp;
pub mod params;
