//! N environments stepped together (one actor process hosts several), with
//! automatic resets and reproducible episode seeds.
//!
//! Episode k of environment i is reset with seed `episode_seed(base, i, k)`,
//! so the same base seed and actions give the same trajectories bit for bit,
//! whatever the number of environments stepped alongside.
//!
//! The environments stay in phase: every episode lasts the task's
//! `max_episode_steps`, and one whose simulation diverged sits out the rest
//! of its episode's steps before it starts the next, so that all are at an
//! episode's first step together (where an actor can be checkpointed).
//!
//! Optionally a share of episodes starts with the object held
//! ([`VecEnv::set_grasped_share`], [`ResetOverrides::grasped`]), decided by
//! the episode's seed, so a resumed run starts the same episodes grasped.

use super::fetch::{EnvConfig, EnvError, FetchEnv, Observation, ResetOverrides, StepOutcome};

/// The reset seed of episode `episode` of environment `index` (SplitMix64 of the three).
pub fn episode_seed(base: u64, index: usize, episode: u64) -> u64 {
    let mut z = base
        .wrapping_add((index as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15))
        .wrapping_add(episode.wrapping_mul(0xBF58_476D_1CE4_E5B9));
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Whether the episode of reset seed `seed` starts grasped at `share`: a
/// uniform draw in [0, 1) from the seed (SplitMix64 of it) below `share`.
fn starts_grasped(seed: u64, share: f64) -> bool {
    if share <= 0.0 {
        return false;
    }
    let u = episode_seed(seed ^ 0x6772_6173_7065_6421, 0, 0) >> 11;
    (u as f64) / ((1u64 << 53) as f64) < share
}

/// Why an environment of a [`VecEnv`] made no step.
#[derive(Clone, Debug, PartialEq)]
pub enum NoStep {
    /// The simulation diverged: the episode is abandoned (nothing of this
    /// step exists) and the environment rebuilt; it sits out the rest of
    /// the episode's steps. The text names the env, episode, seed and state.
    Diverged(String),
    /// The environment is sitting out the rest of an abandoned episode.
    SittingOut,
}

/// The result of stepping one environment of a [`VecEnv`].
#[derive(Clone, Debug)]
pub struct VecStep {
    /// The step itself (its `obs` is the episode's last one when truncated),
    /// or why there is none.
    pub outcome: Result<StepOutcome, NoStep>,
    /// When an episode's last step was taken (or sat out): the first
    /// observation of the next one.
    pub reset_obs: Option<Observation>,
}

/// Several [`FetchEnv`]s of one configuration.
pub struct VecEnv {
    envs: Vec<FetchEnv>,
    base_seed: u64,
    episodes: Vec<u64>,
    /// Per environment: whether it is sitting out an abandoned episode
    /// (until `steps` reaches the episode's length).
    abandoned: Vec<bool>,
    /// Per environment: steps taken (or sat out) in the current episode.
    steps: Vec<usize>,
    /// Share of episodes that start grasped.
    grasped_share: f64,
    /// Per environment: whether its current episode started grasped.
    grasped: Vec<bool>,
}

impl VecEnv {
    /// `n` environments of `config`, not yet reset.
    pub fn new(config: &EnvConfig, n: usize) -> Result<VecEnv, EnvError> {
        let envs = (0..n)
            .map(|_| FetchEnv::new(config))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(VecEnv {
            envs,
            base_seed: 0,
            episodes: vec![0; n],
            abandoned: vec![false; n],
            steps: vec![0; n],
            grasped_share: 0.0,
            grasped: vec![false; n],
        })
    }

    /// From the next reset on, starts this share of episodes with the
    /// object held ([`ResetOverrides::grasped`]; PickAndPlace only).
    pub fn set_grasped_share(&mut self, share: f64) -> Result<(), EnvError> {
        if !(0.0..=1.0).contains(&share) {
            return Err(EnvError::Input(format!(
                "grasped share must be in [0, 1], got {share}"
            )));
        }
        if share > 0.0
            && let Some(e) = self.envs.first()
            && !e.kind().can_start_grasped()
        {
            return Err(EnvError::Input(format!(
                "grasped share {share}: {} has no object to hold in a gripper that opens \
                 (grasped starts are for PickAndPlace)",
                e.params().id
            )));
        }
        self.grasped_share = share;
        Ok(())
    }

    /// Per environment: whether its current episode started grasped.
    pub fn grasped(&self) -> &[bool] {
        &self.grasped
    }

    /// Resets environment i with `seed`, grasped or not.
    fn reset_env(&mut self, i: usize, seed: u64) -> Result<Observation, EnvError> {
        let grasped = starts_grasped(seed, self.grasped_share);
        self.grasped[i] = grasped;
        self.envs[i].reset(
            seed,
            &ResetOverrides {
                grasped,
                ..ResetOverrides::default()
            },
        )
    }

    /// Number of environments.
    pub fn len(&self) -> usize {
        self.envs.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.envs.is_empty()
    }

    /// The environments.
    pub fn envs(&self) -> &[FetchEnv] {
        &self.envs
    }

    /// Environment `i`, to adjust (e.g. its controller gains).
    pub fn env_mut(&mut self, i: usize) -> Option<&mut FetchEnv> {
        self.envs.get_mut(i)
    }

    /// Resets every environment to its first episode of `base_seed`.
    pub fn reset(&mut self, base_seed: u64) -> Result<Vec<Observation>, EnvError> {
        self.base_seed = base_seed;
        self.episodes.fill(0);
        self.abandoned.fill(false);
        self.steps.fill(0);
        (0..self.envs.len())
            .map(|i| self.reset_env(i, episode_seed(base_seed, i, 0)))
            .collect()
    }

    /// Episode counter of each environment.
    pub fn episodes(&self) -> &[u64] {
        &self.episodes
    }

    /// Resets environment i to episode `episodes[i]` of `base_seed` (resume
    /// a run at an episode boundary).
    pub fn reset_to(
        &mut self,
        base_seed: u64,
        episodes: &[u64],
    ) -> Result<Vec<Observation>, EnvError> {
        if episodes.len() != self.envs.len() {
            return Err(EnvError::Input(format!(
                "expected {} episode counters, got {}",
                self.envs.len(),
                episodes.len()
            )));
        }
        self.base_seed = base_seed;
        self.episodes.copy_from_slice(episodes);
        self.abandoned.fill(false);
        self.steps.fill(0);
        (0..self.envs.len())
            .map(|i| self.reset_env(i, episode_seed(base_seed, i, episodes[i])))
            .collect()
    }

    /// Per environment: the index of its next step in the current episode.
    pub fn steps(&self) -> &[usize] {
        &self.steps
    }

    /// Whether every environment is at the first step of an episode.
    pub fn at_episode_boundary(&self) -> bool {
        self.steps.iter().all(|&s| s == 0)
    }

    /// Steps environment i with `actions[i]`; an environment whose episode
    /// ends is reset to its next episode.
    pub fn step(&mut self, actions: &[Vec<f64>]) -> Result<Vec<VecStep>, EnvError> {
        self.step_each(actions, |_, _, _, _, _| {})
    }

    /// As [`VecEnv::step`], calling `seen(i, episode, step, outcome, env)`
    /// after each step taken and before any reset (while the env still holds
    /// the step's annotation); `episode` is the counter of the episode the
    /// step belongs to and `step` its index in it.
    pub fn step_each(
        &mut self,
        actions: &[Vec<f64>],
        mut seen: impl FnMut(usize, u64, usize, &StepOutcome, &FetchEnv),
    ) -> Result<Vec<VecStep>, EnvError> {
        if actions.len() != self.envs.len() {
            return Err(EnvError::Input(format!(
                "expected {} actions, got {}",
                self.envs.len(),
                actions.len()
            )));
        }
        let mut out = Vec::with_capacity(actions.len());
        for (i, action) in actions.iter().enumerate() {
            let env = &mut self.envs[i];
            let last = self.steps[i] + 1 >= env.params().max_episode_steps;
            if self.abandoned[i] {
                self.abandoned[i] = !last;
                out.push(VecStep {
                    outcome: Err(NoStep::SittingOut),
                    reset_obs: self.count_step(i, last)?,
                });
                continue;
            }
            let outcome = match env.step(action) {
                Ok(o) => o,
                Err(EnvError::Diverged(why)) => {
                    // As MuJoCo does on a blow-up: warn and start over. The
                    // episode is abandoned (it never ends, so a replay that
                    // keeps whole episodes drops it); the env is rebuilt,
                    // since the physics engine's state may hold NaNs, and
                    // sits out the episode's remaining steps.
                    let a = env.annotation();
                    let why = format!(
                        "env {i}, episode {} (seed {}), step {}: {why}; the step started at q = {:?}, qd = {:?} with action {:?}",
                        self.episodes[i],
                        episode_seed(self.base_seed, i, self.episodes[i]),
                        self.steps[i],
                        a.q.as_slice(),
                        a.qd.as_slice(),
                        action
                    );
                    env.rebuild()?;
                    self.abandoned[i] = !last;
                    out.push(VecStep {
                        outcome: Err(NoStep::Diverged(why)),
                        reset_obs: self.count_step(i, last)?,
                    });
                    continue;
                }
                Err(e) => return Err(e),
            };
            seen(i, self.episodes[i], self.steps[i], &outcome, env);
            let ended = outcome.truncated || outcome.terminated;
            out.push(VecStep {
                outcome: Ok(outcome),
                reset_obs: self.count_step(i, ended)?,
            });
        }
        Ok(out)
    }

    /// Counts a step (taken or sat out) of environment i; when it was the
    /// episode's last, resets the env to its next episode and returns the
    /// first observation.
    fn count_step(&mut self, i: usize, last: bool) -> Result<Option<Observation>, EnvError> {
        if !last {
            self.steps[i] += 1;
            return Ok(None);
        }
        self.steps[i] = 0;
        self.episodes[i] += 1;
        let seed = episode_seed(self.base_seed, i, self.episodes[i]);
        self.reset_env(i, seed).map(Some)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn episode_seeds_are_distinct_and_stable() {
        let mut seen = std::collections::HashSet::new();
        for i in 0..8 {
            for k in 0..100 {
                assert!(seen.insert(episode_seed(42, i, k)));
            }
        }
        assert_eq!(episode_seed(42, 3, 7), episode_seed(42, 3, 7));
        assert_ne!(episode_seed(42, 3, 7), episode_seed(43, 3, 7));
    }

    #[test]
    fn the_grasped_share_is_that_share_of_seeds() {
        let n = 20_000;
        let count = |share| {
            (0..n)
                .filter(|&k| starts_grasped(episode_seed(7, 0, k), share))
                .count()
        };
        assert_eq!(count(0.0), 0);
        assert_eq!(count(1.0), n as usize);
        let half = count(0.5) as f64 / n as f64;
        assert!((half - 0.5).abs() < 0.015, "{half}");
    }
}
