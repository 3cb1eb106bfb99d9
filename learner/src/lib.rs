//! PIPER learner: networks, algorithms, replay with HER and the physics penalty.
//!
//! Today: the replay buffer with HER ([`replay`]) and the running
//! observation normaliser ([`normalize`]), and the burn building blocks
//! ([`nets`]: MLP, flat weight vectors, Polyak updates). The networks and
//! algorithms (burn) come with the learner issue.

pub mod nets;
pub mod normalize;
pub mod replay;
