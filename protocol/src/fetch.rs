//! Facts about the Fetch robot and tasks (Gymnasium-Robotics Fetch*-v4) that
//! more than one crate needs, written once: the robot dofs and their effort
//! limits, the control period, and where the pieces of an observation lie.

use std::ops::Range;

/// The four Fetch tasks.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum TaskKind {
    /// `FetchReach`: move the gripper to a goal; no object.
    Reach,
    /// `FetchPush`: push a 5 cm cube to a goal on the table.
    Push,
    /// `FetchSlide`: hit a puck so that it slides to a far goal.
    Slide,
    /// `FetchPickAndPlace`: grasp the cube and bring it to a goal that may be
    /// in the air.
    PickAndPlace,
}

impl TaskKind {
    /// All tasks, in spec order.
    pub const ALL: [TaskKind; 4] = [
        TaskKind::Reach,
        TaskKind::Push,
        TaskKind::Slide,
        TaskKind::PickAndPlace,
    ];

    /// The name inside the id: `"Reach"`, `"Push"`, `"Slide"`,
    /// `"PickAndPlace"`.
    pub fn name(self) -> &'static str {
        match self {
            TaskKind::Reach => "Reach",
            TaskKind::Push => "Push",
            TaskKind::Slide => "Slide",
            TaskKind::PickAndPlace => "PickAndPlace",
        }
    }

    /// Whether the task has an object (all but Reach).
    pub fn has_object(self) -> bool {
        self != TaskKind::Reach
    }

    /// Whether the fingers move (PickAndPlace); the other tasks block the
    /// gripper closed (Gymnasium's `block_gripper`).
    pub fn gripper_opens(self) -> bool {
        self == TaskKind::PickAndPlace
    }

    /// Whether an episode can start with the object held between the
    /// fingers (an object and a gripper that opens: PickAndPlace).
    pub fn can_start_grasped(self) -> bool {
        self.has_object() && self.gripper_opens()
    }

    /// The task of a Gymnasium id, `Fetch<Task>-v4` or `Fetch<Task>Dense-v4`
    /// (exact, case-sensitive); `None` for anything else.
    pub fn from_task_id(id: &str) -> Option<TaskKind> {
        let rest = id.strip_prefix("Fetch")?.strip_suffix("-v4")?;
        let name = rest.strip_suffix("Dense").unwrap_or(rest);
        TaskKind::ALL.into_iter().find(|k| k.name() == name)
    }
}

/// Arm joints (shoulder pan … wrist roll), the first robot dofs.
pub const ARM_DOFS: usize = 7;

/// Robot dofs: the arm joints, then the right and left finger slides.
pub const ROBOT_DOFS: usize = 9;

/// Effort limits of the robot dofs (N·m; N for the finger slides), from
/// Fetch Robotics' URDF: shoulder pan, shoulder lift, upper-arm roll, elbow
/// flex, forearm roll, wrist flex, wrist roll, right and left finger.
pub const EFFORT_LIMITS: [f64; ROBOT_DOFS] =
    [33.82, 131.76, 76.94, 66.18, 29.35, 25.7, 7.36, 60.0, 60.0];

/// The orientation part of Gymnasium's mocap action (`_set_action`'s
/// `rot_ctrl`, quaternion w, x, y, z): every step the mocap's quaternion
/// becomes the gripper link's plus this, unnormalised (MuJoCo normalises
/// it), so the weld pulls the gripper about 0.59 of the way back to
/// (1, 0, 1, 0)/√2 rather than to a fixed orientation.
pub const MOCAP_ROT_CTRL: [f64; 4] = [1.0, 0.0, 1.0, 0.0];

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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn task_ids_name_their_task() {
        assert_eq!(TaskKind::from_task_id("FetchPush-v4"), Some(TaskKind::Push));
        assert_eq!(
            TaskKind::from_task_id("FetchPickAndPlaceDense-v4"),
            Some(TaskKind::PickAndPlace)
        );
        assert_eq!(
            TaskKind::from_task_id("FetchReach-v4"),
            Some(TaskKind::Reach)
        );
        for bad in ["fetchpush-v4", "FetchPush-v3", "FetchPusher-v4", "Push", ""] {
            assert_eq!(TaskKind::from_task_id(bad), None, "{bad}");
        }
    }
}
