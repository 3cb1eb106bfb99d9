//! PIPER learner: networks, algorithms, replay with HER and the physics penalty.
//!
//! Today: the replay buffer with HER ([`replay`]). The networks and
//! algorithms (burn) come with the learner issue.

pub mod replay;
