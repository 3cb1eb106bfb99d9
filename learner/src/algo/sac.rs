//! Soft Actor-Critic (Haarnoja et al. 2018) with twin critics and automatic
//! entropy tuning, as Stable-Baselines3's `SAC.train`.
//!
//! Per update, on a batch (s, a, r, s', d):
//! 1. Fresh actions `ã ∼ π_θ(·|s)` (reparameterised: `ã = tanh(μ + σ ε)`),
//!    and a step on `J(log α) = −E[log α (log π(ã|s) + H̄)]` (α used below is
//!    the value before this step).
//! 2. Critic target with `a' ∼ π_θ(·|s')`:
//!    `y = r + γ (1 − d) (min_k Q̄_k(s', a') − α log π(a'|s'))`.
//! 3. Critic loss `L_Q = ½ Σ_k E[(Q_k(s, a) − y)²]`, one Adam step.
//! 4. Actor loss `L_π = E[α log π(ã|s) − min_k Q_k(s, ã)] (+ λ L_phys(ã))`,
//!    with the critics as updated in 3 (no gradient into them), one Adam step.
//! 5. Polyak: `Q̄ ← τ Q + (1 − τ) Q̄`.

use super::entropy::{Entropy, target_entropy};
use super::{ActorPenalty, CheckpointError, Common, Losses, Nets, OffPolicy};
use crate::batch::TensorBatch;
use crate::nets::policy::PolicyNet;
use crate::noise::{LearnerRng, normal};
use burn::prelude::*;
use piper_protocol::policy::PolicyKind;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// SAC hyperparameters (defaults: rl-baselines3-zoo FetchReach).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SacConfig {
    /// Initial α.
    pub ent_coef_init: f32,
    /// Tune α (`false`: keep `ent_coef_init`).
    pub auto_entropy: bool,
    /// Target entropy H̄; `None` = −dim(A).
    pub target_entropy: Option<f32>,
    /// Critics in the ensemble.
    pub n_critics: usize,
}

impl Default for SacConfig {
    fn default() -> Self {
        SacConfig {
            ent_coef_init: 1.0,
            auto_entropy: true,
            target_entropy: None,
            n_critics: 2,
        }
    }
}

/// A SAC learner.
pub struct Sac {
    common: Common,
    nets: Nets,
    entropy: Entropy,
}

impl Sac {
    /// A fresh learner; parameters are drawn at once, in a fixed order, from
    /// burn's generator (seed it first for reproducible initial weights).
    pub fn new(common: Common, cfg: &SacConfig, device: &Device) -> Sac {
        let nets = Nets::new(
            &common,
            PolicyKind::SquashedGaussian,
            cfg.n_critics,
            1,
            device,
        );
        let target_entropy = cfg
            .auto_entropy
            .then(|| target_entropy(cfg.target_entropy, common.action_dim));
        let ad = device.clone().autodiff();
        let entropy = Entropy::new(cfg.ent_coef_init, target_entropy, common.lr, &ad);
        Sac {
            common,
            nets,
            entropy,
        }
    }
}

impl OffPolicy for Sac {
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
        // 2. target
        let (a_next, logp_next) = self
            .nets
            .actor
            .valid()
            .sample_squashed(batch.next_x.clone(), normal(rng, b, a_dim, &device));
        let q_next = self.nets.target.min(batch.next_x.clone(), a_next);
        let soft_v = q_next - logp_next.mul_scalar(alpha);
        let y = self
            .common
            .td_target(batch.reward.clone(), batch.not_done.clone(), soft_v);
        // 3. critic: ½ Σ_k E[(Q_k − y)²]
        let critic_loss = self
            .nets
            .critic
            .squared_error(batch.x.clone(), batch.action.clone(), y);
        let v = self.nets.step_critic(critic_loss.mul_scalar(0.5), lr);
        out.push("critic_loss", v);
        // 4. actor: E[α log π − min_k Q_k] (+ penalty)
        let q_pi = self.nets.critic.valid().min(batch.x.clone(), a_pi.clone());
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
