//! `piper bench updates`: gradient updates per second of the learner at the
//! sizes the learner issue names, beside `bench/sb3_update_speed.py` (same
//! networks, batch and input widths). An update here is what the training
//! loop runs: replay sample with HER relabelling and reward recomputation,
//! normalisation, tensor upload, and the algorithm's update. The replay holds
//! 100k random transitions (2 000 episodes) of the task's dimensions.
//!
//! burn's `flex` backend runs matrix products through the `gemm` crate
//! (AVX-512 kernels with the `x86-v4` feature, AVX2 otherwise); those of at
//! least 192³ multiply–adds on `--threads` threads (`learner/src/threads.rs`;
//! the pool is per process, so compare thread counts by alternating runs).

use super::load_average;
use anyhow::{Result, anyhow, bail};
use piper_actor::env::task::TaskId;
use piper_learner::config::{Algo, TrainConfig};
use piper_learner::learner::{EnvDims, Learner};
use piper_learner::physics::PhysicsConfig;
use piper_protocol::transition::Transition;
use rand::{RngExt, SeedableRng};
use serde::Serialize;
use std::time::Instant;

/// Arguments of `piper bench updates`.
#[derive(clap::Args)]
pub struct UpdatesArgs {
    /// Configurations: sac64 (FetchReach, [64,64], batch 256), sac256
    /// ([256,256], batch 256), tqc (FetchPush zoo: [512,512,512], batch 2048,
    /// 2 critics x 25 quantiles), td3_64, tqc_reduced, sac_reduced and
    /// crossq_reduced (the `reduced` presets of TQC, SAC and CrossQ for
    /// `--task`, whole).
    #[arg(long, value_delimiter = ',', default_value = "sac64,sac256,tqc")]
    configs: Vec<String>,
    /// The task whose `reduced` presets the `*_reduced` configurations are:
    /// a task id with an object (FetchPush-v4, FetchSlide-v4,
    /// FetchPickAndPlace-v4: the same observation and action sizes; the
    /// presets differ).
    #[arg(long, default_value = "FetchPush-v4")]
    task: String,
    /// Timed updates per repeat (default: 300, 30 for tqc).
    #[arg(long)]
    updates: Option<usize>,
    /// Repeats.
    #[arg(long, default_value_t = 3)]
    repeats: usize,
    /// JSON lines instead of the table.
    #[arg(long)]
    json: bool,
    /// Also time PIPER (physics penalty + PINN step, default λ and PINN
    /// [384, 384]) on the same configuration, alternating repeats with the
    /// baseline, and report the overhead.
    #[arg(long)]
    physics: bool,
    /// PIPER settings laid over the defaults, as TOML of the `[physics]`
    /// table (e.g. `--physics-set 'pinn_every = 4'`); implies --physics.
    #[arg(long)]
    physics_set: Option<String>,
    /// Threads of the learner's large matrix products.
    #[arg(long, default_value_t = 1)]
    threads: usize,
}

/// The `[physics]` table `set` (TOML; missing keys take their defaults).
fn physics_config(set: Option<&str>) -> Result<PhysicsConfig> {
    let set = set.unwrap_or("");
    toml::from_str(set).map_err(|e| anyhow!("--physics-set '{set}': {e}"))
}

#[derive(Serialize)]
struct Row {
    config: String,
    /// The task of a `*_reduced` configuration's preset (else the task whose sizes it takes).
    task: String,
    physics: bool,
    threads: usize,
    algo: String,
    hidden: Vec<usize>,
    critic_hidden: Vec<usize>,
    batch: usize,
    input_dim: usize,
    ms_per_update: Vec<f64>,
    median_ms: f64,
    /// Process CPU time per update (all threads): with one thread, what
    /// other jobs on a shared machine disturb least.
    cpu_ms_per_update: Vec<f64>,
    median_cpu_ms: f64,
    updates_per_s: f64,
    batch_ms: f64,
    load_before: [f64; 3],
    load_after: [f64; 3],
}

/// The configuration `name` (see [`UpdatesArgs::configs`]), the `*_reduced`
/// ones from `task`'s presets, with its task set.
fn setup(name: &str, task: &str) -> Result<(TrainConfig, EnvDims)> {
    let reach = EnvDims {
        obs_dim: 10,
        action_dim: 4,
        max_episode_steps: 50,
        free_dofs: 7,
    };
    let push = EnvDims {
        obs_dim: 25,
        ..reach
    };
    // The `*_reduced` configurations are `task`'s `reduced` presets as
    // `piper train --preset reduced` runs them (networks, batch, replay,
    // CrossQ's goal-error inputs); the others set widths and batch alone.
    let reduced = |algo: Algo| -> Result<(TrainConfig, EnvDims)> {
        let id: TaskId = task.parse().map_err(|e| anyhow!("--task: {e}"))?;
        if !id.kind.has_object() {
            bail!("--task {task}: the reduced configurations are those of a task with an object");
        }
        let mut cfg = crate::train::preset::resolve(task, algo, "reduced")?;
        cfg.run.algo = algo;
        cfg.run.task = task.into();
        Ok((cfg, push))
    };
    let sized = |algo: Algo, hidden: Vec<usize>, batch: usize, dims: EnvDims| {
        let mut cfg = TrainConfig::default();
        cfg.run.algo = algo;
        cfg.net.actor_hidden = hidden.clone();
        cfg.net.critic_hidden = hidden;
        cfg.off_policy.batch_size = batch;
        cfg.run.task = if dims.obs_dim == reach.obs_dim {
            "FetchReach-v4"
        } else {
            "FetchPush-v4"
        }
        .into();
        (cfg, dims)
    };
    let (mut cfg, dims) = match name {
        "sac64" => sized(Algo::Sac, vec![64, 64], 256, reach),
        "sac256" => sized(Algo::Sac, vec![256, 256], 256, reach),
        "td3_64" => sized(Algo::Td3, vec![64, 64], 256, reach),
        "tqc" => sized(Algo::Tqc, vec![512, 512, 512], 2048, push),
        "tqc_reduced" => reduced(Algo::Tqc)?,
        "sac_reduced" => reduced(Algo::Sac)?,
        "crossq_reduced" => reduced(Algo::Crossq)?,
        other => bail!(
            "unknown config '{other}' (sac64, sac256, td3_64, tqc, tqc_reduced, sac_reduced, crossq_reduced)"
        ),
    };
    cfg.off_policy.learning_starts = 0;
    cfg.off_policy.buffer_size = 200_000;
    Ok((cfg, dims))
}

/// Random transitions of 50-step episodes; `next` keeps counting across
/// calls, so the one transition added per timed update continues the open
/// episode as training would (a new episode every 50 of them).
struct Filler {
    rng: rand_pcg::Pcg64,
    next: u64,
}

impl Filler {
    fn new() -> Filler {
        Filler {
            rng: rand_pcg::Pcg64::seed_from_u64(1),
            next: 0,
        }
    }

    fn fill(&mut self, learner: &mut Learner, dims: EnvDims, n: usize) -> Result<()> {
        for _ in 0..n {
            let i = self.next;
            self.next += 1;
            let rng = &mut self.rng;
            let mut t = Transition::zeroed(dims.obs_dim, dims.action_dim);
            t.episode = i / 50;
            t.step = (i % 50) as u32;
            t.truncated = u8::from(i % 50 == 49);
            for v in t.obs[..dims.obs_dim]
                .iter_mut()
                .chain(&mut t.next_obs[..dims.obs_dim])
            {
                *v = rng.random_range(-1.0..1.0);
            }
            for v in t.action[..dims.action_dim].iter_mut() {
                *v = rng.random_range(-1.0..1.0);
            }
            t.desired_goal = [rng.random(), rng.random(), rng.random()];
            t.next_achieved_goal = [rng.random(), rng.random(), rng.random()];
            t.reward = -1.0;
            learner.ingest(&t)?;
        }
        Ok(())
    }
}

/// CPU time this process has used (ms).
fn cpu_ms() -> f64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `ts` is a valid, writable timespec.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_PROCESS_CPUTIME_ID, &mut ts) };
    if rc != 0 {
        return f64::NAN;
    }
    ts.tv_sec as f64 * 1e3 + ts.tv_nsec as f64 * 1e-6
}

fn median(v: &[f64]) -> f64 {
    let mut sorted = v.to_vec();
    sorted.sort_by(f64::total_cmp);
    sorted[sorted.len() / 2]
}

fn sparse(a: &[[f64; 3]], d: &[[f64; 3]], out: &mut [f32]) {
    piper_actor::env::reward::compute_reward(
        a,
        d,
        piper_actor::env::task::RewardType::Sparse,
        0.05,
        out,
    );
}

/// Runs `piper bench updates`.
pub fn run(a: &UpdatesArgs) -> Result<()> {
    let threads = piper_learner::threads::init(a.threads);
    if !a.json {
        println!(
            "piper bench updates: ms per update (replay sample + HER + upload + update), {threads} thread(s), *_reduced: {}",
            a.task
        );
        println!(
            "{:<12} {:>22} {:>6} {:>10} {:>8} {:>10} {:>9} {:>10}",
            "config", "hidden", "batch", "median ms", "cpu ms", "updates/s", "batch ms", "load"
        );
    }
    let physics = physics_config(a.physics_set.as_deref())?;
    for name in &a.configs {
        let (mut cfg, dims) = setup(name, &a.task)?;
        cfg.physics = physics.clone();
        let variants: Vec<bool> = if a.physics || a.physics_set.is_some() {
            vec![false, true]
        } else {
            vec![false]
        };
        let mut learners = Vec::new();
        for &phys in &variants {
            let mut c = cfg.clone();
            c.physics.enabled = phys;
            let mut l = Learner::new(&c, dims, Box::new(sparse))?;
            let mut filler = Filler::new();
            filler.fill(&mut l, dims, 100_000)?;
            learners.push((phys, l, filler, Vec::new(), Vec::new()));
        }
        let per = a
            .updates
            .unwrap_or(if cfg.run.algo == Algo::Tqc { 30 } else { 300 });
        let load_before = load_average();
        for (_, l, filler, _, _) in learners.iter_mut() {
            for _ in 0..per.div_ceil(10).max(3) {
                l.train(1);
                filler.fill(l, dims, 1)?;
            }
        }
        // Alternate the variants repeat by repeat (same machine load).
        for _ in 0..a.repeats.max(1) {
            for (_, l, filler, ms, cpu) in learners.iter_mut() {
                let t0 = Instant::now();
                let c0 = cpu_ms();
                for _ in 0..per {
                    l.train(1);
                    // One more transition makes the next update due (UTD 1).
                    filler.fill(l, dims, 1)?;
                }
                ms.push(t0.elapsed().as_secs_f64() * 1e3 / per as f64);
                cpu.push((cpu_ms() - c0) / per as f64);
            }
        }
        let load_after = load_average();
        let mut base = None;
        for (phys, l, _, ms, cpu) in learners.iter_mut() {
            let t0 = Instant::now();
            for _ in 0..per {
                let b = l.draw_batch();
                std::hint::black_box(&b);
            }
            let batch_ms = t0.elapsed().as_secs_f64() * 1e3 / per as f64;
            let (median, median_cpu) = (median(ms), median(cpu));
            let overhead = base.map(|(b, bc): (f64, f64)| {
                (100.0 * (median - b) / b, 100.0 * (median_cpu - bc) / bc)
            });
            if !*phys {
                base = Some((median, median_cpu));
            }
            let row = Row {
                config: name.clone(),
                task: cfg.run.task.clone(),
                physics: *phys,
                threads,
                algo: cfg.run.algo.to_string(),
                hidden: cfg.net.actor_hidden.clone(),
                critic_hidden: cfg.net.critic_hidden.clone(),
                batch: cfg.off_policy.batch_size,
                input_dim: piper_protocol::policy::input_dim(dims.obs_dim, cfg.net.goal_error),
                ms_per_update: ms.clone(),
                median_ms: median,
                cpu_ms_per_update: cpu.clone(),
                median_cpu_ms: median_cpu,
                updates_per_s: 1e3 / median,
                batch_ms,
                load_before,
                load_after,
            };
            if a.json {
                println!("{}", serde_json::to_string(&row)?);
            } else {
                println!(
                    "{:<12} {:>22} {:>6} {:>10.2} {:>8.2} {:>10.1} {:>9.3} {:>4.1}->{:<4.1} {}",
                    format!("{}{}", row.config, if *phys { "+piper" } else { "" }),
                    if row.hidden == row.critic_hidden {
                        format!("{:?}", row.hidden)
                    } else {
                        format!("{:?}/{:?}", row.hidden, row.critic_hidden)
                    },
                    row.batch,
                    row.median_ms,
                    row.median_cpu_ms,
                    row.updates_per_s,
                    row.batch_ms,
                    row.load_before[0],
                    row.load_after[0],
                    overhead
                        .map(|(o, oc)| format!("overhead {o:+.1} % wall, {oc:+.1} % cpu"))
                        .unwrap_or_default()
                );
            }
        }
    }
    Ok(())
}
