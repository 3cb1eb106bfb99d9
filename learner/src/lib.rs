//! PIPER learner: networks, algorithms, replay with HER and the physics penalty.
//!
//! - [`replay`]: whole episodes, HER 'future' relabelling at sample time;
//! - [`normalize`]: running observation statistics;
//! - [`nets`]: burn MLPs, the policy heads, critic ensembles, flat weights;
//! - [`batch`]: replay samples → tensors;
//! - [`algo`]: SAC, TD3, TQC (off-policy) and PPO, one file each.
//!
//! - [`device`]: burn's `flex` CPU backend, or its `wgpu` GPU backend in a
//!   build with `--features gpu` (`net.device`).
//!
//! The code names no backend type: every tensor lives on the `Device`
//! [`device::open`] gives for the run's configuration.

pub mod algo;
pub mod alloc;
pub mod batch;
pub mod config;
pub mod device;
pub mod learner;
pub mod nets;
pub mod noise;
pub mod normalize;
pub mod physics;
pub mod replay;
pub mod threads;
