//! From run directories to the tables' numbers: per-run metrics, per-cell
//! aggregates over seeds, PIPER-vs-baseline comparisons with the paper's
//! gain columns and a verdict per claim.
//!
//! Readings (the report states them too):
//! - success and d_final: the run's last evaluation;
//! - N95: env steps of the first evaluation with success ≥ 95 %; a run that
//!   never got there counts as its budget (`run.steps`) in the aggregates,
//!   which are then lower bounds;
//! - σ (stability): the sample standard deviation, in percentage points, of
//!   the evaluation success rate over the run's last 10 evaluations (all of
//!   them if it has fewer); the across-seed standard deviation of the final
//!   success is reported beside it;
//! - smoothness, jerk, energy: the last evaluation's episode means.
//!
//! A claim holds when the 95 % interval of IQM(PIPER) − IQM(baseline)
//! excludes 0 on the claimed side, does not hold when it excludes 0 on the
//! other side, and is inconclusive otherwise or with fewer than
//! [`MIN_SEEDS`] seeds in an arm.

use super::matrix::{EnvPhysics, RunSpec, Table, Variant};
use super::run_dir::{EvalRow, RunDir, Status};
use super::stats::{self, Estimate};
use serde::Serialize;
use std::collections::BTreeMap;

/// Evaluations σ is taken over.
pub const SIGMA_WINDOW: usize = 10;

/// Seeds each arm needs for a verdict other than "inconclusive".
pub const MIN_SEEDS: usize = 3;

/// The metrics of one finished run.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RunMetrics {
    /// Success of the last evaluation (%).
    pub success_pct: f64,
    /// Final distance of the last evaluation (mm).
    pub final_distance_mm: f64,
    /// First evaluation with success ≥ 95 % (`None`: never).
    pub n95_steps: Option<u64>,
    /// Std (pp) of the success over the last [`SIGMA_WINDOW`] evaluations.
    pub sigma_pp: Option<f64>,
    /// Mean ‖a_t − a_{t−1}‖² at the last evaluation.
    pub action_smoothness: Option<f64>,
    /// Mean grip jerk at the last evaluation (m/s³).
    pub gripper_jerk: Option<f64>,
    /// Actuator energy per episode at the last evaluation (J).
    pub energy_j: Option<f64>,
    /// Evaluations in metrics.csv.
    pub evaluations: usize,
}

/// The metrics of a run's evaluations (`None` without any).
pub fn run_metrics(rows: &[EvalRow]) -> Option<RunMetrics> {
    let last = rows.last()?;
    let window: Vec<f64> = rows[rows.len().saturating_sub(SIGMA_WINDOW)..]
        .iter()
        .map(|r| 100.0 * r.success)
        .collect();
    Some(RunMetrics {
        success_pct: 100.0 * last.success,
        final_distance_mm: last.final_distance_mm,
        n95_steps: rows.iter().find(|r| r.success >= 0.95).map(|r| r.env_steps),
        sigma_pp: stats::std(&window),
        action_smoothness: last.action_smoothness,
        gripper_jerk: last.gripper_jerk,
        energy_j: last.energy_j,
        evaluations: rows.len(),
    })
}

/// One run of the matrix in the results.
#[derive(Clone, Debug, Serialize)]
pub struct RunResult {
    /// Run directory name (under `runs/`).
    pub name: String,
    /// Table.
    pub table: Table,
    /// Task.
    pub task: String,
    /// Algorithm.
    pub algo: String,
    /// Variant.
    pub variant: Variant,
    /// Env physics.
    pub env: EnvPhysics,
    /// Seed.
    pub seed: u64,
    /// `finished`, `unfinished` or `not run`.
    pub status: &'static str,
    /// `run.steps` of its configuration.
    pub budget_steps: Option<u64>,
    /// Env steps of its last evaluation.
    pub last_eval_steps: u64,
    /// Metrics (finished runs only).
    pub metrics: Option<RunMetrics>,
    /// The env physics revision the run records (`None`: not recorded).
    pub env_physics: Option<u32>,
}

/// Mean ± std and IQM [95 % CI] over seeds.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Stat {
    /// Seeds.
    pub n: usize,
    /// Mean.
    pub mean: f64,
    /// Sample std (`None` below two seeds).
    pub std: Option<f64>,
    /// IQM with its bootstrap interval.
    pub iqm: Estimate,
}

fn stat(values: &[f64], resamples: usize, name: &str) -> Option<Stat> {
    let iqm = stats::iqm_interval(&[values.to_vec()], resamples, name)?;
    Some(Stat {
        n: values.len(),
        mean: stats::mean(values),
        std: stats::std(values),
        iqm,
    })
}

/// One point of a cell's learning curve.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct CurvePoint {
    /// Env steps.
    pub env_steps: u64,
    /// Seeds evaluated there.
    pub n: usize,
    /// Mean success (%).
    pub mean_pct: f64,
    /// Std over seeds (pp; 0 with one seed).
    pub std_pp: f64,
}

/// A cell: (table, task, algorithm, variant, env physics) over seeds.
#[derive(Clone, Debug, Serialize)]
pub struct Cell {
    /// Table.
    pub table: Table,
    /// Task.
    pub task: String,
    /// Algorithm.
    pub algo: String,
    /// Variant.
    pub variant: Variant,
    /// Env physics.
    pub env: EnvPhysics,
    /// Seeds with a finished run (the aggregates are over these).
    pub seeds: Vec<u64>,
    /// Seeds asked for whose run is unfinished or not run.
    pub missing_seeds: Vec<u64>,
    /// `run.steps` (of the first finished run).
    pub budget_steps: Option<u64>,
    /// Share of demonstration episodes in training (`off_policy.demo_share`).
    pub demo_share: Option<f32>,
    /// Share of training episodes started with the object in the gripper
    /// (`off_policy.grasped_share`).
    pub grasped_share: Option<f32>,
    /// Seeds that reached 95 %.
    pub n95_reached: usize,
    /// Final success (%); its std is the across-seed σ.
    pub success_pct: Option<Stat>,
    /// Final distance (mm).
    pub final_distance_mm: Option<Stat>,
    /// N95 (env steps; never reached counts as the budget).
    pub n95_steps: Option<Stat>,
    /// σ over the last evaluations (pp).
    pub sigma_pp: Option<Stat>,
    /// Action smoothness.
    pub action_smoothness: Option<Stat>,
    /// Gripper jerk (m/s³).
    pub gripper_jerk: Option<Stat>,
    /// Energy (J).
    pub energy_j: Option<Stat>,
    /// Success vs env steps: mean and std over the seeds.
    pub curve: Vec<CurvePoint>,
}

/// Which direction a claim says PIPER moves a metric.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Better {
    /// Lower is better (N95, σ).
    Lower,
    /// Higher is better (success).
    Higher,
}

/// One claim of the paper tested on our runs.
#[derive(Clone, Debug, Serialize)]
pub struct Claim {
    /// The claim.
    pub claim: &'static str,
    /// The metric.
    pub metric: &'static str,
    /// Its better direction.
    pub better: Better,
    /// IQM(PIPER) − IQM(baseline) with its 95 % interval.
    pub difference: Option<Estimate>,
    /// `holds`, `does not hold`, `inconclusive at these seeds` or `not run`.
    pub verdict: &'static str,
}

/// PIPER against the baseline in one (task, algorithm, env) row, or over a
/// whole table (`task` = `all`, stratified by row).
#[derive(Clone, Debug, Serialize)]
pub struct Comparison {
    /// Table.
    pub table: Table,
    /// Task, or `all`.
    pub task: String,
    /// Algorithm, or `all`.
    pub algo: String,
    /// Env physics.
    pub env: EnvPhysics,
    /// Finished baseline seeds (summed over rows for a table).
    pub seeds_baseline: usize,
    /// Finished PIPER seeds.
    pub seeds_piper: usize,
    /// The paper's N95 gain: (N95_base − N95_PIPER) / N95_base, in %, of
    /// the means over seeds (rows whose seeds all reached 95 % only).
    pub gain_n95_pct: Option<f64>,
    /// The success gain: (S_PIPER − S_base) / S_base, in %, of the means
    /// over seeds (rows only).
    pub gain_success_pct: Option<f64>,
    /// The claims.
    pub claims: Vec<Claim>,
}

/// The verdict on a difference (PIPER − baseline).
pub fn verdict(diff: Option<Estimate>, better: Better, enough_seeds: bool) -> &'static str {
    let Some(d) = diff else {
        return "not run";
    };
    if !enough_seeds {
        return "inconclusive at these seeds";
    }
    let (good, bad) = match better {
        Better::Lower => (d.high < 0.0, d.low > 0.0),
        Better::Higher => (d.low > 0.0, d.high < 0.0),
    };
    if good {
        "holds"
    } else if bad {
        "does not hold"
    } else {
        "inconclusive at these seeds"
    }
}

/// Everything aggregated.
#[derive(Clone, Debug, Serialize)]
pub struct Aggregates {
    /// Every run of the selection.
    pub runs: Vec<RunResult>,
    /// Every cell of the selection.
    pub cells: Vec<Cell>,
    /// PIPER vs baseline, per row and per table.
    pub comparisons: Vec<Comparison>,
}

type CellKey = (Table, String, &'static str, Variant, EnvPhysics);

struct Finished<'a> {
    seed: u64,
    budget: u64,
    demo_share: f32,
    grasped_share: f32,
    metrics: RunMetrics,
    rows: &'a [EvalRow],
}

/// Aggregates `runs` (the selection in its order, each with its directory
/// read) with `resamples` bootstrap resamples.
pub fn aggregate(runs: &[(RunSpec, RunDir)], resamples: usize) -> Aggregates {
    let mut results = Vec::new();
    let mut cells: BTreeMap<CellKey, (Vec<Finished<'_>>, Vec<u64>)> = BTreeMap::new();
    let mut order: Vec<CellKey> = Vec::new();
    for (spec, dir) in runs {
        let metrics = (dir.status == Status::Finished)
            .then(|| run_metrics(&dir.rows))
            .flatten();
        let key = (
            spec.table,
            spec.task.clone(),
            spec.algo.name(),
            spec.variant,
            spec.env,
        );
        if !cells.contains_key(&key) {
            order.push(key.clone());
        }
        let entry = cells.entry(key).or_default();
        match (&metrics, &dir.config) {
            (Some(m), Some(cfg)) => entry.0.push(Finished {
                seed: spec.seed,
                budget: cfg.run.steps,
                demo_share: cfg.off_policy.demo_share,
                grasped_share: cfg.off_policy.grasped_share,
                metrics: m.clone(),
                rows: &dir.rows,
            }),
            _ => entry.1.push(spec.seed),
        }
        results.push(RunResult {
            name: spec.dir_name(),
            table: spec.table,
            task: spec.task.clone(),
            algo: spec.algo.to_string(),
            variant: spec.variant,
            env: spec.env,
            seed: spec.seed,
            status: if dir.status == Status::Finished && metrics.is_none() {
                "finished without evaluations"
            } else {
                dir.status.name()
            },
            budget_steps: dir.config.as_ref().map(|c| c.run.steps),
            last_eval_steps: dir.rows.last().map_or(0, |r| r.env_steps),
            metrics,
            env_physics: dir.env_physics,
        });
    }
    let mut out_cells = Vec::new();
    for key in &order {
        let (finished, missing) = &cells[key];
        out_cells.push(cell(key, finished, missing, resamples));
    }
    let comparisons = compare(&out_cells, &results, resamples);
    Aggregates {
        runs: results,
        cells: out_cells,
        comparisons,
    }
}

fn cell(key: &CellKey, runs: &[Finished<'_>], missing: &[u64], resamples: usize) -> Cell {
    let (table, task, algo, variant, env) = key;
    let name = format!("{}/{task}/{algo}/{variant}/{}", table.name(), env.name());
    let pick = |f: &dyn Fn(&Finished<'_>) -> Option<f64>| -> Vec<f64> {
        runs.iter().filter_map(f).collect()
    };
    let st = |metric: &str, v: Vec<f64>| -> Option<Stat> {
        stat(&v, resamples, &format!("{name}/{metric}"))
    };
    Cell {
        table: *table,
        task: task.clone(),
        algo: algo.to_string(),
        variant: *variant,
        env: *env,
        seeds: runs.iter().map(|r| r.seed).collect(),
        missing_seeds: missing.to_vec(),
        budget_steps: runs.first().map(|r| r.budget),
        demo_share: runs.first().map(|r| r.demo_share),
        grasped_share: runs.first().map(|r| r.grasped_share),
        n95_reached: runs
            .iter()
            .filter(|r| r.metrics.n95_steps.is_some())
            .count(),
        success_pct: st("success", pick(&|r| Some(r.metrics.success_pct))),
        final_distance_mm: st("d_final", pick(&|r| Some(r.metrics.final_distance_mm))),
        n95_steps: st(
            "n95",
            pick(&|r| Some(r.metrics.n95_steps.unwrap_or(r.budget) as f64)),
        ),
        sigma_pp: st("sigma", pick(&|r| r.metrics.sigma_pp)),
        action_smoothness: st("smoothness", pick(&|r| r.metrics.action_smoothness)),
        gripper_jerk: st("jerk", pick(&|r| r.metrics.gripper_jerk)),
        energy_j: st("energy", pick(&|r| r.metrics.energy_j)),
        curve: curve(runs.iter().map(|r| r.rows)),
    }
}

/// Success against env steps over runs: at each evaluation step the mean
/// and std (over the runs evaluated there) of the success in %.
pub fn curve<'a>(runs: impl IntoIterator<Item = &'a [EvalRow]>) -> Vec<CurvePoint> {
    let mut points: BTreeMap<u64, Vec<f64>> = BTreeMap::new();
    for rows in runs {
        for row in rows {
            points
                .entry(row.env_steps)
                .or_default()
                .push(100.0 * row.success);
        }
    }
    points
        .into_iter()
        .map(|(env_steps, v)| CurvePoint {
            env_steps,
            n: v.len(),
            mean_pct: stats::mean(&v),
            std_pp: stats::std(&v).unwrap_or(0.0),
        })
        .collect()
}

/// Per-seed scores of a cell for a claim's metric: success (%), N95 in
/// steps or as a fraction of the budget (comparable across rows), σ (pp).
fn scores(c: &Cell, runs: &[RunResult], metric: &str) -> Vec<f64> {
    runs.iter()
        .filter(|r| {
            r.table == c.table
                && r.task == c.task
                && r.algo == c.algo
                && r.variant == c.variant
                && r.env == c.env
        })
        .filter_map(|r| {
            let m = r.metrics.as_ref()?;
            let budget = r.budget_steps? as f64;
            match metric {
                "success_pct" => Some(m.success_pct),
                "n95_steps" => Some(m.n95_steps.map_or(budget, |n| n as f64)),
                "n95_fraction" => Some(m.n95_steps.map_or(budget, |n| n as f64) / budget),
                _ => m.sigma_pp,
            }
        })
        .collect()
}

/// The claims: (text, metric of rows, metric of tables, better direction).
const CLAIMS: [(&str, &str, &str, Better); 3] = [
    (
        "PIPER reaches 95 % sooner (N95)",
        "n95_steps",
        "n95_fraction",
        Better::Lower,
    ),
    (
        "PIPER ends with a higher success rate",
        "success_pct",
        "success_pct",
        Better::Higher,
    ),
    (
        "PIPER is more stable (lower σ)",
        "sigma_pp",
        "sigma_pp",
        Better::Lower,
    ),
];

/// The claims on `pairs` of (PIPER, baseline) cells, each pair a stratum;
/// `row`: one row (N95 in steps) or a table (N95 as a fraction of the budget).
fn claims(
    pairs: &[(&Cell, &Cell)],
    runs: &[RunResult],
    row: bool,
    resamples: usize,
    name: &str,
) -> Vec<Claim> {
    CLAIMS
        .iter()
        .map(|&(claim, row_metric, table_metric, better)| {
            let metric = if row { row_metric } else { table_metric };
            let a: Vec<Vec<f64>> = pairs.iter().map(|(p, _)| scores(p, runs, metric)).collect();
            let b: Vec<Vec<f64>> = pairs.iter().map(|(_, b)| scores(b, runs, metric)).collect();
            let difference =
                stats::difference_interval(&a, &b, resamples, &format!("{name}/{metric}"));
            let enough = a.iter().chain(&b).all(|s| s.len() >= MIN_SEEDS);
            Claim {
                claim,
                metric,
                better,
                difference,
                verdict: verdict(difference, better, enough),
            }
        })
        .collect()
}

fn compare(cells: &[Cell], runs: &[RunResult], resamples: usize) -> Vec<Comparison> {
    let mut out = Vec::new();
    let mut tables: BTreeMap<(Table, EnvPhysics), Vec<(&Cell, &Cell)>> = BTreeMap::new();
    for base in cells.iter().filter(|c| c.variant == Variant::Baseline) {
        let Some(piper) = cells.iter().find(|o| {
            o.variant == Variant::Piper
                && o.table == base.table
                && o.task == base.task
                && o.algo == base.algo
                && o.env == base.env
        }) else {
            continue;
        };
        let name = format!(
            "compare/{}/{}/{}/{}",
            base.table.name(),
            base.task,
            base.algo,
            base.env.name()
        );
        let mean = |s: &Option<Stat>| s.map(|s| s.mean);
        // Only when every seed of both arms reached 95 % (else a bound).
        let all_reached = |c: &Cell| !c.seeds.is_empty() && c.n95_reached == c.seeds.len();
        let gain_n95_pct = match (mean(&base.n95_steps), mean(&piper.n95_steps)) {
            (Some(b), Some(p)) if b > 0.0 && all_reached(base) && all_reached(piper) => {
                Some(100.0 * (b - p) / b)
            }
            _ => None,
        };
        let gain_success_pct = match (mean(&base.success_pct), mean(&piper.success_pct)) {
            (Some(b), Some(p)) if b > 0.0 => Some(100.0 * (p - b) / b),
            _ => None,
        };
        out.push(Comparison {
            table: base.table,
            task: base.task.clone(),
            algo: base.algo.clone(),
            env: base.env,
            seeds_baseline: base.seeds.len(),
            seeds_piper: piper.seeds.len(),
            gain_n95_pct,
            gain_success_pct,
            claims: claims(&[(piper, base)], runs, true, resamples, &name),
        });
        if !piper.seeds.is_empty() && !base.seeds.is_empty() {
            tables
                .entry((base.table, base.env))
                .or_default()
                .push((piper, base));
        }
    }
    for ((table, env), pairs) in tables {
        if pairs.len() < 2 {
            continue;
        }
        let name = format!("compare/{}/all/{}", table.name(), env.name());
        out.push(Comparison {
            table,
            task: "all".into(),
            algo: "all".into(),
            env,
            seeds_baseline: pairs.iter().map(|(_, b)| b.seeds.len()).sum(),
            seeds_piper: pairs.iter().map(|(p, _)| p.seeds.len()).sum(),
            gain_n95_pct: None,
            gain_success_pct: None,
            claims: claims(&pairs, runs, false, resamples, &name),
        });
    }
    out
}
