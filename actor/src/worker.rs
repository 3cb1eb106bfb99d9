//! An actor: K environments stepped with the latest policy, every step
//! published as an annotated [`Transition`]. The same code runs in the
//! in-process trainer (a thread) and in an actor process (iceoryx2).
//!
//! Until it has weights the actor acts uniformly at random (the off-policy
//! warm-up of `learning_starts` steps); afterwards it samples the policy's
//! exploration distribution ([`piper_protocol::policy::Policy::explore`]).
//! Optionally (`demo_share`), a share of episodes is instead driven by the
//! task's scripted controller ([`crate::env::scripted`]) with Gaussian noise
//! of σ [`DEMO_NOISE`] on its action: demonstrations mixed into the replay,
//! as in Nair et al. 2018 ("Overcoming exploration in reinforcement learning
//! with demonstrations"), decided at each episode's first step.

use crate::env::fetch::{EnvConfig, EnvError, Observation};
use crate::env::scripted::Scripted;
use crate::env::vec_env::{NoStep, VecEnv};
use crate::record::{Origin, record};
use piper_protocol::policy::{Policy, PolicyError, PolicySpec, box_muller, policy_input};
use piper_protocol::transition::Transition;
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64;
use serde::{Deserialize, Serialize};

/// How an actor is set up.
#[derive(Clone, Debug)]
pub struct WorkerConfig {
    /// Actor id within the run (goes into every record).
    pub actor: u32,
    /// Environments hosted.
    pub n_envs: usize,
    /// The environment.
    pub env: EnvConfig,
    /// Run seed (episodes and exploration noise derive from it and `actor`).
    pub seed: u64,
    /// σ of the Gaussian exploration noise of deterministic policies.
    pub action_noise: f32,
    /// With a policy, the probability of a uniformly random action instead
    /// (ε-random exploration; 0 = never, and no draw is made for it).
    pub random_eps: f32,
    /// The probability that an episode is a scripted demonstration
    /// (Cartesian control only; 0 = never, and no draw is made for it).
    pub demo_share: f32,
    /// The share of episodes that start with the object held
    /// ([`crate::env::fetch::ResetOverrides::grasped`]; PickAndPlace only;
    /// decided by the episode's seed).
    pub grasped_share: f32,
}

/// σ of the Gaussian noise on a demonstration's actions.
pub const DEMO_NOISE: f64 = 0.1;

/// What an actor has done.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct WorkerStats {
    /// Environment steps.
    pub steps: u64,
    /// Episodes finished.
    pub episodes: u64,
    /// Of which successful at their last step.
    pub successes: u64,
    /// Of which scripted demonstrations.
    #[serde(default)]
    pub demos: u64,
    /// Of which started with the object held.
    #[serde(default)]
    pub grasped: u64,
    /// Episodes abandoned because the simulation diverged (a physics
    /// blow-up; not counted in `episodes`, nothing of them recorded).
    #[serde(default)]
    pub diverged: u64,
}

/// The resumable part of an actor (at an episode boundary).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WorkerState {
    /// Episode counter per environment.
    pub episodes: Vec<u64>,
    /// Exploration generator.
    pub rng: Pcg64,
    /// Counters.
    pub stats: WorkerStats,
}

/// An actor.
pub struct ActorWorker {
    cfg: WorkerConfig,
    envs: VecEnv,
    obs: Vec<Observation>,
    policy: Option<Policy>,
    version: u32,
    rng: Pcg64,
    stats: WorkerStats,
    input: Vec<f32>,
    obs32: Vec<f32>,
    eps: Vec<f32>,
    action32: Vec<f32>,
    actions: Vec<Vec<f64>>,
    /// Per environment: the scripted controller driving its episode, if any.
    demo: Vec<Option<Scripted>>,
    /// Per environment: whether the episode being stepped started grasped.
    grasped: Vec<bool>,
}

/// The episode base seed of actor `actor` in a run seeded `seed`.
pub fn actor_seed(seed: u64, actor: u32) -> u64 {
    seed.wrapping_mul(0x2545_F491_4F6C_DD1D) ^ (u64::from(actor) << 32 | 0xac70)
}

impl ActorWorker {
    /// An actor with its environments reset to their first episodes.
    pub fn new(cfg: WorkerConfig) -> Result<ActorWorker, EnvError> {
        if cfg.demo_share > 0.0 && cfg.env.control.action_dim() != 4 {
            return Err(EnvError::Input(format!(
                "demo_share {}: scripted demonstrations need the Cartesian control mode, not '{}'",
                cfg.demo_share,
                cfg.env.control.name()
            )));
        }
        let mut envs = VecEnv::new(&cfg.env, cfg.n_envs)?;
        envs.set_grasped_share(f64::from(cfg.grasped_share))?;
        let obs = envs.reset(actor_seed(cfg.seed, cfg.actor))?;
        let a = envs.envs().first().map_or(0, |e| e.action_dim());
        Ok(ActorWorker {
            rng: Pcg64::seed_from_u64(actor_seed(cfg.seed, cfg.actor) ^ 0x0e4e_0153),
            envs,
            obs,
            policy: None,
            version: 0,
            stats: WorkerStats::default(),
            input: Vec::new(),
            obs32: Vec::new(),
            eps: vec![0.0; a],
            action32: vec![0.0; a],
            actions: vec![vec![0.0; a]; cfg.n_envs],
            demo: (0..cfg.n_envs).map(|_| None).collect(),
            grasped: vec![false; cfg.n_envs],
            cfg,
        })
    }

    /// Installs policy weights of `version` (checked against `spec`).
    pub fn set_policy(
        &mut self,
        spec: &PolicySpec,
        version: u32,
        flat: &[f32],
    ) -> Result<(), PolicyError> {
        match &mut self.policy {
            Some(p) if p.spec() == spec => p.set_flat(flat)?,
            _ => self.policy = Some(Policy::new(spec.clone(), flat.to_vec())?),
        }
        self.version = version;
        Ok(())
    }

    /// The policy version in use (0 = none yet).
    pub fn policy_version(&self) -> u32 {
        self.version
    }

    /// Counters so far.
    pub fn stats(&self) -> &WorkerStats {
        &self.stats
    }

    /// Whether every environment is at the start of an episode.
    pub fn at_episode_boundary(&self) -> bool {
        self.envs.at_episode_boundary()
    }

    /// The resumable state (meaningful at an episode boundary).
    pub fn state(&self) -> WorkerState {
        WorkerState {
            episodes: self.envs.episodes().to_vec(),
            rng: self.rng.clone(),
            stats: self.stats.clone(),
        }
    }

    /// Continues from `state`: every environment starts its saved episode.
    pub fn restore(&mut self, state: &WorkerState) -> Result<(), EnvError> {
        self.obs = self
            .envs
            .reset_to(actor_seed(self.cfg.seed, self.cfg.actor), &state.episodes)?;
        self.rng = state.rng.clone();
        self.stats = state.stats.clone();
        Ok(())
    }

    fn choose_actions(&mut self) -> Result<(), PolicyError> {
        let eps = f64::from(self.cfg.random_eps);
        let demo_share = f64::from(self.cfg.demo_share);
        for (i, o) in self.obs.iter().enumerate() {
            if demo_share > 0.0 && self.envs.steps()[i] == 0 {
                self.demo[i] = (self.rng.random::<f64>() < demo_share)
                    .then(|| Scripted::new(self.cfg.env.task.kind));
            }
            if let Some(script) = &mut self.demo[i] {
                let a = script.act(o);
                for (k, (out, v)) in self.actions[i].iter_mut().zip(a).enumerate() {
                    let (n0, n1) = box_muller(1.0 - self.rng.random::<f64>(), self.rng.random());
                    let n = if k % 2 == 0 { n0 } else { n1 };
                    *out = (v + DEMO_NOISE * n).clamp(-1.0, 1.0);
                }
                continue;
            }
            let random = eps > 0.0 && self.policy.is_some() && self.rng.random::<f64>() < eps;
            match &mut self.policy {
                Some(p) if !random => {
                    self.obs32.clear();
                    self.obs32.extend(o.observation.iter().map(|&v| v as f32));
                    policy_input(
                        &self.obs32,
                        &o.achieved_goal.map(|v| v as f32),
                        &o.desired_goal.map(|v| v as f32),
                        p.spec().goal_error,
                        &mut self.input,
                    );
                    for pair in self.eps.chunks_mut(2) {
                        let (a, b) = box_muller(1.0 - self.rng.random::<f64>(), self.rng.random());
                        pair[0] = a as f32;
                        if let Some(x) = pair.get_mut(1) {
                            *x = b as f32;
                        }
                    }
                    p.explore(
                        &self.input,
                        &self.eps,
                        self.cfg.action_noise,
                        &mut self.action32,
                    )?;
                    for (a, &v) in self.actions[i].iter_mut().zip(&self.action32) {
                        *a = f64::from(v);
                    }
                }
                // The warm-up before the first weights, and ε-random actions.
                _ => {
                    for a in &mut self.actions[i] {
                        *a = self.rng.random_range(-1.0..1.0);
                    }
                }
            }
        }
        Ok(())
    }

    /// Steps every environment once and appends their records to `out`.
    pub fn step(&mut self, out: &mut Vec<Transition>) -> Result<(), WorkerError> {
        self.choose_actions()?;
        self.grasped.copy_from_slice(self.envs.grasped());
        let (actor, version) = (self.cfg.actor, self.version);
        let obs = &self.obs;
        let actions = &self.actions;
        let results = self
            .envs
            .step_each(actions, |i, episode, step, outcome, env| {
                out.push(record(
                    &obs[i],
                    &actions[i],
                    outcome,
                    env.annotation(),
                    Origin {
                        actor,
                        env: i as u32,
                        episode,
                        step: step as u32,
                        policy_version: version,
                    },
                ));
            })?;
        for (i, r) in results.into_iter().enumerate() {
            let outcome = match r.outcome {
                Ok(outcome) => outcome,
                Err(no_step) => {
                    if let NoStep::Diverged(why) = no_step {
                        self.stats.diverged += 1;
                        tracing::warn!(
                            actor,
                            diverged = self.stats.diverged,
                            "episode abandoned, the env sits out its remaining steps: {why}"
                        );
                    }
                    if let Some(first) = r.reset_obs {
                        self.obs[i] = first;
                    }
                    continue;
                }
            };
            self.stats.steps += 1;
            match r.reset_obs {
                Some(first) => {
                    self.stats.episodes += 1;
                    self.stats.demos += u64::from(self.demo[i].is_some());
                    self.stats.grasped += u64::from(self.grasped[i]);
                    self.stats.successes += u64::from(outcome.is_success);
                    self.obs[i] = first;
                }
                None => self.obs[i] = outcome.obs,
            }
        }
        Ok(())
    }
}

/// Why an actor step failed.
#[derive(Debug, thiserror::Error)]
pub enum WorkerError {
    /// The environment rejected the step.
    #[error("environment: {0}")]
    Env(EnvError),
    /// The policy could not be evaluated.
    #[error("policy: {0}")]
    Policy(PolicyError),
}

// By hand, not `#[from]`: that would also make the inner error the
// `source`, and an error chain (`{:#}`) would print its text twice.
impl From<EnvError> for WorkerError {
    fn from(e: EnvError) -> WorkerError {
        WorkerError::Env(e)
    }
}

impl From<PolicyError> for WorkerError {
    fn from(e: PolicyError) -> WorkerError {
        WorkerError::Policy(e)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::env::control::ControlMode;
    use crate::env::fetch::Preset;
    use piper_protocol::policy::PolicyKind;

    #[test]
    fn an_error_chain_names_each_cause_once() {
        use std::error::Error;
        let e = WorkerError::from(EnvError::Diverged("tau[0] is NaN".into()));
        assert_eq!(
            e.to_string(),
            "environment: the simulation diverged: tau[0] is NaN"
        );
        // The text already holds the cause: no source to print it again.
        assert!(e.source().is_none());
    }

    /// Actions of 20 steps of a worker running a policy whose action is
    /// always 0 (a deterministic head with zero weights), at `random_eps`.
    fn actions(random_eps: f32) -> Vec<f32> {
        worker_actions("FetchReach-v4", random_eps, 0.0, 20)
    }

    /// A Cartesian-control worker configuration on `task`, seed 3, with no
    /// exploration knob set.
    fn config(task: &str, n_envs: usize) -> WorkerConfig {
        WorkerConfig {
            actor: 0,
            n_envs,
            env: EnvConfig {
                task: task.parse().expect("task id"),
                control: ControlMode::Cartesian,
                preset: Preset::Gymnasium,
            },
            seed: 3,
            action_noise: 0.0,
            random_eps: 0.0,
            demo_share: 0.0,
            grasped_share: 0.0,
        }
    }

    /// Actions of `steps` steps of a zero-policy worker on `task`.
    fn worker_actions(task: &str, random_eps: f32, demo_share: f32, steps: usize) -> Vec<f32> {
        let mut w = ActorWorker::new(WorkerConfig {
            random_eps,
            demo_share,
            ..config(task, 1)
        })
        .expect("worker");
        let spec = PolicySpec {
            kind: PolicyKind::Deterministic,
            input_dim: w.obs[0].observation.len() + 3,
            goal_error: false,
            hidden: vec![],
            action_dim: 4,
            obs_clip: 10.0,
        };
        let flat = vec![0.0; spec.flat_len()];
        w.set_policy(&spec, 1, &flat).expect("policy");
        let mut out = Vec::new();
        for _ in 0..steps {
            w.step(&mut out).expect("step");
        }
        if demo_share >= 1.0 {
            assert_eq!(w.stats().demos, w.stats().episodes, "every episode a demo");
        }
        out.iter().flat_map(|t| t.action[..4].to_vec()).collect()
    }

    #[test]
    fn random_eps_replaces_that_share_of_policy_actions() {
        assert!(actions(0.0).iter().all(|&a| a == 0.0), "the policy's 0");
        let all = actions(1.0);
        assert!(all.iter().all(|&a| a != 0.0 && a.abs() <= 1.0), "uniform");
        let some = actions(0.5);
        let random = some
            .chunks(4)
            .filter(|a| a.iter().any(|&v| v != 0.0))
            .count();
        assert!((4..=16).contains(&random), "about half of 20: {random}");
    }

    #[test]
    fn demo_episodes_follow_the_scripted_controller() {
        // Push, every episode a demonstration: the scripted controller moves
        // the grip (the zero policy would not), within noise of σ 0.1.
        let demo = worker_actions("FetchPush-v4", 0.0, 1.0, 100);
        let moving = demo
            .chunks(4)
            .filter(|a| a[..3].iter().any(|v| v.abs() > 0.3))
            .count();
        // (49 of 100 since the object's contacts have MuJoCo's pyramidal
        // friction cone and the cube reaches the goal sooner; 0 for the zero
        // policy.)
        assert!(moving > 30, "scripted motion in {moving} of 100 steps");
        assert!(demo.iter().all(|v| v.abs() <= 1.0));
        // demo_share 0 draws nothing: the zero policy's actions exactly.
        assert!(
            worker_actions("FetchPush-v4", 0.0, 0.0, 100)
                .iter()
                .all(|&v| v == 0.0)
        );
        // Torque control has no scripted controller.
        let err = ActorWorker::new(WorkerConfig {
            actor: 0,
            n_envs: 1,
            env: EnvConfig {
                task: "FetchPush-v4".parse().expect("task id"),
                control: ControlMode::Torque,
                preset: Preset::Gymnasium,
            },
            seed: 3,
            action_noise: 0.0,
            random_eps: 0.0,
            demo_share: 0.5,
            grasped_share: 0.0,
        });
        assert!(err.is_err());
    }

    #[test]
    fn a_grasped_share_starts_that_share_of_episodes_with_the_object_held() {
        let cfg = |task: &str, grasped_share| WorkerConfig {
            grasped_share,
            ..config(task, 2)
        };
        let mut w = ActorWorker::new(cfg("FetchPickAndPlace-v4", 0.5)).expect("worker");
        let mut out = Vec::new();
        for _ in 0..50 * 20 {
            w.step(&mut out).expect("step");
        }
        // Before the first weights the actions are uniform; the object of a
        // grasped start begins at the grip site, in the air.
        let starts: Vec<&Transition> = out.iter().filter(|t| t.step == 0).collect();
        let held = starts
            .iter()
            .filter(|t| {
                let (g, o) = (&t.obs[..3], &t.achieved_goal);
                (0..3).all(|k| (g[k] - o[k]).abs() < 1e-6)
            })
            .count();
        assert_eq!(starts.len(), 40);
        assert_eq!(held as u64, w.stats().grasped, "counted as started");
        assert!((10..=30).contains(&held), "about half of 40: {held}");
        // Tasks without a gripper that opens refuse it, naming the task.
        let err = ActorWorker::new(cfg("FetchPush-v4", 0.5))
            .err()
            .expect("refused")
            .to_string();
        assert!(err.contains("FetchPush-v4"), "{err}");
    }
}
