//! `piper reproduce`: the paper's Tables 2 and 3 regenerated. Runs the
//! matrix ([`matrix`]) as `piper train --inproc` children ([`runner`]),
//! each a normal run directory `OUT/runs/<task>-<algo>-<variant>[-paper]-<seed>/`,
//! then aggregates them ([`aggregate`], [`stats`]) into `OUT/results.json`,
//! `OUT/report.md` ([`report`]) and `OUT/plots/<task>[-paper].{svg,png}`
//! ([`plot`]). Rerunning the same command skips finished runs and resumes
//! unfinished ones; `--report-only` only aggregates what is there.

pub mod aggregate;
pub mod matrix;
pub mod paper;
pub mod plot;
pub mod report;
pub mod run_dir;
pub mod runner;
pub mod stats;

use anyhow::{Context, Result, bail};
use matrix::{Budget, EnvPhysics, Selection, Table, TableChoice, Variant};
use piper_learner::config::{Algo, TrainConfig};
use serde::Serialize;
use std::path::{Path, PathBuf};

/// Arguments of `piper reproduce`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Which table: reach (Table 2), contact (Table 3) or all.
    #[arg(long, value_enum, default_value = "all")]
    pub table: TableChoice,
    /// smoke (minutes, for tests), cpu (a 2-core machine) or paper (zoo scale).
    #[arg(long, value_enum, default_value = "cpu")]
    pub budget: Budget,
    /// Seeds (default: smoke 42; cpu and paper 42,43,44,45,46).
    #[arg(long, value_delimiter = ',')]
    pub seeds: Option<Vec<u64>>,
    /// Runs trained at once.
    #[arg(long, default_value_t = 1)]
    pub jobs: usize,
    /// Variants (default: reach baseline,piper,residual_only; contact
    /// baseline,piper).
    #[arg(long, value_enum, value_delimiter = ',')]
    pub variants: Option<Vec<Variant>>,
    /// Only these algorithms' rows (reach: ppo, td3, sac; contact: tqc, and
    /// the rows beyond the paper's table, sac and crossq, only when named).
    #[arg(long, value_delimiter = ',')]
    pub algos: Option<Vec<Algo>>,
    /// Only these env physics settings (contact: gymnasium, paper).
    #[arg(long, value_enum, value_delimiter = ',')]
    pub env_physics: Option<Vec<EnvPhysics>>,
    /// Only these tasks' rows (Gymnasium ids: FetchReach-v4, FetchReachDense-v4,
    /// FetchPush-v4, FetchSlide-v4, FetchPickAndPlace-v4).
    #[arg(long, value_delimiter = ',')]
    pub tasks: Option<Vec<String>>,
    /// Output directory (runs/, report.md, results.json, plots/).
    #[arg(long)]
    pub out: PathBuf,
    /// Aggregate the runs already in --out without training.
    #[arg(long)]
    pub report_only: bool,
    /// Bootstrap resamples of the confidence intervals.
    #[arg(long, default_value_t = stats::RESAMPLES)]
    pub bootstrap: usize,
}

/// `results.json`: everything the report shows, without wall times, the
/// date or the command line (the same runs give the same file).
#[derive(Serialize)]
struct Results<'a> {
    budget: &'static str,
    seeds: &'a [u64],
    commit: &'a str,
    bootstrap_resamples: usize,
    confidence: f64,
    sigma_window: usize,
    min_seeds_for_verdict: usize,
    paper: &'a paper::Paper,
    #[serde(flatten)]
    aggregates: &'a aggregate::Aggregates,
}

/// Runs `piper reproduce`.
pub fn run(args: &Args) -> Result<()> {
    let seeds = args
        .seeds
        .clone()
        .unwrap_or_else(|| args.budget.default_seeds());
    if seeds.is_empty() {
        bail!("--seeds: no seed given");
    }
    let sel = Selection {
        tables: args.table.tables(),
        variants: args.variants.clone(),
        algos: args.algos.clone(),
        env: args.env_physics.clone(),
        tasks: args.tasks.clone(),
        seeds: seeds.clone(),
    };
    let specs = sel.runs()?;
    let configs = specs
        .iter()
        .map(|s| s.config(args.budget))
        .collect::<Result<Vec<_>>>()?;
    let runs_dir = args.out.join("runs");
    let mut outcome = None;
    if !args.report_only {
        let jobs = specs
            .iter()
            .zip(&configs)
            .map(|(s, config)| runner::Job {
                name: s.dir_name(),
                dir: runs_dir.join(s.dir_name()),
                config: runner::with_thread_share(config, args.jobs),
            })
            .collect::<Vec<_>>();
        let exe = std::env::current_exe().context("the path of this executable")?;
        outcome = Some(runner::run(&exe, &jobs, args.jobs)?);
    }
    let read = specs
        .iter()
        .map(|s| {
            Ok((
                s.clone(),
                run_dir::RunDir::read(&runs_dir.join(s.dir_name()))?,
            ))
        })
        .collect::<Result<Vec<_>>>()?;
    // Runs whose configuration is not the one this budget gives their cell
    // (an older preset, another budget, a hand-written file): aggregated as
    // they are, but named in the report and the log, never silently mixed in.
    let mut foreign = Vec::new();
    for ((s, run), expected) in read.iter().zip(&configs) {
        if run
            .config
            .as_ref()
            .is_some_and(|cfg| !same_experiment(cfg, expected))
        {
            tracing::warn!(
                run = %s.dir_name(),
                "its configuration is not this reproduction's (another --budget or a changed preset?)"
            );
            foreign.push(s.dir_name());
        }
    }
    let agg = aggregate::aggregate(&read, args.bootstrap);
    let paper = paper::Paper::load()?;
    let commit = git_commit();
    std::fs::create_dir_all(&args.out).with_context(|| format!("create {}", args.out.display()))?;
    let results = Results {
        budget: args.budget.name(),
        seeds: &seeds,
        commit: &commit,
        bootstrap_resamples: args.bootstrap,
        confidence: stats::CONFIDENCE,
        sigma_window: aggregate::SIGMA_WINDOW,
        min_seeds_for_verdict: aggregate::MIN_SEEDS,
        paper: &paper,
        aggregates: &agg,
    };
    let path = args.out.join("results.json");
    std::fs::write(&path, serde_json::to_string_pretty(&results)? + "\n")
        .with_context(|| format!("write {}", path.display()))?;
    let plots = write_plots(&args.out, &agg, args.budget)?;
    let header = report::Header {
        date: utc_now(),
        command: command_line(),
        commit,
        budget: args.budget.name().into(),
        seeds,
        resamples: args.bootstrap,
        foreign,
    };
    let path = args.out.join("report.md");
    std::fs::write(&path, report::render(&header, &agg, &paper, &plots))
        .with_context(|| format!("write {}", path.display()))?;
    tracing::info!(report = %path.display(), "reproduce: report written");
    if let Some(o) = outcome {
        if let Some(sig) = o.interrupted {
            bail!(
                "interrupted by signal {sig}: the report covers the finished runs; \
                 rerun the same command to continue"
            );
        }
        if !o.failed.is_empty() {
            let list: Vec<String> = o
                .failed
                .iter()
                .map(|(n, log)| format!("{n} (log: {})", log.display()))
                .collect();
            bail!("{} run(s) failed: {}", list.len(), list.join("; "));
        }
        if !o.stopped.is_empty() {
            bail!(
                "{} run(s) stopped before their budget and are not in the tables: {}; \
                 rerun the same command to continue them",
                o.stopped.len(),
                o.stopped.join(", ")
            );
        }
        tracing::info!(
            trained = o.completed,
            already_finished = o.skipped,
            "reproduce: done"
        );
    }
    Ok(())
}

/// A figure per (table, task, env physics) with finished runs.
fn write_plots(
    out: &Path,
    agg: &aggregate::Aggregates,
    budget: Budget,
) -> Result<Vec<report::PlotRef>> {
    let dir = out.join("plots");
    std::fs::create_dir_all(&dir).with_context(|| format!("create {}", dir.display()))?;
    let mut keys: Vec<(Table, String, EnvPhysics)> = Vec::new();
    for c in agg.cells.iter().filter(|c| !c.seeds.is_empty()) {
        let k = (c.table, c.task.clone(), c.env);
        if !keys.contains(&k) {
            keys.push(k);
        }
    }
    let mut refs = Vec::new();
    for (table, task, env) in keys {
        let cells: Vec<&aggregate::Cell> = agg
            .cells
            .iter()
            .filter(|c| c.table == table && c.task == task && c.env == env && !c.seeds.is_empty())
            .collect();
        let mut budgets: Vec<String> = cells
            .iter()
            .filter_map(|c| {
                c.budget_steps
                    .map(|b| format!("{} {b}", report::algo_label(&c.algo)))
            })
            .collect();
        budgets.dedup();
        let demo = cells
            .iter()
            .filter_map(|c| c.demo_share)
            .fold(0f32, f32::max);
        let grasped = cells
            .iter()
            .filter_map(|c| c.grasped_share)
            .fold(0f32, f32::max);
        let demos = episode_sources(demo, grasped);
        let stem = match env {
            EnvPhysics::Gymnasium => task.clone(),
            EnvPhysics::Paper => format!("{task}-paper"),
        };
        let fig = plot::Figure {
            title: match table {
                Table::Reach => task.clone(),
                Table::Contact => format!("{task}, {}", env.label()),
            },
            subtitle: format!(
                "budget {}: {} env steps · {demos} · mean ± 1 std over seeds",
                budget.name(),
                budgets.join(", ")
            ),
            series: cells
                .iter()
                .map(|c| plot::Series {
                    label: plot::seeds_label(
                        &format!("{} {}", report::algo_label(&c.algo), c.variant.label()),
                        c.seeds.len(),
                    ),
                    curve: &c.curve,
                })
                .collect(),
        };
        plot::write(&fig, &dir.join(&stem))?;
        refs.push(report::PlotRef { table, env, stem });
    }
    Ok(refs)
}

/// `git rev-parse HEAD` of the source tree (`+dirty` with uncommitted
/// changes to tracked files), or `unknown`.
fn git_commit() -> String {
    let src = concat!(env!("CARGO_MANIFEST_DIR"), "/..");
    let git = |args: &[&str]| {
        std::process::Command::new("git")
            .arg("-C")
            .arg(src)
            .args(args)
            .output()
            .ok()
            .filter(|o| o.status.success())
            .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
    };
    match git(&["rev-parse", "HEAD"]) {
        Some(c) if !c.is_empty() => {
            let dirty = git(&["status", "--porcelain", "--untracked-files=no"])
                .is_some_and(|s| !s.is_empty());
            if dirty { format!("{c}+dirty") } else { c }
        }
        _ => "unknown".into(),
    }
}

/// This process's command line, words with spaces quoted.
fn command_line() -> String {
    std::env::args()
        .enumerate()
        .map(|(i, a)| {
            let a = if i == 0 { "piper".to_string() } else { a };
            if a.contains(' ') { format!("'{a}'") } else { a }
        })
        .collect::<Vec<_>>()
        .join(" ")
}

/// Now, as `YYYY-MM-DD HH:MM:SS UTC`.
fn utc_now() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    let (days, rem) = (secs / 86_400, secs % 86_400);
    // Howard Hinnant's civil_from_days.
    let z = days as i64 + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!(
        "{y:04}-{m:02}-{d:02} {:02}:{:02}:{:02} UTC",
        rem / 3600,
        rem / 60 % 60,
        rem % 60
    )
}

/// What a figure says of its training episodes: the share of scripted
/// demonstrations (or none) and, when used, the share started with the
/// object already grasped.
fn episode_sources(demo_share: f32, grasped_share: f32) -> String {
    let mut s = if demo_share > 0.0 {
        format!(
            "demonstrations: {:.0} % of training episodes",
            100.0 * demo_share
        )
    } else {
        "no demonstrations".into()
    };
    if grasped_share > 0.0 {
        s.push_str(&format!(
            ", grasped starts: {:.0} % of training episodes",
            100.0 * grasped_share
        ));
    }
    s
}

/// Whether a run's configuration is the cell's: equal except for
/// `net.threads`, the matrix-product threads, which set how fast a run goes
/// on its machine (two trainings side by side take one each), not what it
/// computes: a 3000-step CrossQ FetchPush run (matrix products above the
/// threshold) wrote the same `metrics.csv`, losses included, at 1 and 2.
pub(crate) fn same_experiment(run: &TrainConfig, cell: &TrainConfig) -> bool {
    let mut run = run.clone();
    run.net.threads = cell.net.threads;
    &run == cell
}

#[cfg(test)]
mod tests {
    use super::{TrainConfig, episode_sources, same_experiment};

    #[test]
    fn a_run_with_other_threads_is_the_cell_and_one_with_another_batch_is_not() {
        let cell = TrainConfig::default();
        let mut run = cell.clone();
        run.net.threads = cell.net.threads + 1;
        assert!(same_experiment(&run, &cell));
        run.off_policy.batch_size += 1;
        assert!(!same_experiment(&run, &cell));
    }

    #[test]
    fn figures_name_demonstrations_and_grasped_starts() {
        assert_eq!(episode_sources(0.0, 0.0), "no demonstrations");
        assert_eq!(
            episode_sources(0.1, 0.0),
            "demonstrations: 10 % of training episodes"
        );
        assert_eq!(
            episode_sources(0.0, 0.5),
            "no demonstrations, grasped starts: 50 % of training episodes"
        );
    }
}
