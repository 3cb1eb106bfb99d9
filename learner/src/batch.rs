//! From sampled [`Transition`]s to the tensors an update consumes.
//!
//! Network inputs are `x = norm([obs, desired_goal])` at s_t and
//! `x' = norm([next_obs, desired_goal])` at s_{t+1} — with `net.goal_error`
//! each also carries `achieved_goal − desired_goal` of its own step
//! ([`piper_protocol::policy::policy_input`]) — normalised with the same
//! f32 statistics the actors receive ([`piper_protocol::policy::normalize_into`]).
//! `not_done = 1 − terminated`: a time-limit truncation bootstraps (Fetch
//! episodes never terminate), as SB3 does with `handle_timeout_termination`.

use burn::prelude::*;
use piper_protocol::policy::{input_dim, normalize_into, policy_input};
use piper_protocol::transition::{GOAL, Transition};

/// How observations become network inputs: the layout and its normalisation.
#[derive(Clone, Debug, PartialEq)]
pub struct InputNorm {
    /// The input appends the goal error (`net.goal_error`).
    pub goal_error: bool,
    /// μ per input.
    pub mean: Vec<f32>,
    /// 1/√(σ² + ε) per input.
    pub scale: Vec<f32>,
    /// Clip of normalised values.
    pub clip: f32,
}

impl InputNorm {
    /// The identity (no normalisation) of an input of `dim` values.
    pub fn identity(dim: usize, goal_error: bool) -> InputNorm {
        InputNorm {
            goal_error,
            mean: vec![0.0; dim],
            scale: vec![1.0; dim],
            clip: f32::MAX,
        }
    }

    /// Appends the normalised input of (`obs`, `achieved`, `goal`) to `out`.
    pub fn push(
        &self,
        obs: &[f32],
        achieved: &[f32; GOAL],
        goal: &[f32; GOAL],
        raw: &mut Vec<f32>,
        out: &mut Vec<f32>,
    ) {
        policy_input(obs, achieved, goal, self.goal_error, raw);
        let start = out.len();
        out.resize(start + raw.len(), 0.0);
        normalize_into(raw, &self.mean, &self.scale, self.clip, &mut out[start..]);
    }
}

/// One transition as an update reads it: the stored record, the goal it is
/// trained with (HER may have relabelled it) and the reward for that goal.
#[derive(Clone, Copy, Debug)]
pub struct Row<'a> {
    /// The stored transition.
    pub t: &'a Transition,
    /// The desired goal.
    pub goal: &'a [f32; GOAL],
    /// The reward (with n-step returns, the discounted sum of k rewards).
    pub reward: f32,
    /// The transition whose next state the target bootstraps from (`t`
    /// itself for a one-step row; step `t + k − 1` for a k-step one).
    pub next: &'a Transition,
    /// `γ^(k−1)`: the bootstrap's discount beyond the TD target's own `γ`.
    pub bootstrap: f32,
}

impl<'a> Row<'a> {
    /// A transition with its own goal and reward (on-policy rollouts).
    pub fn own(t: &'a Transition) -> Row<'a> {
        Row {
            t,
            goal: &t.desired_goal,
            reward: t.reward,
            next: t,
            bootstrap: 1.0,
        }
    }
}

/// A batch as tensors on the plain device (autodiff modules accept them).
#[derive(Clone, Debug)]
pub struct TensorBatch {
    /// Normalised input at s_t, `[B, input_dim]`.
    pub x: Tensor<2>,
    /// Normalised input at s_{t+1}, `[B, input_dim]`.
    pub next_x: Tensor<2>,
    /// Stored actions, `[B, A]`.
    pub action: Tensor<2>,
    /// Rewards (relabelled), `[B, 1]`.
    pub reward: Tensor<2>,
    /// The weight of `γ V(s′)` in the TD target, `[B, 1]`: `1 − terminated`
    /// for a one-step row, `(1 − terminated) γ^(k−1)` for a k-step one.
    pub not_done: Tensor<2>,
    /// Batch size.
    pub len: usize,
    /// Physics tensors (only when PIPER is on).
    pub physics: Option<crate::physics::data::PhysicsBatch>,
}

/// Builds the tensors of `rows` (all of the run's `obs_dim` and `action_dim`).
pub fn tensor_batch<'a>(
    rows: impl ExactSizeIterator<Item = Row<'a>>,
    norm: &InputNorm,
    obs_dim: usize,
    action_dim: usize,
    device: &Device,
) -> TensorBatch {
    let b = rows.len();
    let input = input_dim(obs_dim, norm.goal_error);
    let mut raw = Vec::with_capacity(input);
    let mut x = Vec::with_capacity(b * input);
    let mut nx = Vec::with_capacity(b * input);
    let mut act = Vec::with_capacity(b * action_dim);
    let mut rew = Vec::with_capacity(b);
    let mut nd = Vec::with_capacity(b);
    for Row {
        t,
        goal,
        reward,
        next,
        bootstrap,
    } in rows
    {
        norm.push(&t.obs[..obs_dim], &t.achieved_goal, goal, &mut raw, &mut x);
        norm.push(
            &next.next_obs[..obs_dim],
            &next.next_achieved_goal,
            goal,
            &mut raw,
            &mut nx,
        );
        act.extend_from_slice(&t.action[..action_dim]);
        rew.push(reward);
        nd.push((1.0 - f32::from(next.terminated)) * bootstrap);
    }
    let t2 = |v: Vec<f32>, d: usize| Tensor::<2>::from_data(TensorData::new(v, [b, d]), device);
    TensorBatch {
        x: t2(x, input),
        next_x: t2(nx, input),
        action: t2(act, action_dim),
        reward: t2(rew, 1),
        not_done: t2(nd, 1),
        len: b,
        physics: None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// With the goal error, `x` carries `ag_t − g` and `x'` carries
    /// `ag_{t+1} − g` for the goal the row is trained with (a relabelled one
    /// here), normalised like every other input column.
    #[test]
    fn goal_error_columns_use_each_steps_achieved_goal_and_the_rows_goal() {
        let mut t = Transition::zeroed(2, 1);
        t.obs[..2].copy_from_slice(&[1.0, 2.0]);
        t.next_obs[..2].copy_from_slice(&[3.0, 4.0]);
        t.achieved_goal = [0.1, 0.2, 0.3];
        t.next_achieved_goal = [0.4, 0.5, 0.6];
        t.desired_goal = [9.0, 9.0, 9.0];
        let relabelled = [0.0, 0.5, 1.0];
        let row = Row {
            t: &t,
            goal: &relabelled,
            reward: -1.0,
            next: &t,
            bootstrap: 1.0,
        };
        let mut norm = InputNorm::identity(8, true);
        norm.mean[7] = 1.0;
        norm.scale[7] = 2.0;
        let b = tensor_batch([row].into_iter(), &norm, 2, 1, &Device::flex());
        let x: Vec<f32> = b.x.into_data().try_to_vec::<f32>().expect("f32");
        let nx: Vec<f32> = b.next_x.into_data().try_to_vec::<f32>().expect("f32");
        let close = |a: &[f32], b: &[f32]| a.iter().zip(b).all(|(a, b)| (a - b).abs() < 1e-6);
        assert!(
            close(&x, &[1.0, 2.0, 0.0, 0.5, 1.0, 0.1, -0.3, -3.4]),
            "{x:?}"
        );
        assert!(
            close(&nx, &[3.0, 4.0, 0.0, 0.5, 1.0, 0.4, 0.0, -2.8]),
            "{nx:?}"
        );
        let plain = tensor_batch(
            [row].into_iter(),
            &InputNorm::identity(5, false),
            2,
            1,
            &Device::flex(),
        );
        assert_eq!(plain.x.dims(), [1, 5]);
    }
}
