//! The training configuration: what a preset file sets and what a run writes
//! back as its resolved `config.toml`. Every table and key is checked:
//! unknown keys are errors naming the key.
//!
//! Defaults are rl-baselines3-zoo's FetchReach SAC+HER values; presets
//! override per task × algorithm.

use crate::algo::crossq::CrossqConfig;
use crate::algo::ppo::PpoConfig;
use crate::algo::sac::SacConfig;
use crate::algo::td3::Td3Config;
use crate::algo::tqc::TqcConfig;
use crate::device::ComputeDevice;
use crate::physics::PhysicsConfig;
use serde::{Deserialize, Serialize};

pub use piper_protocol::weights::Algo;

/// The per-update values an algorithm reports (the metrics columns).
pub fn loss_names(algo: Algo) -> &'static [&'static str] {
    match algo {
        Algo::Sac | Algo::Tqc | Algo::Crossq => &[
            "critic_loss",
            "actor_loss",
            "alpha",
            "alpha_loss",
            "entropy",
        ],
        Algo::Td3 => &["critic_loss", "actor_loss"],
        Algo::Ppo => &[
            "policy_loss",
            "value_loss",
            "entropy",
            "approx_kl",
            "grad_norm",
            "std",
        ],
    }
}

/// `[run]`: what to train and for how long.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RunConfig {
    /// Gymnasium id, e.g. `FetchReach-v4`.
    pub task: String,
    /// Algorithm.
    pub algo: Algo,
    /// Seed of everything (networks, noise, episodes).
    pub seed: u64,
    /// Environment steps (transitions) to collect.
    pub steps: u64,
    /// Environments stepped together.
    pub n_envs: usize,
    /// Evaluate every this many environment steps.
    pub eval_every: u64,
    /// Deterministic evaluation episodes.
    pub eval_episodes: usize,
    /// Checkpoint about every this many environment steps (0 = only at the end).
    pub checkpoint_every: u64,
    /// Physical parameters: `gymnasium` or `paper`.
    pub env_preset: String,
}

impl Default for RunConfig {
    fn default() -> Self {
        RunConfig {
            task: "FetchReach-v4".into(),
            algo: Algo::Sac,
            seed: 0,
            steps: 20_000,
            n_envs: 1,
            eval_every: 1000,
            eval_episodes: 100,
            checkpoint_every: 10_000,
            env_preset: "gymnasium".into(),
        }
    }
}

/// `[net]`: networks and optimisation shared by every algorithm.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct NetConfig {
    /// Policy hidden widths.
    pub actor_hidden: Vec<usize>,
    /// Critic (or value) hidden widths.
    pub critic_hidden: Vec<usize>,
    /// Adam step size.
    pub learning_rate: f64,
    /// Discount γ.
    pub gamma: f32,
    /// Normalise observations and goals with running statistics.
    pub normalize: bool,
    /// Clip of normalised inputs.
    pub obs_clip: f32,
    /// Append the goal error `achieved_goal − desired_goal` to the networks'
    /// input (`[obs, g, ag − g]`, [`piper_protocol::policy::policy_input`]):
    /// the distance the sparse reward thresholds becomes a linear feature.
    pub goal_error: bool,
    /// Where the learner computes: `cpu` (default) or `gpu` (a build with
    /// `--features gpu`; see [`crate::device`]).
    pub device: ComputeDevice,
    /// Threads of the learner's large matrix products on the CPU; 0
    /// (default) = automatic: one for small networks, else the machine's
    /// cores ([`crate::threads::resolve`]).
    pub threads: usize,
}

impl Default for NetConfig {
    fn default() -> Self {
        NetConfig {
            actor_hidden: vec![64, 64],
            critic_hidden: vec![64, 64],
            learning_rate: 1e-3,
            gamma: 0.95,
            normalize: true,
            obs_clip: 10.0,
            goal_error: false,
            device: ComputeDevice::Cpu,
            threads: 0,
        }
    }
}

/// `[off_policy]`: replay and update schedule of SAC, TD3 and TQC.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct OffPolicyConfig {
    /// Minibatch size.
    pub batch_size: usize,
    /// Replay capacity (transitions).
    pub buffer_size: usize,
    /// Uniform-random actions and no updates for this many transitions.
    pub learning_starts: u64,
    /// Updates happen every this many transitions …
    pub train_freq: u64,
    /// … this many at a time (update-to-data ratio = gradient_steps / train_freq).
    pub gradient_steps: u64,
    /// Polyak rate τ.
    pub tau: f64,
    /// HER relabelling ratio k ('future'); 0 disables HER.
    pub her_k: usize,
    /// After the warm-up, the share of actions an actor draws uniformly at
    /// random instead of from the policy (the ε-random exploration of
    /// Plappert et al. 2018's DDPG+HER, which uses 0.3); 0 = off (SB3).
    pub random_eps: f32,
    /// The share of episodes an actor drives with the task's scripted
    /// controller (plus Gaussian noise σ 0.1) instead of the policy:
    /// demonstrations in the replay (Nair et al. 2018); 0 = off (SB3).
    pub demo_share: f32,
    /// The share of training episodes that start with the object held
    /// between the closed fingers (PickAndPlace only): the exploration aid
    /// of Andrychowicz et al. 2017 (HER), who start half of them so;
    /// evaluation episodes never do; 0 = off (SB3).
    pub grasped_share: f32,
    /// Clip TD targets to `[−1/(1−γ), 0]`, the range of the sparse Fetch
    /// return (Plappert et al. 2018); sparse tasks only, off by default (SB3).
    pub clip_target: bool,
    /// Share of each minibatch drawn from episodes in proportion to the
    /// energy they put into the object (energy-based prioritisation, Zhao &
    /// Tresp 2018; `learner/src/replay/energy.rs`); 0 = uniform (SB3).
    pub energy_share: f32,
    /// Clip of each step's energy gain in that score (J/kg; the paper's 0.5).
    pub energy_clip: f32,
    /// Steps of reward summed in each TD target before bootstrapping:
    /// `Σ_{j<k} γ^j r_{t+j} + γ^k V(s_{t+k})`, with `k = n_step` cut at the
    /// episode's end, and every reward recomputed for the row's (relabelled)
    /// goal: n-step HER (Yang et al. 2021 measure it on the Fetch tasks).
    /// Uncorrected, so off-policy returns bias it toward the behaviour
    /// policy; 1 = the one-step target (SB3).
    pub n_step: usize,
}

impl Default for OffPolicyConfig {
    fn default() -> Self {
        OffPolicyConfig {
            batch_size: 256,
            buffer_size: 1_000_000,
            learning_starts: 1000,
            train_freq: 1,
            gradient_steps: 1,
            tau: 0.005,
            her_k: 4,
            random_eps: 0.0,
            demo_share: 0.0,
            grasped_share: 0.0,
            clip_target: false,
            energy_share: 0.0,
            energy_clip: 0.5,
            n_step: 1,
        }
    }
}

/// A whole training configuration.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrainConfig {
    /// `[run]`.
    pub run: RunConfig,
    /// `[net]`.
    pub net: NetConfig,
    /// `[off_policy]`.
    pub off_policy: OffPolicyConfig,
    /// `[sac]`.
    pub sac: SacConfig,
    /// `[td3]`.
    pub td3: Td3Config,
    /// `[tqc]`.
    pub tqc: TqcConfig,
    /// `[ppo]`.
    pub ppo: PpoConfig,
    /// `[crossq]`.
    pub crossq: CrossqConfig,
    /// `[physics]`: PIPER.
    pub physics: PhysicsConfig,
}

/// A configuration that cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// TOML syntax or an unknown/mistyped key.
    #[error("{source_name}: {message}")]
    Parse {
        /// File or preset name.
        source_name: String,
        /// The parser's message (names the key and line).
        message: String,
    },
    /// A value out of range.
    #[error("config {field}: {message}")]
    Invalid {
        /// `table.key`.
        field: &'static str,
        /// Why.
        message: String,
    },
}

impl TrainConfig {
    /// Parses TOML text (`source_name` names it in errors).
    pub fn from_toml(text: &str, source_name: &str) -> Result<TrainConfig, ConfigError> {
        let cfg: TrainConfig = toml::from_str(text).map_err(|e| ConfigError::Parse {
            source_name: source_name.to_string(),
            message: e.to_string(),
        })?;
        cfg.validate()?;
        Ok(cfg)
    }

    /// The TOML text of the resolved configuration.
    pub fn to_toml(&self) -> String {
        toml::to_string(self).unwrap_or_else(|e| format!("# unserialisable config: {e}\n"))
    }

    /// Range checks.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let bad = |field: &'static str, message: &str| {
            Err(ConfigError::Invalid {
                field,
                message: message.to_string(),
            })
        };
        if piper_protocol::fetch::TaskKind::from_task_id(&self.run.task).is_none() {
            return bad(
                "run.task",
                "not a Fetch task id (FetchReach-v4, FetchPush-v4, FetchSlide-v4, FetchPickAndPlace-v4 or a …Dense-v4)",
            );
        }
        if self.run.n_envs == 0 {
            return bad("run.n_envs", "must be at least 1");
        }
        if self.run.eval_every == 0 {
            return bad("run.eval_every", "must be at least 1");
        }
        if !(0.0..=1.0).contains(&self.net.gamma) {
            return bad("net.gamma", "must be in [0, 1]");
        }
        if self.net.learning_rate.is_nan() || self.net.learning_rate <= 0.0 {
            return bad("net.learning_rate", "must be positive");
        }
        if self.net.actor_hidden.len() > 4 || self.net.critic_hidden.len() > 4 {
            return bad("net.actor_hidden", "at most 4 hidden layers");
        }
        if self.net.device == ComputeDevice::Gpu && !crate::device::GPU_BUILT {
            return bad("net.device", crate::device::NOT_BUILT);
        }
        if self.off_policy.batch_size == 0 {
            return bad("off_policy.batch_size", "must be at least 1");
        }
        if self.off_policy.train_freq == 0 {
            return bad("off_policy.train_freq", "must be at least 1");
        }
        if !(0.0..=1.0).contains(&self.off_policy.random_eps) {
            return bad("off_policy.random_eps", "must be in [0, 1]");
        }
        if !(0.0..=1.0).contains(&self.off_policy.demo_share) {
            return bad("off_policy.demo_share", "must be in [0, 1]");
        }
        if !(0.0..=1.0).contains(&self.off_policy.grasped_share) {
            return bad("off_policy.grasped_share", "must be in [0, 1]");
        }
        if self.off_policy.grasped_share > 0.0
            && !piper_protocol::fetch::TaskKind::from_task_id(&self.run.task)
                .is_some_and(|k| k.can_start_grasped())
        {
            return bad(
                "off_policy.grasped_share",
                "grasped starts need an object and a gripper that opens (FetchPickAndPlace)",
            );
        }
        if !(0.0..=1.0).contains(&self.off_policy.energy_share) {
            return bad("off_policy.energy_share", "must be in [0, 1]");
        }
        if self.off_policy.n_step == 0 {
            return bad("off_policy.n_step", "must be at least 1");
        }
        if !(self.off_policy.energy_clip > 0.0 && self.off_policy.energy_clip.is_finite()) {
            return bad("off_policy.energy_clip", "must be positive");
        }
        if self.off_policy.clip_target && self.run.task.ends_with("Dense-v4") {
            return bad(
                "off_policy.clip_target",
                "bounds a sparse −1/0 return; a Dense task's reward is not in [−1, 0]",
            );
        }
        if !(0.0..=1.0).contains(&self.off_policy.tau) {
            return bad("off_policy.tau", "must be in [0, 1]");
        }
        for (field, n) in [
            ("sac.n_critics", self.sac.n_critics),
            ("td3.n_critics", self.td3.n_critics),
            ("tqc.n_critics", self.tqc.n_critics),
            ("crossq.n_critics", self.crossq.n_critics),
            ("crossq.n_quantiles", self.crossq.n_quantiles),
            ("crossq.policy_delay", self.crossq.policy_delay),
        ] {
            if n == 0 {
                return bad(field, "must be at least 1");
            }
        }
        if self.tqc.top_quantiles_to_drop_per_net >= self.tqc.n_quantiles {
            return bad(
                "tqc.top_quantiles_to_drop_per_net",
                "must be below tqc.n_quantiles",
            );
        }
        if self.crossq.n_quantiles > 1
            && self.crossq.top_quantiles_to_drop_per_net >= self.crossq.n_quantiles
        {
            return bad(
                "crossq.top_quantiles_to_drop_per_net",
                "must be below crossq.n_quantiles",
            );
        }
        if !(0.0..=1.0).contains(&self.crossq.bn_momentum) {
            return bad("crossq.bn_momentum", "must be in [0, 1]");
        }
        if self.ppo.n_steps == 0 || self.ppo.batch_size == 0 {
            return bad("ppo.n_steps", "n_steps and batch_size must be at least 1");
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unknown_keys_are_errors_naming_the_key() {
        let err =
            TrainConfig::from_toml("[net]\nlearnig_rate = 1e-3\n", "x.toml").expect_err("typo");
        let msg = err.to_string();
        assert!(
            msg.contains("x.toml") && msg.contains("learnig_rate"),
            "{msg}"
        );
        let err = TrainConfig::from_toml("[nett]\n", "y.toml").expect_err("table");
        assert!(err.to_string().contains("nett"), "{err}");
    }

    #[test]
    fn round_trips_and_defaults_fill_in() {
        let cfg = TrainConfig::from_toml("[run]\nalgo = \"tqc\"\nsteps = 5\n", "p").expect("ok");
        assert_eq!(cfg.run.algo, Algo::Tqc);
        assert_eq!(cfg.run.steps, 5);
        assert_eq!(cfg.net, NetConfig::default());
        let back = TrainConfig::from_toml(&cfg.to_toml(), "resolved").expect("round trip");
        assert_eq!(back, cfg);
    }

    #[test]
    fn out_of_range_values_are_errors() {
        let err = TrainConfig::from_toml("[net]\ngamma = 1.5\n", "p").expect_err("gamma");
        assert!(err.to_string().contains("net.gamma"), "{err}");
        let err = TrainConfig::from_toml("[tqc]\nn_critics = 0\n", "p").expect_err("critics");
        assert!(err.to_string().contains("tqc.n_critics"), "{err}");
        let dense = "[run]\ntask = \"FetchReachDense-v4\"\n[off_policy]\nclip_target = true\n";
        let err = TrainConfig::from_toml(dense, "p").expect_err("clip on dense");
        assert!(err.to_string().contains("off_policy.clip_target"), "{err}");
        let sparse = dense.replace("Dense", "");
        TrainConfig::from_toml(&sparse, "p").expect("clip on a sparse task");
        let push = "[run]\ntask = \"FetchPush-v4\"\n[off_policy]\ngrasped_share = 0.5\n";
        let err = TrainConfig::from_toml(push, "p").expect_err("grasped start on Push");
        assert!(
            err.to_string().contains("off_policy.grasped_share"),
            "{err}"
        );
        TrainConfig::from_toml(&push.replace("Push", "PickAndPlace"), "p")
            .expect("grasped starts on PickAndPlace");
    }
}
