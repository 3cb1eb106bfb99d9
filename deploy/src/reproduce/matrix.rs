//! The reproduction matrix: which runs Tables 2 and 3 are made of (task ×
//! algorithm × variant × environment physics × seed), and the budgets, as
//! data in one place ([`BUDGETS`]).

use crate::train;
use anyhow::{Context, Result, bail};
use clap::ValueEnum;
use piper_learner::config::{Algo, TrainConfig};
use serde::{Deserialize, Serialize};
use std::fmt;

/// A table of the paper.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, ValueEnum, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Table {
    /// Table 2: PPO, TD3, SAC on FetchReach.
    Reach,
    /// Table 3: TQC+HER on FetchPush, FetchSlide, FetchPickAndPlace.
    Contact,
}

impl Table {
    /// The paper's number of the table.
    pub fn number(self) -> u32 {
        match self {
            Table::Reach => 2,
            Table::Contact => 3,
        }
    }

    /// `reach` or `contact`.
    pub fn name(self) -> &'static str {
        match self {
            Table::Reach => "reach",
            Table::Contact => "contact",
        }
    }

    /// The (task, algorithm) rows of the table, in the paper's order.
    pub fn rows(self) -> &'static [(&'static str, Algo)] {
        match self {
            // PPO has no HER: it runs on the dense-reward variant.
            Table::Reach => &[
                ("FetchReachDense-v4", Algo::Ppo),
                ("FetchReach-v4", Algo::Td3),
                ("FetchReach-v4", Algo::Sac),
            ],
            Table::Contact => &[
                ("FetchPush-v4", Algo::Tqc),
                ("FetchSlide-v4", Algo::Tqc),
                ("FetchPickAndPlace-v4", Algo::Tqc),
            ],
        }
    }

    /// Rows beyond the paper's table, run only when `--algos` names their
    /// algorithm: Table 3 with SAC+HER, which the paper names for the
    /// contact tasks but does not tabulate, and whose `reduced` presets are
    /// the recipe that learns them here without demonstrations (TQC's do
    /// not yet; docs/results/README.md), and with CrossQ+HER (SAC with
    /// batch-normalised critics and no target networks), which learns
    /// FetchPush fastest here. The report marks them.
    pub fn extra_rows(self) -> &'static [(&'static str, Algo)] {
        match self {
            Table::Reach => &[],
            Table::Contact => &[
                ("FetchPush-v4", Algo::Sac),
                ("FetchSlide-v4", Algo::Sac),
                ("FetchPickAndPlace-v4", Algo::Sac),
                ("FetchPush-v4", Algo::Crossq),
                ("FetchSlide-v4", Algo::Crossq),
                ("FetchPickAndPlace-v4", Algo::Crossq),
            ],
        }
    }

    /// Whether (`task`, `algo`) is one of the paper's rows of this table.
    pub fn in_paper(self, task: &str, algo: Algo) -> bool {
        self.rows().iter().any(|&(t, a)| t == task && a == algo)
    }

    /// The variants run when `--variants` is not given.
    pub fn default_variants(self) -> &'static [Variant] {
        match self {
            Table::Reach => &[Variant::Baseline, Variant::Piper, Variant::ResidualOnly],
            Table::Contact => &[Variant::Baseline, Variant::Piper],
        }
    }

    /// The environment physics settings of the table: Reach has no
    /// object, so the paper's object mass and friction change nothing there.
    pub fn env_physics(self) -> &'static [EnvPhysics] {
        match self {
            Table::Reach => &[EnvPhysics::Gymnasium],
            Table::Contact => &[EnvPhysics::Gymnasium, EnvPhysics::Paper],
        }
    }
}

/// `--table`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum TableChoice {
    /// Table 2.
    Reach,
    /// Table 3.
    Contact,
    /// Both.
    All,
}

impl TableChoice {
    /// The tables chosen.
    pub fn tables(self) -> Vec<Table> {
        match self {
            TableChoice::Reach => vec![Table::Reach],
            TableChoice::Contact => vec![Table::Contact],
            TableChoice::All => vec![Table::Reach, Table::Contact],
        }
    }
}

/// What is trained: the baseline, PIPER, or one of PIPER's ablations.
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, ValueEnum, Serialize, Deserialize,
)]
#[serde(rename_all = "snake_case")]
pub enum Variant {
    /// The algorithm alone.
    #[value(name = "baseline")]
    Baseline,
    /// `--physics` with its defaults.
    #[value(name = "piper")]
    Piper,
    /// `--physics --lambda-phys 0`: the PINN is trained, the penalty adds 0.
    #[value(name = "lambda0")]
    Lambda0,
    /// `--physics` with every task weight 0: the Lagrangian residual alone.
    #[value(name = "residual_only")]
    ResidualOnly,
    /// `--physics --w-residual 0`: the task term alone.
    #[value(name = "task_only")]
    TaskOnly,
}

impl Variant {
    /// The name in run directories and reports.
    pub fn name(self) -> &'static str {
        match self {
            Variant::Baseline => "baseline",
            Variant::Piper => "piper",
            Variant::Lambda0 => "lambda0",
            Variant::ResidualOnly => "residual_only",
            Variant::TaskOnly => "task_only",
        }
    }

    /// The label in tables and plots.
    pub fn label(self) -> &'static str {
        match self {
            Variant::Baseline => "baseline",
            Variant::Piper => "PIPER",
            Variant::Lambda0 => "PIPER λ=0",
            Variant::ResidualOnly => "PIPER residual only",
            Variant::TaskOnly => "PIPER task term only",
        }
    }

    /// Sets the variant's `piper train` switches on `args`.
    fn apply(self, args: &mut train::Args) {
        args.physics = self != Variant::Baseline;
        match self {
            Variant::Baseline | Variant::Piper => {}
            Variant::Lambda0 => args.lambda_phys = Some(0.0),
            Variant::ResidualOnly => {
                args.w_reach = Some(0.0);
                args.w_push = Some(0.0);
                args.w_slide = Some(0.0);
                args.w_grasp = Some(0.0);
            }
            Variant::TaskOnly => args.w_residual = Some(0.0),
        }
    }
}

impl fmt::Display for Variant {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The environment's physical parameters (`run.env_preset`).
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, ValueEnum, Serialize, Deserialize,
)]
#[serde(rename_all = "snake_case")]
pub enum EnvPhysics {
    /// Gymnasium-Robotics' values (2 kg object, μ 1; Slide μ 0.1).
    Gymnasium,
    /// The paper's: 0.1 kg object, μ 0.5.
    Paper,
}

impl EnvPhysics {
    /// The `run.env_preset` value.
    pub fn name(self) -> &'static str {
        match self {
            EnvPhysics::Gymnasium => "gymnasium",
            EnvPhysics::Paper => "paper",
        }
    }

    /// The label in tables and plots.
    pub fn label(self) -> &'static str {
        match self {
            EnvPhysics::Gymnasium => "Gymnasium physics (2 kg, μ 1)",
            EnvPhysics::Paper => "paper physics (0.1 kg, μ 0.5)",
        }
    }
}

/// `--budget`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Budget {
    /// Minutes: a few thousand steps, a few evaluation episodes (tests).
    Smoke,
    /// What fits a 2-core machine: Reach at the paper's protocol, the
    /// contact tasks on the `reduced` presets.
    Cpu,
    /// Zoo scale: the zoo presets, 1M steps.
    Paper,
}

impl Budget {
    /// The name.
    pub fn name(self) -> &'static str {
        match self {
            Budget::Smoke => "smoke",
            Budget::Cpu => "cpu",
            Budget::Paper => "paper",
        }
    }

    /// Seeds when `--seeds` is not given (the paper's: 42–46).
    pub fn default_seeds(self) -> Vec<u64> {
        match self {
            Budget::Smoke => vec![42],
            Budget::Cpu | Budget::Paper => vec![42, 43, 44, 45, 46],
        }
    }
}

/// Which tasks a budget row applies to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Family {
    /// FetchReach and FetchReachDense.
    Reach,
    /// Push, Slide, PickAndPlace.
    Contact,
}

/// What a budget overrides in a preset's `[run]` (`None`: the preset's value).
#[derive(Clone, Copy, Debug)]
pub struct RunOverrides {
    /// `run.steps`.
    pub steps: Option<u64>,
    /// `run.eval_every`.
    pub eval_every: Option<u64>,
    /// `run.eval_episodes`.
    pub eval_episodes: Option<usize>,
    /// `run.checkpoint_every`.
    pub checkpoint_every: Option<u64>,
}

/// One row of [`BUDGETS`]: the preset and what the budget overrides in it.
#[derive(Clone, Copy, Debug)]
pub struct BudgetRow {
    /// The budget.
    pub budget: Budget,
    /// Reach or contact tasks.
    pub family: Family,
    /// The algorithm (`None`: every algorithm without a row of its own).
    pub algo: Option<Algo>,
    /// `zoo` or `reduced`.
    pub preset: &'static str,
    /// The overrides.
    pub run: RunOverrides,
}

const fn row(
    budget: Budget,
    family: Family,
    algo: Option<Algo>,
    preset: &'static str,
    run: RunOverrides,
) -> BudgetRow {
    BudgetRow {
        budget,
        family,
        algo,
        preset,
        run,
    }
}

/// `run.steps`, `run.eval_every`, `run.eval_episodes`, `run.checkpoint_every`.
const fn run(
    steps: Option<u64>,
    eval_every: Option<u64>,
    eval_episodes: Option<usize>,
    checkpoint_every: Option<u64>,
) -> RunOverrides {
    RunOverrides {
        steps,
        eval_every,
        eval_episodes,
        checkpoint_every,
    }
}

/// The preset's own values.
const PRESET: RunOverrides = run(None, None, None, None);

/// Every budget. The paper's protocol is 100 evaluation episodes every 1000
/// env steps; PPO evaluates every 1024 (its rollout is 4 envs × 256 steps
/// on Reach). `cpu` keeps the `reduced` contact presets' own schedules.
#[rustfmt::skip]
pub const BUDGETS: &[BudgetRow] = &[
    // smoke: the whole matrix in minutes.
    row(Budget::Smoke, Family::Reach, Some(Algo::Ppo), "zoo", run(Some(2048), Some(1024), Some(5), Some(1024))),
    row(Budget::Smoke, Family::Reach, None, "zoo", run(Some(1500), Some(500), Some(5), Some(1000))),
    row(Budget::Smoke, Family::Contact, None, "reduced", run(Some(1400), Some(700), Some(3), Some(1000))),
    // cpu: Reach at the paper's protocol; the contact tasks on the reduced presets.
    row(Budget::Cpu, Family::Reach, Some(Algo::Ppo), "zoo", run(Some(100_000), Some(1024), Some(100), None)),
    row(Budget::Cpu, Family::Reach, None, "zoo", run(Some(10_000), Some(1000), Some(100), None)),
    row(Budget::Cpu, Family::Contact, None, "reduced", PRESET),
    // paper: zoo scale.
    row(Budget::Paper, Family::Reach, Some(Algo::Ppo), "zoo", run(Some(1_000_000), Some(1024), Some(100), Some(100_000))),
    row(Budget::Paper, Family::Reach, None, "zoo", run(Some(1_000_000), Some(1000), Some(100), Some(100_000))),
    row(Budget::Paper, Family::Contact, None, "zoo", run(Some(1_000_000), Some(1000), Some(100), Some(100_000))),
];

/// The budget row of `algo` on `task`.
pub fn budget_row(budget: Budget, task: &str, algo: Algo) -> Result<BudgetRow> {
    let family = if task.starts_with("FetchReach") {
        Family::Reach
    } else {
        Family::Contact
    };
    BUDGETS
        .iter()
        .filter(|r| r.budget == budget && r.family == family)
        .find(|r| r.algo.is_none_or(|a| a == algo))
        .copied()
        .with_context(|| format!("no {} budget for {task} {algo}", budget.name()))
}

/// One run of the matrix.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RunSpec {
    /// The table it belongs to.
    pub table: Table,
    /// Gymnasium id.
    pub task: String,
    /// Algorithm.
    pub algo: Algo,
    /// Variant.
    pub variant: Variant,
    /// Environment physics.
    pub env: EnvPhysics,
    /// Seed.
    pub seed: u64,
}

impl RunSpec {
    /// The run directory's name:
    /// `<task>-<algo>-<variant>[-paper]-<seed>`.
    pub fn dir_name(&self) -> String {
        let env = match self.env {
            EnvPhysics::Gymnasium => "",
            EnvPhysics::Paper => "-paper",
        };
        format!(
            "{}-{}-{}{env}-{}",
            self.task, self.algo, self.variant, self.seed
        )
    }

    /// The run's full training configuration at `budget`.
    pub fn config(&self, budget: Budget) -> Result<TrainConfig> {
        let b = budget_row(budget, &self.task, self.algo)?;
        let mut args = train::Args::inproc(&self.task, self.algo, self.seed, b.preset);
        args.steps = b.run.steps;
        args.eval_every = b.run.eval_every;
        args.eval_episodes = b.run.eval_episodes;
        self.variant.apply(&mut args);
        let mut cfg = train::resolve(&args)
            .with_context(|| format!("configuration of {}", self.dir_name()))?;
        if let Some(c) = b.run.checkpoint_every {
            cfg.run.checkpoint_every = c;
        }
        cfg.run.env_preset = self.env.name().to_string();
        cfg.validate()
            .with_context(|| format!("configuration of {}", self.dir_name()))?;
        Ok(cfg)
    }
}

/// What to run: tables, variants, algorithms, env physics and seeds.
#[derive(Clone, Debug)]
pub struct Selection {
    /// Tables.
    pub tables: Vec<Table>,
    /// Variants (`None`: each table's defaults).
    pub variants: Option<Vec<Variant>>,
    /// Algorithms (`None`: every row).
    pub algos: Option<Vec<Algo>>,
    /// Env physics (`None`: each table's settings).
    pub env: Option<Vec<EnvPhysics>>,
    /// Tasks (`None`: every row's); Gymnasium ids, e.g. `FetchPush-v4`.
    pub tasks: Option<Vec<String>>,
    /// Seeds.
    pub seeds: Vec<u64>,
}

impl Selection {
    /// The variants of `table`.
    pub fn variants(&self, table: Table) -> Vec<Variant> {
        self.variants
            .clone()
            .unwrap_or_else(|| table.default_variants().to_vec())
    }

    /// The (task, algorithm) rows of `table`: the paper's rows (all, or
    /// those of `--algos`), then the [`Table::extra_rows`] `--algos` names.
    pub fn rows(&self, table: Table) -> Vec<(&'static str, Algo)> {
        let paper = table
            .rows()
            .iter()
            .filter(|(_, a)| self.algos.as_ref().is_none_or(|v| v.contains(a)));
        let extra = table
            .extra_rows()
            .iter()
            .filter(|(_, a)| self.algos.as_ref().is_some_and(|v| v.contains(a)));
        paper
            .chain(extra)
            .filter(|(t, _)| self.tasks.as_ref().is_none_or(|v| v.iter().any(|x| x == t)))
            .copied()
            .collect()
    }

    /// The env physics settings of `table`.
    pub fn env(&self, table: Table) -> Vec<EnvPhysics> {
        table
            .env_physics()
            .iter()
            .filter(|e| self.env.as_ref().is_none_or(|v| v.contains(e)))
            .copied()
            .collect()
    }

    /// Every run, in a fixed order (table, row, env, variant, seed).
    pub fn runs(&self) -> Result<Vec<RunSpec>> {
        if let Some(tasks) = &self.tasks {
            let mut known: Vec<&str> = Vec::new();
            for (task, _) in self
                .tables
                .iter()
                .flat_map(|t| t.rows().iter().chain(t.extra_rows()))
            {
                if !known.contains(task) {
                    known.push(task);
                }
            }
            if let Some(bad) = tasks.iter().find(|t| !known.contains(&t.as_str())) {
                bail!(
                    "--tasks: '{bad}' is no task of the tables chosen ({})",
                    known.join(", ")
                );
            }
        }
        let mut out = Vec::new();
        for &table in &self.tables {
            for (task, algo) in self.rows(table) {
                for env in self.env(table) {
                    for variant in self.variants(table) {
                        for &seed in &self.seeds {
                            out.push(RunSpec {
                                table,
                                task: task.to_string(),
                                algo,
                                variant,
                                env,
                                seed,
                            });
                        }
                    }
                }
            }
        }
        if out.is_empty() {
            bail!(
                "the selection is empty: --algos {:?} names no algorithm of the tables chosen \
                 (reach: ppo, td3, sac; contact: tqc, and sac beyond the paper), or \
                 --env-physics none of theirs \
                 (reach: gymnasium; contact: gymnasium, paper)",
                self.algos
                    .as_ref()
                    .map(|v| v.iter().map(|a| a.name()).collect::<Vec<_>>())
            );
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tasks_select_their_rows_and_an_unknown_task_is_named() {
        let sel = |tasks: Vec<&str>| Selection {
            tables: vec![Table::Contact],
            variants: Some(vec![Variant::Piper]),
            algos: Some(vec![Algo::Crossq]),
            env: Some(vec![EnvPhysics::Gymnasium]),
            tasks: Some(tasks.into_iter().map(String::from).collect()),
            seeds: vec![42, 43],
        };
        let runs = sel(vec!["FetchPush-v4"]).runs().expect("runs");
        assert_eq!(runs.len(), 2);
        assert!(runs.iter().all(|r| r.task == "FetchPush-v4"));
        let err = sel(vec!["FetchPush-v4", "FetchPsh-v4"])
            .runs()
            .expect_err("unknown task");
        let msg = format!("{err}");
        assert!(
            msg.contains("'FetchPsh-v4'") && msg.contains("FetchSlide-v4"),
            "{msg}"
        );
        // A task of another table is unknown to this one.
        assert!(sel(vec!["FetchReach-v4"]).runs().is_err());
    }

    #[test]
    fn sac_joins_table_3_only_when_asked_and_runs_the_recipe_at_cpu() {
        let sel = |algos: Option<Vec<Algo>>| Selection {
            tables: vec![Table::Contact],
            variants: None,
            algos,
            env: None,
            tasks: None,
            seeds: vec![42],
        };
        let default: Vec<Algo> = sel(None).rows(Table::Contact).iter().map(|r| r.1).collect();
        assert_eq!(default, vec![Algo::Tqc; 3]);
        let sac = sel(Some(vec![Algo::Sac])).rows(Table::Contact);
        assert_eq!(sac.len(), 3);
        assert!(
            sac.iter()
                .all(|&(t, a)| a == Algo::Sac && !Table::Contact.in_paper(t, a))
        );
        assert!(Table::Contact.in_paper("FetchPush-v4", Algo::Tqc));
        let both = sel(Some(vec![Algo::Tqc, Algo::Sac])).rows(Table::Contact);
        assert_eq!(both.len(), 6);
        let crossq = sel(Some(vec![Algo::Crossq])).rows(Table::Contact);
        assert_eq!(crossq.len(), 3);
        assert!(crossq.iter().all(|&(_, a)| a == Algo::Crossq));
        let push = RunSpec {
            table: Table::Contact,
            task: "FetchPush-v4".into(),
            algo: Algo::Sac,
            variant: Variant::Baseline,
            env: EnvPhysics::Gymnasium,
            seed: 42,
        };
        let cfg = push.config(Budget::Cpu).expect("resolves");
        assert_eq!(cfg.off_policy.energy_share, 0.5);
        assert!(cfg.off_policy.clip_target);
        assert_eq!(cfg.off_policy.demo_share, 0.0);
        assert_eq!(cfg.run.steps, 300_000);
    }

    #[test]
    fn every_budget_resolves_for_every_cell() {
        for budget in [Budget::Smoke, Budget::Cpu, Budget::Paper] {
            for table in [Table::Reach, Table::Contact] {
                for &(task, algo) in table.rows().iter().chain(table.extra_rows()) {
                    for &env in table.env_physics() {
                        for variant in [
                            Variant::Baseline,
                            Variant::Piper,
                            Variant::Lambda0,
                            Variant::ResidualOnly,
                            Variant::TaskOnly,
                        ] {
                            let spec = RunSpec {
                                table,
                                task: task.into(),
                                algo,
                                variant,
                                env,
                                seed: 42,
                            };
                            let cfg = spec.config(budget).expect("resolves");
                            assert_eq!(cfg.run.env_preset, env.name());
                            assert_eq!(cfg.physics.enabled, variant != Variant::Baseline);
                        }
                    }
                }
            }
        }
        let reach = RunSpec {
            table: Table::Reach,
            task: "FetchReach-v4".into(),
            algo: Algo::Sac,
            variant: Variant::ResidualOnly,
            env: EnvPhysics::Gymnasium,
            seed: 42,
        };
        let cfg = reach.config(Budget::Cpu).expect("cpu");
        assert_eq!(
            (cfg.run.steps, cfg.run.eval_every, cfg.run.eval_episodes),
            (10_000, 1000, 100)
        );
        assert_eq!(cfg.physics.reach_weight, Some(0.0));
        assert_eq!(reach.dir_name(), "FetchReach-v4-sac-residual_only-42");
    }
}
