//! The cost model behind PIPER's default cadence.
//!
//! PIPER adds to an off-policy update a PINN step (forward and backward of
//! Φ on the physics rows, Adam), the physics batch (the rows' M, b, A, c, …
//! as tensors) and the penalty (Φ forward and backward to the action, the
//! residual and task terms). At the FetchReach sizes that is several times
//! the whole SAC [64, 64] update, so by default both run only every k-th
//! update: the smallest k whose modelled cost is at most `cost_share` of the
//! modelled baseline update.
//!
//! The model counts multiply–accumulates and adds fixed overheads (what
//! dominates small networks on the CPU backend): a dense layer's forward
//! pass over `rows` rows costs `rows · in · out` MACs plus
//! [`LAYER_OVERHEAD`] (which also carries the update's per-layer Adam,
//! Polyak and bookkeeping ops), a backward pass twice the forward (once for
//! a backward to the input only). The constants are MAC equivalents fitted
//! to `piper bench updates --physics-set 'pinn_every = 1, penalty_every = 1
//! …'` on a 2-core AMD EPYC (AVX2, about 30 M MAC/ms): per layer pass
//! 26 µs, the residual and task terms 0.7 ms, a physics row 2 µs. The model
//! underestimates TQC's quantile loss, which only makes the cadence
//! sparser. The benchmark, not this model, is the evidence for the cost
//! (README, "Cost"). Being a pure function of the configuration, the
//! cadence is the same on every machine and at every resume.

use super::PhysicsConfig;
use crate::config::{Algo, TrainConfig};

/// Fixed cost of one dense layer's forward pass (matrix product, bias,
/// activation), in MAC equivalents.
pub const LAYER_OVERHEAD: f64 = 800_000.0;
/// Fixed cost of the residual, the task term and their backward pass.
pub const RESIDUAL_OVERHEAD: f64 = 20_000_000.0;
/// Cost of building one physics row (M, b, A, c, … into tensors).
pub const ROW_COST: f64 = 60_000.0;

/// Forward cost of an MLP `widths[0] → … → widths[n]` over `rows` rows.
pub fn mlp_forward(rows: usize, widths: &[usize]) -> f64 {
    widths
        .windows(2)
        .map(|w| rows as f64 * (w[0] * w[1]) as f64 + LAYER_OVERHEAD)
        .sum()
}

/// The widths of a network `input → hidden → output`.
fn widths(input: usize, hidden: &[usize], output: usize) -> Vec<usize> {
    let mut w = Vec::with_capacity(hidden.len() + 2);
    w.push(input);
    w.extend_from_slice(hidden);
    w.push(output);
    w
}

/// Modelled cost of one off-policy baseline update (`input` = observation +
/// goal width). Forward = 1, forward + backward = 3.
pub fn agent_update(cfg: &TrainConfig, input: usize, action: usize) -> f64 {
    let b = cfg.off_policy.batch_size;
    let net = &cfg.net;
    // SAC and TQC actors output mean and log-std; TD3's the action.
    let (actor_out, n_critics, critic_out) = match cfg.run.algo {
        Algo::Sac => (2 * action, cfg.sac.n_critics, 1),
        Algo::Td3 => (action, cfg.td3.n_critics, 1),
        Algo::Tqc => (2 * action, cfg.tqc.n_critics, cfg.tqc.n_quantiles),
        Algo::Ppo => (2 * action, 1, 1),
        Algo::Crossq => (
            2 * action,
            cfg.crossq.n_critics,
            cfg.crossq.n_quantiles.max(1),
        ),
    };
    let actor = mlp_forward(b, &widths(input, &net.actor_hidden, actor_out));
    let critic = mlp_forward(b, &widths(input + action, &net.critic_hidden, critic_out));
    let n = n_critics as f64;
    match cfg.run.algo {
        Algo::Td3 => {
            // critics: train (3) + target (1); actor target (1); every
            // policy_delay updates: actor (3) through the first critic (3)
            let d = cfg.td3.policy_delay.max(1) as f64;
            n * 4.0 * critic + actor + (3.0 * actor + 3.0 * critic) / d
        }
        Algo::Crossq => {
            // next action (1); critics: train on the joint batch (2 · 3);
            // every policy_delay updates: actor (3) through every critic (3)
            let d = cfg.crossq.policy_delay.max(1) as f64;
            n * 6.0 * critic + actor + (3.0 * actor + 3.0 * n * critic) / d
        }
        // actor: loss (3) + next action (1); critics: train (3) + target
        // (1) + the actor loss through every critic (3)
        _ => 4.0 * actor + n * 7.0 * critic,
    }
}

/// Modelled cost of PIPER's parts of one update (PINN step, penalty)
/// over `rows` physics rows; `state` is Φ's state input width.
pub fn physics_parts(
    cfg: &PhysicsConfig,
    rows: usize,
    state: usize,
    action: usize,
    outputs: usize,
) -> (f64, f64) {
    let pinn = mlp_forward(rows, &widths(state + action, &cfg.pinn_hidden, outputs));
    let batch = rows as f64 * ROW_COST;
    // PINN step: forward + backward + the residual in its loss.
    let step = 3.0 * pinn + RESIDUAL_OVERHEAD + batch;
    // Penalty: forward + backward to the input only (Φ's parameters are
    // frozen in it), the residual and task terms.
    let penalty = 2.0 * pinn + RESIDUAL_OVERHEAD + batch;
    (step, penalty)
}

/// The default `(pinn_every, penalty_every)` of an off-policy run with
/// observation width `obs`, `action` actions and `free_dofs` moving joints:
/// the PINN step and the penalty each get 40 % of `cost_share`, and each
/// runs every k-th time with the smallest such k. Explicit values in
/// `cfg.physics` are kept. PPO's penalty joins every minibatch: (1, 1).
pub fn cadence(cfg: &TrainConfig, obs: usize, action: usize, free_dofs: usize) -> (u64, u64) {
    let p = &cfg.physics;
    if cfg.run.algo == Algo::Ppo {
        return (p.pinn_every.unwrap_or(1), p.penalty_every.unwrap_or(1));
    }
    let goal = 3;
    let agent = agent_update(cfg, obs + goal, action);
    let rows = match p.batch_rows {
        0 => cfg.off_policy.batch_size,
        k => k.min(cfg.off_policy.batch_size),
    };
    let object = piper_protocol::fetch::TaskKind::from_task_id(&cfg.run.task)
        .is_some_and(|t| t.has_object());
    let outputs = free_dofs + if object { 3 } else { 0 };
    let (step, penalty) = physics_parts(p, rows, obs + 2 * free_dofs, action, outputs);
    // Per update, TD3 steps its actor every policy_delay updates.
    let actor_share = match cfg.run.algo {
        Algo::Td3 => 1.0 / cfg.td3.policy_delay.max(1) as f64,
        _ => 1.0,
    };
    // Each part gets 40 % of the share; the rest is margin for the model's
    // error (measured: it underestimates PIPER at TQC [256, 256] by ~20 %).
    let budget = 0.4 * f64::from(p.cost_share.max(1e-6)) * agent;
    let every = |cost: f64| (cost / budget).ceil().max(1.0) as u64;
    (
        p.pinn_every.unwrap_or_else(|| every(step)),
        p.penalty_every
            .unwrap_or_else(|| every(penalty * actor_share)),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn reach_sac() -> TrainConfig {
        let mut cfg = TrainConfig::default();
        cfg.run.task = "FetchReach-v4".into();
        cfg.run.algo = Algo::Sac;
        cfg
    }

    #[test]
    fn explicit_cadence_is_kept_and_ppo_penalises_every_minibatch() {
        let mut cfg = reach_sac();
        cfg.physics.pinn_every = Some(3);
        cfg.physics.penalty_every = Some(5);
        assert_eq!(cadence(&cfg, 10, 4, 7), (3, 5));
        cfg.run.algo = Algo::Ppo;
        cfg.physics.pinn_every = None;
        cfg.physics.penalty_every = None;
        assert_eq!(cadence(&cfg, 10, 4, 7), (1, 1));
    }

    #[test]
    fn bigger_agents_afford_denser_physics() {
        let small = reach_sac();
        let mut big = reach_sac();
        big.net.actor_hidden = vec![512, 512, 512];
        big.net.critic_hidden = vec![512, 512, 512];
        big.off_policy.batch_size = 2048;
        let (ps, qs) = cadence(&small, 10, 4, 7);
        let (pb, qb) = cadence(&big, 10, 4, 7);
        assert!(ps > pb && qs > qb, "small {ps},{qs} big {pb},{qb}");
        assert_eq!((pb, qb), (1, 1));
        // A bigger budget share means a denser cadence.
        let mut generous = reach_sac();
        generous.physics.cost_share = 1.0;
        let (pg, qg) = cadence(&generous, 10, 4, 7);
        assert!(pg < ps && qg < qs);
    }
}
