//! The rapier world of a scene: every rapier set in one cloneable bundle, so
//! that a snapshot is a plain clone and restoring it is bit-exact (see
//! `docs/notes/rapier.md` §6: in-place resets are not bitwise reproducible,
//! restored clones are).

use rapier3d_f64::prelude::*;

/// All rapier state of a scene except the (stateless) pipeline.
#[derive(Clone)]
pub(crate) struct World {
    pub islands: IslandManager,
    pub broad_phase: BroadPhaseBvh,
    pub narrow_phase: NarrowPhase,
    pub bodies: RigidBodySet,
    pub colliders: ColliderSet,
    pub impulse_joints: ImpulseJointSet,
    pub multibody_joints: MultibodyJointSet,
    pub soft_bodies: SoftBodySet,
    pub ccd: CCDSolver,
}

impl World {
    /// An empty world.
    pub fn new() -> World {
        World {
            islands: IslandManager::new(),
            broad_phase: BroadPhaseBvh::new(),
            narrow_phase: NarrowPhase::new(),
            bodies: RigidBodySet::new(),
            colliders: ColliderSet::new(),
            impulse_joints: ImpulseJointSet::new(),
            multibody_joints: MultibodyJointSet::new(),
            soft_bodies: SoftBodySet::new(),
            ccd: CCDSolver::new(),
        }
    }

    /// One `PhysicsPipeline::step` of `params.dt` (a zero `dt` only applies
    /// user changes, runs forward kinematics and updates contacts).
    pub fn step(
        &mut self,
        pipeline: &mut PhysicsPipeline,
        gravity: Vector,
        params: &IntegrationParameters,
    ) {
        pipeline.step(
            gravity,
            params,
            &mut self.islands,
            &mut self.broad_phase,
            &mut self.narrow_phase,
            &mut self.bodies,
            &mut self.colliders,
            &mut self.impulse_joints,
            &mut self.multibody_joints,
            &mut self.soft_bodies,
            &mut self.ccd,
            &(),
            &(),
        );
    }

    /// A zero-length step (see [`World::step`]).
    pub fn settle(
        &mut self,
        pipeline: &mut PhysicsPipeline,
        gravity: Vector,
        params: &IntegrationParameters,
    ) {
        let mut zero = *params;
        zero.dt = 0.0;
        self.step(pipeline, gravity, &zero);
    }

    /// Overwrites `self` with `other`, reusing allocations where rapier's
    /// `clone_from` does.
    pub fn restore_from(&mut self, other: &World) {
        self.islands.clone_from(&other.islands);
        self.broad_phase.clone_from(&other.broad_phase);
        self.narrow_phase.clone_from(&other.narrow_phase);
        self.bodies.clone_from(&other.bodies);
        self.colliders.clone_from(&other.colliders);
        self.impulse_joints.clone_from(&other.impulse_joints);
        self.multibody_joints.clone_from(&other.multibody_joints);
        self.soft_bodies.clone_from(&other.soft_bodies);
        self.ccd.clone_from(&other.ccd);
    }
}
