//! The contact forces of the last physics step, read back from rapier's
//! solver for transition annotation.
//!
//! rapier stores, per solver contact point, the normal impulse and (with
//! [`FrictionModel::Coulomb`], which multibody contacts always use) the two
//! friction impulses, summed over the substeps of the step, in the basis
//! `d = −n`, `t₁ = d.mujoco_tangent()` (MuJoCo's contact frame, the edges of
//! the pyramidal friction cone the vendored rapier solves), `t₂ = d × t₁`, all acting on
//! collider 1's body (collider 2's body gets the opposite). The solver
//! applies them at `com + dp` with the lever arm `dp` frozen at the pair's
//! last narrow-phase update and `com` the body's centre of mass at the start
//! of the step, and builds the multibody Jacobians there once per step; the
//! report uses exactly that point. Forces are impulses / dt (average over the
//! step).
//!
//! [`FrictionModel::Coulomb`]: rapier3d_f64::prelude::FrictionModel::Coulomb

use super::convert::vec_to_na;
use super::layout::{ColliderInfo, ContactRole, Layout};
use super::world::World;
use nalgebra::Vector3;
use rapier3d_f64::math::Vector;
use rapier3d_f64::utils::OrthonormalBasis;

/// One contact point on a robot link during the last step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RobotContact {
    /// Oracle body of the robot geom (the body to pass to `jacobian::apply_force`).
    pub body: usize,
    /// Oracle geom on the robot side.
    pub geom: usize,
    /// Oracle body on the other side.
    pub other_body: usize,
    /// Oracle geom on the other side.
    pub other_geom: usize,
    /// What the other side is (environment or object; robot self-contacts are off).
    pub other: ContactRole,
    /// World point the force acted at, in the configuration at the start of the step.
    pub point: Vector3<f64>,
    /// Unit contact normal, pointing into the robot link (the direction of the normal force on it).
    pub normal: Vector3<f64>,
    /// Normal force magnitude (N, ≥ 0).
    pub normal_force: f64,
    /// Total world force on the link (normal + friction, N).
    pub force: Vector3<f64>,
}

/// Contact forces of the last [`super::Scene::step`]. Buffers are reused
/// between steps (no allocation once they have grown to the scene's size).
#[derive(Clone, Debug, Default)]
pub struct ContactReport {
    /// Every contact point with a non-zero impulse on a robot link.
    pub robot: Vec<RobotContact>,
    /// Total normal force between objects and the static environment (table,
    /// floor) (N). A 2 kg block at rest on the table reads m·g = 19.62 N.
    pub object_table_normal: f64,
    /// Total world force of the robot on the objects (N).
    pub robot_on_object: Vector3<f64>,
    /// Normal force between each finger and the objects (N), in the order of
    /// [`super::Scene::finger_bodies`].
    pub finger_object_normal: Vec<f64>,
}

impl ContactReport {
    /// An empty report for a scene with `fingers` fingers.
    pub(crate) fn new(fingers: usize) -> ContactReport {
        ContactReport {
            robot: Vec::with_capacity(64),
            object_table_normal: 0.0,
            robot_on_object: Vector3::zeros(),
            finger_object_normal: vec![0.0; fingers],
        }
    }

    /// Zeroes everything, keeping the buffers.
    pub(crate) fn clear(&mut self) {
        self.robot.clear();
        self.object_table_normal = 0.0;
        self.robot_on_object = Vector3::zeros();
        self.finger_object_normal.fill(0.0);
    }

    /// Σ over robot contacts of `force` (N): the net contact force on the robot.
    pub fn robot_total_force(&self) -> Vector3<f64> {
        self.robot.iter().map(|c| c.force).sum()
    }
}

/// One side of a contact point.
struct Side<'a> {
    info: &'a ColliderInfo,
    /// Force on this side's body.
    force: Vector,
    /// Direction of the normal force on this side's body.
    normal: Vector,
    /// The solver's frozen lever arm for this side.
    dp: Vector,
}

/// Fills `report` from the solver impulses of the step just taken.
/// `com_before[slot]` is each rapier body's centre of mass before the step.
pub(crate) fn collect(
    world: &World,
    layout: &Layout,
    com_before: &[Vector],
    dt: f64,
    report: &mut ContactReport,
) {
    report.clear();
    let inv_dt = 1.0 / dt;
    let info = |h: rapier3d_f64::prelude::ColliderHandle| {
        world
            .colliders
            .get(h)
            .and_then(|co| layout.colliders.get(co.user_data as usize))
    };
    for pair in world.narrow_phase.contact_pairs() {
        let (Some(i1), Some(i2)) = (info(pair.collider1), info(pair.collider2)) else {
            continue;
        };
        let interesting = |r: ContactRole| r != ContactRole::Environment;
        if !interesting(i1.role) && !interesting(i2.role) {
            continue;
        }
        for m in pair.solver_manifolds() {
            let d1 = -m.data.normal;
            let t1 = d1.mujoco_tangent();
            let t2 = d1.cross(t1);
            for sc in &m.data.solver_contacts {
                let cid = sc.contact_indices()[0] as usize;
                let Some(pt) = m.points.get(cid) else {
                    continue;
                };
                let imp = pt.data.impulse;
                let ti = pt.data.tangent_impulse;
                if imp == 0.0 && ti.x == 0.0 && ti.y == 0.0 {
                    continue;
                }
                let f1 = (d1 * imp + t1 * ti.x + t2 * ti.y) * inv_dt;
                let normal_force = imp * inv_dt;
                let sides = [
                    Side {
                        info: i1,
                        force: f1,
                        normal: d1,
                        dp: pt.data.solver_dp1,
                    },
                    Side {
                        info: i2,
                        force: -f1,
                        normal: -d1,
                        dp: pt.data.solver_dp2,
                    },
                ];
                for (k, side) in sides.iter().enumerate() {
                    let other = &sides[1 - k];
                    match (side.info.role, other.info.role) {
                        (ContactRole::Robot, other_role) => {
                            let com = com_before.get(side.info.slot).copied().unwrap_or_default();
                            report.robot.push(RobotContact {
                                body: side.info.body,
                                geom: side.info.geom,
                                other_body: other.info.body,
                                other_geom: other.info.geom,
                                other: other_role,
                                point: vec_to_na(com + side.dp),
                                normal: vec_to_na(side.normal),
                                normal_force,
                                force: vec_to_na(side.force),
                            });
                            if other_role == ContactRole::Object {
                                report.robot_on_object += vec_to_na(other.force);
                                if let Some(f) = side.info.finger
                                    && let Some(slot) = report.finger_object_normal.get_mut(f)
                                {
                                    *slot += normal_force;
                                }
                            }
                        }
                        (ContactRole::Object, ContactRole::Environment) => {
                            report.object_table_normal += normal_force;
                        }
                        _ => {}
                    }
                }
            }
        }
    }
}
