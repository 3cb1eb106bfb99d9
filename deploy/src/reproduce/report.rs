//! `report.md`: Tables 2 and 3 in the paper's layout (a row per algorithm
//! or task and variant), our mean ± std and IQM [95 % CI] per cell with its
//! seed count, the paper's numbers beside them, the motion measures, the
//! PIPER-vs-baseline gains and verdicts, and the figures.

use super::aggregate::{Aggregates, Cell, Claim, Comparison, MIN_SEEDS, SIGMA_WINDOW, Stat};
use super::matrix::{EnvPhysics, Table};
use super::paper::Paper;
use piper_learner::config::Algo;
use std::fmt::Write;

/// What the header says about the invocation.
pub struct Header {
    /// UTC date and time.
    pub date: String,
    /// The command line.
    pub command: String,
    /// `git rev-parse HEAD` (or `unknown`).
    pub commit: String,
    /// The budget's name.
    pub budget: String,
    /// Seeds asked for.
    pub seeds: Vec<u64>,
    /// Bootstrap resamples.
    pub resamples: usize,
    /// Runs whose configuration differs from what this budget gives their
    /// cell (aggregated, and listed in the report).
    pub foreign: Vec<String>,
}

/// A figure of the report: its table, env physics and file stem under
/// `plots/`.
pub struct PlotRef {
    /// Table.
    pub table: Table,
    /// Env physics.
    pub env: EnvPhysics,
    /// File name without extension.
    pub stem: String,
}

const NOT_RUN: &str = "not run";
const NOT_GIVEN: &str = "not given here";

fn mean_std(s: &Option<Stat>, digits: usize) -> String {
    match s {
        None => NOT_RUN.into(),
        Some(s) => match s.std {
            Some(sd) => format!("{:.digits$} ± {sd:.digits$}", s.mean),
            None => format!("{:.digits$}", s.mean),
        },
    }
}

fn iqm_ci(s: &Option<Stat>, digits: usize) -> String {
    match s {
        None => NOT_RUN.into(),
        Some(s) => format!(
            "{:.digits$} [{:.digits$}, {:.digits$}]",
            s.iqm.point, s.iqm.low, s.iqm.high
        ),
    }
}

fn std_only(s: &Option<Stat>) -> String {
    match s {
        None => NOT_RUN.into(),
        Some(s) => s.std.map_or("— (1 seed)".into(), |sd| format!("{sd:.1}")),
    }
}

/// N95 as mean ± std, marked when some seeds never reached 95 %.
fn n95(c: &Cell) -> String {
    let Some(s) = &c.n95_steps else {
        return NOT_RUN.into();
    };
    let n = s.n;
    let budget = c.budget_steps.unwrap_or(0);
    if c.n95_reached == 0 {
        return format!("> {budget} (0/{n} reached)");
    }
    let v = mean_std(&c.n95_steps, 0);
    if c.n95_reached < n {
        format!("≥ {v} ({}/{n} reached)", c.n95_reached)
    } else {
        v
    }
}

/// N95's IQM and interval, with the same marks as [`n95`]: a lower bound
/// when some seeds never reached 95 %, "> budget" when none did.
fn n95_iqm(c: &Cell) -> String {
    let Some(s) = &c.n95_steps else {
        return NOT_RUN.into();
    };
    if c.n95_reached == 0 {
        return format!("> {}", c.budget_steps.unwrap_or(0));
    }
    let v = iqm_ci(&c.n95_steps, 0);
    if c.n95_reached < s.n {
        format!("≥ {v}")
    } else {
        v
    }
}

/// The seeds aggregated, `k of n` when some of those asked for are not
/// finished.
fn seeds(c: &Cell) -> String {
    let n = c.seeds.len();
    match c.missing_seeds.len() {
        0 => n.to_string(),
        m => format!("{n} of {}", n + m),
    }
}

fn paper_value(p: &Paper, c: &Cell, metric: &str) -> String {
    // The paper's numbers are for its own physics (Reach has no object).
    if c.table == Table::Contact && c.env != EnvPhysics::Paper {
        return "—".into();
    }
    p.value(c.table, &c.task, &c.algo, c.variant, metric)
        .map_or(NOT_GIVEN.into(), |v| {
            format!("{}{}", if v.approx { "≈ " } else { "" }, v.value)
        })
}

/// An algorithm's display name ([`Algo::label`]) from its results-file name.
pub fn algo_label(name: &str) -> String {
    name.parse::<Algo>()
        .map_or_else(|_| name.to_uppercase(), |a| a.label().to_string())
}

fn row_label(c: &Cell) -> String {
    match c.table {
        Table::Reach => format!("{} ({})", algo_label(&c.algo), c.task),
        Table::Contact => {
            let in_paper = c
                .algo
                .parse()
                .is_ok_and(|a| Table::Contact.in_paper(&c.task, a));
            let mark = if in_paper {
                ""
            } else {
                " (not in the paper's table)"
            };
            format!("{} {}{mark}", algo_label(&c.algo), c.task)
        }
    }
}

fn claim_cell(c: &Claim, digits: usize) -> String {
    match c.difference {
        None => NOT_RUN.into(),
        Some(d) => format!(
            "{:+.digits$} [{:+.digits$}, {:+.digits$}]: **{}**",
            d.point, d.low, d.high, c.verdict
        ),
    }
}

/// Three significant digits.
fn sig(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let mag = v.abs().log10().floor() as i32;
    if !(-3..5).contains(&mag) {
        return format!("{v:.2e}");
    }
    let digits = (2 - mag).max(0) as usize;
    format!("{v:.digits$}")
}

fn pct(v: Option<f64>) -> String {
    v.map_or("—".into(), |v| format!("{v:+.1}"))
}

fn comparison_row(out: &mut String, label: &str, cmp: &Comparison) {
    let digits = |c: &Claim| if c.metric == "n95_fraction" { 3 } else { 1 };
    let claims: Vec<String> = cmp
        .claims
        .iter()
        .map(|c| claim_cell(c, digits(c)))
        .collect();
    let _ = writeln!(
        out,
        "| {label} | {} / {} | {} | {} | {} |",
        cmp.seeds_baseline,
        cmp.seeds_piper,
        pct(cmp.gain_n95_pct),
        pct(cmp.gain_success_pct),
        claims.join(" | ")
    );
}

fn readings(out: &mut String, h: &Header) {
    let _ = writeln!(out, "## How to read these tables\n");
    for line in [
        "Every number is ours unless its column says *paper*. A cell's **seeds** column says how many seeds it aggregates (`k of n` when only k of the n seeds asked for have finished runs); a cell without a finished run says \"not run\", never a number.".to_string(),
        "**mean ± std**: over seeds, the sample standard deviation (n − 1); a single seed shows its value alone.".into(),
        format!("**IQM [95 % CI]**: the interquartile mean over seeds (scipy's `trim_mean(x, 0.25)`, as rliable) with a percentile interval from a stratified bootstrap ({} resamples of the seeds with replacement, per cell; per table, per row), from a generator seeded by the cell's name: the same runs give the same intervals.", h.resamples),
        "**Success**: evaluation success rate (%) of the last evaluation (deterministic policy, fixed evaluation goals). **d_final**: mean final goal distance (mm) there.".into(),
        "**N95**: env steps of the first evaluation with success ≥ 95 %. A seed that never got there counts as the budget in the aggregates, which are then lower bounds (marked ≥, with the count that reached it); none reached: \"> budget\".".into(),
        format!("**σ** (the paper's stability figure, our reading of its definition): the standard deviation, in percentage points, of a run's evaluation success rate over its last {SIGMA_WINDOW} evaluations (all, if it has fewer), then mean ± std over seeds. **σ seeds**: the across-seed standard deviation of the final success (pp)."),
        "**Smoothness**: mean ‖a_t − a_{t−1}‖² over an episode's steps. **Jerk**: mean ‖Δ³p‖/Δt³ of the grip site position (m/s³). **Energy**: Σ_t Σ_joints |τ̄·q̇̄| Δt per episode (J), τ̄ the step-mean joint torque and q̇̄ the step-mean joint velocity. All three at the last evaluation, means over its episodes. The paper claims smoother, cheaper motion but reports no such measure.".into(),
        "**Gains** (the paper's form): N95 gain = (N95_baseline − N95_PIPER) / N95_baseline, success gain = (S_PIPER − S_baseline) / S_baseline, both in % of the means over seeds; the N95 gain only where every seed of both arms reached 95 %, the success gain only where the baseline's success is above 0 (else —).".into(),
        format!("**Verdicts**: Δ = IQM(PIPER) − IQM(baseline) with the 95 % bootstrap interval of the difference (both arms resampled independently). A claim *holds* when the interval excludes 0 on the claimed side, *does not hold* when it excludes 0 on the other side, and is *inconclusive at these seeds* when it contains 0 or an arm has fewer than {MIN_SEEDS} seeds. Over a whole table the rows are the strata and N95 is taken as a fraction of each row's budget."),
    ] {
        let _ = writeln!(out, "- {line}");
    }
    out.push('\n');
}

fn cell_tables(out: &mut String, cells: &[&Cell], paper: &Paper) {
    let first = match cells.first().map(|c| c.table) {
        Some(Table::Reach) => "Algorithm (task)",
        _ => "Task",
    };
    let _ = writeln!(
        out,
        "| {first} | Variant | Seeds | Success (%) | Success IQM [95 % CI] | N95 (env steps) | N95 IQM [95 % CI] | σ last {SIGMA_WINDOW} (pp) | σ seeds (pp) | d_final (mm) | Paper success (%) | Paper N95 | Paper σ (pp) |"
    );
    let _ = writeln!(out, "|{}", "---|".repeat(13));
    for c in cells {
        let _ = writeln!(
            out,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            row_label(c),
            c.variant.label(),
            seeds(c),
            mean_std(&c.success_pct, 1),
            iqm_ci(&c.success_pct, 1),
            n95(c),
            n95_iqm(c),
            mean_std(&c.sigma_pp, 1),
            std_only(&c.success_pct),
            mean_std(&c.final_distance_mm, 1),
            paper_value(paper, c, "success_pct"),
            paper_value(paper, c, "n95_steps"),
            paper_value(paper, c, "sigma_pp"),
        );
    }
    let _ = writeln!(
        out,
        "\nMotion at the last evaluation (mean ± std over seeds; IQM [95 % CI]):\n"
    );
    let _ = writeln!(
        out,
        "| {first} | Variant | Seeds | Smoothness ‖Δa‖² | Gripper jerk (m/s³) | Energy (J/episode) |"
    );
    let _ = writeln!(out, "|{}", "---|".repeat(6));
    for c in cells {
        let both = |s: &Option<Stat>| match s {
            None => NOT_RUN.to_string(),
            Some(s) => format!(
                "{}{}; {} [{}, {}]",
                sig(s.mean),
                s.std.map_or(String::new(), |v| format!(" ± {}", sig(v))),
                sig(s.iqm.point),
                sig(s.iqm.low),
                sig(s.iqm.high)
            ),
        };
        let _ = writeln!(
            out,
            "| {} | {} | {} | {} | {} | {} |",
            row_label(c),
            c.variant.label(),
            seeds(c),
            both(&c.action_smoothness),
            both(&c.gripper_jerk),
            both(&c.energy_j),
        );
    }
    out.push('\n');
}

fn comparisons(out: &mut String, cmps: &[&Comparison]) {
    if cmps.is_empty() {
        let _ = writeln!(
            out,
            "PIPER vs baseline: not run (the selection lacks one of the two).\n"
        );
        return;
    }
    let _ = writeln!(
        out,
        "PIPER vs baseline, Δ = IQM(PIPER) − IQM(baseline) [95 % CI]: verdict\n"
    );
    let _ = writeln!(
        out,
        "| Row | Seeds (baseline / PIPER) | N95 gain (%) | Success gain (%) | N95: Δ (env steps; table: fraction of budget) | Success: Δ (pp) | σ: Δ (pp) |"
    );
    let _ = writeln!(out, "|{}", "---|".repeat(7));
    for c in cmps {
        let label = if c.task == "all" {
            "all rows (stratified)".to_string()
        } else {
            format!("{} {}", algo_label(&c.algo), c.task)
        };
        comparison_row(out, &label, c);
    }
    out.push('\n');
}

/// How many finished runs were trained on each env physics revision
/// (`piper_actor::env::PHYSICS_REVISION`), and which ones recorded none.
fn physics_line(runs: &[super::aggregate::RunResult]) -> String {
    let mut by: std::collections::BTreeMap<Option<u32>, usize> = Default::default();
    for r in runs.iter().filter(|r| r.status == "finished") {
        *by.entry(r.env_physics).or_default() += 1;
    }
    if by.is_empty() {
        return "no finished runs".into();
    }
    let parts: Vec<String> = by
        .iter()
        .map(|(rev, n)| match rev {
            Some(r) => format!("revision {r}: {n} finished runs"),
            None => format!(
                "not recorded: {n} finished runs (from before the record, \
                 revision 1 unless their notes say otherwise)"
            ),
        })
        .collect();
    let mut line = parts.join("; ");
    if by.len() > 1 {
        line += " — **runs of different physics are pooled in the tables below**";
    }
    line
}

/// The whole report.
pub fn render(h: &Header, agg: &Aggregates, paper: &Paper, plots: &[PlotRef]) -> String {
    let mut out = String::new();
    let (fin, unf, not) = agg
        .runs
        .iter()
        .fold((0, 0, 0), |(f, u, n), r| match r.status {
            "finished" => (f + 1, u, n),
            "not run" => (f, u, n + 1),
            _ => (f, u + 1, n),
        });
    let _ = writeln!(out, "# PIPER: the paper's Tables 2 and 3, reproduced\n");
    let _ = writeln!(out, "- date: {}", h.date);
    let _ = writeln!(out, "- command: `{}`", h.command);
    let _ = writeln!(out, "- commit: {}", h.commit);
    let _ = writeln!(
        out,
        "- budget: {}; seeds asked for: {}",
        h.budget,
        h.seeds
            .iter()
            .map(u64::to_string)
            .collect::<Vec<_>>()
            .join(", ")
    );
    let _ = writeln!(
        out,
        "- runs: {fin} finished, {unf} unfinished, {not} not run (each a run directory under `runs/`)"
    );
    let _ = writeln!(out, "- env physics: {}", physics_line(&agg.runs));
    if !h.foreign.is_empty() {
        let _ = writeln!(
            out,
            "- **runs whose configuration is not this budget's** (an older preset or another budget; aggregated as they are): {}",
            h.foreign.join(", ")
        );
    }
    out.push('\n');
    readings(&mut out, h);
    for table in [Table::Reach, Table::Contact] {
        let cells: Vec<&Cell> = agg.cells.iter().filter(|c| c.table == table).collect();
        if cells.is_empty() {
            continue;
        }
        match table {
            Table::Reach => {
                let _ = writeln!(out, "## Table {}: FetchReach\n", table.number());
                let _ = writeln!(
                    out,
                    "SAC and TD3 train with HER on the sparse-reward FetchReach-v4. PPO has no HER: it trains and is evaluated on the dense-reward **FetchReachDense-v4** (same robot, goals and success test; the reward is −distance). Reach has no object, so it has one physics setting.\n"
                );
            }
            Table::Contact => {
                let _ = writeln!(out, "## Table {}: contact tasks, TQC+HER\n", table.number());
                let _ = writeln!(
                    out,
                    "TQC+HER on FetchPush-v4, FetchSlide-v4 and FetchPickAndPlace-v4, under the paper's physics (0.1 kg object, μ 0.5) and Gymnasium's (2 kg, μ 1; Slide μ 0.1). The paper's numbers go beside the paper-physics rows.\n"
                );
            }
        }
        let mut envs: Vec<EnvPhysics> = cells.iter().map(|c| c.env).collect();
        envs.sort();
        envs.dedup();
        for env in envs {
            if table == Table::Contact {
                let _ = writeln!(out, "### {}\n", env.label());
            }
            let cs: Vec<&Cell> = cells.iter().copied().filter(|c| c.env == env).collect();
            cell_tables(&mut out, &cs, paper);
            let cmps: Vec<&Comparison> = agg
                .comparisons
                .iter()
                .filter(|c| c.table == table && c.env == env)
                .collect();
            comparisons(&mut out, &cmps);
            for p in plots.iter().filter(|p| p.table == table && p.env == env) {
                let _ = writeln!(
                    out,
                    "![{}](plots/{}.svg) ([PNG](plots/{}.png))\n",
                    p.stem, p.stem, p.stem
                );
            }
        }
    }
    let _ = writeln!(out, "## The paper's statements known here\n");
    let _ = writeln!(
        out,
        "The paper's tables are not in this repository; `deploy/reproduce/paper.toml` holds the values we have, each with its source. Every other paper cell reads \"{NOT_GIVEN}\".\n"
    );
    for n in &paper.note {
        let _ = writeln!(out, "- {} (source: {})", n.text, n.source);
    }
    for c in &paper.cell {
        let _ = writeln!(
            out,
            "- {} {} {} {}: {} = {}{} (source: {})",
            c.table,
            c.task,
            c.algo,
            c.variant,
            c.metric,
            if c.approx { "≈ " } else { "" },
            c.value,
            c.source
        );
    }
    out.push('\n');
    let _ = writeln!(out, "## Runs\n");
    let _ = writeln!(
        out,
        "| Run | Status | Budget (env steps) | Last evaluation at |"
    );
    let _ = writeln!(out, "|---|---|---|---|");
    for r in &agg.runs {
        let _ = writeln!(
            out,
            "| `{}` | {} | {} | {} |",
            r.name,
            r.status,
            r.budget_steps.map_or("—".into(), |b| b.to_string()),
            r.last_eval_steps
        );
    }
    out
}
