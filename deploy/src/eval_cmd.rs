//! `piper eval`: the trained policy of a run directory (`piper train`'s
//! `config.toml` and `checkpoint/`), run deterministically on N episodes by
//! [`piper_actor::eval::evaluate_observed`] (the training's evaluation, with
//! its seed as an option); one human line on stderr, one JSON line on stdout,
//! and with `--record FILE` the episodes as JSON ([`Recording`]) for
//! `piper view`.

use crate::train::checkpoint;
use crate::train::run_loop::{RunState, env_config};
use anyhow::{Context, Result, bail};
use clap::Parser;
use piper_actor::env::fetch::{EnvConfig, FetchEnv, Observation, StepOutcome};
use piper_actor::eval::{EVAL_SEED, EvalObserver, EvalResult, eval_env, evaluate_observed};
use piper_learner::config::TrainConfig;
use piper_oracle::model::GeomShape;
use piper_protocol::fetch::{object_obs, reach_obs};
use piper_protocol::policy::Policy;
use serde::Serialize;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Arguments of `piper eval`.
#[derive(Parser, Debug, Clone)]
pub struct Args {
    /// Run directory written by `piper train` (config.toml, checkpoint/).
    #[arg(long)]
    pub run: PathBuf,
    /// Checkpoint directory (default: the run's `checkpoint/`, or
    /// `checkpoint.old` if a crash hit the swap).
    #[arg(long)]
    pub checkpoint: Option<PathBuf>,
    /// Episodes.
    #[arg(long, default_value_t = 100)]
    pub episodes: usize,
    /// Episode k is seeded by `episode_seed(seed, 0, k)`; the default is the
    /// training's evaluation seed (the same goals as its evaluations).
    #[arg(long, default_value_t = EVAL_SEED)]
    pub seed: u64,
    /// Write the episodes (body poses, gripper, object, goal, reward and
    /// success per step) as JSON to this file.
    #[arg(long)]
    pub record: Option<PathBuf>,
}

/// Format tag of a [`Recording`].
pub const RECORDING_FORMAT: &str = "piper-eval-recording/1";

/// What `piper eval --record` writes: a header and the episodes.
#[derive(Debug, Serialize)]
pub struct Recording {
    /// [`RECORDING_FORMAT`].
    pub format: &'static str,
    /// The task (Gymnasium id).
    pub task: String,
    /// The algorithm of the run.
    pub algo: String,
    /// The run directory.
    pub run: String,
    /// The checkpoint evaluated.
    pub checkpoint: String,
    /// Env steps the checkpoint was trained for, if its trainer.json says.
    pub env_steps: Option<u64>,
    /// The evaluation seed (a decimal string: seeds are u64s, and
    /// JavaScript's numbers hold integers exactly only up to 2⁵³).
    #[serde(serialize_with = "decimal")]
    pub seed: u64,
    /// Control period (s).
    pub dt: f64,
    /// Success radius around the goal (m).
    pub distance_threshold: f64,
    /// Whether the task has an object.
    pub has_object: bool,
    /// The recorded bodies (robot links), in the order of [`Frame::pos`].
    pub bodies: Vec<String>,
    /// The kinematic chain from the robot's base to the gripper body, as
    /// indices into `bodies` (the arm's polyline).
    pub arm: Vec<usize>,
    /// The finger bodies, as indices into `bodies`.
    pub fingers: Vec<usize>,
    /// The table's box (world, axis-aligned), if the model has one.
    pub table: Option<TableBox>,
    /// The evaluation's measures over all episodes.
    pub result: EvalResult,
    /// The episodes.
    pub episodes: Vec<Episode>,
}

/// An axis-aligned box: centre and half extents (m).
#[derive(Clone, Copy, Debug, Serialize)]
pub struct TableBox {
    /// Centre (world).
    pub center: [f64; 3],
    /// Half extents.
    pub half_size: [f64; 3],
}

/// One recorded episode.
#[derive(Debug, Default, Serialize)]
pub struct Episode {
    /// Episode index k.
    pub index: usize,
    /// Its reset seed (a decimal string).
    #[serde(serialize_with = "decimal")]
    pub seed: u64,
    /// The state after the reset.
    pub initial: Frame,
    /// One frame per step: the state reached, with the step's reward.
    pub steps: Vec<Frame>,
    /// Success at the last step.
    pub success: bool,
    /// Undiscounted return.
    pub r#return: f64,
}

/// One state of an episode.
#[derive(Debug, Default, Serialize)]
pub struct Frame {
    /// Steps taken (0 after the reset).
    pub t: usize,
    /// World position of each of [`Recording::bodies`] (m).
    pub pos: Vec<[f64; 3]>,
    /// World orientation of each of [`Recording::bodies`], `[w, x, y, z]`.
    pub quat: Vec<[f64; 4]>,
    /// The grip site (observation[0..3]).
    pub grip: [f64; 3],
    /// The object (observation[3..6]; object tasks).
    pub object: Option<[f64; 3]>,
    /// The goal (desired_goal).
    pub goal: [f64; 3],
    /// The executed action that led here (none at the reset).
    pub action: Option<Vec<f64>>,
    /// The step's reward (none at the reset).
    pub reward: Option<f64>,
    /// Whether this state is a success.
    pub is_success: bool,
}

/// A u64 as a decimal string.
fn decimal<S: serde::Serializer>(v: &u64, s: S) -> Result<S::Ok, S::Error> {
    s.collect_str(v)
}

/// Micrometre resolution: shorter JSON, far below anything the viewer shows.
fn round(x: f64) -> f64 {
    (x * 1e6).round() / 1e6
}

/// Collects the episodes of an evaluation as [`Episode`]s.
struct Recorder {
    /// Model body index of each recorded body.
    bodies: Vec<usize>,
    has_object: bool,
    episodes: Vec<Episode>,
}

// Reach and the object tasks keep the grip position at the same place.
const _: () = assert!(object_obs::GRIP_POS.start == reach_obs::GRIP_POS.start);

impl Recorder {
    fn frame(&self, env: &FetchEnv, obs: &Observation, t: usize) -> Frame {
        let mut f = Frame {
            t,
            grip: std::array::from_fn(|i| round(obs.observation[object_obs::GRIP_POS.start + i])),
            object: self.has_object.then(|| {
                std::array::from_fn(|i| round(obs.observation[object_obs::OBJECT_POS.start + i]))
            }),
            goal: obs.desired_goal.map(round),
            is_success: env.is_success(),
            ..Frame::default()
        };
        let mut poses = env.body_poses().peekable();
        for &b in &self.bodies {
            while poses.next_if(|p| p.index < b).is_some() {}
            if let Some(p) = poses.next_if(|p| p.index == b) {
                f.pos.push(p.pos.map(round));
                f.quat.push(p.quat.map(round));
            }
        }
        f
    }
}

impl EvalObserver for Recorder {
    fn reset(&mut self, episode: usize, seed: u64, env: &FetchEnv, obs: &Observation) {
        let initial = self.frame(env, obs, 0);
        self.episodes.push(Episode {
            index: episode,
            seed,
            initial,
            ..Episode::default()
        });
    }

    fn step(&mut self, _episode: usize, action: &[f64], out: &StepOutcome, env: &FetchEnv) {
        let t = self.episodes.last().map_or(0, |e| e.steps.len()) + 1;
        let mut f = self.frame(env, &out.obs, t);
        f.action = Some(action.iter().map(|&a| round(a)).collect());
        f.reward = Some(out.reward);
        f.is_success = out.is_success;
        if let Some(e) = self.episodes.last_mut() {
            e.r#return += out.reward;
            e.success = out.is_success;
            e.steps.push(f);
        }
    }
}

/// The recorded bodies of `env`'s model (the robot's links, not the mocap
/// body), the arm chain and the fingers, as (model indices, names, arm,
/// fingers).
fn robot_bodies(env: &FetchEnv) -> (Vec<usize>, Vec<String>, Vec<usize>, Vec<usize>) {
    let model = env.model();
    let (mut idx, mut names) = (Vec::new(), Vec::new());
    for p in env.body_poses() {
        if p.name.starts_with("robot0:") && !model.bodies[p.index].mocap {
            idx.push(p.index);
            names.push(p.name.to_string());
        }
    }
    let pos_of = |b: usize| idx.iter().position(|&i| i == b);
    let mut arm = Vec::new();
    if let Some(mut b) = model.body("robot0:gripper_link") {
        while b != 0 {
            if let Some(k) = pos_of(b) {
                arm.push(k);
            }
            b = model.bodies[b].parent;
        }
    }
    arm.reverse();
    let fingers = names
        .iter()
        .enumerate()
        .filter(|(_, n)| n.ends_with("finger_link"))
        .map(|(k, _)| k)
        .collect();
    (idx, names, arm, fingers)
}

/// The table's box: the first box geom of body `table0`, at its pose.
fn table_box(env: &FetchEnv) -> Option<TableBox> {
    let model = env.model();
    let body = model.body("table0")?;
    let pose = env.body_poses().find(|p| p.index == body)?;
    let g = model
        .geoms
        .iter()
        .find(|g| g.body == body && g.shape == GeomShape::Box)?;
    Some(TableBox {
        center: std::array::from_fn(|i| pose.pos[i] + g.pos[i]),
        half_size: g.size,
    })
}

/// The run's configuration, `run/config.toml`.
fn read_config(run: &Path) -> Result<TrainConfig> {
    if !run.is_dir() {
        bail!(
            "--run {}: no such run directory (expected one written by `piper train`)",
            run.display()
        );
    }
    crate::distributed::read_config(&run.join("config.toml"))
        .with_context(|| format!("is {} a run directory?", run.display()))
}

/// The checkpoint to load: `checkpoint`, else the run's.
fn checkpoint_dir(run: &Path, checkpoint: Option<&Path>) -> Result<PathBuf> {
    match checkpoint {
        Some(dir) => {
            if !dir.join("trainer.json").is_file() {
                bail!(
                    "--checkpoint {}: not a checkpoint directory (no trainer.json)",
                    dir.display()
                );
            }
            Ok(dir.to_path_buf())
        }
        None => checkpoint::dir_to_load(run).with_context(|| {
            format!(
                "{} holds no checkpoint (checkpoint/ with trainer.json); is the run finished?",
                run.display()
            )
        }),
    }
}

/// A run's trained policy as the actors run it, with what it was loaded from.
pub struct LoadedPolicy {
    /// The run's configuration (`config.toml`).
    pub cfg: TrainConfig,
    /// The environment the run trained on.
    pub env_cfg: EnvConfig,
    /// The checkpoint directory the weights came from.
    pub dir: PathBuf,
    /// Env steps the checkpoint was trained for, if its trainer.json says.
    pub env_steps: Option<u64>,
    /// The policy (`policy.f32`: the flat weights with the observation normaliser).
    pub policy: Policy,
}

/// Loads the policy of run directory `run` from `checkpoint` (default: the
/// run's), without its replay buffer; every error names the file.
pub fn load_policy(run: &Path, checkpoint: Option<&Path>) -> Result<LoadedPolicy> {
    let cfg = read_config(run)?;
    let env_cfg = env_config(&cfg)
        .with_context(|| format!("bad configuration {}", run.join("config.toml").display()))?;
    let dir = checkpoint_dir(run, checkpoint)?;
    let spec = crate::distributed::policy_spec(&cfg, crate::distributed::env_dims(&env_cfg)?);
    let path = dir.join("policy.f32");
    let bytes = std::fs::read(&path).with_context(|| format!("read {}", path.display()))?;
    if bytes.len() != 4 * spec.flat_len() {
        bail!(
            "{}: {} bytes, the configuration's policy has {} f32 values",
            path.display(),
            bytes.len(),
            spec.flat_len()
        );
    }
    let weights: Vec<f32> = bytes
        .chunks_exact(4)
        .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
        .collect();
    // The env steps the checkpoint was trained for (informative only).
    let env_steps = std::fs::read_to_string(dir.join("trainer.json"))
        .ok()
        .and_then(|t| serde_json::from_str::<RunState>(&t).ok())
        .map(|s| s.env_steps);
    let policy = Policy::new(spec, weights)
        .with_context(|| format!("build the policy from {}", path.display()))?;
    Ok(LoadedPolicy {
        cfg,
        env_cfg,
        dir,
        env_steps,
        policy,
    })
}

/// Runs `piper eval`.
pub fn run(args: &Args) -> Result<()> {
    let LoadedPolicy {
        cfg,
        env_cfg,
        dir,
        env_steps,
        mut policy,
    } = load_policy(&args.run, args.checkpoint.as_deref())?;
    let mut env = eval_env(&env_cfg).context("build the evaluation environment")?;
    let (idx, names, arm, fingers) = robot_bodies(&env);
    let mut recorder = Recorder {
        bodies: idx,
        has_object: env.params().has_object,
        episodes: Vec::new(),
    };
    let result = if args.record.is_some() {
        evaluate_observed(
            &mut env,
            &mut policy,
            args.episodes,
            args.seed,
            &mut recorder,
        )
    } else {
        evaluate_observed(&mut env, &mut policy, args.episodes, args.seed, &mut ())
    }
    .context("evaluate")?;
    let successes = (result.success_rate * result.episodes as f64).round() as usize;
    let interval = crate::reproduce::stats::wilson_interval(successes, result.episodes);
    tracing::info!(
        task = %cfg.run.task,
        checkpoint = %dir.display(),
        episodes = result.episodes,
        seed = args.seed,
        "eval: success {:.3} (95 % {:.2}–{:.2}), d_final {:.1} mm, return {:.2}, action smoothness {:.4}, gripper jerk {:.1} m/s³, energy {:.3} J",
        result.success_rate,
        interval.map_or(f64::NAN, |i| i.0),
        interval.map_or(f64::NAN, |i| i.1),
        result.final_distance_mm,
        result.mean_return,
        result.action_smoothness,
        result.gripper_jerk,
        result.energy_j,
    );
    if let Some(path) = &args.record {
        let rec = Recording {
            format: RECORDING_FORMAT,
            task: cfg.run.task.clone(),
            algo: cfg.run.algo.to_string(),
            run: args.run.display().to_string(),
            checkpoint: dir.display().to_string(),
            env_steps,
            seed: args.seed,
            dt: env.params().dt(),
            distance_threshold: env.params().distance_threshold,
            has_object: recorder.has_object,
            bodies: names,
            arm,
            fingers,
            table: table_box(&env),
            result,
            episodes: recorder.episodes,
        };
        write_json(path, &rec)?;
        tracing::info!(file = %path.display(), episodes = rec.episodes.len(), "recorded");
    }
    let line = serde_json::json!({
        "task": cfg.run.task,
        "run": args.run.display().to_string(),
        "checkpoint": dir.display().to_string(),
        "env_steps": env_steps,
        "seed": args.seed,
        "episodes": result.episodes,
        "success_rate": result.success_rate,
        "success_interval_95": interval.map(|(lo, hi)| [lo, hi]),
        "final_distance_mm": result.final_distance_mm,
        "mean_return": result.mean_return,
        "action_smoothness": result.action_smoothness,
        "gripper_jerk": result.gripper_jerk,
        "energy_j": result.energy_j,
    });
    println!("{line}");
    Ok(())
}

/// Writes `value` as JSON to `path`.
fn write_json(path: &Path, value: &impl Serialize) -> Result<()> {
    let file = std::fs::File::create(path).with_context(|| format!("create {}", path.display()))?;
    let mut w = std::io::BufWriter::new(file);
    serde_json::to_writer(&mut w, value).with_context(|| format!("write {}", path.display()))?;
    w.flush()
        .with_context(|| format!("write {}", path.display()))?;
    Ok(())
}
