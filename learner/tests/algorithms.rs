//! Loss pieces of each algorithm against hand computations, and whole
//! learner behaviour: finite updates, exact checkpoint round trips.

use burn::prelude::*;
use piper_learner::algo::entropy::{Entropy, target_entropy};
use piper_learner::algo::scalar;
use piper_learner::algo::tqc::{quantile_huber_loss, truncated_pool};
use piper_learner::config::{Algo, TrainConfig};
use piper_learner::device::{ComputeDevice, GPU_BUILT};
use piper_learner::learner::{EnvDims, Learner};
use piper_learner::nets::policy::PolicyNet;
use piper_protocol::policy::{PolicyKind, PolicySpec};
use piper_protocol::transition::Transition;

fn host<const D: usize>(t: Tensor<D>) -> Vec<f32> {
    t.into_data().iter::<f32>().collect()
}

fn mat(rows: usize, cols: usize, v: Vec<f32>) -> Tensor<2> {
    Tensor::<2>::from_data(TensorData::new(v, [rows, cols]), &Device::flex())
}

#[test]
fn tqc_truncation_keeps_the_smallest_pooled_quantiles() {
    // Two critics, M = 4, d = 1: pool 8, keep the 6 smallest, sorted.
    let q1 = mat(1, 4, vec![4.0, 0.0, 7.0, 2.0]);
    let q2 = mat(1, 4, vec![1.0, 9.0, 3.0, 5.0]);
    let kept = host(truncated_pool(Tensor::cat(vec![q1, q2], 1), 2, 1));
    assert_eq!(kept, vec![0.0, 1.0, 2.0, 3.0, 4.0, 5.0]);
}

#[test]
fn quantile_huber_loss_matches_a_host_reference() {
    let (b, m, t) = (2, 3, 4);
    let cur: Vec<f32> = (0..b * m).map(|i| (i as f32 * 0.7).sin() * 2.0).collect();
    let tgt: Vec<f32> = (0..b * t).map(|i| (i as f32 * 1.3).cos() * 1.5).collect();
    let got = scalar(quantile_huber_loss(
        mat(b, m, cur.clone()).unsqueeze(),
        mat(b, t, tgt.clone()),
    ));
    let mut want = 0.0f64;
    for bi in 0..b {
        for j in 0..m {
            let tau = (j as f64 + 0.5) / m as f64;
            for i in 0..t {
                let u = f64::from(tgt[bi * t + i] - cur[bi * m + j]);
                let rho = if u.abs() <= 1.0 {
                    0.5 * u * u
                } else {
                    u.abs() - 0.5
                };
                want += (tau - f64::from(u8::from(u < 0.0))).abs() * rho;
            }
        }
    }
    want /= (b * m * t) as f64;
    assert!((f64::from(got) - want).abs() < 1e-6, "{got} vs {want}");
}

#[test]
fn sac_entropy_target_and_temperature_direction() {
    assert_eq!(target_entropy(None, 4), -4.0);
    assert_eq!(target_entropy(Some(-2.5), 4), -2.5);
    let ad = Device::flex().autodiff();
    let logp = |v: f32| mat(3, 1, vec![v; 3]);
    // H̄ = −4. Entropy estimate −log π = 0 is above it: α must shrink
    // (∂J/∂log α = −(log π + H̄) = 4 > 0), by Adam's first step ≈ lr.
    let mut e = Entropy::new(1.0, Some(-4.0), 1e-2, &ad);
    e.update(logp(0.0));
    assert!((e.alpha().ln() + 1e-2).abs() < 1e-4, "α {}", e.alpha());
    // Entropy −10 is below the target: α must grow.
    let mut e = Entropy::new(1.0, Some(-4.0), 1e-2, &ad);
    e.update(logp(10.0));
    assert!((e.alpha().ln() - 1e-2).abs() < 1e-4, "α {}", e.alpha());
    // Fixed α does not move.
    let mut e = Entropy::new(0.2, None, 1e-2, &ad);
    assert_eq!(e.update(logp(0.0)), 0.0);
    assert!((e.alpha() - 0.2).abs() < 1e-7);
}

#[test]
fn squashed_gaussian_log_prob_matches_the_change_of_variables() {
    let d = Device::flex();
    let spec = PolicySpec {
        kind: PolicyKind::SquashedGaussian,
        input_dim: 3,
        goal_error: false,
        hidden: vec![8],
        action_dim: 2,
        obs_clip: 10.0,
    };
    let net = piper_learner::nets::seeded_init(&d, 3, || {
        let net = PolicyNet::new(&spec, 0.0, &d);
        piper_learner::nets::params::flat_params(&net);
        net
    });
    let x = mat(2, 3, vec![0.1, -0.4, 0.3, 1.0, 0.5, -0.2]);
    let eps = mat(2, 2, vec![0.3, -1.2, 0.8, 0.05]);
    let out = host(net.mlp.forward(x.clone()));
    let (a, logp) = net.sample_squashed(x, eps);
    let (a, logp) = (host(a), host(logp));
    let e = [0.3f64, -1.2, 0.8, 0.05];
    for r in 0..2 {
        let mut want = 0.0f64;
        for k in 0..2 {
            let mu = f64::from(out[r * 4 + k]);
            let ls = f64::from(out[r * 4 + 2 + k]).clamp(-20.0, 2.0);
            let u = mu + ls.exp() * e[r * 2 + k];
            assert!((f64::from(a[r * 2 + k]) - u.tanh()).abs() < 1e-6);
            let log_n = -0.5 * e[r * 2 + k].powi(2) - ls - 0.5 * (2.0 * std::f64::consts::PI).ln();
            want += log_n - (1.0 - u.tanh().powi(2)).ln();
        }
        assert!(
            (f64::from(logp[r]) - want).abs() < 1e-4,
            "{} vs {want}",
            logp[r]
        );
    }
}

/// Synthetic but well-formed episodes of a Reach-sized task.
fn episodes(n: usize, actor: u32) -> Vec<Transition> {
    let mut out = Vec::new();
    for ep in 0..n {
        for t in 0..50 {
            let mut tr = Transition::zeroed(10, 4);
            tr.actor = actor;
            tr.episode = ep as u64;
            tr.step = t as u32;
            tr.truncated = u8::from(t == 49);
            let s = (ep * 50 + t) as f32;
            for (k, v) in tr.obs[..10].iter_mut().enumerate() {
                *v = (s * 0.01 + k as f32).sin();
            }
            for (k, v) in tr.next_obs[..10].iter_mut().enumerate() {
                *v = ((s + 1.0) * 0.01 + k as f32).sin();
            }
            tr.next_achieved_goal = [tr.next_obs[0], tr.next_obs[1], tr.next_obs[2]];
            tr.desired_goal = [0.5, 0.1, -0.2];
            for (k, v) in tr.action[..4].iter_mut().enumerate() {
                *v = ((s + k as f32) * 0.37).sin();
            }
            tr.reward = -1.0;
            out.push(tr);
        }
    }
    out
}

fn sparse(a: &[[f64; 3]], d: &[[f64; 3]], out: &mut [f32]) {
    for ((a, d), o) in a.iter().zip(d).zip(out) {
        let dist = ((a[0] - d[0]).powi(2) + (a[1] - d[1]).powi(2) + (a[2] - d[2]).powi(2)).sqrt();
        *o = -f32::from(u8::from(dist > 0.05));
    }
}

fn learner(algo: Algo) -> Learner {
    learner_on(algo, ComputeDevice::Cpu)
}

fn learner_on(algo: Algo, device: ComputeDevice) -> Learner {
    learner_with(algo, device, 1, None)
}

/// The test learner; `crossq_quantiles` > 1 gives CrossQ TQC's critics,
/// `crossq_renorm = Some(w)` batch renormalisation after w critic updates.
fn learner_with(
    algo: Algo,
    device: ComputeDevice,
    crossq_quantiles: usize,
    crossq_renorm: Option<u64>,
) -> Learner {
    let mut cfg = TrainConfig::default();
    cfg.crossq.n_quantiles = crossq_quantiles;
    cfg.crossq.batch_renorm = crossq_renorm.is_some();
    cfg.crossq.renorm_warmup = crossq_renorm.unwrap_or_default();
    cfg.net.device = device;
    cfg.run.algo = algo;
    cfg.run.seed = 11;
    cfg.off_policy.learning_starts = 100;
    cfg.off_policy.batch_size = 32;
    cfg.net.actor_hidden = vec![16, 16];
    cfg.net.critic_hidden = vec![16, 16];
    cfg.tqc.n_quantiles = 5;
    cfg.ppo.n_steps = 100;
    cfg.ppo.batch_size = 25;
    cfg.ppo.n_epochs = 2;
    let dims = EnvDims {
        obs_dim: 10,
        action_dim: 4,
        max_episode_steps: 50,
        free_dofs: 7,
    };
    Learner::new(&cfg, dims, Box::new(sparse)).expect("a CPU learner")
}

#[test]
fn every_algorithm_updates_finitely_and_resumes_exactly() {
    // Every algorithm, CrossQ with TQC's quantile critics, and CrossQ with
    // batch renormalisation from its 50th critic update (before the
    // checkpoint, about 100 updates in).
    let cases = Algo::ALL
        .iter()
        .map(|&a| (a, 1, None))
        .chain([(Algo::Crossq, 5, None), (Algo::Crossq, 1, Some(50))]);
    for (algo, quantiles, renorm) in cases {
        let learner = |algo| learner_with(algo, ComputeDevice::Cpu, quantiles, renorm);
        let mut l = learner(algo);
        let w0 = l.policy_weights();
        for t in episodes(4, 0) {
            l.ingest(&t).expect("valid");
        }
        assert!(l.updates_due() > 0, "{algo}: updates due");
        l.train(u64::MAX).expect("trained");
        let w1 = l.policy_weights();
        assert_ne!(w0, w1, "{algo}: the policy moved");
        assert!(w1.iter().all(|v| v.is_finite()), "{algo}: finite");

        // Checkpoint, continue both copies by the same data: bit-identical.
        let dir = std::env::temp_dir().join(format!(
            "piper-ckpt-{algo}-{quantiles}-{}-{}",
            renorm.is_some(),
            std::process::id()
        ));
        l.save(&dir).expect("save");
        let mut back = learner(algo);
        back.load(&dir).expect("load");
        assert_eq!(
            back.policy_weights(),
            l.policy_weights(),
            "{algo}: restored"
        );
        assert_eq!(back.counters(), l.counters());
        // PPO only trains on its current version.
        let version = l.policy_version();
        let more: Vec<Transition> = episodes(2, 1)
            .into_iter()
            .map(|mut t| {
                t.policy_version = version;
                t
            })
            .collect();
        for t in &more {
            l.ingest(t).expect("valid");
            back.ingest(t).expect("valid");
        }
        l.train(u64::MAX).expect("trained");
        back.train(u64::MAX).expect("trained");
        assert_eq!(
            back.policy_weights(),
            l.policy_weights(),
            "{algo}: same next update"
        );
        let _ = std::fs::remove_dir_all(&dir);
    }
}

/// `crossq.batch_renorm` changes CrossQ's updates once `renorm_warmup`
/// critic updates are done, and not before.
#[test]
fn crossq_batch_renormalisation_starts_after_its_warmup() {
    let trained = |renorm: Option<u64>| {
        let mut l = learner_with(Algo::Crossq, ComputeDevice::Cpu, 1, renorm);
        for t in episodes(4, 0) {
            l.ingest(&t).expect("valid");
        }
        l.train(u64::MAX).expect("trained");
        l.policy_weights()
    };
    let plain = trained(None);
    assert_eq!(
        trained(Some(1_000_000)),
        plain,
        "renormalisation before its warmup"
    );
    assert_ne!(trained(Some(50)), plain, "renormalisation after 50 updates");
}

/// The learner on burn's wgpu backend (a build with `--features gpu`)
/// continues a CPU checkpoint like the CPU does, up to float
/// reassociation. Where the build has no GPU backend or the machine no
/// adapter it says so and checks nothing.
#[test]
fn the_gpu_backend_continues_a_cpu_checkpoint_alike() {
    if !GPU_BUILT {
        eprintln!("skipped: built without `--features gpu`");
        return;
    }
    if let Err(e) = piper_learner::device::open(ComputeDevice::Gpu) {
        eprintln!("skipped: {e}");
        return;
    }
    for algo in Algo::ALL {
        let mut cpu = learner(algo);
        for t in episodes(4, 0) {
            cpu.ingest(&t).expect("valid");
        }
        cpu.train(u64::MAX).expect("trained");
        let dir = std::env::temp_dir().join(format!("piper-gpu-{algo}-{}", std::process::id()));
        cpu.save(&dir).expect("save");
        let mut gpu = learner_on(algo, ComputeDevice::Gpu);
        gpu.load(&dir).expect("a CPU checkpoint loads on the GPU");
        let w0 = cpu.policy_weights();
        assert_eq!(gpu.policy_weights(), w0, "{algo}: loaded exactly");
        let version = cpu.policy_version();
        for t in episodes(2, 1) {
            let t = Transition {
                policy_version: version,
                ..t
            };
            cpu.ingest(&t).expect("valid");
            gpu.ingest(&t).expect("valid");
        }
        cpu.train(u64::MAX).expect("trained");
        gpu.train(u64::MAX).expect("trained on the GPU");
        let (wc, wg) = (cpu.policy_weights(), gpu.policy_weights());
        // The network's parameters follow the normaliser's mean and scale.
        let skip = 2 * (10 + piper_protocol::transition::GOAL);
        let (wc, wg, w0) = (&wc[skip..], &wg[skip..], &w0[skip..]);
        let n = wc.len() as f32;
        let moved = wc.iter().zip(w0).map(|(a, b)| (a - b).abs()).sum::<f32>() / n;
        let apart = wc.iter().zip(wg).map(|(a, b)| (a - b).abs()).sum::<f32>() / n;
        let worst = wc
            .iter()
            .zip(wg)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f32::max);
        eprintln!("{algo}: moved {moved:.3e}, CPU-GPU mean {apart:.3e}, worst {worst:.3e}");
        assert!(
            wg.iter().all(|v| v.is_finite()),
            "{algo}: finite on the GPU"
        );
        assert!(
            apart < 0.01 * moved && worst < 0.01,
            "{algo}: the GPU update differs: mean {apart} (moved {moved}), worst {worst}"
        );
        let _ = std::fs::remove_dir_all(&dir);
    }
}

#[test]
fn bad_transitions_are_rejected_counted_and_never_stored() {
    let mut l = learner(Algo::Sac);
    let mut eps = episodes(1, 0);
    eps[3].obs[2] = f32::NAN;
    eps[5].action_dim = 7;
    let mut rejected = 0;
    for t in &eps {
        if l.ingest(t).is_err() {
            rejected += 1;
        }
    }
    assert_eq!(rejected, 2);
    let c = l.counters();
    assert_eq!(
        (c.rejected_nonfinite, c.rejected_layout, c.transitions),
        (1, 1, 48)
    );
    // Nothing non-finite reached the normaliser.
    assert!(l.policy_weights().iter().all(|v| v.is_finite()));
}

/// DDPG+HER's action penalty `c · E[‖a‖²]/dim(A)` pulls TD3's and
/// CrossQ's actions toward 0: after the same updates on the same data, a
/// large c leaves smaller (deterministic) actions than c = 0.
#[test]
fn action_l2_shrinks_the_actions_of_td3_and_crossq() {
    let mean_square = |algo: Algo, c: f32| -> f64 {
        let mut cfg = TrainConfig::default();
        cfg.run.algo = algo;
        cfg.run.seed = 11;
        cfg.off_policy.learning_starts = 100;
        cfg.off_policy.batch_size = 32;
        cfg.net.actor_hidden = vec![16, 16];
        cfg.net.critic_hidden = vec![16, 16];
        cfg.td3.action_l2 = c;
        cfg.crossq.action_l2 = c;
        // an actor step per update, as many as TD3's test takes
        cfg.crossq.policy_delay = 1;
        let dims = EnvDims {
            obs_dim: 10,
            action_dim: 4,
            max_episode_steps: 50,
            free_dofs: 7,
        };
        let mut l = Learner::new(&cfg, dims, Box::new(sparse)).expect("a CPU learner");
        let data = episodes(32, 0);
        for t in &data {
            l.ingest(t).expect("valid");
        }
        l.train(u64::MAX).expect("trained");
        let mut policy = piper_protocol::policy::Policy::new(l.policy_spec(), l.policy_weights())
            .expect("policy");
        let norm = l.input_norm();
        let (mut x, mut xn, mut a) = (Vec::new(), vec![0.0; 13], [0.0f32; 4]);
        let mut sum = 0.0;
        for t in &data {
            piper_protocol::policy::policy_input(
                &t.obs[..10],
                &t.achieved_goal,
                &t.desired_goal,
                false,
                &mut x,
            );
            piper_protocol::policy::normalize_into(&x, &norm.mean, &norm.scale, norm.clip, &mut xn);
            policy.deterministic(&xn, &mut a).expect("act");
            sum += a.iter().map(|v| f64::from(v * v)).sum::<f64>() / 4.0;
        }
        sum / data.len() as f64
    };
    for algo in [Algo::Td3, Algo::Crossq] {
        let (free, penalised) = (mean_square(algo, 0.0), mean_square(algo, 10.0));
        eprintln!("{algo}: E[a²] c = 0 {free}, c = 10 {penalised}");
        assert!(
            penalised < 0.5 * free,
            "{algo}: E[a²]: c = 0 {free}, c = 10 {penalised}"
        );
    }
}
