//! `piper bench system`: environment steps per second of the whole training
//! system, in-process and distributed with 1, 2, 4 … actor processes, on the
//! same machine and configuration, plus the learner's idle fraction.
//!
//! Each row is one `piper train` run (this executable) of `--steps` steps
//! into a scratch directory, without evaluation episodes and with one
//! checkpoint at the end. Two regimes:
//!
//! - `collect`: `learning_starts` above `--steps`, so no gradient update
//!   runs: environments, records and transport only (the learner ingests);
//! - `train`: the preset's schedule (SAC+HER Reach: one update per
//!   transition after 1000 random steps): the learner paces the actors.
//!
//! Rate = `env_steps / wall_s` of the run's `summary.json` (the learner's
//! wall time from setup to the final checkpoint). The distributed rows also
//! give the ingest-window rate (first → last transition), the learner idle
//! fraction (training thread waiting for transitions) and the mean policy lag.
//!
//! `--preset FILE` lays a TOML file (as `piper train --preset`) under the
//! regime's settings; `--threads 1,0` repeats every row with the learner's
//! matrix-product threads at each value (`net.threads`; 0 = the automatic
//! choice, `learner/src/threads.rs`).

use super::load_average;
use anyhow::{Context, Result, bail};
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

/// Arguments of `piper bench system`.
#[derive(clap::Args)]
pub struct SystemArgs {
    /// Actor process counts of the distributed rows.
    #[arg(long, value_delimiter = ',', default_value = "1,2,4")]
    actors: Vec<usize>,
    /// Task.
    #[arg(long, default_value = "FetchReach-v4")]
    task: String,
    /// Algorithm.
    #[arg(long, default_value = "sac")]
    algo: String,
    /// Environment steps per run.
    #[arg(long, default_value_t = 4000)]
    steps: u64,
    /// Regimes: `collect` (no updates) and/or `train` (the preset's schedule).
    #[arg(long, value_delimiter = ',', default_value = "collect,train")]
    regimes: Vec<String>,
    /// A TOML preset laid over the zoo preset (as `piper train --preset`),
    /// under the regime's settings.
    #[arg(long)]
    preset: Option<PathBuf>,
    /// Learner matrix-product threads, one set of rows per value
    /// (`net.threads`; 0 = automatic).
    #[arg(long, value_delimiter = ',', default_value = "0")]
    threads: Vec<usize>,
    /// Leave out the in-process rows.
    #[arg(long)]
    no_inproc: bool,
    /// Scratch directory for the runs (default: the system temp dir).
    #[arg(long)]
    dir: Option<PathBuf>,
    /// One JSON line per row instead of the table.
    #[arg(long)]
    json: bool,
}

#[derive(Serialize)]
struct Row {
    regime: String,
    mode: String,
    actors: usize,
    threads: usize,
    env_steps: u64,
    updates: u64,
    wall_s: f64,
    process_wall_s: f64,
    env_steps_per_s: f64,
    ingest_steps_per_s: Option<f64>,
    learner_idle_fraction: Option<f64>,
    policy_lag_mean: Option<f64>,
    rejected: u64,
    load_before: [f64; 3],
    load_after: [f64; 3],
}

/// The run's preset: `base` (if any) with the regime's and the row's
/// settings set over it.
fn preset(
    dir: &Path,
    base: Option<&Path>,
    regime: &str,
    steps: u64,
    threads: usize,
) -> Result<PathBuf> {
    let mut t: toml::Table = match base {
        Some(b) => {
            let text =
                std::fs::read_to_string(b).with_context(|| format!("read {}", b.display()))?;
            toml::from_str(&text).with_context(|| format!("parse {}", b.display()))?
        }
        None => toml::Table::new(),
    };
    let mut set = |table: &str, key: &str, v: toml::Value| -> Result<()> {
        let entry = t
            .entry(table)
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        let toml::Value::Table(tab) = entry else {
            bail!("--preset: `{table}` is not a table");
        };
        tab.insert(key.into(), v);
        Ok(())
    };
    set("run", "checkpoint_every", toml::Value::Integer(0))?;
    set("net", "threads", toml::Value::Integer(threads as i64))?;
    match regime {
        "collect" => set(
            "off_policy",
            "learning_starts",
            toml::Value::Integer(steps as i64 + 1),
        )?,
        "train" => {}
        other => bail!("--regimes: unknown regime '{other}' (collect, train)"),
    }
    let path = dir.join(format!("{regime}-{threads}.toml"));
    std::fs::write(&path, toml::to_string(&t)?)
        .with_context(|| format!("write {}", path.display()))?;
    Ok(path)
}

fn one(
    a: &SystemArgs,
    dir: &Path,
    regime: &str,
    actors: Option<usize>,
    threads: usize,
) -> Result<Row> {
    let exe = std::env::current_exe().context("locate the piper executable")?;
    let label = actors.map_or("inproc".to_string(), |n| format!("dist{n}"));
    let out = dir.join(format!("{regime}-{label}"));
    if out.exists() {
        std::fs::remove_dir_all(&out).with_context(|| format!("clear {}", out.display()))?;
    }
    let preset = preset(dir, a.preset.as_deref(), regime, a.steps, threads)?;
    let mut c = Command::new(&exe);
    c.args(["train", "--task", &a.task, "--algo", &a.algo])
        .args(["--steps", &a.steps.to_string()])
        .args(["--eval-episodes", "0", "--eval-every"])
        .arg((a.steps * 10).to_string())
        .arg("--preset")
        .arg(&preset)
        .arg("--out")
        .arg(&out)
        .env("RUST_LOG", "warn");
    match actors {
        Some(n) => c.args(["--actors", &n.to_string()]),
        None => c.arg("--inproc"),
    };
    let load_before = load_average();
    let t0 = Instant::now();
    let o = c
        .output()
        .with_context(|| format!("run {}", exe.display()))?;
    let process_wall_s = t0.elapsed().as_secs_f64();
    let load_after = load_average();
    if !o.status.success() {
        bail!(
            "{regime} {label}: piper train failed ({}): {}",
            o.status,
            String::from_utf8_lossy(&o.stderr)
        );
    }
    let path = out.join("summary.json");
    let s: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(&path).with_context(|| format!("read {}", path.display()))?,
    )
    .with_context(|| format!("parse {}", path.display()))?;
    let num = |v: &serde_json::Value| v.as_f64();
    let env_steps = s["env_steps"].as_u64().unwrap_or(0);
    let wall_s = num(&s["wall_s"]).unwrap_or(f64::NAN);
    let d = &s["distributed"];
    let _ = std::fs::remove_dir_all(&out);
    Ok(Row {
        regime: regime.to_string(),
        mode: if actors.is_some() {
            "distributed"
        } else {
            "in-process"
        }
        .into(),
        actors: actors.unwrap_or(1),
        threads,
        env_steps,
        updates: s["updates"].as_u64().unwrap_or(0),
        wall_s,
        process_wall_s,
        env_steps_per_s: env_steps as f64 / wall_s,
        ingest_steps_per_s: num(&d["ingest_steps_per_s"]),
        learner_idle_fraction: num(&d["learner_idle_fraction"]),
        policy_lag_mean: num(&d["policy_lag_mean"]),
        rejected: s["rejected"].as_u64().unwrap_or(0),
        load_before,
        load_after,
    })
}

/// Runs `piper bench system`.
pub fn run(a: &SystemArgs) -> Result<()> {
    let dir = a.dir.clone().unwrap_or_else(|| {
        std::env::temp_dir().join(format!("piper-bench-system-{}", std::process::id()))
    });
    std::fs::create_dir_all(&dir).with_context(|| format!("create {}", dir.display()))?;
    if !a.json {
        println!(
            "piper bench system: {} {}, {} env steps per run, machine cpus {}",
            a.task,
            a.algo,
            a.steps,
            std::thread::available_parallelism().map_or(0, |n| n.get())
        );
        println!(
            "{:<8} {:<12} {:>6} {:>7} {:>10} {:>10} {:>8} {:>9} {:>10} {:>7} {:>8}   load before -> after",
            "regime",
            "mode",
            "actors",
            "threads",
            "steps/s",
            "ingest/s",
            "updates",
            "wall s",
            "idle",
            "lag",
            "rejected"
        );
    }
    let opt = |v: Option<f64>, prec: usize| v.map_or("-".to_string(), |x| format!("{x:.prec$}"));
    for regime in &a.regimes {
        let mut modes: Vec<Option<usize>> = Vec::new();
        if !a.no_inproc {
            modes.push(None);
        }
        modes.extend(a.actors.iter().map(|&n| Some(n)));
        for (m, &threads) in modes
            .iter()
            .flat_map(|m| a.threads.iter().map(move |t| (*m, t)))
        {
            let r = one(a, &dir, regime, m, threads)?;
            if a.json {
                println!("{}", serde_json::to_string(&r)?);
            } else {
                println!(
                    "{:<8} {:<12} {:>6} {:>7} {:>10.0} {:>10} {:>8} {:>9.1} {:>10} {:>7} {:>8}   {:.2} {:.2} {:.2} -> {:.2} {:.2} {:.2}",
                    r.regime,
                    r.mode,
                    r.actors,
                    if r.threads == 0 {
                        "auto".to_string()
                    } else {
                        r.threads.to_string()
                    },
                    r.env_steps_per_s,
                    opt(r.ingest_steps_per_s, 0),
                    r.updates,
                    r.wall_s,
                    opt(r.learner_idle_fraction, 3),
                    opt(r.policy_lag_mean, 1),
                    r.rejected,
                    r.load_before[0],
                    r.load_before[1],
                    r.load_before[2],
                    r.load_after[0],
                    r.load_after[1],
                    r.load_after[2]
                );
            }
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
    Ok(())
}
