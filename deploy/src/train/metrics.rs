//! The run directory's `metrics.csv` (a row per evaluation) and
//! `summary.json`.

use anyhow::{Context, Result};
use piper_actor::eval::EvalResult;
use serde::{Deserialize, Serialize};
use std::io::Write;
use std::path::{Path, PathBuf};

/// First columns of every row (the last three: the evaluation's motion
/// measures, see [`piper_actor::eval`]).
pub const BASE_COLUMNS: [&str; 10] = [
    "env_steps",
    "updates",
    "wall_s",
    "success_rate",
    "final_distance_mm",
    "mean_return",
    "replay_size",
    "action_smoothness",
    "gripper_jerk",
    "energy_j",
];

/// Mean of named values between two evaluations.
#[derive(Clone, Debug, Default)]
pub struct Means {
    sums: Vec<(&'static str, f64, u64)>,
}

impl Means {
    /// Adds one observation of each `(name, value)`.
    pub fn add(&mut self, values: &[(&'static str, f32)]) {
        for &(name, v) in values {
            match self.sums.iter_mut().find(|(n, _, _)| *n == name) {
                Some((_, s, c)) => {
                    *s += f64::from(v);
                    *c += 1;
                }
                None => self.sums.push((name, f64::from(v), 1)),
            }
        }
    }

    /// The mean of `name` (None if never seen since the last reset).
    pub fn mean(&self, name: &str) -> Option<f64> {
        self.sums
            .iter()
            .find(|(n, _, c)| *n == name && *c > 0)
            .map(|(_, s, c)| s / *c as f64)
    }

    /// Every name seen since the last reset with its mean, in first-seen order.
    pub fn iter(&self) -> impl Iterator<Item = (&'static str, f64)> + '_ {
        self.sums
            .iter()
            .filter(|(_, _, c)| *c > 0)
            .map(|(n, s, c)| (*n, s / *c as f64))
    }

    /// Forgets everything.
    pub fn clear(&mut self) {
        self.sums.clear();
    }
}

/// One evaluation row.
#[derive(Clone, Debug)]
pub struct Row {
    /// Transitions collected.
    pub env_steps: u64,
    /// Gradient updates.
    pub updates: u64,
    /// Seconds since the run started (this process).
    pub wall_s: f64,
    /// The evaluation.
    pub eval: EvalResult,
    /// Replay size.
    pub replay_size: usize,
}

/// Appends rows to `metrics.csv` with a fixed header.
pub struct MetricsCsv {
    file: std::fs::File,
    extra: Vec<&'static str>,
    path: PathBuf,
}

impl MetricsCsv {
    /// Opens `dir/metrics.csv` for a new run (`resume_before = None`: a new
    /// file) or a resumed one: the rows of evaluations at env steps below
    /// `resume_before` (those the checkpoint had done) are kept, later ones
    /// (written after the checkpoint by the interrupted run) dropped, so the
    /// file's `env_steps` stay unique and increasing. `extra` are the loss
    /// columns.
    pub fn open(
        dir: &Path,
        extra: Vec<&'static str>,
        resume_before: Option<u64>,
    ) -> Result<MetricsCsv> {
        let path = dir.join("metrics.csv");
        let mut header: Vec<&str> = BASE_COLUMNS.to_vec();
        header.extend(&extra);
        let mut text = format!("{}\n", header.join(","));
        if let Some(limit) = resume_before
            && let Ok(old) = std::fs::read_to_string(&path)
        {
            for line in old.lines().skip(1) {
                let step = line.split(',').next().and_then(|c| c.parse::<u64>().ok());
                if step.is_some_and(|s| s < limit) {
                    text.push_str(line);
                    text.push('\n');
                }
            }
        }
        let tmp = dir.join("metrics.csv.tmp");
        std::fs::write(&tmp, &text)
            .and_then(|()| std::fs::rename(&tmp, &path))
            .with_context(|| format!("write {}", path.display()))?;
        let file = std::fs::OpenOptions::new()
            .append(true)
            .open(&path)
            .with_context(|| format!("open {}", path.display()))?;
        Ok(MetricsCsv { file, extra, path })
    }

    /// Writes one row; losses missing from `means` are left empty.
    pub fn write(&mut self, row: &Row, means: &Means) -> Result<()> {
        let mut cells = vec![
            row.env_steps.to_string(),
            row.updates.to_string(),
            format!("{:.3}", row.wall_s),
            format!("{:.4}", row.eval.success_rate),
            format!("{:.2}", row.eval.final_distance_mm),
            format!("{:.4}", row.eval.mean_return),
            row.replay_size.to_string(),
            format!("{:.6e}", row.eval.action_smoothness),
            format!("{:.6e}", row.eval.gripper_jerk),
            format!("{:.6e}", row.eval.energy_j),
        ];
        for name in &self.extra {
            cells.push(
                means
                    .mean(name)
                    .map(|v| format!("{v:.6e}"))
                    .unwrap_or_default(),
            );
        }
        writeln!(self.file, "{}", cells.join(","))
            .and_then(|()| self.file.flush())
            .with_context(|| format!("write {}", self.path.display()))
    }
}

/// `summary.json`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// Env steps at the first evaluation with success ≥ 95 %.
    pub steps_to_95: Option<u64>,
    /// Success of the last evaluation.
    pub final_success: f64,
    /// Final distance of the last evaluation (mm).
    pub final_distance_mm: f64,
    /// Wall time of the run (s, summed over resumed segments).
    pub wall_s: f64,
    /// Transitions collected.
    pub env_steps: u64,
    /// Gradient updates.
    pub updates: u64,
    /// Rejected transitions (NaN or wrong layout).
    pub rejected: u64,
    /// Best success seen.
    pub best_success: f64,
    /// The env physics revision the run was trained on
    /// ([`piper_actor::env::PHYSICS_REVISION`]); absent in runs from before
    /// it was recorded.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub env_physics: Option<u32>,
    /// Why the run stopped before `run.steps` (signal, shutdown request),
    /// if it did; `--resume` continues it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub interrupted: Option<String>,
    /// Distributed runs: transport, policy lag and actor figures.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub distributed: Option<DistSummary>,
}

/// The distributed part of `summary.json`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct DistSummary {
    /// Actor processes the learner was started for.
    pub actors: usize,
    /// Policy lag (learner version − the transition's version) over the
    /// transitions ingested by this learner process: minimum.
    pub policy_lag_min: u64,
    /// Mean policy lag.
    pub policy_lag_mean: f64,
    /// Largest policy lag.
    pub policy_lag_max: u64,
    /// Malformed transitions dropped at the shared-memory boundary (whole run).
    pub rejected_transport: u64,
    /// Of which (this process): another layout version.
    pub rejected_version: u64,
    /// Of which (this process): wrong `obs_dim`/`action_dim`.
    pub rejected_dimension: u64,
    /// Of which (this process): NaN or infinite values.
    pub rejected_non_finite: u64,
    /// PPO: transitions of an older policy version, dropped.
    pub stale_dropped: u64,
    /// Transitions actors sent that reached no learner (as the actors reported them).
    pub undelivered: u64,
    /// Fraction of the training thread's time spent waiting for transitions.
    pub learner_idle_fraction: f64,
    /// Ingested transitions per second between the first and the last one.
    pub ingest_steps_per_s: f64,
    /// Actor restarts by the launcher (filled in by `piper train`).
    pub actor_restarts: Option<u64>,
    /// Transitions this learner process ingested, by host (0: the
    /// learner's; N: actors behind `piper relay --host N`).
    #[serde(default)]
    pub transitions_by_host: std::collections::BTreeMap<u32, u64>,
}

impl Summary {
    /// Folds in one evaluation.
    pub fn observe(&mut self, env_steps: u64, eval: &EvalResult) {
        if self.steps_to_95.is_none() && eval.success_rate >= 0.95 {
            self.steps_to_95 = Some(env_steps);
        }
        self.final_success = eval.success_rate;
        self.final_distance_mm = eval.final_distance_mm;
        self.best_success = self.best_success.max(eval.success_rate);
    }

    /// Writes `dir/summary.json`.
    pub fn write(&self, dir: &Path) -> Result<()> {
        let path = dir.join("summary.json");
        let text = serde_json::to_string_pretty(self)?;
        std::fs::write(&path, text + "\n").with_context(|| format!("write {}", path.display()))
    }
}

/// The metrics.csv columns after [`BASE_COLUMNS`] for a configuration: the
/// algorithm's losses, PIPER's terms when on, and the transport counters.
pub fn metric_columns(cfg: &piper_learner::config::TrainConfig) -> Vec<&'static str> {
    let mut extra: Vec<&'static str> = piper_learner::config::loss_names(cfg.run.algo).to_vec();
    if cfg.physics.enabled {
        extra.extend(PHYSICS_COLUMNS);
        extra.extend(piper_learner::physics::JOINT_NAMES);
    }
    extra.extend(["rejected", "policy_version"]);
    extra
}

/// Metrics columns of PIPER runs (besides the per-joint residuals).
pub const PHYSICS_COLUMNS: [&str; 13] = [
    "l_phys",
    "r_norm",
    "lambda",
    "lambda_l_phys",
    "phys_ratio",
    "pinn_loss",
    "pinn_data",
    "pinn_residual",
    "pinn_energy",
    "task_reach",
    "task_push",
    "task_slide",
    "task_grasp",
];

/// The tracing line of one evaluation.
pub fn log_eval(row: &Row, total_steps: u64, means: &Means, train_success: Option<f64>) {
    let pct = 100.0 * row.env_steps as f64 / total_steps.max(1) as f64;
    let f4 = |name: &str| means.mean(name).map(|v| format!("{v:.4}"));
    tracing::info!(
        progress = format!("{pct:.0}%"),
        env_steps = row.env_steps,
        updates = row.updates,
        success = row.eval.success_rate,
        final_distance_mm = format!("{:.1}", row.eval.final_distance_mm),
        train_success = train_success.map(|s| format!("{s:.3}")),
        critic_loss = f4("critic_loss"),
        actor_loss = f4("actor_loss").or(f4("policy_loss")),
        r_norm = f4("r_norm"),
        lambda_l_phys = means.mean("lambda_l_phys").map(|v| format!("{v:.3e}")),
        pinn_loss = f4("pinn_loss"),
        wall_s = format!("{:.1}", row.wall_s),
        "eval"
    );
}

/// The deterministic evaluation of `learner`'s current policy on `env`.
pub fn evaluate_policy(
    learner: &piper_learner::learner::Learner,
    env: &mut piper_actor::env::fetch::FetchEnv,
    episodes: usize,
) -> Result<EvalResult> {
    let mut policy =
        piper_protocol::policy::Policy::new(learner.policy_spec(), learner.policy_weights())?;
    Ok(piper_actor::eval::evaluate(env, &mut policy, episodes)?)
}
