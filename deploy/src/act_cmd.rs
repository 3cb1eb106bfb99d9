//! `piper act --run DIR [--checkpoint C]`: a trained run's policy served as
//! JSON lines on stdin/stdout, deterministic as `piper eval` runs it, so a
//! policy trained here can drive another simulator of the same task
//! (`bench/policy_on_mujoco.py` runs it on Gymnasium-Robotics' MuJoCo
//! Fetch envs, paired with ours).
//!
//! Requests, one per line: the observation dict
//! `{"observation":[…],"achieved_goal":[x,y,z],"desired_goal":[x,y,z]}`
//! (Gymnasium-Robotics' layout), or `{"cmd":"close"}`. Each observation gets
//! `{"action":[…]}`, the policy's mean action clipped to [−1, 1]. A bad
//! request (unknown key, wrong length, a value that is not finite) gets
//! `{"error":"…"}` naming the field, and the server keeps serving.

use crate::eval_cmd::{LoadedPolicy, load_policy};
use anyhow::{Context, Result};
use piper_actor::eval::{ActScratch, deterministic_action};
use piper_protocol::policy::Policy;
use piper_protocol::transition::GOAL;
use serde::Deserialize;
use std::io::{BufRead, Write};
use std::path::PathBuf;

/// Arguments of `piper act`.
#[derive(clap::Args, Debug, Clone)]
pub struct Args {
    /// Run directory written by `piper train` (config.toml, checkpoint/).
    #[arg(long)]
    pub run: PathBuf,
    /// Checkpoint directory (default: the run's `checkpoint/`, or
    /// `checkpoint.old` if a crash hit the swap).
    #[arg(long)]
    pub checkpoint: Option<PathBuf>,
}

/// One observation, as Gymnasium-Robotics' Fetch envs return it.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ObsRequest {
    observation: Vec<f64>,
    achieved_goal: [f64; GOAL],
    desired_goal: [f64; GOAL],
}

/// The policy and its buffers.
struct Actor {
    policy: Policy,
    obs_dim: usize,
    scratch: ActScratch,
    action: Vec<f64>,
}

impl Actor {
    fn new(policy: Policy) -> Actor {
        let spec = policy.spec();
        let goal_inputs = if spec.goal_error { 2 * GOAL } else { GOAL };
        let (obs_dim, action_dim) = (spec.input_dim - goal_inputs, spec.action_dim);
        Actor {
            policy,
            obs_dim,
            scratch: ActScratch::default(),
            action: vec![0.0; action_dim],
        }
    }

    /// The deterministic action for `req` (as the evaluation takes it), or
    /// why `req` is not an observation of this policy's task.
    fn act(&mut self, req: &ObsRequest) -> Result<&[f64], String> {
        if req.observation.len() != self.obs_dim {
            return Err(format!(
                "observation has {} values, the policy's task has {}",
                req.observation.len(),
                self.obs_dim
            ));
        }
        let fields = [
            ("observation", &req.observation[..]),
            ("achieved_goal", &req.achieved_goal[..]),
            ("desired_goal", &req.desired_goal[..]),
        ];
        for (name, values) in fields {
            if let Some(i) = values.iter().position(|v| !v.is_finite()) {
                return Err(format!("{name}[{i}] is not finite"));
            }
        }
        deterministic_action(
            &mut self.policy,
            &req.observation,
            &req.achieved_goal,
            &req.desired_goal,
            &mut self.scratch,
            &mut self.action,
        )
        .map_err(|e| e.to_string())?;
        Ok(&self.action)
    }
}

/// Runs the server until `{"cmd":"close"}` or end of input.
pub fn run(args: &Args) -> Result<()> {
    let LoadedPolicy {
        cfg,
        dir,
        env_steps,
        policy,
        ..
    } = load_policy(&args.run, args.checkpoint.as_deref())?;
    tracing::info!(
        task = %cfg.run.task,
        checkpoint = %dir.display(),
        env_steps,
        "serving the policy"
    );
    let mut actor = Actor::new(policy);
    let stdin = std::io::stdin();
    let mut out = std::io::stdout().lock();
    for line in stdin.lock().lines() {
        let line = line.context("reading stdin")?;
        if line.trim().is_empty() {
            continue;
        }
        let reply = match serde_json::from_str::<serde_json::Value>(&line) {
            Err(e) => error_line(&format!("bad request: {e}")),
            Ok(v) if v.get("cmd").and_then(|c| c.as_str()) == Some("close") => break,
            Ok(v) => match serde_json::from_value::<ObsRequest>(v) {
                Err(e) => error_line(&format!("bad request: {e}")),
                Ok(req) => match actor.act(&req) {
                    Ok(action) => serde_json::json!({ "action": action }).to_string(),
                    Err(e) => error_line(&e),
                },
            },
        };
        writeln!(out, "{reply}")?;
        out.flush()?;
    }
    Ok(())
}

fn error_line(message: &str) -> String {
    serde_json::json!({ "error": message }).to_string()
}
