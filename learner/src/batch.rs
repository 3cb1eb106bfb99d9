//! From sampled [`Transition`]s to the tensors an update consumes.
//!
//! Network inputs are `x = norm([obs, desired_goal])` at s_t and
//! `x' = norm([next_obs, desired_goal])` at s_{t+1}, normalised with the same
//! f32 statistics the actors receive ([`piper_protocol::policy::normalize_into`]).
//! `not_done = 1 − terminated`: a time-limit truncation bootstraps (Fetch
//! episodes never terminate), as SB3 does with `handle_timeout_termination`.

use burn::prelude::*;
use piper_protocol::policy::{normalize_into, policy_input};
use piper_protocol::transition::{GOAL, Transition};

/// How observations are normalised for the networks.
#[derive(Clone, Debug, PartialEq)]
pub struct InputNorm {
    /// μ per input.
    pub mean: Vec<f32>,
    /// 1/√(σ² + ε) per input.
    pub scale: Vec<f32>,
    /// Clip of normalised values.
    pub clip: f32,
}

impl InputNorm {
    /// The identity (no normalisation).
    pub fn identity(dim: usize) -> InputNorm {
        InputNorm {
            mean: vec![0.0; dim],
            scale: vec![1.0; dim],
            clip: f32::MAX,
        }
    }

    /// Appends the normalised input of (`obs`, `goal`) to `out`.
    pub fn push(&self, obs: &[f32], goal: &[f32], raw: &mut Vec<f32>, out: &mut Vec<f32>) {
        policy_input(obs, goal, raw);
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
    /// The reward.
    pub reward: f32,
}

impl<'a> Row<'a> {
    /// A transition with its own goal and reward (on-policy rollouts).
    pub fn own(t: &'a Transition) -> Row<'a> {
        Row {
            t,
            goal: &t.desired_goal,
            reward: t.reward,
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
    /// `1 − terminated`, `[B, 1]`.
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
    let input = obs_dim + GOAL;
    let mut raw = Vec::with_capacity(input);
    let mut x = Vec::with_capacity(b * input);
    let mut nx = Vec::with_capacity(b * input);
    let mut act = Vec::with_capacity(b * action_dim);
    let mut rew = Vec::with_capacity(b);
    let mut nd = Vec::with_capacity(b);
    for Row { t, goal, reward } in rows {
        norm.push(&t.obs[..obs_dim], goal, &mut raw, &mut x);
        norm.push(&t.next_obs[..obs_dim], goal, &mut raw, &mut nx);
        act.extend_from_slice(&t.action[..action_dim]);
        rew.push(reward);
        nd.push(1.0 - f32::from(t.terminated));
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
