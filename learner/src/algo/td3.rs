//! Twin Delayed DDPG (Fujimoto et al. 2018), as Stable-Baselines3's `TD3.train`.
//!
//! Per update, on a batch (s, a, r, s', d):
//! 1. Target policy smoothing: `a' = clip(μ̄(s') + clip(ε, −c, c), −1, 1)`,
//!    `ε ∼ N(0, σ̃²)`.
//! 2. Clipped double-Q target: `y = r + γ (1 − d) min_k Q̄_k(s', a')`
//!    (clipped to `[−1/(1−γ), 0]` with `off_policy.clip_target`).
//! 3. Critic loss `L_Q = Σ_k E[(Q_k(s, a) − y)²]`, one Adam step.
//! 4. Every `policy_delay` updates: actor loss `L_μ = −E[Q₁(s, μ(s))]
//!    (+ λ L_phys(μ(s)))`, one Adam step, then Polyak on both targets:
//!    `Q̄ ← τ Q + (1 − τ) Q̄`, `μ̄ ← τ μ + (1 − τ) μ̄`.
//!    With `action_l2 = c > 0` the actor loss gains `c · E[‖μ(s)‖²]/dim(A)`,
//!    DDPG+HER's action penalty (Plappert et al. 2018 use c = 1), which keeps
//!    the deterministic policy off the saturated corners of `[−1, 1]ᵈ`.

use super::{
    ActorPenalty, CheckpointError, Common, Losses, Nets, OffPolicy, PolicyDelay, load_module,
    save_module,
};
use crate::batch::TensorBatch;
use crate::nets::params::soft_update;
use crate::nets::policy::PolicyNet;
use crate::noise::{LearnerRng, normal};
use burn::prelude::*;
use piper_protocol::policy::PolicyKind;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// TD3 hyperparameters (defaults: SB3 / rl-baselines3-zoo).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Td3Config {
    /// Actor and target updates every this many critic updates.
    pub policy_delay: usize,
    /// σ̃ of the target smoothing noise.
    pub target_noise: f32,
    /// c: the smoothing noise is clipped to ±c.
    pub noise_clip: f32,
    /// σ of the actors' Gaussian exploration noise.
    pub action_noise: f32,
    /// Critics in the ensemble.
    pub n_critics: usize,
    /// c of the actor's action penalty `c · E[‖μ(s)‖²]/dim(A)`; 0 = off (SB3).
    pub action_l2: f32,
}

impl Default for Td3Config {
    fn default() -> Self {
        Td3Config {
            policy_delay: 2,
            target_noise: 0.2,
            noise_clip: 0.5,
            action_noise: 0.1,
            n_critics: 2,
            action_l2: 0.0,
        }
    }
}

/// A TD3 learner.
pub struct Td3 {
    common: Common,
    cfg: Td3Config,
    nets: Nets,
    /// μ̄ (plain).
    actor_target: PolicyNet,
    /// Which critic updates also step the actor.
    delay: PolicyDelay,
}

impl Td3 {
    /// A fresh learner (parameters drawn at once, actor first).
    pub fn new(common: Common, cfg: &Td3Config, device: &Device) -> Td3 {
        let nets = Nets::new(&common, PolicyKind::Deterministic, cfg.n_critics, 1, device);
        Td3 {
            actor_target: nets.actor.clone().valid().fork(device),
            common,
            cfg: cfg.clone(),
            nets,
            delay: PolicyDelay::new(cfg.policy_delay),
        }
    }
}

impl OffPolicy for Td3 {
    fn update(
        &mut self,
        batch: &TensorBatch,
        rng: &mut LearnerRng,
        penalty: Option<&dyn ActorPenalty>,
    ) -> Losses {
        let (b, a_dim, lr) = (batch.len, self.common.action_dim, self.common.lr);
        let device = batch.x.device();
        let mut out = Losses::default();
        // 1–2. smoothed target
        let c = self.cfg.noise_clip;
        let eps = normal(rng, b, a_dim, &device)
            .mul_scalar(self.cfg.target_noise)
            .clamp(-c, c);
        let a_next = (self.actor_target.deterministic(batch.next_x.clone()) + eps).clamp(-1.0, 1.0);
        let q_next = self.nets.target.min(batch.next_x.clone(), a_next);
        let y = self
            .common
            .td_target(batch.reward.clone(), batch.not_done.clone(), q_next);
        // 3. critic: Σ_k E[(Q_k − y)²]
        let critic_loss = self
            .nets
            .critic
            .squared_error(batch.x.clone(), batch.action.clone(), y);
        let v = self.nets.step_critic(critic_loss, lr);
        out.push("critic_loss", v);
        // 4. delayed actor and targets
        if self.delay.tick() {
            let a_pi = self.nets.actor.deterministic(batch.x.clone());
            let q1 = self
                .nets
                .critic
                .valid()
                .first(batch.x.clone(), a_pi.clone());
            let mut rl_loss = q1.mean().neg();
            if self.cfg.action_l2 > 0.0 {
                rl_loss = rl_loss
                    + a_pi
                        .clone()
                        .powi_scalar(2)
                        .mean()
                        .mul_scalar(self.cfg.action_l2);
            }
            self.nets
                .step_actor_with_penalty(rl_loss, batch, a_pi, penalty, &mut out, lr);
            self.nets.update_target(self.common.tau);
            self.actor_target =
                soft_update(self.actor_target.clone(), &self.nets.actor, self.common.tau);
        }
        out
    }

    fn steps_actor_next(&self) -> bool {
        self.delay.steps_next()
    }

    fn policy(&self) -> &PolicyNet {
        &self.nets.actor
    }

    fn save(&self, dir: &Path) -> Result<(), CheckpointError> {
        self.nets.save(dir)?;
        save_module(&self.actor_target, dir, "actor_target")?;
        self.delay.save(dir, "td3_updates")
    }

    fn load(&mut self, dir: &Path) -> Result<(), CheckpointError> {
        self.nets.load(dir)?;
        self.actor_target = load_module(self.actor_target.clone(), dir, "actor_target")?;
        self.delay.load(dir, "td3_updates")
    }
}
