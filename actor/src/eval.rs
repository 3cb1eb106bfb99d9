//! Deterministic evaluation: N episodes with the policy's mean action, on a
//! fixed set of episode seeds (the same goals at every evaluation of a run
//! and across algorithms), success and final goal distance at the last step,
//! and three per-episode measures of how the motion was made (means over the
//! episodes):
//!
//! - action smoothness: the mean over the episode's steps t ≥ 1 of
//!   ‖a_t − a_{t−1}‖² (the actions as executed, clipped to [−1, 1]);
//! - gripper jerk: the mean over steps t ≥ 3 of ‖Δ³p_t‖ / Δt³ (m/s³), p the
//!   grip site position (the observation's first three values, p_0 at reset)
//!   and Δt the control period;
//! - actuator energy: Σ_t Σ_i |τ̄_i q̇̄_i| Δt (J) over the robot's joints, τ̄
//!   the step-mean torque of the step's annotation and q̇̄ = q̇_t + ½ q̈_obs Δt
//!   its mean velocity over the step (the annotation's q̇_t and q̈_obs).

use crate::env::annotate::Annotation;
use crate::env::fetch::{EnvConfig, EnvError, FetchEnv, Observation, ResetOverrides, StepOutcome};
use crate::env::reward::goal_distance;
use crate::env::vec_env::episode_seed;
use crate::worker::WorkerError;
use piper_protocol::policy::{Policy, PolicyError, policy_input};
use piper_protocol::transition::GOAL;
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
    /// Mean over episodes of the mean ‖a_t − a_{t−1}‖².
    pub action_smoothness: f64,
    /// Mean over episodes of the mean grip-site jerk ‖Δ³p‖/Δt³ (m/s³).
    pub gripper_jerk: f64,
    /// Mean over episodes of the actuator energy Σ|τ·q̇|Δt (J).
    pub energy_j: f64,
    /// Episodes whose simulation diverged (counted as failures at the
    /// distance of their last good step; the env is rebuilt).
    pub diverged: usize,
}

/// The per-episode motion measures of [`EvalResult`], accumulated step by step.
#[derive(Default)]
struct Motion {
    /// The previous executed action (empty before the first step).
    prev_action: Vec<f64>,
    /// The last four grip positions, newest last (`grip_n` of them valid).
    grip: [[f64; 3]; 4],
    grip_n: usize,
    smooth_sum: f64,
    smooth_n: usize,
    jerk_sum: f64,
    jerk_n: usize,
    energy: f64,
}

impl Motion {
    fn new(grip0: [f64; 3]) -> Motion {
        let mut m = Motion::default();
        m.push_grip(grip0);
        m
    }

    /// Appends a grip position to the four-position window.
    fn push_grip(&mut self, p: [f64; 3]) {
        self.grip.rotate_left(1);
        self.grip[3] = p;
        self.grip_n = (self.grip_n + 1).min(4);
    }

    /// One step: the executed action, the grip position after it, the
    /// step's annotation.
    fn step(&mut self, action: &[f64], grip: [f64; 3], ann: &Annotation, dt: f64) {
        if !self.prev_action.is_empty() {
            self.smooth_sum += self
                .prev_action
                .iter()
                .zip(action)
                .map(|(p, a)| (a - p).powi(2))
                .sum::<f64>();
            self.smooth_n += 1;
        }
        self.prev_action.clear();
        self.prev_action.extend_from_slice(action);
        self.push_grip(grip);
        if self.grip_n == 4 {
            let [p0, p1, p2, p3] = self.grip;
            let j: f64 = (0..3)
                .map(|i| (p3[i] - 3.0 * p2[i] + 3.0 * p1[i] - p0[i]).powi(2))
                .sum::<f64>()
                .sqrt();
            self.jerk_sum += j / dt.powi(3);
            self.jerk_n += 1;
        }
        let qd_mean = ann.qd + ann.qdd_obs * (0.5 * dt);
        self.energy += ann
            .tau
            .iter()
            .zip(qd_mean.iter())
            .map(|(t, v)| (t * v).abs())
            .sum::<f64>()
            * dt;
    }

    /// (smoothness, jerk, energy) of the episode.
    fn finish(&self) -> (f64, f64, f64) {
        (
            self.smooth_sum / self.smooth_n.max(1) as f64,
            self.jerk_sum / self.jerk_n.max(1) as f64,
            self.energy,
        )
    }
}

/// The grip site position of an observation (its first three values).
fn grip_position(obs: &Observation) -> [f64; 3] {
    [obs.observation[0], obs.observation[1], obs.observation[2]]
}

/// Sees an evaluation as it runs (e.g. to record the episodes); every
/// method defaults to doing nothing.
pub trait EvalObserver {
    /// Episode `episode` (seed `seed`) starts; `env` is just reset to `obs`.
    fn reset(&mut self, _episode: usize, _seed: u64, _env: &FetchEnv, _obs: &Observation) {}

    /// A step of episode `episode`: the executed (clipped) `action` and its
    /// outcome; `env` is at the state after it.
    fn step(&mut self, _episode: usize, _action: &[f64], _out: &StepOutcome, _env: &FetchEnv) {}
}

/// The observer that observes nothing.
impl EvalObserver for () {}

/// The buffers of [`deterministic_action`], reused from step to step.
#[derive(Debug, Default)]
pub struct ActScratch {
    obs: Vec<f32>,
    input: Vec<f32>,
    action: Vec<f32>,
}

/// The action the evaluation takes: `policy`'s mean action for the
/// observation dict (`observation`, `achieved_goal`, `desired_goal`),
/// clipped to [−1, 1], written into `action` (the policy's action width).
pub fn deterministic_action(
    policy: &mut Policy,
    observation: &[f64],
    achieved_goal: &[f64; GOAL],
    desired_goal: &[f64; GOAL],
    scratch: &mut ActScratch,
    action: &mut [f64],
) -> Result<(), PolicyError> {
    scratch.obs.clear();
    scratch.obs.extend(observation.iter().map(|&v| v as f32));
    policy_input(
        &scratch.obs,
        &achieved_goal.map(|v| v as f32),
        &desired_goal.map(|v| v as f32),
        policy.spec().goal_error,
        &mut scratch.input,
    );
    scratch.action.resize(action.len(), 0.0);
    policy.deterministic(&scratch.input, &mut scratch.action)?;
    for (d, s) in action.iter_mut().zip(&scratch.action) {
        *d = f64::from(*s).clamp(-1.0, 1.0);
    }
    Ok(())
}

/// Runs `episodes` deterministic episodes of `policy` on `env`, on the
/// training's evaluation seeds ([`EVAL_SEED`]).
pub fn evaluate(
    env: &mut FetchEnv,
    policy: &mut Policy,
    episodes: usize,
) -> Result<EvalResult, WorkerError> {
    evaluate_observed(env, policy, episodes, EVAL_SEED, &mut ())
}

/// [`evaluate`] with episode k seeded by `episode_seed(seed, 0, k)` and
/// every reset and step shown to `observer`.
pub fn evaluate_observed(
    env: &mut FetchEnv,
    policy: &mut Policy,
    episodes: usize,
    seed: u64,
    observer: &mut dyn EvalObserver,
) -> Result<EvalResult, WorkerError> {
    let mut scratch = ActScratch::default();
    let mut action = vec![0.0f64; env.action_dim()];
    let dt = env.params().dt();
    let mut r = EvalResult {
        episodes,
        ..EvalResult::default()
    };
    for k in 0..episodes {
        let ep_seed = episode_seed(seed, 0, k as u64);
        let mut obs = env.reset(ep_seed, &ResetOverrides::default())?;
        observer.reset(k, ep_seed, env, &obs);
        let mut motion = Motion::new(grip_position(&obs));
        loop {
            deterministic_action(
                policy,
                &obs.observation,
                &obs.achieved_goal,
                &obs.desired_goal,
                &mut scratch,
                &mut action,
            )?;
            let out = match env.step(&action) {
                Ok(out) => out,
                Err(EnvError::Diverged(why)) => {
                    tracing::warn!(
                        episode = k,
                        seed = ep_seed,
                        "evaluation episode abandoned: {why}"
                    );
                    r.diverged += 1;
                    r.final_distance_mm +=
                        1000.0 * goal_distance(&obs.achieved_goal, &obs.desired_goal);
                    env.rebuild()?;
                    break;
                }
                Err(e) => return Err(e.into()),
            };
            motion.step(&action, grip_position(&out.obs), env.annotation(), dt);
            observer.step(k, &action, &out, env);
            r.mean_return += out.reward;
            if out.truncated || out.terminated {
                r.success_rate += f64::from(u8::from(out.is_success));
                r.final_distance_mm +=
                    1000.0 * goal_distance(&out.obs.achieved_goal, &out.obs.desired_goal);
                let (smooth, jerk, energy) = motion.finish();
                r.action_smoothness += smooth;
                r.gripper_jerk += jerk;
                r.energy_j += energy;
                break;
            }
            obs = out.obs;
        }
    }
    let n = episodes.max(1) as f64;
    r.success_rate /= n;
    r.final_distance_mm /= n;
    r.mean_return /= n;
    r.action_smoothness /= n;
    r.gripper_jerk /= n;
    r.energy_j /= n;
    Ok(r)
}

/// A fresh environment for evaluation.
pub fn eval_env(config: &EnvConfig) -> Result<FetchEnv, EnvError> {
    FetchEnv::new(config)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn motion_measures_match_hand_computed_values() {
        let dt = 0.5;
        let mut ann = Annotation::zeros(4);
        ann.tau[0] = 2.0;
        ann.tau[1] = -1.0;
        ann.qd[0] = 1.0;
        ann.qd[1] = 3.0;
        // q̇̄ = q̇ + ½ q̈ Δt: joint 0 at 1 + 0.25 · 4 = 2, joint 1 at 3.
        ann.qdd_obs[0] = 4.0;
        let mut m = Motion::new([0.0; 3]);
        // p_t = (t³, 0, 0): Δ³p = 6 at every t ≥ 3.
        for (t, a) in [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]
            .iter()
            .enumerate()
        {
            let x = ((t + 1) as f64).powi(3);
            m.step(a, [x, 0.0, 0.0], &ann, dt);
        }
        let (smooth, jerk, energy) = m.finish();
        // ‖Δa‖²: 1, 1, 1 over three differences.
        assert!((smooth - 1.0).abs() < 1e-12, "{smooth}");
        // Jerk at t = 3 and 4: 6 / 0.125 = 48.
        assert!((jerk - 48.0).abs() < 1e-9, "{jerk}");
        // (|2 · 2| + |−1 · 3|) · 0.5 = 3.5 per step, four steps.
        assert!((energy - 14.0).abs() < 1e-12, "{energy}");
    }
}
