//! How the oracle model maps onto the rapier world: which rapier body carries
//! each oracle body, where each dof lives in rapier, what each collider is.

use rapier3d_f64::prelude::*;

/// What a collider belongs to, for the collision filter and the contact report.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ContactRole {
    /// A geom of the robot (its moving links and the static base it stands on).
    Robot,
    /// A geom of a static non-robot body (table, floor).
    Environment,
    /// A geom of a free-joint body (the manipulated object).
    Object,
}

/// One collider of the scene (indexed by the collider's `user_data`).
#[derive(Clone, Debug)]
pub(crate) struct ColliderInfo {
    /// The oracle geom.
    pub geom: usize,
    /// The oracle body of the geom.
    pub body: usize,
    /// Robot, environment or object.
    pub role: ContactRole,
    /// Index into [`Layout::slots`] of the rapier body carrying it.
    pub slot: usize,
    /// Index into [`Layout::fingers`] if the geom is on a finger.
    pub finger: Option<usize>,
}

/// One hinge or slide dof of the robot, simulated as a 1-dof multibody joint.
#[derive(Clone, Debug)]
pub(crate) struct RobotJoint {
    /// The oracle dof (= qvel index).
    pub dof: usize,
    /// The `qpos` index.
    pub qpos_adr: usize,
    /// MuJoCo's `qpos0` of the joint (rapier coordinate 0).
    pub qpos0: f64,
    /// Slide (prismatic, rapier axis `LinX`) rather than hinge (`AngX`).
    pub slide: bool,
    /// The child link's rapier body (also the multibody joint handle).
    pub child: RigidBodyHandle,
    /// The parent's rapier body (a link, or the fixed multibody root).
    pub parent: RigidBodyHandle,
    /// The joint axis in the parent body's frame (`local_frame1 · X`).
    pub axis_in_parent: Vector,
    /// Spring stiffness (0 when springs are disabled).
    pub stiffness: f64,
    /// Spring rest position in MuJoCo coordinates (`qpos_spring`).
    pub spring_ref: f64,
    /// The multibody holding the joint.
    pub multibody: MultibodyIndex,
    /// The child's link id in the multibody.
    pub link: usize,
    /// Index of the dof in the multibody's generalized vectors.
    pub assembly: usize,
}

impl RobotJoint {
    /// Index of the joint's coordinate in `MultibodyJoint::coords()`.
    pub fn coord_axis(&self) -> usize {
        if self.slide { 0 } else { 3 }
    }
}

/// A free-joint body, simulated as a dynamic rapier rigid body.
#[derive(Clone, Debug)]
pub(crate) struct FreeBody {
    /// The first `qpos` index (7 entries).
    pub qpos_adr: usize,
    /// The first dof index (6 entries).
    pub dof_adr: usize,
    /// The rapier body (its frame is the principal inertia frame).
    pub handle: RigidBodyHandle,
    /// Pose of the oracle body frame in the rapier body's frame.
    pub offset: Pose,
    /// Centre of mass in the oracle body frame.
    pub com: Vector,
}

/// Where an oracle body's frame is in the rapier world.
#[derive(Clone, Copy, Debug)]
pub(crate) enum BodyFrame {
    /// Rigidly attached to rapier body `slot` at pose `offset` (slot frame → body frame).
    Attached {
        /// Index into [`Layout::slots`].
        slot: usize,
        /// Pose of the body frame in the slot body's frame.
        offset: Pose,
    },
    /// A static body without a rapier body of its own: its constant world pose.
    Static(Pose),
}

/// The whole mapping.
#[derive(Clone, Debug)]
pub(crate) struct Layout {
    /// `qpos` length of the model.
    pub nq: usize,
    /// `qvel` length of the model.
    pub nv: usize,
    /// The robot's hinge/slide dofs in model dof order.
    pub robot: Vec<RobotJoint>,
    /// Free-joint bodies in model order.
    pub free: Vec<FreeBody>,
    /// Per collider `user_data`.
    pub colliders: Vec<ColliderInfo>,
    /// Per oracle body.
    pub frames: Vec<BodyFrame>,
    /// The rapier bodies created, in creation order.
    pub slots: Vec<RigidBodyHandle>,
    /// Slots of the robot's dynamic links (their forces are rewritten each step).
    pub link_slots: Vec<usize>,
    /// The multibodies (one per fixed root the arm chains hang from).
    pub multibodies: Vec<MultibodyIndex>,
    /// Oracle bodies of the fingers (leaf robot bodies moved by a slide joint).
    pub fingers: Vec<usize>,
}
