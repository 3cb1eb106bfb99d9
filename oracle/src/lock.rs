//! Reducing a model by locking joints at given values: the locked joints'
//! displacements are baked into their bodies' frames and the joints removed.
//!
//! The Fetch robot's base slides (damping 1e11), torso lift (1e7) and head
//! joints barely move in the tasks; the environments lock them at their reset
//! values so that the simulated and the annotated system is the 7-joint arm
//! plus the two fingers (and the object's free joint).

use crate::compile_common::{add_body, add_joint, finish, new_model};
use crate::error::{OracleError, Result, check_vector};
use crate::model::{Actuator, Equality, JointKind, Model};
use nalgebra::{Quaternion, Unit, UnitQuaternion, Vector3};

/// A model with some joints locked, and where its coordinates come from.
#[derive(Clone, Debug)]
pub struct Locked {
    /// The reduced model.
    pub model: Model,
    /// For each `qpos` entry of the reduced model, its index in the original.
    pub qpos_index: Vec<usize>,
    /// For each dof of the reduced model, its index in the original.
    pub dof_index: Vec<usize>,
    /// For each joint of the reduced model, its index in the original.
    pub joint_index: Vec<usize>,
}

impl Locked {
    /// The reduced model's `qpos` taken from a full `qpos` of the original.
    pub fn qpos_from(&self, full: &[f64]) -> Vec<f64> {
        self.qpos_index.iter().map(|&i| full[i]).collect()
    }

    /// The reduced model's `qvel` taken from a full `qvel` of the original.
    pub fn qvel_from(&self, full: &[f64]) -> Vec<f64> {
        self.dof_index.iter().map(|&i| full[i]).collect()
    }
}

/// Locks the joints `locked` (indices into `model.joints`) at their values in
/// `qpos` (a full configuration of `model`).
///
/// The locked joints of a body must come before its free joints (their
/// transforms are composed into the body frame, in which later joints are
/// expressed); an actuator or joint equality on a locked joint is an error.
pub fn lock_joints(model: &Model, locked: &[usize], qpos: &[f64]) -> Result<Locked> {
    check_vector("qpos", qpos, model.nq)?;
    let err = |message: String| OracleError::Model {
        path: model.source.as_ref().clone(),
        message,
    };
    let mut is_locked = vec![false; model.joints.len()];
    for &j in locked {
        let jnt = model.joints.get(j).ok_or_else(|| OracleError::NotFound {
            kind: "joint",
            name: j.to_string(),
        })?;
        is_locked[j] = true;
        let body = &model.bodies[jnt.body];
        let before = body.joint_start..j;
        if before.clone().any(|k| !locked.contains(&k)) {
            return Err(err(format!(
                "cannot lock joint '{}' after an unlocked joint of body '{}'",
                jnt.name.as_deref().unwrap_or("?"),
                body.name.as_deref().unwrap_or("?")
            )));
        }
    }
    let mut out = new_model(model.source.clone(), model.bodies[0].loc.clone());
    out.opt = model.opt.clone();
    let (mut qpos_index, mut dof_index, mut joint_index) = (Vec::new(), Vec::new(), Vec::new());
    for (b, body) in model.bodies.iter().enumerate().skip(1) {
        let (mut pos, mut quat) = (body.pos, body.quat);
        let joints = body.joint_start..body.joint_start + body.joint_count;
        for j in joints.clone().filter(|&j| is_locked[j]) {
            let jnt = &model.joints[j];
            let a = jnt.qpos_adr;
            let (dp, dq) = match jnt.kind {
                JointKind::Slide => (
                    jnt.axis * (qpos[a] - model.qpos0[a]),
                    UnitQuaternion::identity(),
                ),
                JointKind::Hinge => {
                    let r = UnitQuaternion::from_axis_angle(
                        &Unit::new_unchecked(jnt.axis),
                        qpos[a] - model.qpos0[a],
                    );
                    (jnt.pos - r * jnt.pos, r)
                }
                JointKind::Ball => {
                    let r = UnitQuaternion::from_quaternion(Quaternion::new(
                        qpos[a],
                        qpos[a + 1],
                        qpos[a + 2],
                        qpos[a + 3],
                    ));
                    (jnt.pos - r * jnt.pos, r)
                }
                JointKind::Free => {
                    // The pose is qpos itself (the body is a child of the world).
                    let r = UnitQuaternion::from_quaternion(Quaternion::new(
                        qpos[a + 3],
                        qpos[a + 4],
                        qpos[a + 5],
                        qpos[a + 6],
                    ));
                    pos = Vector3::new(qpos[a], qpos[a + 1], qpos[a + 2]);
                    quat = r;
                    continue;
                }
            };
            pos += quat * dp;
            quat *= dq;
        }
        let id = add_body(
            &mut out,
            body.name.clone(),
            body.parent,
            pos,
            quat,
            body.loc.clone(),
        );
        debug_assert_eq!(id, b);
        let nb = &mut out.bodies[id];
        nb.mass = body.mass;
        nb.ipos = body.ipos;
        nb.inertia = body.inertia;
        nb.mocap = body.mocap;
        for j in joints.filter(|&j| !is_locked[j]) {
            let jnt = &model.joints[j];
            let (a, d) = (jnt.qpos_adr, jnt.dof_adr);
            let (nq, nv) = (jnt.kind.nq(), jnt.kind.nv());
            add_joint(
                &mut out,
                jnt.clone(),
                &model.qpos0[a..a + nq],
                &model.qpos_spring[a..a + nq],
            );
            qpos_index.extend(a..a + nq);
            dof_index.extend(d..d + nv);
            joint_index.push(j);
        }
    }
    let new_joint = |j: usize| joint_index.iter().position(|&k| k == j);
    for g in &model.geoms {
        out.geoms.push(g.clone());
    }
    out.sites = model.sites.clone();
    out.meshes = model.meshes.clone();
    out.excludes = model.excludes.clone();
    for act in &model.actuators {
        let joint = new_joint(act.joint).ok_or_else(|| {
            err(format!(
                "actuator '{}' drives a locked joint",
                act.name.as_deref().unwrap_or("?")
            ))
        })?;
        out.actuators.push(Actuator {
            joint,
            ..act.clone()
        });
    }
    for eq in &model.equalities {
        out.equalities.push(match eq {
            Equality::Joint {
                joint1,
                joint2,
                polycoef,
                active,
            } => Equality::Joint {
                joint1: new_joint(*joint1)
                    .ok_or_else(|| err("a joint equality uses a locked joint".into()))?,
                joint2: match joint2 {
                    Some(j) => Some(
                        new_joint(*j)
                            .ok_or_else(|| err("a joint equality uses a locked joint".into()))?,
                    ),
                    None => None,
                },
                polycoef: *polycoef,
                active: *active,
            },
            other => other.clone(),
        });
    }
    Ok(Locked {
        model: finish(out)?,
        qpos_index,
        dof_index,
        joint_index,
    })
}
