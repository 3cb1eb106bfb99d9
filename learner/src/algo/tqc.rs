//! Truncated Quantile Critics (Kuznetsov et al. 2020), as sb3-contrib's
//! `TQC.train`: SAC's actor and temperature with N distributional critics of
//! M quantiles each, whose pooled target distribution is truncated.
//!
//! Per update, on a batch (s, a, r, s', d):
//! 1. Fresh actions `ã ∼ π(·|s)` and the α step (as [`super::sac`]).
//! 2. Target: `a' ∼ π(·|s')`; pool the N·M target quantiles `Z̄_k^j(s', a')`,
//!    sort them, keep the smallest `N·M − N·d` (d = quantiles dropped per net):
//!    `y_i = r + γ (1 − d) (z_(i) − α log π(a'|s'))`, i = 1..N(M − d).
//! 3. Critic loss, the quantile Huber loss averaged over everything:
//!    `L = mean_{k,j,i} |τ_j − 𝟙(y_i − Z_k^j < 0)| · ρ(y_i − Z_k^j)`,
//!    `τ_j = (j + ½)/M`, `ρ(u) = ½u²` if `|u| ≤ 1` else `|u| − ½`.
//! 4. Actor loss `L_π = E[α log π(ã|s) − mean_{k,j} Z_k^j(s, ã)] (+ λ L_phys(ã))`.
//! 5. Polyak on the critics.

use super::entropy::{Entropy, target_entropy};
use super::{ActorPenalty, CheckpointError, Common, Losses, Nets, OffPolicy};
use crate::batch::TensorBatch;
use crate::nets::policy::PolicyNet;
use crate::noise::{LearnerRng, normal};
use burn::prelude::*;
use piper_protocol::policy::PolicyKind;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// TQC hyperparameters (defaults: sb3-contrib / rl-baselines3-zoo Fetch).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TqcConfig {
    /// N, the number of critics.
    pub n_critics: usize,
    /// M, quantiles per critic.
    pub n_quantiles: usize,
    /// d, the largest quantiles of each net dropped from the target.
    pub top_quantiles_to_drop_per_net: usize,
    /// Initial α.
    pub ent_coef_init: f32,
    /// Tune α.
    pub auto_entropy: bool,
    /// Target entropy H̄; `None` = −dim(A).
    pub target_entropy: Option<f32>,
}

impl Default for TqcConfig {
    fn default() -> Self {
        TqcConfig {
            n_critics: 2,
            n_quantiles: 25,
            top_quantiles_to_drop_per_net: 2,
            ent_coef_init: 1.0,
            auto_entropy: true,
            target_entropy: None,
        }
    }
}

/// The quantile Huber loss of N critics' quantiles `current` `[N, B, M]`
/// against `target` `[B, T]` (plain), averaged over N·B·M·T
/// (`sum_over_quantiles = False`; the mean over critics of each critic's
/// loss).
pub fn quantile_huber_loss(current: Tensor<3>, target: Tensor<2>) -> Tensor<1> {
    let [_, _, m] = current.dims();
    let device = current.device();
    // [N, B, M, T]
    let delta = target.unsqueeze_dims::<4>(&[0, 2]) - current.unsqueeze_dim::<4>(3);
    // ρ(u) = c (|u| − c/2) with c = min(|u|, 1): ½u² inside, |u| − ½ outside.
    let abs = delta.clone().abs();
    let c = abs.clone().clamp_max(1.0);
    let huber = c.clone() * (abs - c.mul_scalar(0.5));
    // |τ_j − 𝟙(u < 0)| carries no gradient: computed on the plain tensor.
    let taus: Vec<f32> = (0..m).map(|j| (j as f32 + 0.5) / m as f32).collect();
    let tau = Tensor::<4>::from_data(TensorData::new(taus, [1, 1, m, 1]), &device);
    let below = delta.inner().lower_elem(0.0).float();
    let weight = (tau - below).abs();
    (huber * weight).mean()
}

/// Sorts N critics' pooled quantiles `[B, N·M]` per sample and keeps the
/// smallest `N·(M − d)`: `[B, N(M − d)]`.
pub fn truncated_pool(pooled: Tensor<2>, n: usize, drop_per_net: usize) -> Tensor<2> {
    let pooled = pooled.sort(1);
    let [_, total] = pooled.dims();
    let keep = total - n * drop_per_net;
    pooled.slice(s![.., 0..keep])
}

/// A TQC learner.
pub struct Tqc {
    common: Common,
    cfg: TqcConfig,
    nets: Nets,
    entropy: Entropy,
}

impl Tqc {
    /// A fresh learner (parameters drawn at once, actor first).
    pub fn new(common: Common, cfg: &TqcConfig, device: &Device) -> Tqc {
        let nets = Nets::new(
            &common,
            PolicyKind::SquashedGaussian,
            cfg.n_critics,
            cfg.n_quantiles,
            device,
        );
        let target_entropy = cfg
            .auto_entropy
            .then(|| target_entropy(cfg.target_entropy, common.action_dim));
        let ad = device.clone().autodiff();
        Tqc {
            entropy: Entropy::new(cfg.ent_coef_init, target_entropy, common.lr, &ad),
            common,
            cfg: cfg.clone(),
            nets,
        }
    }
}

impl OffPolicy for Tqc {
    fn update(
        &mut self,
        batch: &TensorBatch,
        rng: &mut LearnerRng,
        penalty: Option<&dyn ActorPenalty>,
    ) -> Losses {
        let (b, a_dim, lr) = (batch.len, self.common.action_dim, self.common.lr);
        let device = batch.x.device();
        let mut out = Losses::default();
        // 1. fresh actions and the temperature step
        let (a_pi, logp) = self
            .nets
            .actor
            .sample_squashed(batch.x.clone(), normal(rng, b, a_dim, &device));
        let alpha = self.entropy.alpha();
        let alpha_loss = self.entropy.update(logp.clone().inner());
        // 2. truncated pooled target
        let (a_next, logp_next) = self
            .nets
            .actor
            .valid()
            .sample_squashed(batch.next_x.clone(), normal(rng, b, a_dim, &device));
        let z = truncated_pool(
            self.nets.target.pooled(batch.next_x.clone(), a_next),
            self.nets.target.len(),
            self.cfg.top_quantiles_to_drop_per_net,
        ) - logp_next.mul_scalar(alpha);
        let y = self
            .common
            .td_target(batch.reward.clone(), batch.not_done.clone(), z);
        // 3. quantile Huber loss, averaged over the critics
        let current = self
            .nets
            .critic
            .forward(batch.x.clone(), batch.action.clone());
        let v = self.nets.step_critic(quantile_huber_loss(current, y), lr);
        out.push("critic_loss", v);
        // 4. actor on the mean of all quantiles
        let q_pi = self
            .nets
            .critic
            .valid()
            .pooled(batch.x.clone(), a_pi.clone())
            .mean_dim(1);
        let actor_loss = (logp.clone().mul_scalar(alpha) - q_pi).mean();
        self.nets
            .step_actor_with_penalty(actor_loss, batch, a_pi, penalty, &mut out, lr);
        // 5. targets
        self.nets.update_target(self.common.tau);
        Entropy::record(&mut out, alpha, alpha_loss, logp);
        out
    }

    fn policy(&self) -> &PolicyNet {
        &self.nets.actor
    }

    fn save(&self, dir: &Path) -> Result<(), CheckpointError> {
        self.nets.save(dir)?;
        self.entropy.save(dir)
    }

    fn load(&mut self, dir: &Path) -> Result<(), CheckpointError> {
        self.nets.load(dir)?;
        self.entropy.load(dir)
    }
}
