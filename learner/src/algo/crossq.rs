//! CrossQ (Bhatt et al., "CrossQ: Batch Normalization in Deep Reinforcement
//! Learning for Greater Sample Efficiency and Simplicity", ICLR 2024): SAC
//! whose critics are batch-normalised ([`BnCritics`]) and have no target
//! networks, as SBX's `CrossQ.train`.
//!
//! Per update, on a batch (s, a, r, s', d):
//! 1. Next actions `a' ∼ π_θ(·|s')` (no gradient).
//! 2. One critic pass in training mode on the joint batch
//!    `[(s, a); (s', a')]`, so that the batch statistics of both halves are
//!    the same (the point of the method: with a target network the two
//!    halves would see different statistics):
//!    `[Q_k(s, a); Q_k(s', a')]`.
//! 3. Target, from the second half without gradient (no target network):
//!    `y = r + γ (1 − d) (min_k Q_k(s', a') − α log π(a'|s'))`
//!    (clipped to `[−1/(1−γ), 0]` with `off_policy.clip_target`).
//! 4. Critic loss `L_Q = ½ Σ_k E[(Q_k(s, a) − y)²]`, one Adam step
//!    (β₁ = 0.5, the paper's).
//! 5. Every `policy_delay` updates: fresh `ã ∼ π_θ(·|s)`, a step on
//!    `J(log α) = −E[log α (log π(ã|s) + H̄)]`, and the actor loss
//!    `L_π = E[α log π(ã|s) − min_k Q_k(s, ã)] (+ λ L_phys(ã))` with the
//!    critics in evaluation mode (running statistics), one Adam step (β₁ =
//!    0.5). With `action_l2 = c > 0` the actor loss gains
//!    `c · E[‖tanh μ(s)‖²]/dim(A)`, DDPG+HER's action penalty (Plappert et
//!    al. 2018 use c = 1; as in [`super::td3`]) on the policy's
//!    deterministic action (on the sampled one it would also shrink σ,
//!    against the entropy term).
//!
//! With `n_quantiles = M > 1` the critics are TQC's ([`super::tqc`]):
//! M quantiles each, the target in 3 is the pooled next-state quantiles
//! truncated by the `top_quantiles_to_drop_per_net` largest of each critic,
//! the loss in 4 the quantile Huber loss, and the actor in 5 maximises the
//! mean of all quantiles — TQC trained the CrossQ way.
//!
//! Left out: the paper's critic widths (2048) — the width is `net.critic_hidden`
//! as for every algorithm; batch normalisation in the actor (the actors run
//! the shared policy MLP, `piper_protocol::policy`); batch renormalisation
//! (SBX's later default).

use super::entropy::{Entropy, target_entropy};
use super::tqc::{quantile_huber_loss, truncated_pool};
use super::{
    ActorPenalty, CheckpointError, Common, Losses, OffPolicy, PolicyDelay, adam_beta1, load_module,
    load_optim_as, save_module, save_optim, scalar, with_penalty,
};
use crate::batch::TensorBatch;
use crate::nets::bn_critic::{BnCritics, Renorm, Stats};
use crate::nets::params::flat_params;
use crate::nets::policy::PolicyNet;
use crate::noise::{LearnerRng, normal};
use burn::optim::{GradientsParams, ModuleOptimizer};
use burn::prelude::*;
use piper_protocol::policy::PolicyKind;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// CrossQ hyperparameters (defaults: the paper's and SBX's).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CrossqConfig {
    /// Initial α.
    pub ent_coef_init: f32,
    /// Tune α (`false`: keep `ent_coef_init`).
    pub auto_entropy: bool,
    /// Target entropy H̄; `None` = −dim(A).
    pub target_entropy: Option<f32>,
    /// Critics in the ensemble.
    pub n_critics: usize,
    /// Actor (and α) steps every this many critic steps.
    pub policy_delay: usize,
    /// Update rate m of the running statistics, `μ̄ ← (1 − m) μ̄ + m μ`
    /// (PyTorch's convention; SBX's flax momentum 0.99 is m = 0.01).
    pub bn_momentum: f64,
    /// Adam's β₁ for actor and critics.
    pub adam_beta1: f32,
    /// Quantiles per critic: 1 = SAC's scalar critics and their minimum,
    /// M > 1 = TQC's distributional critics.
    pub n_quantiles: usize,
    /// With `n_quantiles > 1`: the largest quantiles of each critic dropped
    /// from the target (TQC's d).
    pub top_quantiles_to_drop_per_net: usize,
    /// Batch renormalisation in the critics' training passes after
    /// `renorm_warmup` critic updates ([`crate::nets::bn_critic`], clips
    /// [`Renorm::SBX`]), as SBX's CrossQ; `false`: batch normalisation throughout.
    pub batch_renorm: bool,
    /// Critic updates of plain batch normalisation before renormalisation
    /// starts (SBX: 100 000).
    pub renorm_warmup: u64,
    /// c of the actor's action penalty `c · E[‖tanh μ(s)‖²]/dim(A)`; 0 = off (SBX).
    pub action_l2: f32,
}

impl Default for CrossqConfig {
    fn default() -> Self {
        CrossqConfig {
            ent_coef_init: 1.0,
            auto_entropy: true,
            target_entropy: None,
            n_critics: 2,
            policy_delay: 3,
            bn_momentum: 0.01,
            adam_beta1: 0.5,
            n_quantiles: 1,
            top_quantiles_to_drop_per_net: 2,
            batch_renorm: false,
            renorm_warmup: 100_000,
            action_l2: 0.0,
        }
    }
}

/// A CrossQ learner.
pub struct Crossq {
    common: Common,
    cfg: CrossqConfig,
    /// π (autodiff).
    actor: PolicyNet,
    /// The batch-normalised Q ensemble (autodiff).
    critic: BnCritics,
    actor_opt: ModuleOptimizer,
    critic_opt: ModuleOptimizer,
    entropy: Entropy,
    /// Which critic updates also step the actor and α.
    delay: PolicyDelay,
}

impl Crossq {
    /// A fresh learner; parameters are drawn at once, actor first, from
    /// burn's generator.
    pub fn new(common: Common, cfg: &CrossqConfig, device: &Device) -> Crossq {
        let ad = device.clone().autodiff();
        let actor = PolicyNet::new(&common.spec(PolicyKind::SquashedGaussian), 0.0, &ad);
        let critic = BnCritics::new(
            cfg.n_critics,
            common.input_dim,
            common.action_dim,
            &common.critic_hidden,
            cfg.n_quantiles.max(1),
            &ad,
        );
        // burn initialises lazily, at first use: touch everything now, in order.
        flat_params(&actor);
        flat_params(&critic);
        let target_entropy = cfg
            .auto_entropy
            .then(|| target_entropy(cfg.target_entropy, common.action_dim));
        Crossq {
            entropy: Entropy::new(cfg.ent_coef_init, target_entropy, common.lr, &ad),
            actor,
            critic,
            actor_opt: adam_beta1(cfg.adam_beta1),
            critic_opt: adam_beta1(cfg.adam_beta1),
            common,
            cfg: cfg.clone(),
            delay: PolicyDelay::new(cfg.policy_delay),
        }
    }

    /// The training passes' statistics: the batch's, renormalised once
    /// `renorm_warmup` critic updates are done (if `batch_renorm`).
    fn stats(&self) -> Stats {
        let renorm = self.cfg.batch_renorm && self.delay.updates() >= self.cfg.renorm_warmup;
        Stats::Batch {
            momentum: self.cfg.bn_momentum,
            renorm: renorm.then_some(Renorm::SBX),
        }
    }
}

impl OffPolicy for Crossq {
    fn update(
        &mut self,
        batch: &TensorBatch,
        rng: &mut LearnerRng,
        penalty: Option<&dyn ActorPenalty>,
    ) -> Losses {
        let (b, a_dim, lr) = (batch.len, self.common.action_dim, self.common.lr);
        let device = batch.x.device();
        let mut out = Losses::default();
        let alpha = self.entropy.alpha();
        // 1. next actions
        let (a_next, logp_next) = self
            .actor
            .valid()
            .sample_squashed(batch.next_x.clone(), normal(rng, b, a_dim, &device));
        // 2. the joint pass
        let q = self.critic.forward(
            Tensor::cat(vec![batch.x.clone(), batch.next_x.clone()], 0),
            Tensor::cat(vec![batch.action.clone(), a_next.detach()], 0),
            self.stats(),
        );
        let q_now = q.clone().narrow(1, 0, b);
        let [n, _, m] = q.dims();
        // 3. the target from the second half
        let q_next = q.narrow(1, b, b).detach();
        let v_next = if m == 1 {
            q_next.min_dim(0).reshape([b, 1])
        } else {
            let pooled = q_next.swap_dims(0, 1).reshape([b, n * m]);
            truncated_pool(pooled, n, self.cfg.top_quantiles_to_drop_per_net)
        };
        let y = self
            .common
            .td_target(
                batch.reward.clone(),
                batch.not_done.clone(),
                v_next - logp_next.mul_scalar(alpha),
            )
            .detach();
        // 4. critic: ½ Σ_k E[(Q_k − y)²], or the quantile Huber loss
        let critic_loss = if m == 1 {
            (q_now - y.unsqueeze::<3>())
                .square()
                .mean()
                .mul_scalar(0.5 * n as f64)
        } else {
            quantile_huber_loss(q_now, y)
        };
        out.push("critic_loss", scalar(critic_loss.clone().inner()));
        let g = GradientsParams::from_grads(critic_loss.backward(), &self.critic);
        self.critic = self.critic_opt.step(lr, self.critic.clone(), g);
        // 5. delayed actor and temperature
        if self.delay.tick() {
            let (a_pi, logp) = self
                .actor
                .sample_squashed(batch.x.clone(), normal(rng, b, a_dim, &device));
            let alpha_loss = self.entropy.update(logp.clone().inner());
            let q = self
                .critic
                .valid()
                .forward(batch.x.clone(), a_pi.clone(), Stats::Running);
            let q_pi = if m == 1 {
                q.min_dim(0).reshape([b, 1])
            } else {
                // the mean of every critic's quantiles
                q.mean_dim(0).mean_dim(2).reshape([b, 1])
            };
            let mut rl_loss = (logp.clone().mul_scalar(alpha) - q_pi).mean();
            if self.cfg.action_l2 > 0.0 {
                rl_loss = rl_loss
                    + self
                        .actor
                        .deterministic(batch.x.clone())
                        .powi_scalar(2)
                        .mean()
                        .mul_scalar(self.cfg.action_l2);
            }
            let loss = with_penalty(rl_loss, batch, a_pi, penalty, &mut out);
            let g = GradientsParams::from_grads(loss.backward(), &self.actor);
            self.actor = self.actor_opt.step(lr, self.actor.clone(), g);
            Entropy::record(&mut out, alpha, alpha_loss, logp);
        }
        out
    }

    fn steps_actor_next(&self) -> bool {
        self.delay.steps_next()
    }

    fn policy(&self) -> &PolicyNet {
        &self.actor
    }

    fn save(&self, dir: &Path) -> Result<(), CheckpointError> {
        save_module(&self.actor, dir, "actor")?;
        save_module(&self.critic, dir, "critic")?;
        save_optim(&self.actor_opt, dir, "actor")?;
        save_optim(&self.critic_opt, dir, "critic")?;
        self.entropy.save(dir)?;
        self.delay.save(dir, "crossq_updates")
    }

    fn load(&mut self, dir: &Path) -> Result<(), CheckpointError> {
        self.actor = load_module(self.actor.clone(), dir, "actor")?;
        self.critic = load_module(self.critic.clone(), dir, "critic")?;
        let fresh = || adam_beta1(self.cfg.adam_beta1);
        self.actor_opt = load_optim_as(fresh(), dir, "actor")?;
        self.critic_opt = load_optim_as(fresh(), dir, "critic")?;
        self.entropy.load(dir)?;
        self.delay.load(dir, "crossq_updates")
    }
}
