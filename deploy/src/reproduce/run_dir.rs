//! Reading a run directory written by `piper train`: its `config.toml`
//! (budget, demonstrations), `summary.json` (finished or not) and
//! `metrics.csv` (a row per evaluation).

use anyhow::{Context, Result, bail};
use piper_learner::config::TrainConfig;
use std::path::{Path, PathBuf};

/// Where a run is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Status {
    /// No run directory (or no `config.toml` in it).
    NotRun,
    /// Started, not finished.
    Unfinished,
    /// `summary.json` written with `env_steps` ≥ `run.steps`.
    Finished,
}

impl Status {
    /// `not run`, `unfinished` or `finished`.
    pub fn name(self) -> &'static str {
        match self {
            Status::NotRun => "not run",
            Status::Unfinished => "unfinished",
            Status::Finished => "finished",
        }
    }
}

/// One `metrics.csv` row (the columns the reproduction reads).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EvalRow {
    /// Env steps at the evaluation.
    pub env_steps: u64,
    /// Success rate, 0–1.
    pub success: f64,
    /// Mean final goal distance (mm).
    pub final_distance_mm: f64,
    /// Mean ‖a_t − a_{t−1}‖² (absent in runs from before the column).
    pub action_smoothness: Option<f64>,
    /// Mean grip jerk (m/s³).
    pub gripper_jerk: Option<f64>,
    /// Actuator energy per episode (J).
    pub energy_j: Option<f64>,
}

/// What a run directory holds.
#[derive(Clone, Debug)]
pub struct RunDir {
    /// Where the run is.
    pub status: Status,
    /// The configuration (`None` when not run).
    pub config: Option<TrainConfig>,
    /// The evaluations so far.
    pub rows: Vec<EvalRow>,
    /// The env physics revision `summary.json` records (`None`: no summary,
    /// or a run from before the record).
    pub env_physics: Option<u32>,
}

impl RunDir {
    /// Reads `dir`.
    pub fn read(dir: &Path) -> Result<RunDir> {
        let cfg_path = dir.join("config.toml");
        if !cfg_path.exists() {
            return Ok(RunDir {
                status: Status::NotRun,
                config: None,
                rows: Vec::new(),
                env_physics: None,
            });
        }
        let text = std::fs::read_to_string(&cfg_path)
            .with_context(|| format!("read {}", cfg_path.display()))?;
        let config = TrainConfig::from_toml(&text, &cfg_path.display().to_string())?;
        let csv = dir.join("metrics.csv");
        let rows = if csv.exists() {
            read_metrics(&csv)?
        } else {
            Vec::new()
        };
        let finished = summary_env_steps(dir)?.is_some_and(|s| s >= config.run.steps);
        Ok(RunDir {
            status: if finished {
                Status::Finished
            } else {
                Status::Unfinished
            },
            config: Some(config),
            rows,
            env_physics: summary_env_physics(dir)?,
        })
    }
}

/// `dir/summary.json` parsed, with its path, if the file exists.
fn read_summary(dir: &Path) -> Result<Option<(serde_json::Value, PathBuf)>> {
    let path = dir.join("summary.json");
    if !path.exists() {
        return Ok(None);
    }
    let text =
        std::fs::read_to_string(&path).with_context(|| format!("read {}", path.display()))?;
    let v = serde_json::from_str(&text).with_context(|| format!("parse {}", path.display()))?;
    Ok(Some((v, path)))
}

/// `env_physics` of `dir/summary.json`, if the file and the field exist.
pub fn summary_env_physics(dir: &Path) -> Result<Option<u32>> {
    let Some((v, path)) = read_summary(dir)? else {
        return Ok(None);
    };
    match v.get("env_physics") {
        None | Some(serde_json::Value::Null) => Ok(None),
        Some(x) => x
            .as_u64()
            .and_then(|r| u32::try_from(r).ok())
            .map(Some)
            .with_context(|| format!("{}: env_physics is not a revision number", path.display())),
    }
}

/// `env_steps` of `dir/summary.json`, if the file exists.
pub fn summary_env_steps(dir: &Path) -> Result<Option<u64>> {
    let Some((v, path)) = read_summary(dir)? else {
        return Ok(None);
    };
    let steps = v
        .get("env_steps")
        .and_then(serde_json::Value::as_u64)
        .with_context(|| format!("{}: no integer field env_steps", path.display()))?;
    Ok(Some(steps))
}

/// The env steps of the last row of `dir/metrics.csv` (0 without one): the
/// progress of a running run.
pub fn last_eval_steps(dir: &Path) -> u64 {
    std::fs::read_to_string(dir.join("metrics.csv"))
        .ok()
        .and_then(|t| {
            t.lines()
                .skip(1)
                .filter_map(|l| l.split(',').next()?.parse::<u64>().ok())
                .last()
        })
        .unwrap_or(0)
}

/// Parses the rows of a `metrics.csv`.
pub fn read_metrics(path: &Path) -> Result<Vec<EvalRow>> {
    let text = std::fs::read_to_string(path).with_context(|| format!("read {}", path.display()))?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines
        .next()
        .with_context(|| format!("{}: empty (no header)", path.display()))?
        .split(',')
        .collect();
    let col = |name: &str| header.iter().position(|c| *c == name);
    let need =
        |name: &str| col(name).with_context(|| format!("{}: no column {name}", path.display()));
    let (steps, success, dist) = (
        need("env_steps")?,
        need("success_rate")?,
        need("final_distance_mm")?,
    );
    let (smooth, jerk, energy) = (
        col("action_smoothness"),
        col("gripper_jerk"),
        col("energy_j"),
    );
    let mut rows = Vec::new();
    for (i, line) in lines.enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let cells: Vec<&str> = line.split(',').collect();
        let at = |c: usize, name: &str| -> Result<f64> {
            let cell = cells.get(c).copied().unwrap_or("");
            cell.parse::<f64>().with_context(|| {
                format!(
                    "{} row {}: column {name}: '{cell}' is not a number",
                    path.display(),
                    i + 1
                )
            })
        };
        let opt = |c: Option<usize>| {
            c.and_then(|c| cells.get(c))
                .and_then(|s| s.parse::<f64>().ok())
        };
        let env_steps = cells
            .get(steps)
            .and_then(|s| s.parse::<u64>().ok())
            .with_context(|| format!("{} row {}: env_steps", path.display(), i + 1))?;
        rows.push(EvalRow {
            env_steps,
            success: at(success, "success_rate")?,
            final_distance_mm: at(dist, "final_distance_mm")?,
            action_smoothness: opt(smooth),
            gripper_jerk: opt(jerk),
            energy_j: opt(energy),
        });
    }
    if rows.windows(2).any(|w| w[1].env_steps <= w[0].env_steps) {
        bail!("{}: env_steps not increasing", path.display());
    }
    Ok(rows)
}
