//! `piper bench learn`: the learning benchmark of the learner issue. Runs
//! `piper train` (in-process) for each seed and prints, per seed, the env
//! steps at which deterministic evaluation first reached 95 % success, the
//! final success and distance, and the wall time; then how many seeds made
//! 95 % within `--within` steps. Every run keeps its directory
//! (`<out>/<task>-<algo>-<seed>`) with config, metrics and summary.

use super::load_average;
use crate::train::{self, inproc};
use anyhow::Result;
use piper_learner::config::Algo;
use serde::Serialize;
use std::path::PathBuf;

/// Arguments of `piper bench learn`.
#[derive(clap::Args)]
pub struct LearnArgs {
    /// Task.
    #[arg(long, default_value = "FetchReach-v4")]
    task: String,
    /// Algorithm.
    #[arg(long, default_value = "sac")]
    algo: Algo,
    /// Seeds.
    #[arg(long, value_delimiter = ',', default_value = "0,1,2")]
    seeds: Vec<u64>,
    /// Preset (zoo, reduced or a TOML file).
    #[arg(long, default_value = "zoo")]
    preset: String,
    /// Env steps per run (default: the preset's).
    #[arg(long)]
    steps: Option<u64>,
    /// Evaluation episodes (default: the preset's, 100).
    #[arg(long)]
    eval_episodes: Option<usize>,
    /// The success criterion: 95 % within this many env steps.
    #[arg(long, default_value_t = 10_000)]
    within: u64,
    /// Where the runs go.
    #[arg(long, default_value = "runs/bench-learn")]
    out: PathBuf,
    /// JSON lines instead of the table.
    #[arg(long)]
    json: bool,
    /// PIPER: the physics penalty with the default λ.
    #[arg(long)]
    physics: bool,
    /// λ_phys (implies --physics).
    #[arg(long)]
    lambda_phys: Option<f32>,
}

#[derive(Serialize)]
struct Row {
    task: String,
    algo: String,
    seed: u64,
    steps_to_95: Option<u64>,
    final_success: f64,
    final_distance_mm: f64,
    wall_s: f64,
    env_steps: u64,
    updates: u64,
    load_before: [f64; 3],
    load_after: [f64; 3],
}

/// Runs `piper bench learn`.
pub fn run(a: &LearnArgs) -> Result<()> {
    let mut reached = 0;
    if !a.json {
        println!(
            "piper bench learn: {} {}{} preset {}, 95 % within {} steps",
            a.task,
            a.algo,
            if a.physics || a.lambda_phys.is_some() {
                " + PIPER physics"
            } else {
                ""
            },
            a.preset,
            a.within
        );
        println!(
            "{:>5} {:>12} {:>14} {:>18} {:>9} {:>10}",
            "seed", "steps_to_95", "final_success", "final_distance_mm", "wall_s", "load"
        );
    }
    for &seed in &a.seeds {
        let args = train::Args {
            steps: a.steps,
            eval_episodes: a.eval_episodes,
            physics: a.physics,
            lambda_phys: a.lambda_phys,
            ..train::Args::inproc(&a.task, a.algo, seed, &a.preset)
        };
        let cfg = train::resolve(&args)?;
        let tag = if cfg.physics.enabled { "-piper" } else { "" };
        let dir = a.out.join(format!("{}-{}{tag}-{seed}", a.task, a.algo));
        if dir.exists() {
            std::fs::remove_dir_all(&dir)?;
        }
        std::fs::create_dir_all(&dir)?;
        std::fs::write(dir.join("config.toml"), cfg.to_toml())?;
        let load_before = load_average();
        let s = inproc::train(cfg, &dir, false)?;
        if s.steps_to_95.is_some_and(|n| n <= a.within) {
            reached += 1;
        }
        let row = Row {
            task: a.task.clone(),
            algo: a.algo.to_string(),
            seed,
            steps_to_95: s.steps_to_95,
            final_success: s.final_success,
            final_distance_mm: s.final_distance_mm,
            wall_s: s.wall_s,
            env_steps: s.env_steps,
            updates: s.updates,
            load_before,
            load_after: load_average(),
        };
        if a.json {
            println!("{}", serde_json::to_string(&row)?);
        } else {
            println!(
                "{:>5} {:>12} {:>14.2} {:>18.1} {:>9.1} {:>4.1}->{:<4.1}",
                seed,
                row.steps_to_95.map_or("-".to_string(), |n| n.to_string()),
                row.final_success,
                row.final_distance_mm,
                row.wall_s,
                row.load_before[0],
                row.load_after[0]
            );
        }
    }
    if !a.json {
        println!(
            "{reached}/{} seeds reached 95 % within {} env steps",
            a.seeds.len(),
            a.within
        );
    }
    Ok(())
}
