//! `piper`: the one user-facing command of PIPER.

mod bench_cmd;
mod env_cmd;
mod oracle_cmd;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// PIPER — physics-informed reinforcement learning for robot manipulation.
#[derive(Parser)]
#[command(name = "piper", version, about)]
struct Cli {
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
    /// Benchmarks (environment steps/s).
    Bench(bench_cmd::Args),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Oracle(args) => oracle_cmd::run(&args),
        Command::Env(args) => env_cmd::run(&args),
        Command::Bench(args) => bench_cmd::run(&args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("piper: error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
