//! Facts about the Fetch robot and tasks (Gymnasium-Robotics Fetch*-v4) that
//! more than one crate needs, written once: the robot dofs and their effort
//! limits, the control period, and where the pieces of an observation lie.

use std::ops::Range;

/// Arm joints (shoulder pan … wrist roll), the first robot dofs.
pub const ARM_DOFS: usize = 7;

/// Robot dofs: the arm joints, then the right and left finger slides.
pub const ROBOT_DOFS: usize = 9;

/// Effort limits of the robot dofs (N·m; N for the finger slides), from
/// Fetch Robotics' URDF: shoulder pan, shoulder lift, upper-arm roll, elbow
/// flex, forearm roll, wrist flex, wrist roll, right and left finger.
pub const EFFORT_LIMITS: [f64; ROBOT_DOFS] =
    [33.82, 131.76, 76.94, 66.18, 29.35, 25.7, 7.36, 60.0, 60.0];

/// Physics steps per control step (Gymnasium's `n_substeps`).
pub const SUBSTEPS: usize = 20;

/// Physics step of the task models (their MJCF `timestep`, s).
pub const TIMESTEP: f64 = 0.002;

/// Control period `SUBSTEPS · TIMESTEP` = 0.04 s (Gymnasium's `dt`).
pub const CONTROL_PERIOD: f64 = SUBSTEPS as f64 * TIMESTEP;

/// The 25-value observation of the object tasks (Push, Slide,
/// PickAndPlace). Velocities are multiplied by [`CONTROL_PERIOD`].
pub mod object_obs {
    use super::Range;
    /// Grip-site position.
    pub const GRIP_POS: Range<usize> = 0..3;
    /// Object position.
    pub const OBJECT_POS: Range<usize> = 3..6;
    /// Object position − grip position.
    pub const OBJECT_REL_POS: Range<usize> = 6..9;
    /// Finger positions [r, l].
    pub const FINGERS: Range<usize> = 9..11;
    /// Object Euler angles.
    pub const OBJECT_ROT: Range<usize> = 11..14;
    /// (Object velocity − grip velocity) · dt.
    pub const OBJECT_REL_VEL: Range<usize> = 14..17;
    /// Object angular velocity · dt.
    pub const OBJECT_ANG_VEL: Range<usize> = 17..20;
    /// Grip velocity · dt.
    pub const GRIP_VEL: Range<usize> = 20..23;
    /// Finger velocities · dt.
    pub const FINGER_VEL: Range<usize> = 23..25;
}

/// The 10-value observation of Reach.
pub mod reach_obs {
    use super::Range;
    /// Grip-site position.
    pub const GRIP_POS: Range<usize> = 0..3;
    /// Finger positions [r, l].
    pub const FINGERS: Range<usize> = 3..5;
    /// Grip velocity · dt.
    pub const GRIP_VEL: Range<usize> = 5..8;
    /// Finger velocities · dt.
    pub const FINGER_VEL: Range<usize> = 8..10;
}

/// The object's world velocity from an object-task observation.
pub fn object_velocity(obs: &[f32]) -> [f32; 3] {
    let dt = CONTROL_PERIOD as f32;
    std::array::from_fn(|k| {
        (obs[object_obs::OBJECT_REL_VEL.start + k] + obs[object_obs::GRIP_VEL.start + k]) / dt
    })
}
