//! The learner's state machine, independent of how transitions arrive (an
//! in-process channel or iceoryx2): ingest validated records, run the
//! updates that are due, export the policy, checkpoint everything.
//!
//! Off-policy schedule: after `learning_starts` transitions, updates are due
//! at `gradient_steps / train_freq` per transition (SB3's `train_freq = 1,
//! gradient_steps = 1` is one update per transition, whatever the number of
//! environments). PPO: a rollout is `n_steps × n_envs` transitions of the
//! current policy version; transitions of older versions are dropped and
//! counted.

use crate::algo::crossq::Crossq;
use crate::algo::ppo::Ppo;
use crate::algo::sac::Sac;
use crate::algo::td3::Td3;
use crate::algo::tqc::Tqc;
use crate::algo::{ActorPenalty, CheckpointError, Common, Losses, OffPolicy};
use crate::batch::{InputNorm, Row, TensorBatch, tensor_batch};
use crate::config::{Algo, TrainConfig};
use crate::device::DeviceError;
use crate::nets::params::flat_params;
use crate::noise::LearnerRng;
use crate::normalize::RunningNorm;
use crate::physics::data::physics_batch;
use crate::physics::{Physics, TaskKind};
use crate::replay::{Batch, Replay, ReplayConfig, RewardFn};
use burn::prelude::*;
use piper_protocol::policy::{self, PolicySpec, policy_input};
use piper_protocol::transition::{Transition, TransitionError};
use rand::SeedableRng;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The environment's sizes the learner needs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct EnvDims {
    /// Observation width (without the goal).
    pub obs_dim: usize,
    /// Action width.
    pub action_dim: usize,
    /// Episode length.
    pub max_episode_steps: usize,
    /// Robot dofs that move (the transition records' `free_dofs`).
    pub free_dofs: usize,
}

/// Counters of a run (saved with checkpoints).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Counters {
    /// Transitions accepted.
    pub transitions: u64,
    /// Gradient updates done (PPO: minibatch steps).
    pub updates: u64,
    /// Policy versions published.
    pub policy_version: u32,
    /// Rejected records: NaN/∞ values.
    pub rejected_nonfinite: u64,
    /// Rejected records: wrong dimensions or layout.
    pub rejected_layout: u64,
    /// PPO: transitions of an older policy version, dropped.
    pub stale_dropped: u64,
    /// PPO rollouts trained.
    pub rollouts: u64,
}

/// The algorithm instance: an off-policy one behind its trait, or PPO.
enum Agent {
    Off(Box<dyn OffPolicy>),
    Ppo(Box<Ppo>),
}

/// The learner.
pub struct Learner {
    cfg: TrainConfig,
    dims: EnvDims,
    algo: Agent,
    replay: Replay,
    rollout: Vec<Transition>,
    norm: RunningNorm,
    rng: LearnerRng,
    counters: Counters,
    physics: Option<Physics>,
    sample: Batch,
    raw: Vec<f32>,
    device: Device,
}

#[derive(Serialize, Deserialize)]
struct State {
    counters: Counters,
    norm: RunningNorm,
    rng: LearnerRng,
}

impl Learner {
    /// A fresh learner for `cfg` on an environment of `dims`; `reward`
    /// recomputes rewards of relabelled goals (the env's `compute_reward`).
    /// burn's generator is seeded with `cfg.run.seed` for the initial weights.
    /// Fails only if `cfg.net.device` cannot be opened.
    pub fn new(
        cfg: &TrainConfig,
        dims: EnvDims,
        reward: Box<RewardFn>,
    ) -> Result<Learner, DeviceError> {
        let device = crate::device::open(cfg.net.device)?;
        let input_dim = policy::input_dim(dims.obs_dim, cfg.net.goal_error);
        let common = Common {
            gamma: cfg.net.gamma,
            tau: cfg.off_policy.tau,
            lr: cfg.net.learning_rate,
            input_dim,
            goal_error: cfg.net.goal_error,
            action_dim: dims.action_dim,
            actor_hidden: cfg.net.actor_hidden.clone(),
            critic_hidden: cfg.net.critic_hidden.clone(),
            obs_clip: cfg.net.obs_clip,
            clip_target: cfg.off_policy.clip_target,
        };
        let (algo, physics) = crate::nets::seeded_init(&device, cfg.run.seed, || {
            let algo = match cfg.run.algo {
                Algo::Sac => Agent::Off(Box::new(Sac::new(common, &cfg.sac, &device))),
                Algo::Td3 => Agent::Off(Box::new(Td3::new(common, &cfg.td3, &device))),
                Algo::Tqc => Agent::Off(Box::new(Tqc::new(common, &cfg.tqc, &device))),
                Algo::Ppo => Agent::Ppo(Box::new(Ppo::new(common, &cfg.ppo, &device))),
                Algo::Crossq => Agent::Off(Box::new(Crossq::new(common, &cfg.crossq, &device))),
            };
            let physics = cfg.physics.enabled.then(|| {
                // The default cadence from the cost model (explicit values kept).
                let (pinn_every, penalty_every) = crate::physics::cost::cadence(
                    cfg,
                    dims.obs_dim,
                    dims.action_dim,
                    dims.free_dofs.clamp(1, piper_protocol::transition::DOF),
                );
                let physics_cfg = crate::physics::PhysicsConfig {
                    pinn_every: Some(pinn_every),
                    penalty_every: Some(penalty_every),
                    ..cfg.physics.clone()
                };
                Physics::new(
                    &physics_cfg,
                    // `TrainConfig::validate` rejects a task that is not a Fetch id.
                    TaskKind::from_task_id(&cfg.run.task).unwrap_or(TaskKind::Reach),
                    cfg.run.algo == Algo::Ppo,
                    (dims.obs_dim, dims.action_dim, dims.free_dofs),
                    &device,
                )
            });
            (algo, physics)
        });
        let her_k = if cfg.run.algo == Algo::Ppo {
            0
        } else {
            cfg.off_policy.her_k
        };
        let replay_capacity = if cfg.run.algo == Algo::Ppo {
            dims.max_episode_steps
        } else {
            cfg.off_policy.buffer_size
        };
        Ok(Learner {
            replay: Replay::new(
                ReplayConfig {
                    capacity: replay_capacity,
                    max_len: dims.max_episode_steps,
                    her_k,
                    energy_share: f64::from(cfg.off_policy.energy_share),
                    energy_clip: f64::from(cfg.off_policy.energy_clip),
                    n_step: cfg.off_policy.n_step,
                    gamma: f64::from(cfg.net.gamma),
                },
                reward,
            ),
            rollout: Vec::new(),
            norm: RunningNorm::new(input_dim, f64::from(cfg.net.obs_clip)),
            rng: LearnerRng::seed_from_u64(cfg.run.seed ^ 0x5eed_1ea2_0000_0001),
            counters: Counters::default(),
            physics,
            sample: Batch::default(),
            raw: Vec::with_capacity(input_dim),
            cfg: cfg.clone(),
            dims,
            algo,
            device,
        })
    }

    /// PIPER's physics module, when enabled.
    pub fn physics(&self) -> Option<&Physics> {
        self.physics.as_ref()
    }

    /// The configuration.
    pub fn config(&self) -> &TrainConfig {
        &self.cfg
    }

    /// The counters.
    pub fn counters(&self) -> &Counters {
        &self.counters
    }

    /// Transitions in the replay buffer.
    pub fn replay_len(&self) -> usize {
        self.replay.len()
    }

    /// Bytes of replay storage at full capacity.
    pub fn replay_capacity_bytes(&self) -> usize {
        self.replay.capacity_bytes()
    }

    /// Whether the algorithm is on-policy (PPO).
    pub fn on_policy(&self) -> bool {
        matches!(self.algo, Agent::Ppo(_))
    }

    /// Validates and stores one transition. A rejected record is counted and
    /// never reaches the replay buffer or the normaliser.
    pub fn ingest(&mut self, t: &Transition) -> Result<(), TransitionError> {
        if let Err(e) = t.validate(self.dims.obs_dim, self.dims.action_dim) {
            match e {
                TransitionError::NonFinite { .. } => self.counters.rejected_nonfinite += 1,
                _ => self.counters.rejected_layout += 1,
            }
            return Err(e);
        }
        if self.cfg.net.normalize {
            policy_input(
                &t.obs[..self.dims.obs_dim],
                &t.achieved_goal,
                &t.desired_goal,
                self.cfg.net.goal_error,
                &mut self.raw,
            );
            self.norm.update(&self.raw);
        }
        if let Some(p) = &mut self.physics {
            p.observe(t);
        }
        self.counters.transitions += 1;
        match self.algo {
            Agent::Off(_) => self.replay.push(*t),
            Agent::Ppo(_) => {
                if t.policy_version == self.counters.policy_version {
                    self.rollout.push(*t);
                } else {
                    self.counters.stale_dropped += 1;
                }
            }
        }
        Ok(())
    }

    /// Whether actors should still act uniformly at random (off-policy warm-up).
    pub fn warming_up(&self) -> bool {
        !self.on_policy() && self.counters.transitions < self.cfg.off_policy.learning_starts
    }

    /// Updates due now (off-policy), or 1 if a PPO rollout is complete.
    pub fn updates_due(&self) -> u64 {
        match self.algo {
            Agent::Off(_) => {
                let o = &self.cfg.off_policy;
                if self.counters.transitions < o.learning_starts || self.replay.is_empty() {
                    return 0;
                }
                let after = self.counters.transitions - o.learning_starts;
                // Updates owed since learning started (the first due at the start itself).
                let owed = (after / o.train_freq + 1) * o.gradient_steps;
                owed.saturating_sub(self.counters.updates)
            }
            Agent::Ppo(_) => {
                let need = self.cfg.ppo.n_steps * self.cfg.run.n_envs;
                u64::from(self.rollout.len() >= need)
            }
        }
    }

    /// Runs at most `max` of the due updates; returns the last update's
    /// losses (PPO: the rollout's means) or `None` if none ran.
    pub fn train(&mut self, max: u64) -> Option<Losses> {
        let due = self.updates_due().min(max);
        let mut last = None;
        let norm = self.input_norm();
        match &mut self.algo {
            Agent::Off(algo) => {
                for _ in 0..due {
                    let mut batch = Self::sample_batch(
                        &self.replay,
                        &mut self.sample,
                        &mut self.rng,
                        &norm,
                        &self.cfg,
                        self.dims,
                        &self.device,
                    );
                    let mut pinn = Losses::default();
                    if let Some(ph) = &mut self.physics {
                        let plan = ph.plan(algo.steps_actor_next());
                        if plan.any() {
                            let rows = self.replay.rows(&self.sample);
                            let take = match self.cfg.physics.batch_rows {
                                0 => rows.len(),
                                k => k.min(rows.len()),
                            };
                            attach_physics(
                                ph,
                                rows.take(take),
                                usize::from(plan.pinn),
                                &mut batch,
                                &mut pinn,
                            );
                        }
                    }
                    let penalty = self.physics.as_ref().map(|p| p as &dyn ActorPenalty);
                    let mut l = algo.update(&batch, &mut self.rng, penalty);
                    l.0.extend(pinn.0);
                    last = Some(l);
                    self.counters.updates += 1;
                }
            }
            Agent::Ppo(ppo) => {
                if due > 0 {
                    let mut roll = std::mem::take(&mut self.rollout);
                    roll.sort_by_key(|t| (t.actor, t.env, t.episode, t.step));
                    let mut segments = Vec::new();
                    let mut start = 0;
                    for i in 1..=roll.len() {
                        if i == roll.len()
                            || (roll[i].actor, roll[i].env) != (roll[i - 1].actor, roll[i - 1].env)
                        {
                            segments.push(start..i);
                            start = i;
                        }
                    }
                    let ends: Vec<bool> = roll
                        .iter()
                        .map(|t| t.truncated != 0 || t.terminated != 0)
                        .collect();
                    let mut batch = tensor_batch(
                        roll.iter().map(Row::own),
                        &norm,
                        self.dims.obs_dim,
                        self.dims.action_dim,
                        &self.device,
                    );
                    let mut pinn = Losses::default();
                    // The PINN takes one step per minibatch of one epoch.
                    let pinn_steps = roll.len().div_ceil(self.cfg.ppo.batch_size.max(1));
                    if let Some(ph) = &mut self.physics {
                        ph.plan_rollout(pinn_steps);
                        attach_physics(
                            ph,
                            roll.iter().map(Row::own),
                            pinn_steps,
                            &mut batch,
                            &mut pinn,
                        );
                    }
                    let penalty = self.physics.as_ref().map(|p| p as &dyn ActorPenalty);
                    let mut losses = ppo.train(batch, &segments, &ends, &mut self.rng, penalty);
                    losses.0.extend(pinn.0);
                    let mb = self.cfg.ppo.batch_size.max(1);
                    self.counters.updates +=
                        (self.cfg.ppo.n_epochs * roll.len().div_ceil(mb)) as u64;
                    self.counters.rollouts += 1;
                    // The next rollout must come from the new policy.
                    self.counters.policy_version += 1;
                    last = Some(losses);
                }
            }
        }
        last
    }

    fn sample_batch(
        replay: &Replay,
        sample: &mut Batch,
        rng: &mut LearnerRng,
        norm: &InputNorm,
        cfg: &TrainConfig,
        dims: EnvDims,
        device: &Device,
    ) -> TensorBatch {
        replay.sample(cfg.off_policy.batch_size, rng, sample);
        tensor_batch(
            replay.rows(sample),
            norm,
            dims.obs_dim,
            dims.action_dim,
            device,
        )
    }

    /// One replay minibatch as tensors (HER relabelled, normalised), as an
    /// update would draw it (benchmarks time this part separately).
    pub fn draw_batch(&mut self) -> TensorBatch {
        let norm = self.input_norm();
        Self::sample_batch(
            &self.replay,
            &mut self.sample,
            &mut self.rng,
            &norm,
            &self.cfg,
            self.dims,
            &self.device,
        )
    }

    /// Width of the networks' input (`net.goal_error` adds three).
    fn input_dim(&self) -> usize {
        policy::input_dim(self.dims.obs_dim, self.cfg.net.goal_error)
    }

    /// The normaliser as the networks see it.
    pub fn input_norm(&self) -> InputNorm {
        if self.cfg.net.normalize {
            let (mean, scale) = self.norm.export();
            InputNorm {
                goal_error: self.cfg.net.goal_error,
                mean,
                scale,
                clip: self.cfg.net.obs_clip,
            }
        } else {
            InputNorm::identity(self.input_dim(), self.cfg.net.goal_error)
        }
    }

    /// The policy's shape.
    pub fn policy_spec(&self) -> PolicySpec {
        let kind = self.cfg.run.algo.policy_kind();
        let n = self.input_norm();
        PolicySpec {
            kind,
            input_dim: self.input_dim(),
            goal_error: self.cfg.net.goal_error,
            hidden: self.cfg.net.actor_hidden.clone(),
            action_dim: self.dims.action_dim,
            obs_clip: n.clip,
        }
    }

    /// The policy as the actors evaluate it: `[μ_x, s_x, network…]`.
    pub fn policy_weights(&self) -> Vec<f32> {
        let n = self.input_norm();
        let mut flat = n.mean;
        flat.extend(n.scale);
        let net = match &self.algo {
            Agent::Off(a) => flat_params(a.policy()),
            Agent::Ppo(p) => flat_params(p.policy()),
        };
        flat.extend(net);
        flat
    }

    /// The version the next published weights carry (off-policy: bumped by
    /// [`Learner::publish`]; PPO: by each trained rollout).
    pub fn policy_version(&self) -> u32 {
        self.counters.policy_version
    }

    /// Weights to broadcast, with their version. Off-policy learners count
    /// a new version per call; PPO's version changes only with a rollout.
    pub fn publish(&mut self) -> (u32, Vec<f32>) {
        if !self.on_policy() {
            self.counters.policy_version += 1;
        }
        (self.counters.policy_version, self.policy_weights())
    }

    /// Writes a complete checkpoint into `dir` (created).
    pub fn save(&self, dir: &Path) -> Result<(), CheckpointError> {
        std::fs::create_dir_all(dir).map_err(|e| CheckpointError::new(dir, e))?;
        match &self.algo {
            Agent::Off(a) => a.save(dir)?,
            Agent::Ppo(p) => p.save(dir)?,
        }
        if let Some(p) = &self.physics {
            p.save(dir)?;
        }
        let path = dir.join("replay.bin");
        self.replay
            .save(&path)
            .map_err(|e| CheckpointError::new(&path, e))?;
        // The policy as actors see it (little-endian f32), for inspection and
        // for comparing runs bit for bit (burnpack files carry parameter ids).
        let path = dir.join("policy.f32");
        let bytes: Vec<u8> = self
            .policy_weights()
            .iter()
            .flat_map(|v| v.to_le_bytes())
            .collect();
        std::fs::write(&path, bytes).map_err(|e| CheckpointError::new(&path, e))?;
        let state = State {
            counters: self.counters.clone(),
            norm: self.norm.clone(),
            rng: self.rng.clone(),
        };
        let path = dir.join("learner.json");
        let text = serde_json::to_string(&state).map_err(|e| CheckpointError::new(&path, e))?;
        std::fs::write(&path, text).map_err(|e| CheckpointError::new(&path, e))?;
        if self.on_policy() {
            let path = dir.join("rollout.bin");
            let mut b = Vec::new();
            for t in &self.rollout {
                piper_protocol::transition::bytes::write(t, &mut b);
            }
            std::fs::write(&path, b).map_err(|e| CheckpointError::new(&path, e))?;
        }
        Ok(())
    }

    /// Restores what [`Learner::save`] wrote (same configuration).
    pub fn load(&mut self, dir: &Path) -> Result<(), CheckpointError> {
        match &mut self.algo {
            Agent::Off(a) => a.load(dir)?,
            Agent::Ppo(p) => p.load(dir)?,
        }
        if let Some(p) = &mut self.physics {
            p.load(dir)?;
        }
        let path = dir.join("replay.bin");
        self.replay
            .load(&path)
            .map_err(|e| CheckpointError::new(&path, e))?;
        let path = dir.join("learner.json");
        let text = std::fs::read_to_string(&path).map_err(|e| CheckpointError::new(&path, e))?;
        let state: State =
            serde_json::from_str(&text).map_err(|e| CheckpointError::new(&path, e))?;
        self.counters = state.counters;
        self.norm = state.norm;
        self.rng = state.rng;
        if self.on_policy() {
            let path = dir.join("rollout.bin");
            let b = std::fs::read(&path).map_err(|e| CheckpointError::new(&path, e))?;
            let bytes = piper_protocol::transition::bytes::BYTES;
            self.rollout = b
                .chunks_exact(bytes)
                .filter_map(piper_protocol::transition::bytes::read)
                .collect();
        }
        Ok(())
    }
}

/// PIPER's part of an update on `ts` (when physics is on): `pinn_steps` PINN
/// steps on the batch's stored actions, their losses into `out`, and the
/// physics tensors into `batch` for the actor penalty.
fn attach_physics<'a>(
    ph: &mut Physics,
    rows: impl ExactSizeIterator<Item = Row<'a>> + Clone,
    pinn_steps: usize,
    batch: &mut TensorBatch,
    out: &mut Losses,
) {
    let [_, action_dim] = batch.action.dims();
    let p = physics_batch(
        rows,
        action_dim,
        ph.free_dofs(),
        ph.has_object(),
        ph.weights().reach != 0.0,
        &batch.x.device(),
    );
    for _ in 0..pinn_steps {
        ph.train_pinn(batch, &p, out);
    }
    batch.physics = Some(p);
}
