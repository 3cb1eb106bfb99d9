//! Observation assembly (Gymnasium-Robotics `_get_obs`), from oracle
//! kinematics of the current state.
//!
//! Object tasks (25): grip_pos, object_pos, object_pos − grip_pos, finger
//! qpos [r, l], object Euler angles, (v_obj − v_grip)·dt, ω_obj·dt,
//! v_grip·dt, finger qvel·dt. Reach (10): grip_pos, finger qpos, v_grip·dt,
//! finger qvel·dt. Velocities are world-frame site velocities J q̇ times the
//! control period.

use super::rotations::mat2euler;
use nalgebra::{Matrix3xX, Vector3};
use piper_oracle::{Data, Model, jacobian};

/// Where the observation's pieces live in the (reduced) model.
#[derive(Clone, Debug)]
pub struct ObsLayout {
    /// Site `robot0:grip`.
    pub grip_site: usize,
    /// Site `object0`, for object tasks.
    pub object_site: Option<usize>,
    /// qpos/qvel index of the right and left finger joints.
    pub fingers: [usize; 2],
    /// Control period (s).
    pub dt: f64,
}

/// Scratch Jacobians (3 × nv) reused across calls.
#[derive(Clone, Debug)]
pub struct ObsScratch {
    jacp: Matrix3xX<f64>,
    jacr: Matrix3xX<f64>,
}

impl ObsScratch {
    /// Scratch for a model with `nv` dofs.
    pub fn new(nv: usize) -> ObsScratch {
        ObsScratch {
            jacp: Matrix3xX::zeros(nv),
            jacr: Matrix3xX::zeros(nv),
        }
    }
}

/// Linear and angular world velocity of a site.
fn site_velocity(
    model: &Model,
    data: &Data,
    site: usize,
    qvel: &[f64],
    s: &mut ObsScratch,
) -> (Vector3<f64>, Vector3<f64>) {
    // The site index comes from the model itself, so this cannot fail.
    if jacobian::site(model, data, site, &mut s.jacp, &mut s.jacr).is_err() {
        return (Vector3::zeros(), Vector3::zeros());
    }
    let v = nalgebra::DVectorView::from_slice(qvel, qvel.len());
    (&s.jacp * v, &s.jacr * v)
}

/// Writes the observation of the state whose kinematics are in `data` into
/// `out` (length 10 without an object, 25 with one); returns the grip and
/// object positions (the achieved goal is the latter, or the former for Reach).
pub fn observe(
    model: &Model,
    data: &Data,
    layout: &ObsLayout,
    qpos: &[f64],
    qvel: &[f64],
    scratch: &mut ObsScratch,
    out: &mut Vec<f64>,
) -> (Vector3<f64>, Option<Vector3<f64>>) {
    out.clear();
    let dt = layout.dt;
    let grip = data.site_xpos[layout.grip_site];
    let (grip_v, _) = site_velocity(model, data, layout.grip_site, qvel, scratch);
    let [r, l] = layout.fingers;
    out.extend_from_slice(grip.as_slice());
    let object = layout.object_site.map(|os| {
        let pos = data.site_xpos[os];
        let (v, w) = site_velocity(model, data, os, qvel, scratch);
        out.extend_from_slice(pos.as_slice());
        out.extend_from_slice((pos - grip).as_slice());
        out.extend_from_slice(&[qpos[r], qpos[l]]);
        out.extend_from_slice(&mat2euler(&data.site_xmat[os]));
        out.extend_from_slice(((v - grip_v) * dt).as_slice());
        out.extend_from_slice((w * dt).as_slice());
        pos
    });
    if object.is_none() {
        out.extend_from_slice(&[qpos[r], qpos[l]]);
    }
    out.extend_from_slice((grip_v * dt).as_slice());
    out.extend_from_slice(&[qvel[r] * dt, qvel[l] * dt]);
    (grip, object)
}
