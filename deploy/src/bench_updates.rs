//! `piper bench updates`: gradient updates per second of the learner at the
//! sizes the learner issue names, beside `bench/sb3_update_speed.py` (same
//! networks, batch and input widths). An update here is what the training
//! loop runs: replay sample with HER relabelling and reward recomputation,
//! normalisation, tensor upload, and the algorithm's update. The replay holds
//! 100k random transitions (2 000 episodes) of the task's dimensions.
//!
//! burn's `flex` backend runs matrix products through the `gemm` crate
//! (AVX-512 kernels with the `x86-v4` feature, AVX2 otherwise), one thread.

use crate::bench_cmd::load_average;
use anyhow::{Result, bail};
use piper_learner::config::{AlgoName, TrainConfig};
use piper_learner::learner::{EnvDims, Learner};
use piper_protocol::transition::Transition;
use rand::{RngExt, SeedableRng};
use serde::Serialize;
use std::time::Instant;

/// Arguments of `piper bench updates`.
#[derive(clap::Args)]
pub struct UpdatesArgs {
    /// Configurations: sac64 (FetchReach, [64,64], batch 256), sac256
    /// ([256,256], batch 256), tqc (FetchPush zoo: [512,512,512], batch 2048,
    /// 2 critics x 25 quantiles), td3_64, tqc_reduced (the FetchPush reduced preset).
    #[arg(long, value_delimiter = ',', default_value = "sac64,sac256,tqc")]
    configs: Vec<String>,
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
}

#[derive(Serialize)]
struct Row {
    config: String,
    physics: bool,
    algo: String,
    hidden: Vec<usize>,
    batch: usize,
    input_dim: usize,
    ms_per_update: Vec<f64>,
    median_ms: f64,
    updates_per_s: f64,
    batch_ms: f64,
    load_before: [f64; 3],
    load_after: [f64; 3],
}

fn setup(name: &str) -> Result<(TrainConfig, EnvDims)> {
    let mut cfg = TrainConfig::default();
    let reach = EnvDims {
        obs_dim: 10,
        action_dim: 4,
        max_episode_steps: 50,
    };
    let push = EnvDims {
        obs_dim: 25,
        ..reach
    };
    let (algo, hidden, batch, dims) = match name {
        "sac64" => (AlgoName::Sac, vec![64, 64], 256, reach),
        "sac256" => (AlgoName::Sac, vec![256, 256], 256, reach),
        "td3_64" => (AlgoName::Td3, vec![64, 64], 256, reach),
        "tqc" => (AlgoName::Tqc, vec![512, 512, 512], 2048, push),
        "tqc_reduced" => {
            // Whatever the FetchPush reduced preset says.
            let p = crate::train::preset::resolve("FetchPush-v4", AlgoName::Tqc, "reduced")?;
            (
                AlgoName::Tqc,
                p.net.critic_hidden,
                p.off_policy.batch_size,
                push,
            )
        }
        other => bail!("unknown config '{other}' (sac64, sac256, td3_64, tqc, tqc_reduced)"),
    };
    cfg.run.algo = algo;
    cfg.net.actor_hidden = hidden.clone();
    cfg.net.critic_hidden = hidden;
    cfg.off_policy.batch_size = batch;
    cfg.off_policy.learning_starts = 0;
    cfg.off_policy.buffer_size = 200_000;
    Ok((cfg, dims))
}

fn fill(learner: &mut Learner, dims: EnvDims, n: usize) -> Result<()> {
    let mut rng = rand_pcg::Pcg64::seed_from_u64(1);
    for i in 0..n {
        let mut t = Transition::zeroed(dims.obs_dim, dims.action_dim);
        t.episode = (i / 50) as u64;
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
    if !a.json {
        println!(
            "piper bench updates: ms per update (replay sample + HER + upload + update), 1 thread"
        );
        println!(
            "{:<12} {:>16} {:>6} {:>10} {:>10} {:>9} {:>10}",
            "config", "hidden", "batch", "median ms", "updates/s", "batch ms", "load"
        );
    }
    for name in &a.configs {
        let (cfg, dims) = setup(name)?;
        let variants: Vec<bool> = if a.physics {
            vec![false, true]
        } else {
            vec![false]
        };
        let mut learners = Vec::new();
        for &phys in &variants {
            let mut c = cfg.clone();
            c.physics.enabled = phys;
            c.run.task = if dims.obs_dim == 10 {
                "FetchReach-v4"
            } else {
                "FetchPush-v4"
            }
            .into();
            let mut l = Learner::new(&c, dims, Box::new(sparse));
            if phys {
                l.set_arm_model(crate::train::inproc::arm_model()?);
            }
            fill(&mut l, dims, 100_000)?;
            learners.push((phys, l, Vec::new()));
        }
        let per = a.updates.unwrap_or(if cfg.run.algo == AlgoName::Tqc {
            30
        } else {
            300
        });
        let load_before = load_average();
        for (_, l, _) in learners.iter_mut() {
            for _ in 0..per.div_ceil(10).max(3) {
                l.train(1);
                fill(l, dims, 1)?;
            }
        }
        // Alternate the variants repeat by repeat (same machine load).
        for _ in 0..a.repeats.max(1) {
            for (_, l, ms) in learners.iter_mut() {
                let t0 = Instant::now();
                for _ in 0..per {
                    l.train(1);
                    // One more transition makes the next update due (UTD 1).
                    fill(l, dims, 1)?;
                }
                ms.push(t0.elapsed().as_secs_f64() * 1e3 / per as f64);
            }
        }
        let load_after = load_average();
        let mut base_median = None;
        for (phys, l, ms) in learners.iter_mut() {
            let t0 = Instant::now();
            for _ in 0..per {
                let b = l.draw_batch();
                std::hint::black_box(&b);
            }
            let batch_ms = t0.elapsed().as_secs_f64() * 1e3 / per as f64;
            let mut sorted = ms.clone();
            sorted.sort_by(f64::total_cmp);
            let median = sorted[sorted.len() / 2];
            let overhead = base_median.map(|b: f64| 100.0 * (median - b) / b);
            if !*phys {
                base_median = Some(median);
            }
            let row = Row {
                config: name.clone(),
                physics: *phys,
                algo: cfg.run.algo.to_string(),
                hidden: cfg.net.actor_hidden.clone(),
                batch: cfg.off_policy.batch_size,
                input_dim: dims.obs_dim + 3,
                ms_per_update: ms.clone(),
                median_ms: median,
                updates_per_s: 1e3 / median,
                batch_ms,
                load_before,
                load_after,
            };
            if a.json {
                println!("{}", serde_json::to_string(&row)?);
            } else {
                println!(
                    "{:<12} {:>16} {:>6} {:>10.2} {:>10.1} {:>9.3} {:>4.1}->{:<4.1} {}",
                    format!("{}{}", row.config, if *phys { "+piper" } else { "" }),
                    format!("{:?}", row.hidden),
                    row.batch,
                    row.median_ms,
                    row.updates_per_s,
                    row.batch_ms,
                    row.load_before[0],
                    row.load_after[0],
                    overhead
                        .map(|o| format!("overhead {o:+.1} %"))
                        .unwrap_or_default()
                );
            }
        }
    }
    Ok(())
}
