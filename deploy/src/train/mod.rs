//! `piper train`: resolve the configuration, prepare the run directory, and
//! train: by default distributed (`piper learner` and `--actors N` `piper
//! actor` processes over iceoryx2, launched and supervised by
//! [`crate::distributed::launcher`]), with `--inproc` in one process
//! ([`inproc::InProcess`]). Both run the same [`run_loop::RunLoop`].

pub mod checkpoint;
pub mod inproc;
pub mod metrics;
pub mod preset;
pub mod run_loop;

use anyhow::{Context, Result};
use clap::Parser;
use piper_learner::config::{Algo, TrainConfig};
use std::path::PathBuf;

/// Arguments of `piper train`.
#[derive(Parser, Debug, Clone)]
pub struct Args {
    /// Task (Gymnasium id): FetchReach-v4, FetchReachDense-v4, FetchPush-v4,
    /// FetchSlide-v4, FetchPickAndPlace-v4 (and their Dense variants).
    #[arg(long, default_value = "FetchReach-v4")]
    pub task: String,
    /// Algorithm: sac, td3, tqc, ppo, crossq (SAC with batch-normalised critics, no target network).
    #[arg(long, default_value = "sac")]
    pub algo: Algo,
    /// Seed of networks, noise and episodes.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// `zoo` (rl-baselines3-zoo values), `reduced` (fits a 2-core machine)
    /// or a TOML file laid over the zoo preset.
    #[arg(long, default_value = "zoo")]
    pub preset: String,
    /// Environment steps (overrides the preset).
    #[arg(long)]
    pub steps: Option<u64>,
    /// Environments (overrides the preset).
    #[arg(long)]
    pub n_envs: Option<usize>,
    /// Evaluation episodes (overrides the preset).
    #[arg(long)]
    pub eval_episodes: Option<usize>,
    /// Evaluate every N env steps (overrides the preset).
    #[arg(long)]
    pub eval_every: Option<u64>,
    /// Run directory (default `runs/<task>-<algo>-<seed>`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Continue the run in `--out` from its last checkpoint.
    #[arg(long)]
    pub resume: bool,
    // Distributed mode (crate::distributed), the default unless --inproc.
    /// Actor processes (default: cores − 1, at least 1); ignored with --inproc.
    #[arg(long)]
    pub actors: Option<usize>,
    /// iceoryx2 run name, `piper/<run>/…` (default: the run directory's name
    /// and this process's id, unique per launch).
    #[arg(long)]
    pub run: Option<String>,
    /// Off-policy: the learner broadcasts weights every this many updates.
    #[arg(long, default_value_t = 1)]
    pub broadcast_every: u64,
    /// Only write the run directory and print the `piper learner` and
    /// `piper actor` command lines to start the run by hand.
    #[arg(long)]
    pub prepare: bool,
    /// Train in one process (actor thread + learner).
    #[arg(long)]
    pub inproc: bool,
    /// PIPER: add the physics penalty (PINN + residual) with the
    /// algorithm's default λ (0.005 off-policy, 0.01 PPO).
    #[arg(long)]
    pub physics: bool,
    /// λ_phys (implies --physics).
    #[arg(long)]
    pub lambda_phys: Option<f32>,
    /// β of the PINN's residual term.
    #[arg(long)]
    pub beta: Option<f32>,
    /// Reach constraint weight.
    #[arg(long)]
    pub w_reach: Option<f32>,
    /// Push constraint weight.
    #[arg(long)]
    pub w_push: Option<f32>,
    /// Slide constraint weight.
    #[arg(long)]
    pub w_slide: Option<f32>,
    /// Grasp constraint weight.
    #[arg(long)]
    pub w_grasp: Option<f32>,
    /// Weight of the Lagrangian residual in the penalty (0: task terms only).
    #[arg(long)]
    pub w_residual: Option<f32>,
}

impl Args {
    /// `piper train --inproc` arguments for `task`, `algo`, `seed` and
    /// `preset` with every other option at its default.
    pub fn inproc(task: &str, algo: Algo, seed: u64, preset: &str) -> Args {
        Args {
            task: task.to_string(),
            algo,
            seed,
            preset: preset.to_string(),
            steps: None,
            n_envs: None,
            eval_episodes: None,
            eval_every: None,
            out: None,
            resume: false,
            actors: None,
            run: None,
            broadcast_every: 1,
            prepare: false,
            inproc: true,
            physics: false,
            lambda_phys: None,
            beta: None,
            w_reach: None,
            w_push: None,
            w_slide: None,
            w_grasp: None,
            w_residual: None,
        }
    }
}

/// The resolved configuration of `args`.
pub fn resolve(args: &Args) -> Result<TrainConfig> {
    let mut cfg = preset::resolve(&args.task, args.algo, &args.preset)?;
    cfg.run.seed = args.seed;
    if let Some(s) = args.steps {
        cfg.run.steps = s;
    }
    if let Some(n) = args.n_envs {
        cfg.run.n_envs = n;
    }
    if let Some(n) = args.eval_episodes {
        cfg.run.eval_episodes = n;
    }
    if let Some(n) = args.eval_every {
        cfg.run.eval_every = n;
    }
    let ph = &mut cfg.physics;
    ph.enabled |= args.physics || args.lambda_phys.is_some();
    ph.lambda = args.lambda_phys.or(ph.lambda);
    ph.beta = args.beta.unwrap_or(ph.beta);
    ph.reach_weight = args.w_reach.or(ph.reach_weight);
    ph.push_weight = args.w_push.or(ph.push_weight);
    ph.slide_weight = args.w_slide.or(ph.slide_weight);
    ph.grasp_weight = args.w_grasp.or(ph.grasp_weight);
    ph.residual_weight = args.w_residual.unwrap_or(ph.residual_weight);
    cfg.validate()?;
    Ok(cfg)
}

/// Runs `piper train`.
pub fn run(args: &Args) -> Result<()> {
    let out = args.out.clone().unwrap_or_else(|| {
        PathBuf::from(format!("runs/{}-{}-{}", args.task, args.algo, args.seed))
    });
    let cfg = if args.resume {
        let path = out.join("config.toml");
        let text = std::fs::read_to_string(&path)
            .with_context(|| format!("--resume: read {}", path.display()))?;
        let mut cfg = TrainConfig::from_toml(&text, &path.display().to_string())?;
        if let Some(s) = args.steps {
            cfg.run.steps = s;
        }
        cfg
    } else {
        resolve(args)?
    };
    run_loop::check_fresh(&out, args.resume)?;
    std::fs::create_dir_all(&out).with_context(|| format!("create {}", out.display()))?;
    let path = out.join("config.toml");
    std::fs::write(&path, cfg.to_toml()).with_context(|| format!("write {}", path.display()))?;
    if !args.inproc {
        return crate::distributed::launcher::launch(args, &cfg, &out);
    }
    tracing::info!(
        task = %cfg.run.task,
        algo = %cfg.run.algo,
        physics = cfg.physics.enabled,
        seed = cfg.run.seed,
        steps = cfg.run.steps,
        out = %out.display(),
        "train (in-process)"
    );
    crate::process::catch_stop_signals()?;
    let summary = inproc::train(cfg, &out, args.resume)?;
    println!("{}", serde_json::to_string(&summary)?);
    Ok(())
}
