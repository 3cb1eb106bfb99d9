//! Proximal Policy Optimization (Schulman et al. 2017), as Stable-Baselines3's
//! `PPO.train`, with generalized advantage estimation (Schulman et al. 2016).
//!
//! A rollout is the transitions of one policy version, per environment in
//! time order. With `V` the value net before the update:
//! - TD error `δ_t = r_t + γ (1 − term_t) V(s'_t) − V(s_t)` (a time-limit
//!   truncation bootstraps from `V(s'_t)`, the true next observation);
//! - GAE `Â_t = δ_t + γ λ (1 − end_t) Â_{t+1}` (`end_t`: the episode ended
//!   after t, or t is the environment's last step in the rollout), returns
//!   `R_t = Â_t + V(s_t)`.
//!
//! Then `n_epochs` passes over shuffled minibatches, each one Adam step on
//! `L = L_clip + c_v L_V − c_e H (+ λ L_phys(μ(s)))`:
//! - `ρ = exp(log π(a|s) − log π_old(a|s))`, `Â` normalised per minibatch,
//!   `L_clip = −E[min(ρ Â, clip(ρ, 1 − ε, 1 + ε) Â)]`;
//! - `L_V = E[(R − V(s))²]`; `H` the Gaussian entropy;
//! - the gradient's global norm is clipped to `max_grad_norm`.
//!
//! Stored actions are the clipped ones the environment applied, so
//! `log π(a|s)` is that of the clipped action (a small bias where σ is large
//! near the bounds; SB3 keeps the unclipped sample instead).

use super::{ActorPenalty, CheckpointError, Common, Losses, load_module, load_optim, save_module};
use super::{adam, save_optim, scalar};
use crate::batch::TensorBatch;
use crate::nets::mlp::{Mlp, MlpConfig};
use crate::nets::params::flat_params;
use crate::nets::policy::PolicyNet;
use crate::noise::LearnerRng;
use burn::module::{ModuleVisitor, Param};
use burn::optim::{GradientsParams, ModuleOptimizer};
use burn::prelude::*;
use piper_protocol::policy::PolicyKind;
use rand::RngExt;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// PPO hyperparameters (defaults: SB3's, with γ from `[net]`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PpoConfig {
    /// Steps per environment per rollout.
    pub n_steps: usize,
    /// Minibatch size.
    pub batch_size: usize,
    /// Passes over each rollout.
    pub n_epochs: usize,
    /// GAE λ.
    pub gae_lambda: f32,
    /// Clip range ε.
    pub clip_range: f32,
    /// Entropy coefficient c_e.
    pub ent_coef: f32,
    /// Value-loss coefficient c_v.
    pub vf_coef: f32,
    /// Global gradient-norm clip.
    pub max_grad_norm: f32,
    /// Initial log σ.
    pub log_std_init: f32,
    /// Normalise advantages per minibatch.
    pub normalize_advantage: bool,
}

impl Default for PpoConfig {
    fn default() -> Self {
        PpoConfig {
            n_steps: 2048,
            batch_size: 64,
            n_epochs: 10,
            gae_lambda: 0.95,
            clip_range: 0.2,
            ent_coef: 0.0,
            vf_coef: 0.5,
            max_grad_norm: 0.5,
            log_std_init: 0.0,
            normalize_advantage: true,
        }
    }
}

/// Policy and value networks, one module so one optimizer and one gradient
/// norm cover both.
#[derive(Module, Debug)]
pub struct PpoNets {
    /// π (Gaussian head).
    pub policy: PolicyNet,
    /// V.
    pub value: Mlp,
}

/// GAE over one environment's time-ordered rollout: returns `(Â, R)`.
/// `end[t]` cuts the recursion after t; `not_done[t] = 1 − term_t`.
pub fn gae(
    rewards: &[f32],
    values: &[f32],
    next_values: &[f32],
    not_done: &[f32],
    end: &[bool],
    gamma: f32,
    lambda: f32,
) -> (Vec<f32>, Vec<f32>) {
    let n = rewards.len();
    let mut adv = vec![0.0f32; n];
    let mut next_adv = 0.0f32;
    for t in (0..n).rev() {
        let delta = rewards[t] + gamma * not_done[t] * next_values[t] - values[t];
        let carry = if end[t] { 0.0 } else { next_adv };
        adv[t] = delta + gamma * lambda * carry;
        next_adv = adv[t];
    }
    let ret = adv.iter().zip(values).map(|(a, v)| a + v).collect();
    (adv, ret)
}

/// The clipped surrogate `−E[min(ρ Â, clip(ρ, 1−ε, 1+ε) Â)]` from
/// `log ρ = log π − log π_old` `[B,1]` and advantages `[B,1]`.
pub fn clipped_surrogate(log_ratio: Tensor<2>, adv: Tensor<2>, clip: f32) -> Tensor<1> {
    let ratio = log_ratio.exp();
    let unclipped = ratio.clone() * adv.clone();
    let clipped = ratio.clamp(1.0 - clip, 1.0 + clip) * adv;
    unclipped.min_pair(clipped).mean().neg()
}

/// Scales `grads` of `module` so their global L2 norm is at most `max_norm`
/// (torch's `clip_grad_norm_`); returns the norm before clipping.
pub fn clip_grad_norm<M: Module>(grads: &mut GradientsParams, module: &M, max_norm: f32) -> f32 {
    struct SumSq<'a> {
        grads: &'a GradientsParams,
        total: f64,
        ids: Vec<(burn::module::ParamId, usize)>,
    }
    impl ModuleVisitor for SumSq<'_> {
        fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
            if let Some(g) = self.grads.get::<D>(param.id) {
                self.total += f64::from(scalar(g.square().sum()));
                self.ids.push((param.id, D));
            }
        }
    }
    struct Scale<'a> {
        grads: &'a mut GradientsParams,
        factor: f32,
    }
    impl ModuleVisitor for Scale<'_> {
        fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
            if let Some(g) = self.grads.remove::<D>(param.id) {
                self.grads
                    .register::<D>(param.id, g.mul_scalar(self.factor));
            }
        }
    }
    let mut s = SumSq {
        grads,
        total: 0.0,
        ids: Vec::new(),
    };
    module.visit(&mut s);
    let norm = s.total.sqrt() as f32;
    if norm > max_norm && norm.is_finite() {
        let mut sc = Scale {
            grads,
            factor: max_norm / (norm + 1e-6),
        };
        module.visit(&mut sc);
    }
    norm
}

/// A PPO learner.
pub struct Ppo {
    common: Common,
    cfg: PpoConfig,
    nets: PpoNets,
    opt: ModuleOptimizer,
}

/// A rollout prepared for the epochs: tensors plus per-sample targets.
struct Prepared {
    batch: TensorBatch,
    logp_old: Vec<f32>,
    adv: Vec<f32>,
    ret: Vec<f32>,
}

impl Ppo {
    /// A fresh learner (parameters drawn at once, policy first).
    pub fn new(common: Common, cfg: &PpoConfig, device: &Device) -> Ppo {
        let ad = device.clone().autodiff();
        let policy = PolicyNet::new(&common.spec(PolicyKind::Gaussian), cfg.log_std_init, &ad);
        let value = MlpConfig::new(common.input_dim, common.critic_hidden.clone(), 1).init(&ad);
        let nets = PpoNets { policy, value };
        flat_params(&nets);
        Ppo {
            common,
            cfg: cfg.clone(),
            nets,
            opt: adam(),
        }
    }

    /// The policy network.
    pub fn policy(&self) -> &PolicyNet {
        &self.nets.policy
    }

    /// Values, old log-probabilities and GAE of a rollout. `segments` are
    /// index ranges of `batch`, one per environment, each in time order;
    /// `episode_end[i]` says the episode ended after sample i.
    fn prepare(
        &self,
        batch: TensorBatch,
        segments: &[std::ops::Range<usize>],
        episode_end: &[bool],
    ) -> Prepared {
        let nets = self.nets.valid();
        let host = |t: Tensor<2>| -> Vec<f32> { t.into_data().iter::<f32>().collect() };
        let v = host(nets.value.forward(batch.x.clone()));
        let v_next = host(nets.value.forward(batch.next_x.clone()));
        let (logp, _) = nets
            .policy
            .gaussian_log_prob(batch.x.clone(), batch.action.clone());
        let logp_old = host(logp);
        let r = host(batch.reward.clone());
        let nd = host(batch.not_done.clone());
        let mut adv = vec![0.0; batch.len];
        let mut ret = vec![0.0; batch.len];
        for seg in segments {
            let mut end: Vec<bool> = episode_end[seg.clone()].to_vec();
            if let Some(last) = end.last_mut() {
                *last = true;
            }
            let (a, rt) = gae(
                &r[seg.clone()],
                &v[seg.clone()],
                &v_next[seg.clone()],
                &nd[seg.clone()],
                &end,
                self.common.gamma,
                self.cfg.gae_lambda,
            );
            adv[seg.clone()].copy_from_slice(&a);
            ret[seg.clone()].copy_from_slice(&rt);
        }
        Prepared {
            batch,
            logp_old,
            adv,
            ret,
        }
    }

    /// Trains on one rollout (see the module docs).
    pub fn train(
        &mut self,
        batch: TensorBatch,
        segments: &[std::ops::Range<usize>],
        episode_end: &[bool],
        rng: &mut LearnerRng,
        penalty: Option<&dyn ActorPenalty>,
    ) -> Losses {
        let p = self.prepare(batch, segments, episode_end);
        let n = p.batch.len;
        let device = p.batch.x.device();
        let mb = self.cfg.batch_size.min(n).max(1);
        let mut sums = Losses::default();
        let mut count = 0.0f32;
        let mut order: Vec<usize> = (0..n).collect();
        for _ in 0..self.cfg.n_epochs {
            // Fisher–Yates with our generator.
            for i in (1..n).rev() {
                let j = rng.random_range(0..=i);
                order.swap(i, j);
            }
            for chunk in order.chunks(mb) {
                let idx = Tensor::<1, Int>::from_data(
                    TensorData::new(
                        chunk.iter().map(|&i| i as i32).collect::<Vec<_>>(),
                        [chunk.len()],
                    ),
                    &device,
                );
                let pick = |v: &[f32]| -> Tensor<2> {
                    let data: Vec<f32> = chunk.iter().map(|&i| v[i]).collect();
                    Tensor::<2>::from_data(TensorData::new(data, [chunk.len(), 1]), &device)
                };
                let mut adv_host: Vec<f32> = chunk.iter().map(|&i| p.adv[i]).collect();
                if self.cfg.normalize_advantage && adv_host.len() > 1 {
                    let m = adv_host.iter().sum::<f32>() / adv_host.len() as f32;
                    let var = adv_host.iter().map(|a| (a - m).powi(2)).sum::<f32>()
                        / (adv_host.len() - 1) as f32;
                    let sd = var.sqrt() + 1e-8;
                    for a in &mut adv_host {
                        *a = (*a - m) / sd;
                    }
                }
                let adv =
                    Tensor::<2>::from_data(TensorData::new(adv_host, [chunk.len(), 1]), &device);
                let sub = TensorBatch {
                    x: p.batch.x.clone().select(0, idx.clone()),
                    next_x: p.batch.next_x.clone().select(0, idx.clone()),
                    action: p.batch.action.clone().select(0, idx.clone()),
                    reward: p.batch.reward.clone().select(0, idx.clone()),
                    not_done: p.batch.not_done.clone().select(0, idx.clone()),
                    len: chunk.len(),
                    physics: p.batch.physics.as_ref().map(|ph| ph.select(idx)),
                };
                let (logp, entropy) = self
                    .nets
                    .policy
                    .gaussian_log_prob(sub.x.clone(), sub.action.clone());
                let log_ratio = logp - pick(&p.logp_old);
                let approx_kl = scalar(
                    (log_ratio.clone().exp().sub_scalar(1.0) - log_ratio.clone())
                        .mean()
                        .inner(),
                );
                let pg = clipped_surrogate(log_ratio, adv, self.cfg.clip_range);
                let v = self.nets.value.forward(sub.x.clone());
                let v_loss = (v - pick(&p.ret)).square().mean();
                let ent = entropy.mean();
                let mut loss = pg.clone() + v_loss.clone().mul_scalar(self.cfg.vf_coef)
                    - ent.clone().mul_scalar(self.cfg.ent_coef);
                let mut step = Losses::default();
                // The penalty sees the action the environment applies: the
                // deterministic mean, clipped to [−1, 1] as the env clips.
                if let Some(pen) = penalty.and_then(|pen| {
                    let (mean, _) = self.nets.policy.gaussian(sub.x.clone());
                    pen.penalty(&sub, mean.clamp(-1.0, 1.0), &mut step)
                }) {
                    loss = loss + pen;
                }
                let mut g = GradientsParams::from_grads(loss.backward(), &self.nets);
                let gn = clip_grad_norm(&mut g, &self.nets, self.cfg.max_grad_norm);
                self.nets = self.opt.step(self.common.lr, self.nets.clone(), g);
                step.push("policy_loss", scalar(pg.inner()));
                step.push("value_loss", scalar(v_loss.inner()));
                step.push("entropy", scalar(ent.inner()));
                step.push("approx_kl", approx_kl);
                step.push("grad_norm", gn);
                accumulate(&mut sums, &step);
                count += 1.0;
            }
        }
        for (_, v) in &mut sums.0 {
            *v /= count.max(1.0);
        }
        let std = self
            .nets
            .policy
            .log_std
            .as_ref()
            .map(|p| scalar(p.val().inner().exp().mean()))
            .unwrap_or(f32::NAN);
        sums.push("std", std);
        sums
    }

    /// Writes the networks and optimizer into `dir`.
    pub fn save(&self, dir: &Path) -> Result<(), CheckpointError> {
        save_module(&self.nets, dir, "ppo")?;
        save_optim(&self.opt, dir, "ppo")
    }

    /// Reads what [`Ppo::save`] wrote.
    pub fn load(&mut self, dir: &Path) -> Result<(), CheckpointError> {
        self.nets = load_module(self.nets.clone(), dir, "ppo")?;
        self.opt = load_optim(dir, "ppo")?;
        Ok(())
    }
}

/// Adds `step`'s values into `sums` by name.
fn accumulate(sums: &mut Losses, step: &Losses) {
    for &(name, v) in &step.0 {
        match sums.0.iter_mut().find(|(n, _)| *n == name) {
            Some((_, s)) => *s += v,
            None => sums.push(name, v),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gae_matches_a_hand_computed_example() {
        // γ = 0.9, λ = 0.5; three steps, the episode ends after step 1.
        let r = [1.0, 0.0, 2.0];
        let v = [0.5, 1.0, 0.2];
        let vn = [1.0, 3.0, 0.4];
        let nd = [1.0, 0.0, 1.0];
        let end = [false, true, true];
        let (adv, ret) = gae(&r, &v, &vn, &nd, &end, 0.9, 0.5);
        let d2 = 2.0 + 0.9 * 0.4 - 0.2; // 2.16, last step: no carry
        let d1 = 0.0 + 0.0 - 1.0; // terminated: no bootstrap; episode end: no carry
        let d0 = 1.0 + 0.9 * 1.0 - 0.5; // 1.4
        let a0 = d0 + 0.9 * 0.5 * d1; // 1.4 − 0.45
        let want = [a0, d1, d2];
        for (a, w) in adv.iter().zip(want) {
            assert!((a - w).abs() < 1e-6, "{a} vs {w}");
        }
        for i in 0..3 {
            assert!((ret[i] - (want[i] + v[i])).abs() < 1e-6);
        }
    }

    #[test]
    fn surrogate_clips_the_ratio_on_the_side_the_advantage_favours() {
        let d = Device::flex();
        let col =
            |v: Vec<f32>| Tensor::<2>::from_data(TensorData::new(v.clone(), [v.len(), 1]), &d);
        // ρ = e^{0.5} ≈ 1.65 with Â = 1: clipped to 1.2; with Â = −1: min picks −1.65.
        let l = clipped_surrogate(col(vec![0.5, 0.5]), col(vec![1.0, -1.0]), 0.2);
        let want = -(1.2 + (-(0.5f32).exp())) / 2.0;
        assert!((scalar(l) - want).abs() < 1e-6);
        // ρ = e^{−0.5} ≈ 0.61 with Â = 1: min picks 0.61; with Â = −1: clipped to −0.8.
        let l = clipped_surrogate(col(vec![-0.5, -0.5]), col(vec![1.0, -1.0]), 0.2);
        let want = -((-0.5f32).exp() - 0.8) / 2.0;
        assert!((scalar(l) - want).abs() < 1e-6);
    }

    #[test]
    fn global_norm_clipping_scales_every_gradient_together() {
        let ad = Device::flex().autodiff();
        let m = MlpConfig::new(3, vec![4], 2).init(&ad);
        let x = Tensor::<2>::from_data(TensorData::new(vec![10.0f32; 6], [2, 3]), &ad);
        let loss = m.forward(x.clone()).sum().mul_scalar(100.0);
        let mut g = GradientsParams::from_grads(loss.backward(), &m);
        let before = clip_grad_norm(&mut g, &m, 0.5);
        assert!(before > 0.5);
        let after = clip_grad_norm(&mut g, &m, f32::MAX);
        assert!((after - 0.5).abs() < 1e-3, "clipped norm {after}");
    }
}
