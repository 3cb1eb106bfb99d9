//! Forward kinematics: body, joint and site frames, body spatial inertias and
//! dof motion subspaces (MuJoCo `mj_kinematics` + `mj_comPos`).

use crate::data::Data;
use crate::error::{Result, check_vector};
use crate::model::{JointKind, Model, Site};
use crate::spatial::{Inertia, Motion, mul3, rotate_symmetric};
use nalgebra::{Quaternion, UnitQuaternion, Vector3};

/// Computes every world frame of `qpos` into `data`: `xpos`, `xquat`, `xmat`,
/// `xipos`, `xanchor`, `xaxis`, `site_xpos`, `site_xmat`, `cinert`, `cdof`.
///
/// For each body: `x = x_parent ∘ (pos, quat)`, then each joint in order —
/// slide: `x.p += axis_w (q − q0)`; hinge: rotate by `q − q0` about the axis
/// through the anchor; ball: rotate by the (normalised) quaternion about the
/// anchor; free: the pose is `qpos` itself. Static bodies (no dof above
/// them) and their sites keep the frames [`Data::new`] gave them.
pub fn forward(model: &Model, data: &mut Data, qpos: &[f64]) -> Result<()> {
    check_vector("qpos", qpos, model.nq)?;
    for (b, body) in model.bodies.iter().enumerate().skip(1) {
        if !body.is_static() {
            body_frame(model, data, b, qpos);
        }
    }
    for (s, site) in model.sites.iter().enumerate() {
        if !model.bodies[site.body].is_static() {
            site_frame(data, s, site);
        }
    }
    motion_subspaces(model, data);
    Ok(())
}

/// The frames of the static bodies ([`crate::model::Body::is_static`]) and of
/// their sites, which depend on the model alone: [`Data::new`] calls this
/// once, and [`forward`] leaves them as they are.
pub(crate) fn static_frames(model: &Model, data: &mut Data) {
    for (b, body) in model.bodies.iter().enumerate().skip(1) {
        if body.is_static() {
            body_frame(model, data, b, &model.qpos0);
        }
    }
    for (s, site) in model.sites.iter().enumerate() {
        if model.bodies[site.body].is_static() {
            site_frame(data, s, site);
        }
    }
}

/// Frame, centre of mass and spatial inertia of body `b` from its parent's
/// frame and its joints' coordinates in `qpos`.
fn body_frame(model: &Model, data: &mut Data, b: usize, qpos: &[f64]) {
    let body = &model.bodies[b];
    let p = body.parent;
    let mut xpos;
    let mut xquat;
    let joints = body.joint_start..body.joint_start + body.joint_count;
    if body.joint_count == 1 && model.joints[body.joint_start].kind == JointKind::Free {
        let j = body.joint_start;
        let a = model.joints[j].qpos_adr;
        xpos = Vector3::new(qpos[a], qpos[a + 1], qpos[a + 2]);
        xquat = normalized_quat(&qpos[a + 3..a + 7]);
        data.xanchor[j] = xpos;
        data.xaxis[j] = xquat * Vector3::z();
    } else {
        xpos = data.xpos[p] + mul3(&data.xmat[p], &body.pos);
        xquat = if body.quat == UnitQuaternion::identity() {
            data.xquat[p]
        } else {
            data.xquat[p] * body.quat
        };
        for j in joints {
            let jnt = &model.joints[j];
            let a = jnt.qpos_adr;
            let centred = jnt.pos == Vector3::zeros();
            let anchor = if centred {
                xpos
            } else {
                xquat * jnt.pos + xpos
            };
            data.xanchor[j] = anchor;
            data.xaxis[j] = xquat * jnt.axis;
            match jnt.kind {
                JointKind::Slide => xpos += data.xaxis[j] * (qpos[a] - model.qpos0[a]),
                JointKind::Hinge => {
                    let (s, c) = (0.5 * (qpos[a] - model.qpos0[a])).sin_cos();
                    let v = jnt.axis * s;
                    xquat = UnitQuaternion::new_unchecked(
                        xquat.into_inner() * Quaternion::new(c, v.x, v.y, v.z),
                    );
                    if !centred {
                        xpos = anchor - xquat * jnt.pos;
                    }
                }
                JointKind::Ball => {
                    xquat *= normalized_quat(&qpos[a..a + 4]);
                    if !centred {
                        xpos = anchor - xquat * jnt.pos;
                    }
                }
                // A free joint is the only joint of its body (checked when
                // the model is compiled): handled above.
                JointKind::Free => {}
            }
        }
        xquat.renormalize_fast();
    }
    let xmat = xquat.to_rotation_matrix().into_inner();
    data.xpos[b] = xpos;
    data.xquat[b] = xquat;
    data.xmat[b] = xmat;
    let com = xpos + mul3(&xmat, &body.ipos);
    data.xipos[b] = com;
    data.cinert[b] = if body.mass > 0.0 {
        Inertia::from_com(body.mass, &com, &rotate_symmetric(&xmat, &body.inertia))
    } else {
        Inertia::default()
    };
}

fn site_frame(data: &mut Data, s: usize, site: &Site) {
    let b = site.body;
    data.site_xpos[s] = data.xpos[b] + data.xquat[b] * site.pos;
    data.site_xmat[s] = (data.xquat[b] * site.quat)
        .to_rotation_matrix()
        .into_inner();
}

/// Dof motion subspaces `cdof` about the world origin. Ball and free rotations
/// use the axes of the body's final frame (MuJoCo's convention).
fn motion_subspaces(model: &Model, data: &mut Data) {
    for (j, jnt) in model.joints.iter().enumerate() {
        let d = jnt.dof_adr;
        let anchor = data.xanchor[j];
        let xmat = &data.xmat[jnt.body];
        match jnt.kind {
            JointKind::Hinge => data.cdof[d] = Motion::rotation(data.xaxis[j], &anchor),
            JointKind::Slide => data.cdof[d] = Motion::translation(data.xaxis[j]),
            JointKind::Ball => {
                for k in 0..3 {
                    data.cdof[d + k] = Motion::rotation(xmat.column(k).into_owned(), &anchor);
                }
            }
            JointKind::Free => {
                for k in 0..3 {
                    data.cdof[d + k] = Motion::translation(Vector3::ith(k, 1.0));
                    data.cdof[d + 3 + k] = Motion::rotation(xmat.column(k).into_owned(), &anchor);
                }
            }
        }
    }
}

fn normalized_quat(q: &[f64]) -> UnitQuaternion<f64> {
    let raw = Quaternion::new(q[0], q[1], q[2], q[3]);
    if raw.norm() < 1e-15 {
        UnitQuaternion::identity()
    } else {
        UnitQuaternion::from_quaternion(raw)
    }
}
