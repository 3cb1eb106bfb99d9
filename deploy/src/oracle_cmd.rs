//! `piper oracle --model FILE --states STATES.json`: the oracle's M, bias,
//! gravity and passive forces at each state, as JSON on stdout.

use anyhow::{Context, Result, bail};
use piper_oracle::{Data, Model};
use serde::{Deserialize, Serialize};
use std::io::Write;
use std::path::{Path, PathBuf};

/// Arguments of `piper oracle`.
#[derive(clap::Args)]
pub struct Args {
    /// The robot model: MuJoCo MJCF (.xml) or URDF (.urdf).
    #[arg(long)]
    model: PathBuf,
    /// `{"states":[{"qpos":[…],"qvel":[…]}, …]}` in MuJoCo's qpos/qvel layout ("-" for stdin).
    #[arg(long)]
    states: PathBuf,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct StatesFile {
    states: Vec<State>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct State {
    qpos: Vec<f64>,
    qvel: Vec<f64>,
}

#[derive(Serialize)]
struct Output {
    nq: usize,
    nv: usize,
    dof_names: Vec<String>,
    results: Vec<Evaluation>,
}

#[derive(Serialize)]
#[allow(non_snake_case)]
struct Evaluation {
    M: Vec<Vec<f64>>,
    qfrc_bias: Vec<f64>,
    gravity: Vec<f64>,
    qfrc_passive: Vec<f64>,
}

/// Loads an MJCF or URDF model by its extension.
pub fn load_model(path: &Path) -> Result<Model> {
    let model = piper_oracle::load(path)?;
    Ok(model)
}

/// Runs `piper oracle`.
pub fn run(args: &Args) -> Result<()> {
    let model = load_model(&args.model)?;
    let text = if args.states.as_os_str() == "-" {
        std::io::read_to_string(std::io::stdin()).context("reading states from stdin")?
    } else {
        std::fs::read_to_string(&args.states)
            .with_context(|| format!("{}: cannot read", args.states.display()))?
    };
    let file: StatesFile = serde_json::from_str(&text)
        .with_context(|| format!("{}: not a states file", args.states.display()))?;
    let mut data = Data::new(&model);
    let mut results = Vec::with_capacity(file.states.len());
    for (i, s) in file.states.iter().enumerate() {
        if s.qpos.len() != model.nq || s.qvel.len() != model.nv {
            bail!(
                "{}: states[{i}]: qpos has {} values and qvel {}, the model needs nq = {} and nv = {}",
                args.states.display(),
                s.qpos.len(),
                s.qvel.len(),
                model.nq,
                model.nv
            );
        }
        piper_oracle::evaluate(&model, &mut data, &s.qpos, &s.qvel)
            .with_context(|| format!("{}: states[{i}]", args.states.display()))?;
        let m = &data.mass_matrix;
        results.push(Evaluation {
            M: (0..model.nv)
                .map(|r| m.row(r).iter().copied().collect())
                .collect(),
            qfrc_bias: data.qfrc_bias.as_slice().to_vec(),
            gravity: data.qfrc_gravity.as_slice().to_vec(),
            qfrc_passive: data.qfrc_passive.as_slice().to_vec(),
        });
    }
    let out = Output {
        nq: model.nq,
        nv: model.nv,
        dof_names: model.dof_names(),
        results,
    };
    let stdout = std::io::stdout();
    let mut lock = stdout.lock();
    serde_json::to_writer(&mut lock, &out)?;
    writeln!(lock)?;
    Ok(())
}
