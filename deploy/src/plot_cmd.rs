//! `piper plot`: learning curves from `metrics.csv` files, drawn by the
//! reproduction's figure code (`reproduce/plot.rs`): evaluation success
//! against env steps, one line per labelled group of runs (the mean over
//! its runs with a ±1 std band), as `<out>.svg` and `<out>.png`.

use crate::reproduce::aggregate::curve;
use crate::reproduce::plot::{Figure, Series, seeds_label, write};
use crate::reproduce::run_dir::{EvalRow, read_metrics};
use anyhow::{Context, Result, bail};
use std::path::PathBuf;

/// `piper plot` arguments.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// One line: `LABEL=FILE[,FILE…]`, the `metrics.csv` of each seed of
    /// the group (averaged, with a ±1 std band); repeat for more lines
    #[arg(long = "series", required = true)]
    pub series: Vec<String>,
    /// Title (the task, say)
    #[arg(long)]
    pub title: String,
    /// Second line: what every curve needs said (seeds, budget, whether
    /// demonstrations were used)
    #[arg(long)]
    pub subtitle: String,
    /// Output stem: writes STEM.svg and STEM.png
    #[arg(long)]
    pub out: PathBuf,
}

/// A parsed `--series`: the label and its runs' rows.
fn series(spec: &str) -> Result<(String, Vec<Vec<EvalRow>>)> {
    let Some((label, files)) = spec.split_once('=') else {
        bail!("--series '{spec}': expected LABEL=FILE[,FILE…]");
    };
    if label.trim().is_empty() {
        bail!("--series '{spec}': the label is empty");
    }
    let mut runs = Vec::new();
    for file in files.split(',').filter(|f| !f.is_empty()) {
        let rows = read_metrics(file.as_ref())?;
        if rows.is_empty() {
            bail!("--series '{label}': {file} has no evaluation row");
        }
        runs.push(rows);
    }
    if runs.is_empty() {
        bail!("--series '{spec}': no file");
    }
    Ok((label.trim().to_string(), runs))
}

/// Runs `piper plot`.
pub fn run(args: &Args) -> Result<()> {
    let groups = args
        .series
        .iter()
        .map(|s| series(s))
        .collect::<Result<Vec<_>>>()?;
    let curves: Vec<_> = groups
        .iter()
        .map(|(_, runs)| curve(runs.iter().map(Vec::as_slice)))
        .collect();
    let fig = Figure {
        title: args.title.clone(),
        subtitle: args.subtitle.clone(),
        series: groups
            .iter()
            .zip(&curves)
            .map(|((label, runs), c)| Series {
                label: seeds_label(label, runs.len()),
                curve: c,
            })
            .collect(),
    };
    if let Some(dir) = args.out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("create {}", dir.display()))?;
    }
    write(&fig, &args.out)?;
    tracing::info!(
        svg = %args.out.with_extension("svg").display(),
        png = %args.out.with_extension("png").display(),
        "plot written"
    );
    Ok(())
}
