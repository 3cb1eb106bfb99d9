//! The Fetch manipulation tasks (Gymnasium-Robotics Fetch*-v4 semantics) on
//! rapier3d: task definitions, rewards, observations, the physics scene built
//! from the oracle's model, and the low-level controllers.

pub mod annotate;
pub mod control;
pub mod fetch;
pub mod locked_scene;
pub mod obs;
pub mod reward;
pub mod rotations;
pub mod scene;
pub mod scripted;
pub mod task;
pub mod vec_env;
