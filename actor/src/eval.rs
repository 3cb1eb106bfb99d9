//! Deterministic evaluation: N episodes with the policy's mean action, on a
//! fixed set of episode seeds (the same goals at every evaluation of a run
//! and across algorithms), success and final goal distance at the last step.

use crate::env::fetch::{EnvConfig, EnvError, FetchEnv, ResetOverrides};
use crate::env::reward::goal_distance;
use crate::env::vec_env::episode_seed;
use crate::worker::WorkerError;
use piper_protocol::policy::{Policy, policy_input};
use serde::{Deserialize, Serialize};

/// Episode seeds of evaluation episode k: `episode_seed(EVAL_SEED, 0, k)`.
pub const EVAL_SEED: u64 = 1_000_000;

/// What an evaluation measured.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct EvalResult {
    /// Episodes run.
    pub episodes: usize,
    /// Fraction successful at their last step.
    pub success_rate: f64,
    /// Mean goal distance at the last step (mm).
    pub final_distance_mm: f64,
    /// Mean undiscounted return.
    pub mean_return: f64,
}

/// Runs `episodes` deterministic episodes of `policy` on `env`.
pub fn evaluate(
    env: &mut FetchEnv,
    policy: &mut Policy,
    episodes: usize,
) -> Result<EvalResult, WorkerError> {
    let a = env.action_dim();
    let (mut obs32, mut input, mut act32) = (Vec::new(), Vec::new(), vec![0.0f32; a]);
    let mut action = vec![0.0f64; a];
    let mut r = EvalResult {
        episodes,
        ..EvalResult::default()
    };
    for k in 0..episodes {
        let mut obs = env.reset(
            episode_seed(EVAL_SEED, 0, k as u64),
            &ResetOverrides::default(),
        )?;
        loop {
            obs32.clear();
            obs32.extend(obs.observation.iter().map(|&v| v as f32));
            policy_input(&obs32, &obs.desired_goal.map(|v| v as f32), &mut input);
            policy.deterministic(&input, &mut act32)?;
            for (d, s) in action.iter_mut().zip(&act32) {
                *d = f64::from(*s);
            }
            let out = env.step(&action)?;
            r.mean_return += out.reward;
            if out.truncated || out.terminated {
                r.success_rate += f64::from(u8::from(out.is_success));
                r.final_distance_mm +=
                    1000.0 * goal_distance(&out.obs.achieved_goal, &out.obs.desired_goal);
                break;
            }
            obs = out.obs;
        }
    }
    let n = episodes.max(1) as f64;
    r.success_rate /= n;
    r.final_distance_mm /= n;
    r.mean_return /= n;
    Ok(r)
}

/// A fresh environment for evaluation.
pub fn eval_env(config: &EnvConfig) -> Result<FetchEnv, EnvError> {
    FetchEnv::new(config)
}
