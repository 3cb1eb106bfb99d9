//! The paper's numbers (`deploy/reproduce/paper.toml`): only values with a
//! source; the report prints "not given here" for every other cell.

use super::matrix::{Table, Variant};
use anyhow::{Context, Result, bail};
use serde::{Deserialize, Serialize};

const PAPER: &str = include_str!("../../reproduce/paper.toml");

/// The metrics a paper cell can give.
pub const METRICS: [&str; 4] = ["success_pct", "n95_steps", "sigma_pp", "final_distance_mm"];

/// One number of one of the paper's table cells.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PaperCell {
    /// Table.
    pub table: String,
    /// Task.
    pub task: String,
    /// Algorithm.
    pub algo: String,
    /// Variant.
    pub variant: Variant,
    /// One of [`METRICS`].
    pub metric: String,
    /// The number.
    pub value: f64,
    /// Given as "about".
    #[serde(default)]
    pub approx: bool,
    /// Where it was read.
    pub source: String,
}

/// A statement of the paper that is no table cell.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PaperNote {
    /// The statement.
    pub text: String,
    /// Where it was read.
    pub source: String,
}

/// Everything the repository has of the paper's numbers.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Paper {
    /// Table cells.
    #[serde(default)]
    pub cell: Vec<PaperCell>,
    /// Other statements.
    #[serde(default)]
    pub note: Vec<PaperNote>,
}

impl Paper {
    /// The committed file.
    pub fn load() -> Result<Paper> {
        let p: Paper = toml::from_str(PAPER).context("deploy/reproduce/paper.toml")?;
        for c in &p.cell {
            if !METRICS.contains(&c.metric.as_str()) {
                bail!(
                    "deploy/reproduce/paper.toml: metric '{}' (one of {})",
                    c.metric,
                    METRICS.join(", ")
                );
            }
        }
        Ok(p)
    }

    /// The paper's `metric` for a row and variant, as the report prints it.
    pub fn value(
        &self,
        table: Table,
        task: &str,
        algo: &str,
        variant: Variant,
        metric: &str,
    ) -> Option<&PaperCell> {
        self.cell.iter().find(|c| {
            c.table == table.name()
                && c.task == task
                && c.algo == algo
                && c.variant == variant
                && c.metric == metric
        })
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_committed_file_parses() {
        let p = super::Paper::load().expect("paper.toml");
        assert!(p.note.iter().all(|n| !n.source.is_empty()));
        assert!(p.cell.iter().all(|c| !c.source.is_empty()));
    }
}
