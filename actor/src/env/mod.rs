//! The Fetch manipulation tasks (Gymnasium-Robotics Fetch*-v4 semantics) on
//! rapier3d: task definitions, rewards, observations, the physics scene built
//! from the oracle's model, and the low-level controllers.

/// The revision of the simulated physics, recorded in every run
/// (`summary.json`'s `env_physics`) so that results from different physics
/// are not pooled and a checkpoint is not resumed under other physics.
/// Bump it with any change that alters trajectories.
///
/// - 1: rapier's round friction cone on every contact (every run of a
///   binary before 2026-12-24's commit c923327).
/// - 2: MuJoCo's pyramidal cone on the object's contacts
///   (`vendor/README.md`, rapier's fourth change).
/// - 3: MuJoCo's soft contact (impedance, `solref`/`solimp`/margin) on the
///   normal rows of the robot's contacts with the object
///   (`scene::soft_contact`, rapier's fifth change).
/// - 4: the multibody's Coriolis, centrifugal and gyroscopic forces explicit,
///   as in MuJoCo's Euler step (`IntegrationParameters::multibody_explicit_coriolis`,
///   rapier's seventh change; 2026-12-25).
/// - 5: the Cartesian controller's weld as Gymnasium's: it holds the
///   gripper link's origin (not the grip site), the mocap's orientation is
///   reset to the gripper's plus (1, 0, 1, 0) every step, its rotation
///   rows have MuJoCo's half-angle regulariser, and the joints' damping
///   within a step leaks through it (`control`; 2026-12-25).
///
/// Binaries before 8ea5e7d record no revision: their runs are revision 1,
/// or 2 for those of c923327 … 8ea5e7d.
pub const PHYSICS_REVISION: u32 = 5;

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
