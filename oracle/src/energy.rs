//! Kinetic and potential energy (MuJoCo `mj_energyVel`, `mj_energyPos`).

use crate::configuration::sub_quat;
use crate::data::Data;
use crate::error::{Result, check_vector};
use crate::model::{JointKind, Model};

/// Kinetic energy ½ q̇ᵀ M q̇ with M from the last [`crate::crba::mass_matrix`]
/// (armature included, as MuJoCo reports it).
pub fn kinetic(model: &Model, data: &Data, qvel: &[f64]) -> Result<f64> {
    check_vector("qvel", qvel, model.nv)?;
    let m = &data.mass_matrix;
    let mut e = 0.0;
    for i in 0..model.nv {
        let mut row = 0.0;
        for j in 0..model.nv {
            row += m[(i, j)] * qvel[j];
        }
        e += qvel[i] * row;
    }
    Ok(0.5 * e)
}

/// Potential energy: gravity `−Σ m_b g·c_b` (frames of the last
/// [`crate::kinematics::forward`]) plus joint springs `½ k |q ⊖ q_spring|²`.
pub fn potential(model: &Model, data: &Data, qpos: &[f64]) -> Result<f64> {
    check_vector("qpos", qpos, model.nq)?;
    let mut e = 0.0;
    if model.opt.gravity_enabled {
        for (b, body) in model.bodies.iter().enumerate().skip(1) {
            e -= body.mass * model.opt.gravity.dot(&data.xipos[b]);
        }
    }
    if model.opt.spring_enabled {
        let rest = &model.qpos_spring;
        for jnt in model.joints.iter().filter(|j| j.stiffness != 0.0) {
            let (a, k) = (jnt.qpos_adr, jnt.stiffness);
            let sq = match jnt.kind {
                JointKind::Hinge | JointKind::Slide => (qpos[a] - rest[a]).powi(2),
                JointKind::Ball => sub_quat(&qpos[a..a + 4], &rest[a..a + 4]).norm_squared(),
                JointKind::Free => {
                    (0..3)
                        .map(|c| (qpos[a + c] - rest[a + c]).powi(2))
                        .sum::<f64>()
                        + sub_quat(&qpos[a + 3..a + 7], &rest[a + 3..a + 7]).norm_squared()
                }
            };
            e += 0.5 * k * sq;
        }
    }
    Ok(e)
}
