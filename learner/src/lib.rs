//! PIPER learner: networks, algorithms, replay with HER and the physics penalty.
//!
//! - [`replay`]: whole episodes, HER 'future' relabelling at sample time;
//! - [`normalize`]: running observation statistics;
//! - [`nets`]: burn MLPs, the policy heads, critic ensembles, flat weights;
//! - [`batch`]: replay samples → tensors;
//! - [`algo`]: SAC, TD3, TQC (off-policy) and PPO, one file each.
//!
//! The code runs on burn's `flex` CPU backend; it names no backend type, so
//! another burn device (e.g. a GPU one, behind a cargo feature) is a change
//! of the `Device` the caller passes, not of this crate.

pub mod algo;
pub mod alloc;
pub mod batch;
pub mod config;
pub mod learner;
pub mod nets;
pub mod noise;
pub mod normalize;
pub mod physics;
pub mod replay;
