//! The RL algorithms, one file each, with their equations beside the code.
//!
//! Off-policy ([`sac`], [`td3`], [`tqc`], [`crossq`]) implement [`OffPolicy`]: one
//! gradient update from a replay batch. [`ppo`] is on-policy and has its own
//! rollout interface. Every actor loss takes an optional [`ActorPenalty`],
//! the hook through which PIPER's physics penalty enters; `None` is exactly
//! the baseline algorithm.

pub mod crossq;
pub mod entropy;
pub mod ppo;
pub mod sac;
pub mod td3;
pub mod tqc;

use crate::batch::TensorBatch;
use crate::nets::critic::Critics;
use crate::nets::params::{flat_params, soft_update};
use crate::nets::policy::PolicyNet;
use crate::noise::LearnerRng;
use burn::optim::{AdamConfig, GradientsParams, ModuleOptimizer};
use burn::prelude::*;
use piper_protocol::policy::{PolicyKind, PolicySpec};
use std::path::Path;

/// What every off-policy learner shares: discount, Polyak rate, step size,
/// network widths.
#[derive(Clone, Debug, PartialEq)]
pub struct Common {
    /// γ.
    pub gamma: f32,
    /// τ.
    pub tau: f64,
    /// Adam step size (all networks).
    pub lr: f64,
    /// Network input width.
    pub input_dim: usize,
    /// The input carries the goal error (`net.goal_error`, part of the policy spec).
    pub goal_error: bool,
    /// Action width.
    pub action_dim: usize,
    /// Actor hidden widths.
    pub actor_hidden: Vec<usize>,
    /// Critic hidden widths.
    pub critic_hidden: Vec<usize>,
    /// Normalised-input clip (part of the policy spec).
    pub obs_clip: f32,
    /// Clip TD targets to `[−1/(1−γ), 0]`, the range of a sparse −1/0
    /// return (`off_policy.clip_target`).
    pub clip_target: bool,
}

impl Common {
    /// The TD target `y = r + γ (1 − d) v'`, clipped to `[−1/(1−γ), 0]` when
    /// `clip_target` is set (Plappert et al. 2018's DDPG+HER: a sparse −1/0
    /// reward bounds every return, so a target outside that range is
    /// bootstrapping error). `v'` is `[B, 1]` or `[B, N]` (quantiles).
    pub fn td_target(
        &self,
        reward: Tensor<2>,
        not_done: Tensor<2>,
        v_next: Tensor<2>,
    ) -> Tensor<2> {
        let y = reward + (not_done * v_next).mul_scalar(self.gamma);
        if self.clip_target {
            y.clamp(-1.0 / (1.0 - self.gamma).max(1e-6), 0.0)
        } else {
            y
        }
    }

    /// The policy spec of `kind` with these widths.
    pub fn spec(&self, kind: PolicyKind) -> PolicySpec {
        PolicySpec {
            kind,
            input_dim: self.input_dim,
            goal_error: self.goal_error,
            hidden: self.actor_hidden.clone(),
            action_dim: self.action_dim,
            obs_clip: self.obs_clip,
        }
    }
}

/// Named scalar results of one update (losses, α, penalty terms).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Losses(pub Vec<(&'static str, f32)>);

impl Losses {
    /// Appends `name = value`.
    pub fn push(&mut self, name: &'static str, value: f32) {
        self.0.push((name, value));
    }

    /// The value of `name`, if recorded.
    pub fn get(&self, name: &str) -> Option<f32> {
        self.0.iter().find(|(n, _)| *n == name).map(|(_, v)| *v)
    }
}

/// An extra actor loss evaluated on the policy's (differentiable) action
/// `a = π(s)` of a batch — PIPER's physics penalty. It returns the loss (a
/// `[1]` tensor whose gradient reaches θ only through `action`) and appends
/// its telemetry to `out`.
pub trait ActorPenalty {
    /// The penalty for `action` `[B, A]` of `batch`, or `None` if it is off.
    fn penalty(
        &self,
        batch: &TensorBatch,
        action: Tensor<2>,
        out: &mut Losses,
    ) -> Option<Tensor<1>>;
}

/// One gradient update of an off-policy algorithm.
pub trait OffPolicy {
    /// Updates from `batch`; noise comes from `rng`.
    fn update(
        &mut self,
        batch: &TensorBatch,
        rng: &mut LearnerRng,
        penalty: Option<&dyn ActorPenalty>,
    ) -> Losses;
    /// Whether the next [`OffPolicy::update`] steps the actor (TD3's
    /// delayed policy updates skip some).
    fn steps_actor_next(&self) -> bool {
        true
    }
    /// The online policy network.
    fn policy(&self) -> &PolicyNet;
    /// Writes networks, target networks and optimizer states into `dir`.
    fn save(&self, dir: &Path) -> Result<(), CheckpointError>;
    /// Reads what [`OffPolicy::save`] wrote (same architecture).
    fn load(&mut self, dir: &Path) -> Result<(), CheckpointError>;
}

/// A checkpoint file that cannot be written or read.
#[derive(Debug, thiserror::Error)]
#[error("checkpoint {path}: {message}")]
pub struct CheckpointError {
    /// The file.
    pub path: String,
    /// What went wrong.
    pub message: String,
}

impl CheckpointError {
    /// An error about `path`.
    pub fn new(path: &Path, message: impl std::fmt::Display) -> CheckpointError {
        CheckpointError {
            path: path.display().to_string(),
            message: message.to_string(),
        }
    }
}

/// The networks every off-policy learner has: the online policy, the critic
/// ensemble and its target copy (plain device), and their optimizers.
pub struct Nets {
    /// π (autodiff).
    pub actor: PolicyNet,
    /// Q ensemble (autodiff).
    pub critic: Critics,
    /// Q̄ (plain).
    pub target: Critics,
    /// Adam of π.
    pub actor_opt: ModuleOptimizer,
    /// Adam of Q.
    pub critic_opt: ModuleOptimizer,
}

impl Nets {
    /// Builds the nets on `device` (autodiff for the online ones), drawing
    /// every parameter at once, actor first, from burn's generator.
    pub fn new(
        common: &Common,
        kind: PolicyKind,
        n_critics: usize,
        critic_outputs: usize,
        device: &Device,
    ) -> Nets {
        let ad = device.clone().autodiff();
        let actor = PolicyNet::new(&common.spec(kind), 0.0, &ad);
        let critic = Critics::new(
            n_critics,
            common.input_dim,
            common.action_dim,
            &common.critic_hidden,
            critic_outputs,
            &ad,
        );
        // burn initialises lazily, at first use: touch everything now, in order.
        flat_params(&actor);
        flat_params(&critic);
        Nets {
            target: critic.clone().valid().fork(device),
            actor,
            critic,
            actor_opt: adam(),
            critic_opt: adam(),
        }
    }

    /// One Adam step of the critics on `loss`; returns its value.
    pub fn step_critic(&mut self, loss: Tensor<1>, lr: f64) -> f32 {
        let value = scalar(loss.clone().inner());
        let g = GradientsParams::from_grads(loss.backward(), &self.critic);
        self.critic = self.critic_opt.step(lr, self.critic.clone(), g);
        value
    }

    /// One Adam step of the policy on `loss`.
    pub fn step_actor(&mut self, loss: Tensor<1>, lr: f64) {
        let g = GradientsParams::from_grads(loss.backward(), &self.actor);
        self.actor = self.actor_opt.step(lr, self.actor.clone(), g);
    }

    /// The actor step of every off-policy algorithm: records the RL loss as
    /// `actor_loss`, adds the penalty evaluated at the policy's action
    /// `a_pi` (if any), and takes one Adam step on the sum.
    pub fn step_actor_with_penalty(
        &mut self,
        rl_loss: Tensor<1>,
        batch: &TensorBatch,
        a_pi: Tensor<2>,
        penalty: Option<&dyn ActorPenalty>,
        out: &mut Losses,
        lr: f64,
    ) {
        let loss = with_penalty(rl_loss, batch, a_pi, penalty, out);
        self.step_actor(loss, lr);
    }

    /// `Q̄ ← τ Q + (1 − τ) Q̄`.
    pub fn update_target(&mut self, tau: f64) {
        self.target = soft_update(self.target.clone(), &self.critic, tau);
    }

    /// Saves the five parts into `dir`.
    pub fn save(&self, dir: &Path) -> Result<(), CheckpointError> {
        save_module(&self.actor, dir, "actor")?;
        save_module(&self.critic, dir, "critic")?;
        save_module(&self.target, dir, "critic_target")?;
        save_optim(&self.actor_opt, dir, "actor")?;
        save_optim(&self.critic_opt, dir, "critic")
    }

    /// Loads what [`Nets::save`] wrote.
    pub fn load(&mut self, dir: &Path) -> Result<(), CheckpointError> {
        self.actor = load_module(self.actor.clone(), dir, "actor")?;
        self.critic = load_module(self.critic.clone(), dir, "critic")?;
        self.target = load_module(self.target.clone(), dir, "critic_target")?;
        self.actor_opt = load_optim(dir, "actor")?;
        self.critic_opt = load_optim(dir, "critic")?;
        Ok(())
    }
}

/// Delayed policy updates (TD3's and CrossQ's): counts critic updates and
/// says which of them also step the actor — every `every`-th. The count is
/// checkpointed as `dir/<name>.txt`.
#[derive(Clone, Debug)]
pub struct PolicyDelay {
    every: u64,
    /// Critic updates done.
    updates: u64,
}

impl PolicyDelay {
    /// A delay of `every` updates (0 counts as 1).
    pub fn new(every: usize) -> PolicyDelay {
        PolicyDelay {
            every: every.max(1) as u64,
            updates: 0,
        }
    }

    /// Counts one critic update; whether the actor steps after it.
    pub fn tick(&mut self) -> bool {
        self.updates += 1;
        self.updates.is_multiple_of(self.every)
    }

    /// Critic updates counted so far.
    pub fn updates(&self) -> u64 {
        self.updates
    }

    /// Whether the next [`PolicyDelay::tick`] will return true.
    pub fn steps_next(&self) -> bool {
        (self.updates + 1).is_multiple_of(self.every)
    }

    /// Writes the count to `dir/<name>.txt`.
    pub fn save(&self, dir: &Path, name: &str) -> Result<(), CheckpointError> {
        let path = dir.join(format!("{name}.txt"));
        std::fs::write(&path, self.updates.to_string()).map_err(|e| CheckpointError::new(&path, e))
    }

    /// Reads what [`PolicyDelay::save`] wrote.
    pub fn load(&mut self, dir: &Path, name: &str) -> Result<(), CheckpointError> {
        let path = dir.join(format!("{name}.txt"));
        let text = std::fs::read_to_string(&path).map_err(|e| CheckpointError::new(&path, e))?;
        self.updates = text
            .trim()
            .parse()
            .map_err(|e| CheckpointError::new(&path, e))?;
        Ok(())
    }
}

/// The actor loss of every off-policy algorithm: records the RL loss as
/// `actor_loss` and adds the penalty evaluated at the policy's action `a_pi`
/// (if any).
pub fn with_penalty(
    rl_loss: Tensor<1>,
    batch: &TensorBatch,
    a_pi: Tensor<2>,
    penalty: Option<&dyn ActorPenalty>,
    out: &mut Losses,
) -> Tensor<1> {
    out.push("actor_loss", scalar(rl_loss.clone().inner()));
    match penalty.and_then(|p| p.penalty(batch, a_pi, out)) {
        Some(p) => rl_loss + p,
        None => rl_loss,
    }
}

/// Adam with PyTorch's ε = 1e-8 (burn's default is 1e-5).
pub fn adam() -> ModuleOptimizer {
    adam_beta1(0.9)
}

/// [`adam`] with first-moment rate β₁ (CrossQ uses 0.5).
pub fn adam_beta1(beta_1: f32) -> ModuleOptimizer {
    AdamConfig::new()
        .with_epsilon(1e-8)
        .with_beta_1(beta_1)
        .init()
}

/// Saves `module` to `dir/name.bpk`.
pub fn save_module<M: Module>(module: &M, dir: &Path, name: &str) -> Result<(), CheckpointError> {
    let path = dir.join(format!("{name}.bpk"));
    module
        .clone()
        .save_file(&path)
        .map_err(|e| CheckpointError::new(&path, format!("{e:?}")))
}

/// Loads `dir/name.bpk` into `module` (same architecture).
pub fn load_module<M: Module>(module: M, dir: &Path, name: &str) -> Result<M, CheckpointError> {
    let path = dir.join(format!("{name}.bpk"));
    module
        .try_load_file(&path)
        .map_err(|e| CheckpointError::new(&path, format!("{e:?}")))
}

/// Saves an optimizer's state to `dir/name.opt.bpk`.
pub fn save_optim(opt: &ModuleOptimizer, dir: &Path, name: &str) -> Result<(), CheckpointError> {
    let path = dir.join(format!("{name}.opt.bpk"));
    opt.save(&path)
        .map_err(|e| CheckpointError::new(&path, format!("{e:?}")))
}

/// Loads an [`adam`] optimizer's state from `dir/name.opt.bpk`.
pub fn load_optim(dir: &Path, name: &str) -> Result<ModuleOptimizer, CheckpointError> {
    load_optim_as(adam(), dir, name)
}

/// Loads the state of `fresh` (an optimizer of the saved one's
/// configuration) from `dir/name.opt.bpk`.
pub fn load_optim_as(
    fresh: ModuleOptimizer,
    dir: &Path,
    name: &str,
) -> Result<ModuleOptimizer, CheckpointError> {
    let path = dir.join(format!("{name}.opt.bpk"));
    fresh
        .load(&path)
        .map_err(|e| CheckpointError::new(&path, format!("{e:?}")))
}

/// The scalar of a `[1]` (or any) tensor's first element.
pub fn scalar<const D: usize>(t: Tensor<D>) -> f32 {
    t.into_data().iter::<f32>().next().unwrap_or(f32::NAN)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn common(clip_target: bool) -> Common {
        Common {
            gamma: 0.98,
            tau: 0.005,
            lr: 1e-3,
            input_dim: 4,
            goal_error: false,
            action_dim: 2,
            actor_hidden: vec![8],
            critic_hidden: vec![8],
            obs_clip: 10.0,
            clip_target,
        }
    }

    fn col(v: &[f32], d: &Device) -> Tensor<2> {
        Tensor::<2>::from_data(TensorData::new(v.to_vec(), [v.len(), 1]), d)
    }

    #[test]
    fn td_targets_clip_to_the_sparse_return_range() {
        let d = Device::flex();
        let r = col(&[-1.0, 0.0, -1.0, 0.0], &d);
        let not_done = col(&[1.0, 1.0, 0.0, 1.0], &d);
        // v' beyond −1/(1−γ) = −50, above 0, ignored (done), inside
        let v = col(&[-80.0, 3.0, -80.0, -10.0], &d);
        let y = |c: bool| -> Vec<f32> {
            common(c)
                .td_target(r.clone(), not_done.clone(), v.clone())
                .into_data()
                .iter::<f32>()
                .collect()
        };
        let raw = y(false);
        let clipped = y(true);
        let want_raw = [-1.0 - 0.98 * 80.0, 0.98 * 3.0, -1.0, -0.98 * 10.0];
        for (a, b) in raw.iter().zip(want_raw) {
            assert!((a - b).abs() < 1e-4, "{raw:?}");
        }
        let want = [-50.0, 0.0, -1.0, -9.8];
        for (a, b) in clipped.iter().zip(want) {
            assert!((a - b).abs() < 1e-3, "{clipped:?}");
        }
    }
}
