//! Critic ensembles: `n` independent MLPs `Q_k(s, a)`, each with `m` outputs
//! (m = 1: twin/clipped double Q for SAC and TD3; m = 25: TQC's quantiles),
//! and the PPO value net `V(s)` (an [`Mlp`] with one output).

use super::mlp::{Mlp, MlpConfig};
use burn::prelude::*;

/// `n` critics on `[x, a]`.
#[derive(Module, Debug)]
pub struct Critics {
    /// The critics.
    pub nets: Vec<Mlp>,
}

impl Critics {
    /// `n` critics of `input_dim + action_dim → hidden → outputs`.
    pub fn new(
        n: usize,
        input_dim: usize,
        action_dim: usize,
        hidden: &[usize],
        outputs: usize,
        device: &Device,
    ) -> Critics {
        let nets = (0..n)
            .map(|_| MlpConfig::new(input_dim + action_dim, hidden.to_vec(), outputs).init(device))
            .collect();
        Critics { nets }
    }

    /// Each critic's output `[B, outputs]` on `[x, a]`.
    pub fn forward(&self, x: Tensor<2>, a: Tensor<2>) -> Vec<Tensor<2>> {
        let xa = Tensor::cat(vec![x, a], 1);
        self.nets.iter().map(|n| n.forward(xa.clone())).collect()
    }

    /// The first critic only (TD3's actor loss uses Q₁).
    pub fn first(&self, x: Tensor<2>, a: Tensor<2>) -> Option<Tensor<2>> {
        let xa = Tensor::cat(vec![x, a], 1);
        self.nets.first().map(|n| n.forward(xa))
    }

    /// Element-wise minimum over the critics (`[B, outputs]`).
    pub fn min(&self, x: Tensor<2>, a: Tensor<2>) -> Option<Tensor<2>> {
        self.forward(x, a).into_iter().reduce(|m, q| m.min_pair(q))
    }
}
