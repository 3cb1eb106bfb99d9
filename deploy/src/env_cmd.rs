//! `piper env --task ID [--reward dense] [--control torque] [--preset paper]`:
//! one Fetch environment served as JSON lines on stdin/stdout, so any
//! language can drive it.
//!
//! Requests, one per line: `{"cmd":"reset","seed":S}` (optional
//! `"goal":[x,y,z]`, `"object":[x,y]`), `{"cmd":"step","action":[…]}`,
//! `{"cmd":"close"}`. Each gets one line: the observation dict
//! (`observation`, `achieved_goal`, `desired_goal`, `info`), plus `reward`,
//! `terminated`, `truncated` for a step. A bad request gets `{"error":"…"}`
//! and the server keeps serving.

use anyhow::{Context, Result};
use piper_actor::env::control::ControlMode;
use piper_actor::env::fetch::{EnvConfig, FetchEnv, Observation, Preset, ResetOverrides};
use piper_actor::env::task::{RewardType, TaskId};
use serde::{Deserialize, Serialize};
use std::io::{BufRead, Write};

/// Arguments of `piper env`.
#[derive(clap::Args)]
pub struct Args {
    /// Task id, e.g. FetchPush-v4 or FetchReachDense-v4.
    #[arg(long)]
    task: TaskId,
    /// Reward type (overrides the id's): sparse or dense.
    #[arg(long)]
    reward: Option<RewardArg>,
    /// Low-level control: cartesian (Gymnasium's action meaning) or torque.
    #[arg(long, default_value = "cartesian")]
    control: ControlMode,
    /// Physical parameters: gymnasium (2 kg block, μ = 1) or paper (0.1 kg, μ = 0.5).
    #[arg(long, default_value = "gymnasium")]
    preset: Preset,
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum RewardArg {
    Sparse,
    Dense,
}

#[derive(Deserialize)]
#[serde(tag = "cmd", rename_all = "lowercase", deny_unknown_fields)]
enum Request {
    Reset {
        seed: u64,
        goal: Option<[f64; 3]>,
        object: Option<[f64; 2]>,
    },
    Step {
        action: Vec<f64>,
    },
    Close,
}

#[derive(Serialize)]
struct Info {
    is_success: u8,
}

#[derive(Serialize)]
struct ObsReply<'a> {
    observation: &'a [f64],
    achieved_goal: &'a [f64; 3],
    desired_goal: &'a [f64; 3],
    info: Info,
}

#[derive(Serialize)]
struct StepReply<'a> {
    #[serde(flatten)]
    obs: ObsReply<'a>,
    reward: f64,
    terminated: bool,
    truncated: bool,
}

fn obs_reply(o: &Observation, success: bool) -> ObsReply<'_> {
    ObsReply {
        observation: &o.observation,
        achieved_goal: &o.achieved_goal,
        desired_goal: &o.desired_goal,
        info: Info {
            is_success: u8::from(success),
        },
    }
}

/// Runs the server until `close` or end of input.
pub fn run(args: &Args) -> Result<()> {
    let mut task = args.task;
    match args.reward {
        Some(RewardArg::Sparse) => task.reward = RewardType::Sparse,
        Some(RewardArg::Dense) => task.reward = RewardType::Dense,
        None => {}
    }
    let config = EnvConfig {
        task,
        control: args.control,
        preset: args.preset,
    };
    let mut env = FetchEnv::new(&config).with_context(|| format!("creating {task}"))?;
    let stdin = std::io::stdin();
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    for line in stdin.lock().lines() {
        let line = line.context("reading stdin")?;
        if line.trim().is_empty() {
            continue;
        }
        let reply = match serde_json::from_str::<Request>(&line) {
            Err(e) => error_line(&format!("bad request: {e}")),
            Ok(Request::Close) => break,
            Ok(Request::Reset { seed, goal, object }) => {
                match env.reset(
                    seed,
                    &ResetOverrides {
                        goal,
                        object,
                        ..ResetOverrides::default()
                    },
                ) {
                    Ok(o) => serde_json::to_string(&obs_reply(&o, env.is_success()))?,
                    Err(e) => error_line(&e.to_string()),
                }
            }
            Ok(Request::Step { action }) => match env.step(&action) {
                Ok(s) => serde_json::to_string(&StepReply {
                    obs: obs_reply(&s.obs, s.is_success),
                    reward: s.reward,
                    terminated: s.terminated,
                    truncated: s.truncated,
                })?,
                Err(e) => error_line(&e.to_string()),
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
