//! The PINN Φ_φ(s, a): an MLP from the state — the normalised observation
//! and the free joints' q and q̇ from the record (the Fetch observation holds
//! the gripper, not the joints, and q̈ depends on both) — and the action to
//! the free joints' accelerations q̈̂ (n) and, for object tasks, the object's
//! linear acceleration (3).
//!
//! Outputs are standardised: `Φ = μ + σ ⊙ z(s, a)` with the running mean
//! and standard deviation of the observed targets (σ floored at
//! `max(1e-2, 1e-3 · maxⱼ σⱼ)`, so the locked fingers of Reach, whose q̈ is
//! always 0, do not blow up), and the data term is `mean((z − z_obs)²)`.

use crate::nets::mlp::{Mlp, MlpConfig};
use crate::normalize::RunningNorm;
use burn::prelude::*;

/// The network.
#[derive(Module, Debug)]
pub struct Pinn {
    /// `[state, a] → hidden → out`.
    pub mlp: Mlp,
}

impl Pinn {
    /// `obs_dim + action_dim → hidden → out_dim`, `obs_dim` the state's width.
    pub fn new(
        obs_dim: usize,
        action_dim: usize,
        hidden: &[usize],
        out_dim: usize,
        device: &Device,
    ) -> Pinn {
        Pinn {
            mlp: MlpConfig::new(obs_dim + action_dim, hidden.to_vec(), out_dim).init(device),
        }
    }

    /// Standardised prediction `z` `[B, out]` for states `[B, obs]` and
    /// actions `[B, A]`.
    pub fn forward(&self, state: Tensor<2>, action: Tensor<2>) -> Tensor<2> {
        self.mlp.forward(Tensor::cat(vec![state, action], 1))
    }
}

/// The target standardisation `(μ, σ)` as `[1, out]` tensors.
pub fn target_scale(norm: &RunningNorm, device: &Device) -> (Tensor<2>, Tensor<2>) {
    let d = norm.dim();
    let mean: Vec<f32> = norm.mean().iter().map(|&m| m as f32).collect();
    let sd: Vec<f64> = norm.var().iter().map(|v| v.max(0.0).sqrt()).collect();
    let floor = sd.iter().cloned().fold(0.0f64, f64::max) * 1e-3;
    let sd: Vec<f32> = sd.iter().map(|&s| s.max(floor).max(1e-2) as f32).collect();
    (
        Tensor::<2>::from_data(TensorData::new(mean, [1, d]), device),
        Tensor::<2>::from_data(TensorData::new(sd, [1, d]), device),
    )
}
