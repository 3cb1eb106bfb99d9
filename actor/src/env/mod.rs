//! The Fetch manipulation tasks (Gymnasium-Robotics Fetch*-v4 semantics) on
//! rapier3d: task definitions, rewards, observations, the physics scene built
//! from the oracle's model, and the low-level controllers.

pub mod control;
pub mod reward;
pub mod rotations;
pub mod task;
