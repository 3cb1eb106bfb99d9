//! Joint passive forces: springs and dampers (the joint part of MuJoCo's
//! `qfrc_passive`, = `qfrc_spring + qfrc_damper`).

use crate::configuration::sub_quat;
use crate::data::Data;
use crate::error::{Result, check_vector};
use crate::model::{JointKind, Model};

/// Fills `data.qfrc_spring`, `data.qfrc_damper` and `data.qfrc_passive`.
///
/// Spring: hinge/slide `−k (q − q_spring)`; ball `−k · subquat(q, q_spring)`;
/// free: `−k (p − p_spring)` then the ball term. Damper: `−d_i q̇_i` per dof.
/// Each part is zero when disabled by `<flag spring/damper="disable">`.
pub fn passive(model: &Model, data: &mut Data, qpos: &[f64], qvel: &[f64]) -> Result<()> {
    check_vector("qpos", qpos, model.nq)?;
    check_vector("qvel", qvel, model.nv)?;
    data.qfrc_spring.fill(0.0);
    if model.opt.spring_enabled {
        for jnt in model.joints.iter().filter(|j| j.stiffness != 0.0) {
            let (a, d, k) = (jnt.qpos_adr, jnt.dof_adr, jnt.stiffness);
            let rest = &model.qpos_spring;
            match jnt.kind {
                JointKind::Hinge | JointKind::Slide => {
                    data.qfrc_spring[d] = -k * (qpos[a] - rest[a]);
                }
                JointKind::Ball => {
                    let r = sub_quat(&qpos[a..a + 4], &rest[a..a + 4]);
                    for c in 0..3 {
                        data.qfrc_spring[d + c] = -k * r[c];
                    }
                }
                JointKind::Free => {
                    for c in 0..3 {
                        data.qfrc_spring[d + c] = -k * (qpos[a + c] - rest[a + c]);
                    }
                    let r = sub_quat(&qpos[a + 3..a + 7], &rest[a + 3..a + 7]);
                    for c in 0..3 {
                        data.qfrc_spring[d + 3 + c] = -k * r[c];
                    }
                }
            }
        }
    }
    for (i, dof) in model.dofs.iter().enumerate() {
        data.qfrc_damper[i] = if model.opt.damper_enabled {
            -dof.damping * qvel[i]
        } else {
            0.0
        };
    }
    data.qfrc_passive.copy_from(&data.qfrc_spring);
    data.qfrc_passive += &data.qfrc_damper;
    Ok(())
}
