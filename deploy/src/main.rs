//! `piper`: the one user-facing command of PIPER.

mod act_cmd;
mod bench;
mod distributed;
mod env_cmd;
mod eval_cmd;
mod oracle_cmd;
mod plot_cmd;
mod process;
mod reproduce;
mod train;
mod view;

use clap::{Parser, Subcommand};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};

/// Whether this process logs JSON lines (`--log-json`); the launcher passes
/// the flag on to the processes it starts.
static LOG_JSON: AtomicBool = AtomicBool::new(false);

/// Whether `--log-json` was given.
pub fn log_json() -> bool {
    LOG_JSON.load(Ordering::Relaxed)
}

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
    /// Evaluate a trained run's policy deterministically (success, final
    /// distance, smoothness, jerk, energy); `--record` writes the episodes
    /// for `piper view`.
    Eval(eval_cmd::Args),
    /// Serve a trained run's policy as JSON lines on stdin/stdout
    /// (observation dict in, deterministic action out), to drive another
    /// simulator of the task.
    Act(act_cmd::Args),
    /// Write a self-contained HTML page playing a `piper eval --record` file.
    View(view::Args),
    /// The paper's Tables 2 and 3: run the matrix of seeds, variants and
    /// tasks (resumable), then write report.md, results.json and plots.
    Reproduce(reproduce::Args),
    /// Plot evaluation success against env steps from `metrics.csv` files
    /// (mean ± 1 std per labelled group; SVG and PNG).
    Plot(plot_cmd::Args),
    /// Benchmarks (environment steps/s, IPC transport).
    Bench(bench::Args),
    /// The learner process of a distributed run (`piper train` starts it;
    /// or start it by hand, see `piper train --prepare`).
    Learner(distributed::learner::LearnerArgs),
    /// An actor process of a distributed run (`piper train` starts them;
    /// or start them by hand, see `piper train --prepare`).
    Actor(distributed::actor::ActorArgs),
    /// Carry a run's records between hosts over zenoh: one relay on the
    /// learner's host (`--side learner`), one on each actor host.
    Relay(distributed::relay::RelayArgs),
}

/// mimalloc: the learner's many small tensor allocations are cheaper than
/// with glibc's malloc (`deploy/Cargo.toml`).
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn main() -> ExitCode {
    if let Some(missing) = missing_cpu_features() {
        eprintln!(
            "piper: error: this build targets x86-64-v3 (.cargo/config.toml) and the CPU lacks {missing}; \
             rebuild with RUSTFLAGS=\"-C target-cpu=x86-64\""
        );
        return ExitCode::FAILURE;
    }
    let cli = Cli::parse();
    LOG_JSON.store(cli.log_json, Ordering::Relaxed);
    init_logging(cli.log_json);
    let result = match cli.command {
        Command::Oracle(args) => oracle_cmd::run(&args),
        Command::Env(args) => env_cmd::run(&args),
        Command::Bench(args) => bench::run(&args),
        Command::Train(args) => train::run(&args),
        Command::Eval(args) => eval_cmd::run(&args),
        Command::Act(args) => act_cmd::run(&args),
        Command::View(args) => view::run(&args),
        Command::Plot(args) => plot_cmd::run(&args),
        Command::Reproduce(args) => reproduce::run(&args),
        Command::Learner(args) => distributed::learner::run(&args),
        Command::Actor(args) => distributed::actor::run(&args),
        Command::Relay(args) => distributed::relay::run(&args),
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

/// The x86-64-v3 features this build was compiled to use (`.cargo/config.toml`)
/// that the CPU does not have, if any.
fn missing_cpu_features() -> Option<String> {
    #[cfg(target_arch = "x86_64")]
    {
        // (name, compiled in, present)
        let features = [
            (
                "AVX2",
                cfg!(target_feature = "avx2"),
                std::arch::is_x86_feature_detected!("avx2"),
            ),
            (
                "FMA",
                cfg!(target_feature = "fma"),
                std::arch::is_x86_feature_detected!("fma"),
            ),
            (
                "BMI2",
                cfg!(target_feature = "bmi2"),
                std::arch::is_x86_feature_detected!("bmi2"),
            ),
        ];
        let missing: Vec<&str> = features
            .iter()
            .filter(|(_, built, present)| *built && !*present)
            .map(|(name, ..)| *name)
            .collect();
        if !missing.is_empty() {
            return Some(missing.join(", "));
        }
    }
    None
}
