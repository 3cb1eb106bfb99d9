//! Recursive Newton–Euler with q̈ = 0: bias forces C(q,q̇)q̇ + G(q) (MuJoCo
//! `mj_rne` with `flg_acc = 0`, i.e. `qfrc_bias`), gravity alone, and Ṁq̇.

// Dof loops index several per-dof arrays (cdof, cdof_dot, qvel) in step;
// index ranges read clearer than zipped iterators here.
#![allow(clippy::needless_range_loop)]

use crate::data::Data;
use crate::error::{Result, check_vector};
use crate::model::{JointKind, Model};
use crate::spatial::Motion;

/// Fills `data.qfrc_bias` = C(q,q̇)q̇ + G(q) at the frames of the last
/// [`crate::kinematics::forward`], and `cvel`, `cdof_dot`, `cacc`, `cfrc`.
///
/// Forward pass: `v_b = v_parent + Σ S_j q̇_j`, `Ṡ_j = v × S_j` with `v` the
/// velocity accumulated before joint j (ball and free rotations use the velocity
/// before the joint for all three axes; free translations have `Ṡ = 0`),
/// `a_b = a_parent + Σ Ṡ_j q̇_j` with `a_world = −g`,
/// `f_b = I_b a_b + v_b ×* I_b v_b`. Backward pass: `f_parent += f_b`.
/// Projection: `bias_i = S_iᵀ f_{body(i)}`. Static bodies are skipped: no dof
/// reads them, and their `cvel` and `cfrc` stay zero.
pub fn bias(model: &Model, data: &mut Data, qvel: &[f64]) -> Result<()> {
    check_vector("qvel", qvel, model.nv)?;
    velocities(model, data, qvel);
    let g = gravity_vector(model);
    data.cacc[0] = Motion {
        ang: nalgebra::Vector3::zeros(),
        lin: -g,
    };
    for (b, body) in model.bodies.iter().enumerate().skip(1) {
        let mut a = data.cacc[body.parent];
        if body.is_static() {
            // At rest: the base acceleration, and no force any dof reads.
            data.cacc[b] = a;
            continue;
        }
        for d in body.dof_start..body.dof_start + body.dof_count {
            a = a.add_scaled(&data.cdof_dot[d], qvel[d]);
        }
        data.cacc[b] = a;
        let i = &data.cinert[b];
        let v = &data.cvel[b];
        data.cfrc[b] = i.mul(&a) + v.cross_force(&i.mul(v));
    }
    backward_project(model, data, Output::Bias);
    Ok(())
}

/// Fills `data.qfrc_gravity` = G(q), the bias with q̇ = 0, at the frames of the
/// last [`crate::kinematics::forward`]: `f_b = I_b (0, −g)`, summed over
/// subtrees and projected on each dof.
pub fn gravity(model: &Model, data: &mut Data) {
    let g = gravity_vector(model);
    let a = Motion {
        ang: nalgebra::Vector3::zeros(),
        lin: -g,
    };
    for (b, body) in model.bodies.iter().enumerate().skip(1) {
        if !body.is_static() {
            data.cfrc[b] = data.cinert[b].mul(&a);
        }
    }
    backward_project(model, data, Output::Gravity);
}

/// Fills `data.mdot_qvel` = Ṁ(q,q̇) q̇ at the frames of the last
/// [`crate::kinematics::forward`].
///
/// With generalized momentum `p_i = S_iᵀ h_i`, `h_i = Σ_{b ∈ subtree(i)} I_b v_b`,
/// at q̈ = 0: `(Ṁq̇)_i = ṗ_i = Ṡ_iᵀ h_i + S_iᵀ Σ (I_b a_b + v_b ×* I_b v_b)`,
/// `a_b` the velocity-product acceleration without gravity. `Ṡ_i = v_f × S_i`
/// is the true derivative, `v_f` the velocity of the frame `S_i` is fixed in:
/// the frame before the joint for hinges and slides, the frame right after the
/// joint for ball and free rotations (only slides may follow a ball, so its
/// axes and anchor ride that frame).
pub fn mdot_qvel(model: &Model, data: &mut Data, qvel: &[f64]) -> Result<()> {
    check_vector("qvel", qvel, model.nv)?;
    velocities(model, data, qvel);
    data.cacc[0] = Motion::ZERO;
    for (b, body) in model.bodies.iter().enumerate().skip(1) {
        if body.is_static() {
            data.cacc[b] = Motion::ZERO;
            continue;
        }
        let mut v = data.cvel[body.parent];
        for jnt in &model.joints[body.joint_start..body.joint_start + body.joint_count] {
            let d = jnt.dof_adr;
            let dofs = d..d + jnt.kind.nv();
            for k in dofs.clone() {
                v = v.add_scaled(&data.cdof[k], qvel[k]);
            }
            match jnt.kind {
                JointKind::Hinge | JointKind::Slide => data.sdot[d] = data.cdof_dot[d],
                JointKind::Ball | JointKind::Free => {
                    for k in dofs {
                        let translation = jnt.kind == JointKind::Free && k < d + 3;
                        data.sdot[k] = if translation {
                            Motion::ZERO
                        } else {
                            v.cross_motion(&data.cdof[k])
                        };
                    }
                }
            }
        }
        let mut a = data.cacc[body.parent];
        for d in body.dof_start..body.dof_start + body.dof_count {
            a = a.add_scaled(&data.cdof_dot[d], qvel[d]);
        }
        data.cacc[b] = a;
        let i = &data.cinert[b];
        let h = i.mul(&data.cvel[b]);
        data.momentum[b] = h;
        data.cfrc[b] = i.mul(&a) + data.cvel[b].cross_force(&h);
    }
    for b in (1..model.bodies.len()).rev() {
        let p = model.bodies[b].parent;
        if !model.bodies[p].is_static() {
            let (f, h) = (data.cfrc[b], data.momentum[b]);
            data.cfrc[p] += f;
            data.momentum[p] += h;
        }
    }
    for (i, dof) in model.dofs.iter().enumerate() {
        let b = dof.body;
        data.mdot_qvel[i] = data.sdot[i].dot(&data.momentum[b]) + data.cdof[i].dot(&data.cfrc[b]);
    }
    Ok(())
}

/// Body velocities and MuJoCo's `cdof_dot`.
fn velocities(model: &Model, data: &mut Data, qvel: &[f64]) {
    data.cvel[0] = Motion::ZERO;
    for (b, body) in model.bodies.iter().enumerate().skip(1) {
        if body.is_static() {
            continue;
        }
        let mut v = data.cvel[body.parent];
        for j in body.joint_start..body.joint_start + body.joint_count {
            let jnt = &model.joints[j];
            let d = jnt.dof_adr;
            match jnt.kind {
                JointKind::Hinge | JointKind::Slide => {
                    data.cdof_dot[d] = v.cross_motion(&data.cdof[d]);
                    v = v.add_scaled(&data.cdof[d], qvel[d]);
                }
                JointKind::Ball => {
                    for k in d..d + 3 {
                        data.cdof_dot[k] = v.cross_motion(&data.cdof[k]);
                    }
                    for k in d..d + 3 {
                        v = v.add_scaled(&data.cdof[k], qvel[k]);
                    }
                }
                JointKind::Free => {
                    for k in d..d + 3 {
                        data.cdof_dot[k] = Motion::ZERO;
                        v = v.add_scaled(&data.cdof[k], qvel[k]);
                    }
                    for k in d + 3..d + 6 {
                        data.cdof_dot[k] = v.cross_motion(&data.cdof[k]);
                    }
                    for k in d + 3..d + 6 {
                        v = v.add_scaled(&data.cdof[k], qvel[k]);
                    }
                }
            }
        }
        data.cvel[b] = v;
    }
}

enum Output {
    Bias,
    Gravity,
}

/// Sums `cfrc` over subtrees and projects it on every dof.
fn backward_project(model: &Model, data: &mut Data, out: Output) {
    for b in (1..model.bodies.len()).rev() {
        let p = model.bodies[b].parent;
        if !model.bodies[p].is_static() {
            let f = data.cfrc[b];
            data.cfrc[p] += f;
        }
    }
    let dst = match out {
        Output::Bias => &mut data.qfrc_bias,
        Output::Gravity => &mut data.qfrc_gravity,
    };
    for (i, dof) in model.dofs.iter().enumerate() {
        dst[i] = data.cdof[i].dot(&data.cfrc[dof.body]);
    }
}

fn gravity_vector(model: &Model) -> nalgebra::Vector3<f64> {
    if model.opt.gravity_enabled {
        model.opt.gravity
    } else {
        nalgebra::Vector3::zeros()
    }
}
