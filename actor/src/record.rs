//! From an environment step to the wire [`Transition`] record (f64 → f32).

use crate::env::annotate::Annotation;
use crate::env::control::N;
use crate::env::fetch::{Observation, StepOutcome};
use piper_protocol::transition::{DOF, MAX_ACTION, Transition};

/// Who produced a transition.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Origin {
    /// Actor process id.
    pub actor: u32,
    /// Environment index in the actor.
    pub env: u32,
    /// Episode counter of the environment.
    pub episode: u64,
    /// Step within the episode.
    pub step: u32,
    /// Policy version that chose the action.
    pub policy_version: u32,
}

fn copy(dst: &mut [f32], src: &[f64]) {
    for (d, s) in dst.iter_mut().zip(src) {
        *d = *s as f32;
    }
}

/// The record of the step from `obs` with (clipped) `action` to `out`, annotated by `ann`.
pub fn record(
    obs: &Observation,
    action: &[f64],
    out: &StepOutcome,
    ann: &Annotation,
    origin: Origin,
) -> Transition {
    let mut t = Transition::zeroed(obs.observation.len(), action.len());
    t.actor = origin.actor;
    t.env = origin.env;
    t.episode = origin.episode;
    t.step = origin.step;
    t.policy_version = origin.policy_version;
    t.truncated = u8::from(out.truncated);
    t.terminated = u8::from(out.terminated);
    t.is_success = u8::from(out.is_success);
    t.reward = out.reward as f32;
    copy(&mut t.obs, &obs.observation);
    copy(&mut t.next_obs, &out.obs.observation);
    copy(&mut t.achieved_goal, &obs.achieved_goal);
    copy(&mut t.next_achieved_goal, &out.obs.achieved_goal);
    copy(&mut t.desired_goal, &obs.desired_goal);
    for (d, a) in t.action.iter_mut().zip(action) {
        *d = a.clamp(-1.0, 1.0) as f32;
    }
    copy(&mut t.q, ann.q.as_slice());
    copy(&mut t.qd, ann.qd.as_slice());
    copy(&mut t.bias, ann.bias.as_slice());
    copy(&mut t.gravity, ann.gravity.as_slice());
    copy(&mut t.c, ann.c.as_slice());
    copy(&mut t.tau_rest, ann.tau_rest.as_slice());
    t.free_dofs = ann.free_dofs.min(DOF) as u32;
    copy(&mut t.qdd_obs, ann.qdd_obs.as_slice());
    for r in 0..3 {
        for c in 0..DOF.min(N) {
            t.grip_jac[r * DOF + c] = ann.grip_jac[(r, c)] as f32;
        }
    }
    for r in 0..DOF.min(N) {
        for c in 0..DOF.min(N) {
            t.mass[r * DOF + c] = ann.mass[(r, c)] as f32;
        }
        for c in 0..ann.action_dim.min(MAX_ACTION) {
            t.a[r * MAX_ACTION + c] = ann.a[(r, c)] as f32;
        }
    }
    let k = &ann.contact;
    t.contact.object_table_normal = k.object_table_normal as f32;
    copy(&mut t.contact.robot_object_impulse, &k.robot_object_impulse);
    copy(&mut t.contact.finger_grip_normal, &k.finger_grip_normal);
    t.contact.object_mass = k.object_mass as f32;
    t.contact.friction = k.friction as f32;
    t
}
