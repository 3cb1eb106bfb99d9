//! The transition record: one environment step with its analytic
//! annotation, fixed-size and `#[repr(C)]` so it can cross a process boundary
//! as plain bytes (zero-copy shared memory) and sit in the replay buffer as is.
//!
//! Every array has room for the largest Fetch task (25-D observation, 9-D
//! action, 9 robot dofs); the `*_dim` fields say how much is used, and
//! [`Transition::validate`] checks them and every value at the boundary.

/// Layout version: bump whenever a field changes.
pub const LAYOUT_VERSION: u32 = 3;
/// Largest observation.
pub const MAX_OBS: usize = 25;
/// Goal size.
pub const GOAL: usize = 3;
/// Largest action (torque mode: one per robot dof).
pub const MAX_ACTION: usize = 9;
/// Robot dofs (7 arm joints, 2 fingers).
pub const DOF: usize = crate::fetch::ROBOT_DOFS;

/// Contact quantities of the step.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Contact {
    /// Mean object–table normal force (N).
    pub object_table_normal: f32,
    /// Robot-on-object impulse over the step (N·s, world).
    pub robot_object_impulse: [f32; 3],
    /// Mean finger–object normal force [r, l] (N).
    pub finger_grip_normal: [f32; 2],
    /// Object mass (kg), 0 without an object.
    pub object_mass: f32,
    /// Object sliding friction coefficient.
    pub friction: f32,
}

/// One annotated environment step (s_t, a_t, r_t, s_{t+1}).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transition {
    /// [`LAYOUT_VERSION`] of the writer.
    pub layout_version: u32,
    /// Used length of `obs`/`next_obs`.
    pub obs_dim: u32,
    /// Used length of `action` (and columns of `a`).
    pub action_dim: u32,
    /// Policy version (weights broadcast count) that chose the action.
    pub policy_version: u32,
    /// Actor process id within the run.
    pub actor: u32,
    /// Environment index within the actor.
    pub env: u32,
    /// Episode counter of that environment.
    pub episode: u64,
    /// Step within the episode (0-based).
    pub step: u32,
    /// Robot dofs that move: the first `free_dofs` of the [`DOF`] (7 arm
    /// joints when the task locks the fingers, 9 otherwise). The rows and
    /// columns of the others are 0 in every physics field.
    pub free_dofs: u32,
    /// 1 if the episode ended by time limit after this step.
    pub truncated: u8,
    /// 1 if the episode terminated (never for Fetch).
    pub terminated: u8,
    /// 1 if the state after the step is a success.
    pub is_success: u8,
    /// Padding (zero).
    pub _pad: u8,
    /// Reward of the step.
    pub reward: f32,
    /// Observation at s_t.
    pub obs: [f32; MAX_OBS],
    /// Observation at s_{t+1}.
    pub next_obs: [f32; MAX_OBS],
    /// Achieved goal at s_t.
    pub achieved_goal: [f32; GOAL],
    /// Achieved goal at s_{t+1}.
    pub next_achieved_goal: [f32; GOAL],
    /// Desired goal of the episode.
    pub desired_goal: [f32; GOAL],
    /// The action taken (clipped to [−1, 1]).
    pub action: [f32; MAX_ACTION],
    /// Joint positions at s_t.
    pub q: [f32; DOF],
    /// Joint velocities at s_t.
    pub qd: [f32; DOF],
    /// M(q_t) incl. armature, row-major.
    pub mass: [f32; DOF * DOF],
    /// b over the step: C q̇ + G (mean of s_t and s_{t+1}) − τ_passive (step
    /// mean) − τ_ext (contact torques, step mean).
    pub bias: [f32; DOF],
    /// G(q_t).
    pub gravity: [f32; DOF],
    /// A of τ = A a + c, row-major DOF × MAX_ACTION (unused columns 0).
    pub a: [f32; DOF * MAX_ACTION],
    /// c of τ = A a + c.
    pub c: [f32; DOF],
    /// τ̄ − (A a + c): the applied mean torque τ̄ beyond the affine part (the
    /// controller's feedback; 0 in torque mode).
    pub tau_rest: [f32; DOF],
    /// J_p(q_t), the gripper site's translational Jacobian in the world
    /// frame, row-major 3 × DOF (locked dofs' columns 0): what the learner's
    /// reach term predicts the next gripper position with.
    pub grip_jac: [f32; GOAL * DOF],
    /// (q̇_{t+1} − q̇_t)/Δt.
    pub qdd_obs: [f32; DOF],
    /// Contact quantities.
    pub contact: Contact,
}

/// Why a transition was rejected.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TransitionError {
    /// Written with another layout.
    #[error("transition layout version {got}, expected {expected}")]
    Version {
        /// Ours.
        expected: u32,
        /// Theirs.
        got: u32,
    },
    /// A dimension field is out of range or not the run's.
    #[error("transition {field} = {got}, expected {expected}")]
    Dimension {
        /// The field.
        field: &'static str,
        /// The run's value.
        expected: u32,
        /// The record's.
        got: u32,
    },
    /// A NaN or infinite value.
    #[error("transition {field}[{index}] is not finite ({value})")]
    NonFinite {
        /// The field.
        field: &'static str,
        /// Index of the first bad value.
        index: usize,
        /// The value.
        value: f32,
    },
}

impl Transition {
    /// An all-zero record of the current layout with the given dimensions.
    pub fn zeroed(obs_dim: usize, action_dim: usize) -> Transition {
        Transition {
            layout_version: LAYOUT_VERSION,
            obs_dim: obs_dim as u32,
            action_dim: action_dim as u32,
            policy_version: 0,
            actor: 0,
            env: 0,
            episode: 0,
            step: 0,
            free_dofs: DOF as u32,
            truncated: 0,
            terminated: 0,
            is_success: 0,
            _pad: 0,
            reward: 0.0,
            obs: [0.0; MAX_OBS],
            next_obs: [0.0; MAX_OBS],
            achieved_goal: [0.0; GOAL],
            next_achieved_goal: [0.0; GOAL],
            desired_goal: [0.0; GOAL],
            action: [0.0; MAX_ACTION],
            q: [0.0; DOF],
            qd: [0.0; DOF],
            mass: [0.0; DOF * DOF],
            bias: [0.0; DOF],
            gravity: [0.0; DOF],
            a: [0.0; DOF * MAX_ACTION],
            c: [0.0; DOF],
            tau_rest: [0.0; DOF],
            grip_jac: [0.0; GOAL * DOF],
            qdd_obs: [0.0; DOF],
            contact: Contact::default(),
        }
    }

    /// Checks the layout version, that the dimensions are the run's
    /// (`obs_dim`, `action_dim`), and that every used value is finite.
    pub fn validate(&self, obs_dim: usize, action_dim: usize) -> Result<(), TransitionError> {
        if self.layout_version != LAYOUT_VERSION {
            return Err(TransitionError::Version {
                expected: LAYOUT_VERSION,
                got: self.layout_version,
            });
        }
        for (field, got, expected) in [
            ("obs_dim", self.obs_dim, obs_dim),
            ("action_dim", self.action_dim, action_dim),
        ] {
            if got as usize != expected || expected > MAX_OBS {
                return Err(TransitionError::Dimension {
                    field,
                    expected: expected as u32,
                    got,
                });
            }
        }
        if self.free_dofs == 0 || self.free_dofs as usize > DOF {
            return Err(TransitionError::Dimension {
                field: "free_dofs",
                expected: DOF as u32,
                got: self.free_dofs,
            });
        }
        if action_dim > MAX_ACTION {
            return Err(TransitionError::Dimension {
                field: "action_dim",
                expected: MAX_ACTION as u32,
                got: self.action_dim,
            });
        }
        let c = &self.contact;
        let contact = [
            c.object_table_normal,
            c.robot_object_impulse[0],
            c.robot_object_impulse[1],
            c.robot_object_impulse[2],
            c.finger_grip_normal[0],
            c.finger_grip_normal[1],
            c.object_mass,
            c.friction,
        ];
        let fields: [(&'static str, &[f32]); 18] = [
            ("reward", std::slice::from_ref(&self.reward)),
            ("obs", &self.obs[..obs_dim]),
            ("next_obs", &self.next_obs[..obs_dim]),
            ("achieved_goal", &self.achieved_goal),
            ("next_achieved_goal", &self.next_achieved_goal),
            ("desired_goal", &self.desired_goal),
            ("action", &self.action[..action_dim]),
            ("q", &self.q),
            ("qd", &self.qd),
            ("mass", &self.mass),
            ("bias", &self.bias),
            ("gravity", &self.gravity),
            ("a", &self.a),
            ("c", &self.c),
            ("tau_rest", &self.tau_rest),
            ("grip_jac", &self.grip_jac),
            ("qdd_obs", &self.qdd_obs),
            ("contact", &contact),
        ];
        for (field, values) in fields {
            if let Some((index, &value)) = values.iter().enumerate().find(|(_, v)| !v.is_finite()) {
                return Err(TransitionError::NonFinite {
                    field,
                    index,
                    value,
                });
            }
        }
        Ok(())
    }
}

/// Little-endian field-by-field encoding of a [`Transition`] (checkpoints of
/// the replay buffer): [`BYTES`] bytes, no padding, independent of the
/// in-memory layout.
pub mod bytes {
    use super::{Contact, DOF, Transition};

    /// Encoded size of one record.
    pub const BYTES: usize = 6 * 4 + 8 + 4 + 4 + 4 + 4 + 4 * (292 + DOF + 3 * DOF);

    struct W<'a>(&'a mut Vec<u8>);
    impl W<'_> {
        fn u32(&mut self, v: u32) {
            self.0.extend_from_slice(&v.to_le_bytes());
        }
        fn f32s(&mut self, v: &[f32]) {
            for x in v {
                self.0.extend_from_slice(&x.to_le_bytes());
            }
        }
    }

    struct R<'a>(&'a [u8]);
    impl R<'_> {
        fn take<const N: usize>(&mut self) -> [u8; N] {
            let mut out = [0u8; N];
            let (head, tail) = self.0.split_at(N);
            out.copy_from_slice(head);
            self.0 = tail;
            out
        }
        fn u32(&mut self) -> u32 {
            u32::from_le_bytes(self.take::<4>())
        }
        fn f32s(&mut self, out: &mut [f32]) {
            for x in out {
                *x = f32::from_le_bytes(self.take::<4>());
            }
        }
    }

    /// Appends the encoding of `t` to `out`.
    pub fn write(t: &Transition, out: &mut Vec<u8>) {
        let mut w = W(out);
        for v in [
            t.layout_version,
            t.obs_dim,
            t.action_dim,
            t.policy_version,
            t.actor,
            t.env,
        ] {
            w.u32(v);
        }
        w.0.extend_from_slice(&t.episode.to_le_bytes());
        w.u32(t.step);
        w.u32(t.free_dofs);
        w.0.extend_from_slice(&[t.truncated, t.terminated, t.is_success, t._pad]);
        w.f32s(&[t.reward]);
        for a in [
            &t.obs[..],
            &t.next_obs,
            &t.achieved_goal,
            &t.next_achieved_goal,
            &t.desired_goal,
            &t.action,
            &t.q,
            &t.qd,
            &t.mass,
            &t.bias,
            &t.gravity,
            &t.a,
            &t.c,
            &t.tau_rest,
            &t.grip_jac,
            &t.qdd_obs,
        ] {
            w.f32s(a);
        }
        let c = &t.contact;
        w.f32s(&[c.object_table_normal]);
        w.f32s(&c.robot_object_impulse);
        w.f32s(&c.finger_grip_normal);
        w.f32s(&[c.object_mass, c.friction]);
    }

    /// Decodes one record from the first [`BYTES`] of `b` (`None` if short).
    pub fn read(b: &[u8]) -> Option<Transition> {
        if b.len() < BYTES {
            return None;
        }
        let mut r = R(&b[..BYTES]);
        let mut t = Transition::zeroed(0, 0);
        t.layout_version = r.u32();
        t.obs_dim = r.u32();
        t.action_dim = r.u32();
        t.policy_version = r.u32();
        t.actor = r.u32();
        t.env = r.u32();
        t.episode = u64::from_le_bytes(r.take::<8>());
        t.step = r.u32();
        t.free_dofs = r.u32();
        let [tr, te, su, pad] = r.take::<4>();
        (t.truncated, t.terminated, t.is_success, t._pad) = (tr, te, su, pad);
        let mut reward = [0.0];
        r.f32s(&mut reward);
        t.reward = reward[0];
        r.f32s(&mut t.obs);
        r.f32s(&mut t.next_obs);
        r.f32s(&mut t.achieved_goal);
        r.f32s(&mut t.next_achieved_goal);
        r.f32s(&mut t.desired_goal);
        r.f32s(&mut t.action);
        r.f32s(&mut t.q);
        r.f32s(&mut t.qd);
        r.f32s(&mut t.mass);
        r.f32s(&mut t.bias);
        r.f32s(&mut t.gravity);
        r.f32s(&mut t.a);
        r.f32s(&mut t.c);
        r.f32s(&mut t.tau_rest);
        r.f32s(&mut t.grip_jac);
        r.f32s(&mut t.qdd_obs);
        let mut c = [0.0f32; 8];
        r.f32s(&mut c);
        t.contact = Contact {
            object_table_normal: c[0],
            robot_object_impulse: [c[1], c[2], c[3]],
            finger_grip_normal: [c[4], c[5]],
            object_mass: c[6],
            friction: c[7],
        };
        Some(t)
    }

    #[cfg(test)]
    mod tests {
        use super::*;

        #[test]
        fn encoding_round_trips_every_field() {
            let mut t = Transition::zeroed(25, 4);
            t.episode = 0x0102_0304_0506_0708;
            t.truncated = 1;
            t.is_success = 1;
            t.reward = -1.0;
            for (i, v) in t.obs.iter_mut().enumerate() {
                *v = i as f32 * 0.5;
            }
            t.mass[80] = 3.25;
            t.qdd_obs[8] = -7.0;
            t.free_dofs = 7;
            t.tau_rest[4] = 2.5;
            t.grip_jac[26] = -0.75;
            t.contact.friction = 0.5;
            t.contact.robot_object_impulse[2] = 1e-3;
            let mut b = Vec::new();
            write(&t, &mut b);
            assert_eq!(b.len(), BYTES);
            assert_eq!(read(&b), Some(t));
            assert_eq!(read(&b[1..]), None);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn size_is_fixed_and_documented() {
        // 1 360 bytes: one replay slot and one shared-memory sample (1e6 = 1.36 GB).
        assert_eq!(std::mem::size_of::<Transition>(), 1360);
        assert_eq!(std::mem::align_of::<Transition>(), 8);
    }

    #[test]
    fn validation_rejects_bad_records() {
        let t = Transition::zeroed(25, 4);
        assert_eq!(t.validate(25, 4), Ok(()));
        assert!(matches!(
            t.validate(10, 4),
            Err(TransitionError::Dimension {
                field: "obs_dim",
                ..
            })
        ));
        let mut v = t;
        v.layout_version = 0;
        assert!(matches!(
            v.validate(25, 4),
            Err(TransitionError::Version { .. })
        ));
        let mut n = t;
        n.bias[3] = f32::NAN;
        assert_eq!(
            n.validate(25, 4).map_err(|e| e.to_string()),
            Err("transition bias[3] is not finite (NaN)".to_string())
        );
        let mut unused = t;
        unused.obs[24] = f32::INFINITY;
        assert!(unused.validate(24, 4).is_err(), "dims must match");
        let mut ok = Transition::zeroed(10, 4);
        ok.obs[20] = f32::NAN; // beyond obs_dim: unused
        assert_eq!(ok.validate(10, 4), Ok(()));
    }
}
