//! `piper`: the one user-facing command of PIPER.

mod bench_cmd;
mod bench_ipc;
mod bench_learn;
mod bench_updates;
mod env_cmd;
mod oracle_cmd;
mod train;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// PIPER — physics-informed reinforcement learning for robot manipulation.
#[derive(Parser)]
#[command(name = "piper", version, about)]
struct Cli {
    /// Logs as JSON lines (default: human-readable).
    #[arg(long, global = true)]
    log_json: bool,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Evaluate the dynamics oracle (M, bias, gravity, passive forces) of a
    /// MuJoCo MJCF or URDF model at given states; JSON in, JSON out on stdout.
    Oracle(oracle_cmd::Args),
    /// Serve one Fetch environment as JSON lines on stdin/stdout.
    Env(env_cmd::Args),
    /// Train an agent (writes config.toml, metrics.csv, summary.json and
    /// checkpoints into the run directory).
    Train(train::Args),
    /// Benchmarks (environment steps/s, IPC transport).
    Bench(bench_cmd::Args),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    init_logging(cli.log_json);
    let result = match cli.command {
        Command::Oracle(args) => oracle_cmd::run(&args),
        Command::Env(args) => env_cmd::run(&args),
        Command::Bench(args) => bench_cmd::run(&args),
        Command::Train(args) => train::run(&args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("piper: error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

/// tracing to stderr; `RUST_LOG` filters (default `info`).
fn init_logging(json: bool) {
    use tracing_subscriber::EnvFilter;
    let filter = EnvFilter::try_from_default_env().unwrap_or_else(|_| EnvFilter::new("info"));
    let builder = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_ansi(std::io::IsTerminal::is_terminal(&std::io::stderr()))
        .with_writer(std::io::stderr);
    if json {
        builder.json().init();
    } else {
        builder.compact().init();
    }
}
