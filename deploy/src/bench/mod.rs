//! `piper bench`: the benchmarks, one module each — `env` (environment
//! steps/s), `updates` (learner updates/s), `learn` (learning curves over
//! seeds), `ipc` (the iceoryx2 transport), `system` (the whole system).

mod env;
mod ipc;
mod learn;
mod system;
mod updates;

use anyhow::Result;

/// Arguments of `piper bench`.
#[derive(clap::Args)]
pub struct Args {
    #[command(subcommand)]
    what: What,
}

#[derive(clap::Subcommand)]
enum What {
    /// Env steps/s per core, random actions, reset every 50 steps.
    Env(env::EnvArgs),
    /// Learner gradient updates/s (SAC, TD3, TQC at the sizes).
    Updates(updates::UpdatesArgs),
    /// Learning curves: `piper train` over several seeds, steps to 95 %.
    Learn(learn::LearnArgs),
    /// iceoryx2 transport: transitions/s (1 -> 1, P -> 1) and weights broadcast latency.
    Ipc(ipc::IpcArgs),
    /// Whole system: env steps/s in-process and with 1, 2, 4 actor processes; learner idle fraction.
    System(system::SystemArgs),
}

/// The 1-, 5- and 15-minute load averages (zeros where /proc is absent).
pub fn load_average() -> [f64; 3] {
    let text = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    let mut it = text.split_whitespace().map(|t| t.parse().unwrap_or(0.0));
    [
        it.next().unwrap_or(0.0),
        it.next().unwrap_or(0.0),
        it.next().unwrap_or(0.0),
    ]
}

/// Runs `piper bench`.
pub fn run(args: &Args) -> Result<()> {
    match &args.what {
        What::Env(a) => env::run(a),
        What::Ipc(a) => ipc::run(a),
        What::Updates(a) => updates::run(a),
        What::Learn(a) => learn::run(a),
        What::System(a) => system::run(a),
    }
}
