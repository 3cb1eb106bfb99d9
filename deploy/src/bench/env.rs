//! `piper bench env`: environment steps per second per core, with the same
//! protocol as `bench/gym_env_steps.py` (Gymnasium-Robotics on MuJoCo) so the
//! two can be compared in one session: per task, `--steps` steps with uniform
//! random actions, a reset every 50 steps (next seed), timed over the loop,
//! `--repeats` times; the machine load is printed before and after.

use super::load_average;
use anyhow::Result;
use piper_actor::env::control::ControlMode;
use piper_actor::env::fetch::{EnvConfig, FetchEnv, Preset, ResetOverrides};
use piper_actor::env::task::{TaskId, task_rng};
use rand::RngExt;
use serde::Serialize;
use std::time::Instant;

#[derive(clap::Args)]
pub struct EnvArgs {
    /// Tasks to measure.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "FetchReach-v4,FetchPush-v4,FetchSlide-v4,FetchPickAndPlace-v4"
    )]
    tasks: Vec<TaskId>,
    /// Steps per repeat.
    #[arg(long, default_value_t = 5000)]
    steps: usize,
    /// Repeats per task.
    #[arg(long, default_value_t = 3)]
    repeats: usize,
    /// Control mode.
    #[arg(long, default_value = "cartesian")]
    control: ControlMode,
    /// One JSON line per task instead of the table.
    #[arg(long)]
    json: bool,
    /// Steps without the annotation (what a consumer that never reads it
    /// runs, as Gymnasium-Robotics computes none; the same trajectory).
    #[arg(long)]
    no_annotation: bool,
}

#[derive(Serialize)]
struct Row {
    task: String,
    #[serde(rename = "impl")]
    implementation: String,
    steps: usize,
    repeats: usize,
    steps_per_s: Vec<f64>,
    median: f64,
    load_before: [f64; 3],
    load_after: [f64; 3],
}

pub fn run(a: &EnvArgs) -> Result<()> {
    if !a.json {
        println!(
            "piper bench env: {} steps x {} repeats, {} control, {}, random actions, reset every 50",
            a.steps,
            a.repeats,
            a.control.name(),
            annotation(a)
        );
        println!(
            "{:<24} {:>10} {:>10} {:>10}   load before -> after",
            "task", "min/s", "median/s", "max/s"
        );
    }
    for &task in &a.tasks {
        let mut env = FetchEnv::new(&EnvConfig {
            task,
            control: a.control,
            preset: Preset::Gymnasium,
        })?;
        env.set_annotate(!a.no_annotation);
        let load_before = load_average();
        let mut rates = Vec::with_capacity(a.repeats);
        for rep in 0..a.repeats {
            let mut rng = task_rng(rep as u64);
            let mut action = vec![0.0; env.action_dim()];
            let mut seed = 0;
            let start = Instant::now();
            env.reset(seed, &ResetOverrides::default())?;
            for _ in 0..a.steps {
                for x in action.iter_mut() {
                    *x = rng.random_range(-1.0..1.0);
                }
                if env.step(&action)?.truncated {
                    seed += 1;
                    env.reset(seed, &ResetOverrides::default())?;
                }
            }
            rates.push(a.steps as f64 / start.elapsed().as_secs_f64());
        }
        let load_after = load_average();
        let mut sorted = rates.clone();
        sorted.sort_by(f64::total_cmp);
        let row = Row {
            task: task.to_string(),
            implementation: format!(
                "piper/rapier3d-f64 ({} control, {})",
                a.control.name(),
                annotation(a)
            ),
            steps: a.steps,
            repeats: a.repeats,
            median: sorted[sorted.len() / 2],
            steps_per_s: rates,
            load_before,
            load_after,
        };
        if a.json {
            println!("{}", serde_json::to_string(&row)?);
        } else {
            println!(
                "{:<24} {:>10.0} {:>10.0} {:>10.0}   {:.2} {:.2} {:.2} -> {:.2} {:.2} {:.2}",
                row.task,
                sorted[0],
                row.median,
                sorted[sorted.len() - 1],
                load_before[0],
                load_before[1],
                load_before[2],
                load_after[0],
                load_after[1],
                load_after[2]
            );
        }
    }
    Ok(())
}

/// Whether the steps compute their annotation, as the output says it.
fn annotation(a: &EnvArgs) -> &'static str {
    if a.no_annotation {
        "no annotation"
    } else {
        "annotated"
    }
}
