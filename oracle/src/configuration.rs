//! Operations on configurations with quaternion coordinates (MuJoCo
//! `mj_integratePos`, `mju_subQuat`).

use crate::error::{Result, check_vector};
use crate::model::{JointKind, Model};
use nalgebra::{Quaternion, UnitQuaternion, Vector3};

/// The rotation vector `r` with `qb · exp(r) = qa` (MuJoCo `mju_subQuat`):
/// the body-frame angular displacement from `qb` to `qa`, angle in (−π, π].
pub fn sub_quat(qa: &[f64], qb: &[f64]) -> Vector3<f64> {
    let a = UnitQuaternion::from_quaternion(Quaternion::new(qa[0], qa[1], qa[2], qa[3]));
    let b = UnitQuaternion::from_quaternion(Quaternion::new(qb[0], qb[1], qb[2], qb[3]));
    (b.inverse() * a).scaled_axis()
}

/// `qpos ← qpos ⊕ qvel·dt`: slides and hinges add, balls and free rotations
/// compose `q ← q · exp(ω dt)` in the body frame, free positions add the
/// world-frame velocity.
pub fn integrate(model: &Model, qpos: &mut [f64], qvel: &[f64], dt: f64) -> Result<()> {
    check_vector("qpos", qpos, model.nq)?;
    check_vector("qvel", qvel, model.nv)?;
    for jnt in &model.joints {
        let (a, d) = (jnt.qpos_adr, jnt.dof_adr);
        match jnt.kind {
            JointKind::Hinge | JointKind::Slide => qpos[a] += qvel[d] * dt,
            JointKind::Ball => rotate(&mut qpos[a..a + 4], &qvel[d..d + 3], dt),
            JointKind::Free => {
                for k in 0..3 {
                    qpos[a + k] += qvel[d + k] * dt;
                }
                rotate(&mut qpos[a + 3..a + 7], &qvel[d + 3..d + 6], dt);
            }
        }
    }
    Ok(())
}

fn rotate(q: &mut [f64], w: &[f64], dt: f64) {
    let cur = UnitQuaternion::from_quaternion(Quaternion::new(q[0], q[1], q[2], q[3]));
    let step = UnitQuaternion::from_scaled_axis(Vector3::new(w[0], w[1], w[2]) * dt);
    let out = cur * step;
    q.copy_from_slice(&[out.w, out.i, out.j, out.k]);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sub_quat_inverts_integration() {
        let qb = [0.9, 0.1, -0.3, 0.2];
        let n = qb.iter().map(|x| x * x).sum::<f64>().sqrt();
        let qb: Vec<f64> = qb.iter().map(|x| x / n).collect();
        let mut qa = qb.clone();
        rotate(&mut qa, &[0.3, -0.2, 0.5], 1.0);
        let r = sub_quat(&qa, &qb);
        assert!((r - Vector3::new(0.3, -0.2, 0.5)).norm() < 1e-14);
    }
}
