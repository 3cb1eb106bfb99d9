//! The learner's threads. burn's flex backend runs a matrix product of at
//! least 192³ multiply–adds on rayon's global pool and smaller ones on the
//! calling thread (a batch of small products, such as the stacked critics',
//! from 128³ in all), so the zoo TQC's [512]³ critics at batch 2048 and
//! [256, 256] at batch 256 spread over the pool. With a pool of one thread
//! the vendored flex runs every product on the calling thread (handing it
//! to the pool's one worker cost a thread switch per product: the SAC
//! [64, 64] update went 1.02 → 0.66 ms, `vendor/README.md`). The pool is
//! sized once per process, before the first update, from `net.threads`.

use crate::config::{Algo, TrainConfig};

/// The product size (multiply–adds) from which flex runs a matrix product
/// on the pool (burn-flex 0.22's `PARALLEL_THRESHOLD`).
pub const PARALLEL_PRODUCT: usize = 192 * 192 * 192;

/// The largest layer product of an update of `cfg`: rows × width² over the
/// policy, critic and (with PIPER) PINN layers.
pub fn largest_product(cfg: &TrainConfig) -> usize {
    let rows = if cfg.run.algo == Algo::Ppo {
        cfg.ppo.batch_size
    } else {
        cfg.off_policy.batch_size
    };
    let widest = |h: &[usize]| h.iter().copied().max().unwrap_or(0);
    let nets = widest(&cfg.net.actor_hidden).max(widest(&cfg.net.critic_hidden));
    let mut largest = rows * nets * nets;
    if cfg.physics.enabled {
        let p = widest(&cfg.physics.pinn_hidden);
        largest = largest.max(rows.min(cfg.physics.batch_rows) * p * p);
    }
    largest
}

/// The threads the learner's matrix products may use: `cfg.net.threads`
/// when it is non-zero. Else one when no product of an update reaches
/// [`PARALLEL_PRODUCT`] (a second thread would only add rayon's overhead to
/// the batched small products: SAC [64, 64] at batch 256 measured 3–10 %
/// slower with two); otherwise every core of the machine, whatever the
/// number of actor processes on it. An update that large makes the learner
/// the bottleneck, and actors paced by it wait most of the time: FetchPush
/// SAC [256, 256] at batch 256, one update per transition, ran 1.25–1.4×
/// faster with two threads than with one on 2 cores with one *and* with two
/// actor processes (`piper bench system --threads 1,2`, README "Learner
/// threads"). Taking the cores less the actors, as this did before, kept
/// the learner on one.
pub fn resolve(cfg: &TrainConfig) -> usize {
    if cfg.net.threads > 0 {
        return cfg.net.threads;
    }
    if largest_product(cfg) < PARALLEL_PRODUCT {
        return 1;
    }
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// Sizes rayon's global pool to `threads` and returns the size in use: the
/// first call in a process decides (a later call, or a pool something else
/// already started, keeps the existing size).
pub fn init(threads: usize) -> usize {
    // An error only means the pool exists already.
    let _ = rayon::ThreadPoolBuilder::new()
        .num_threads(threads.max(1))
        .thread_name(|i| format!("learner-gemm-{i}"))
        .build_global();
    rayon::current_num_threads()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cfg(hidden: usize, batch: usize, threads: usize) -> TrainConfig {
        let mut c = TrainConfig::default();
        c.net.actor_hidden = vec![hidden, hidden];
        c.net.critic_hidden = vec![hidden, hidden];
        c.off_policy.batch_size = batch;
        c.net.threads = threads;
        c
    }

    #[test]
    fn an_explicit_count_wins_and_small_networks_stay_serial() {
        let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
        assert_eq!(resolve(&cfg(64, 256, 3)), 3);
        assert_eq!(resolve(&cfg(64, 256, 0)), 1);
        assert_eq!(resolve(&cfg(128, 256, 0)), 1, "128² × 256 < 192³");
        assert_eq!(resolve(&cfg(256, 256, 0)), cores);
        assert_eq!(resolve(&cfg(512, 2048, 0)), cores);
        // The paper-sized PINN makes a [64, 64] SAC update large.
        let mut piper = cfg(64, 256, 0);
        piper.physics.enabled = true;
        assert_eq!(largest_product(&piper), 256 * 384 * 384);
        assert_eq!(resolve(&piper), cores);
    }
}
