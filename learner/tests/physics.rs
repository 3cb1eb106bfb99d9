//! PIPER's physics penalty: the gradient check (autodiff vs central finite
//! differences vs the closed form 2 rᵀS⁻¹(M ∂Φ/∂a − A) ∂π/∂θ), the λ = 0
//! identity with the baseline, and finite PINN training.

use burn::optim::GradientsParams;
use burn::prelude::*;
use piper_learner::algo::{ActorPenalty, Losses, scalar};
use piper_learner::batch::Row;
use piper_learner::batch::TensorBatch;
use piper_learner::config::{Algo, TrainConfig};
use piper_learner::learner::{EnvDims, Learner};
use piper_learner::nets::params::flat_params;
use piper_learner::nets::policy::PolicyNet;
use piper_learner::nets::seeded_init;
use piper_learner::physics::data::physics_batch;
use piper_learner::physics::{Physics, PhysicsConfig, ResidualUnits, TaskKind};
use piper_protocol::policy::{PolicyKind, PolicySpec};
use piper_protocol::transition::{DOF, MAX_ACTION, Transition};

const OBS: usize = 10;
const ACT: usize = 4;
const IN: usize = OBS + 3;
/// The PINN's input: observation, q, q̇, action.
const PINN_IN: usize = OBS + 2 * DOF + ACT;

/// Deterministic pseudo-random values in [−1, 1].
fn wave(i: usize, k: f64) -> f64 {
    ((i as f64 + 1.0) * k).sin()
}

/// Transitions with a symmetric positive-definite M and arbitrary b, A, c.
fn records(n: usize) -> Vec<Transition> {
    (0..n)
        .map(|s| {
            let mut t = Transition::zeroed(OBS, ACT);
            for (k, v) in t.obs[..OBS].iter_mut().enumerate() {
                *v = wave(s * 31 + k, 0.7) as f32;
            }
            t.desired_goal = [0.1, -0.2, 0.3];
            for r in 0..DOF {
                for c in 0..DOF {
                    let sym = wave(s + r * c + r + c, 0.3) * 0.1;
                    t.mass[r * DOF + c] = (sym + if r == c { 1.5 } else { 0.0 }) as f32;
                }
                for c in 0..ACT {
                    t.a[r * MAX_ACTION + c] = (5.0 * wave(s * 7 + r * 5 + c, 0.9)) as f32;
                }
                t.bias[r] = (3.0 * wave(s * 3 + r, 1.1)) as f32;
                t.c[r] = wave(s * 11 + r, 0.5) as f32;
                t.q[r] = (0.5 * wave(s * 19 + r, 0.35)) as f32;
                t.qd[r] = wave(s * 13 + r, 0.4) as f32;
                t.qdd_obs[r] = (2.0 * wave(s * 17 + r, 0.6)) as f32;
            }
            t
        })
        .collect()
}

fn batch(ts: &[Transition], d: &Device) -> TensorBatch {
    let mut x = Vec::new();
    for t in ts {
        x.extend_from_slice(&t.obs[..OBS]);
        x.extend_from_slice(&t.desired_goal);
    }
    let b = ts.len();
    let z = |c: usize| Tensor::<2>::zeros([b, c], d);
    TensorBatch {
        x: Tensor::<2>::from_data(TensorData::new(x, [b, IN]), d),
        next_x: z(IN),
        action: z(ACT),
        reward: z(1),
        not_done: z(1),
        len: b,
        physics: Some(physics_batch(
            ts.iter().map(Row::own),
            ACT,
            DOF,
            false,
            false,
            d,
        )),
    }
}

fn linear(flat: &[f32], off: &mut usize, din: usize, dout: usize) -> (Vec<f64>, Vec<f64>) {
    let w: Vec<f64> = flat[*off..*off + din * dout]
        .iter()
        .map(|&v| f64::from(v))
        .collect();
    *off += din * dout;
    let b: Vec<f64> = flat[*off..*off + dout]
        .iter()
        .map(|&v| f64::from(v))
        .collect();
    *off += dout;
    (w, b)
}

/// Host f64 reference of the penalty `λ mean_b(Σⱼ rⱼ²)/n` for a linear
/// deterministic policy `a = tanh(x W + w0)` and a linear PINN
/// `Φ = [x_obs, q, q̇, a] P + p` (targets standardised with μ = 0, σ = 1).
struct Reference {
    pw: Vec<f64>,
    pb: Vec<f64>,
    scale: Vec<f64>,
    lambda: f64,
    ts: Vec<Transition>,
    /// The per-sample divisor: n (scaled units) or 1 (torque units).
    per_sample: f64,
}

impl Reference {
    fn actions(&self, theta: &[f64]) -> Vec<Vec<f64>> {
        let (w, w0) = theta.split_at(IN * ACT);
        self.ts
            .iter()
            .map(|t| {
                let x: Vec<f64> = t.obs[..OBS]
                    .iter()
                    .chain(&t.desired_goal)
                    .map(|&v| f64::from(v))
                    .collect();
                (0..ACT)
                    .map(|j| (w0[j] + (0..IN).map(|i| x[i] * w[i * ACT + j]).sum::<f64>()).tanh())
                    .collect()
            })
            .collect()
    }

    /// Residuals of sample s at action a, and ∂r/∂a (n × A).
    fn residual(&self, s: usize, a: &[f64]) -> (Vec<f64>, Vec<Vec<f64>>) {
        let t = &self.ts[s];
        let inp: Vec<f64> = t.obs[..OBS]
            .iter()
            .chain(&t.q)
            .chain(&t.qd)
            .map(|&v| f64::from(v))
            .chain(a.iter().copied())
            .collect();
        let phi: Vec<f64> = (0..DOF)
            .map(|j| {
                self.pb[j]
                    + (0..PINN_IN)
                        .map(|i| inp[i] * self.pw[i * DOF + j])
                        .sum::<f64>()
            })
            .collect();
        let m = |r: usize, c: usize| f64::from(t.mass[r * DOF + c]);
        let am = |r: usize, c: usize| f64::from(t.a[r * MAX_ACTION + c]);
        let mut r = vec![0.0; DOF];
        let mut dr = vec![vec![0.0; ACT]; DOF];
        for j in 0..DOF {
            let mq: f64 = (0..DOF).map(|k| m(j, k) * phi[k]).sum();
            let tau: f64 = (0..ACT).map(|k| am(j, k) * a[k]).sum::<f64>() + f64::from(t.c[j]);
            r[j] = (mq + f64::from(t.bias[j]) - tau) / self.scale[j];
            for (col, d) in dr[j].iter_mut().enumerate() {
                // ∂Φ_k/∂a_col = P[OBS + 2n + col, k]
                let m_dphi: f64 = (0..DOF)
                    .map(|k| m(j, k) * self.pw[(PINN_IN - ACT + col) * DOF + k])
                    .sum();
                *d = (m_dphi - am(j, col)) / self.scale[j];
            }
        }
        (r, dr)
    }

    fn loss(&self, theta: &[f64]) -> f64 {
        let acts = self.actions(theta);
        let mut l = 0.0;
        for (s, a) in acts.iter().enumerate() {
            let (r, _) = self.residual(s, a);
            l += r.iter().map(|v| v * v).sum::<f64>();
        }
        self.lambda * l / (self.ts.len() as f64 * self.per_sample)
    }

    /// The closed form: ∂L/∂θ = λ/(B n) Σ_s 2 rᵀ (S⁻¹(M ∂Φ/∂a − A)) ∂a/∂θ.
    fn closed_form(&self, theta: &[f64]) -> Vec<f64> {
        let acts = self.actions(theta);
        let mut g = vec![0.0; theta.len()];
        let k = self.lambda / (self.ts.len() as f64 * self.per_sample);
        for (s, a) in acts.iter().enumerate() {
            let (r, dr) = self.residual(s, a);
            let t = &self.ts[s];
            let x: Vec<f64> = t.obs[..OBS]
                .iter()
                .chain(&t.desired_goal)
                .map(|&v| f64::from(v))
                .collect();
            for col in 0..ACT {
                let dl_da: f64 = 2.0 * (0..DOF).map(|j| r[j] * dr[j][col]).sum::<f64>();
                let dtanh = 1.0 - a[col] * a[col];
                for i in 0..IN {
                    g[i * ACT + col] += k * dl_da * dtanh * x[i];
                }
                g[IN * ACT + col] += k * dl_da * dtanh;
            }
        }
        g
    }
}

/// A linear deterministic policy `a = tanh(x W + w0)` (what [`Reference`]
/// evaluates on the host).
fn linear_policy() -> PolicySpec {
    PolicySpec {
        kind: PolicyKind::Deterministic,
        input_dim: IN,
        goal_error: false,
        hidden: vec![],
        action_dim: ACT,
        obs_clip: 10.0,
    }
}

#[test]
fn physics_gradient_equals_finite_differences_and_the_closed_form() {
    let d = Device::flex();
    let ad = d.clone().autodiff();
    let spec = linear_policy();
    let cfg = PhysicsConfig {
        enabled: true,
        lambda: Some(0.5),
        pinn_hidden: vec![],
        reach_weight: Some(0.0),
        ..PhysicsConfig::default()
    };
    let (policy, physics) = seeded_init(&d, 5, || {
        let policy = PolicyNet::new(&spec, 0.0, &ad);
        flat_params(&policy);
        let physics = Physics::new(&cfg, TaskKind::Reach, false, (OBS, ACT, DOF), &d);
        flat_params(physics.pinn());
        (policy, physics)
    });
    let ts = records(6);
    let b = batch(&ts, &d);
    // autodiff
    let a = policy.deterministic(b.x.clone());
    let mut out = Losses::default();
    let loss = physics.penalty(&b, a, &mut out).expect("penalty on");
    let value = f64::from(scalar(loss.clone().inner()));
    let grads = GradientsParams::from_grads(loss.backward(), &policy);
    let layer = &policy.mlp.layers[0];
    let gw: Vec<f64> = grads
        .get::<2>(layer.weight.id)
        .expect("weight grad")
        .into_data()
        .iter::<f32>()
        .map(f64::from)
        .collect();
    let gb: Vec<f64> = grads
        .get::<1>(layer.bias.as_ref().expect("bias").id)
        .expect("bias grad")
        .into_data()
        .iter::<f32>()
        .map(f64::from)
        .collect();
    let autodiff: Vec<f64> = gw.into_iter().chain(gb).collect();
    // host reference in f64
    let theta: Vec<f64> = flat_params(&policy).iter().map(|&v| f64::from(v)).collect();
    let pinn = flat_params(physics.pinn());
    let mut off = 0;
    let (pw, pb) = linear(&pinn, &mut off, PINN_IN, DOF);
    let reference = Reference {
        pw,
        pb,
        scale: cfg.torque_scale.iter().map(|&v| f64::from(v)).collect(),
        lambda: 0.5,
        ts: ts.clone(),
        per_sample: DOF as f64,
    };
    let l_ref = reference.loss(&theta);
    assert!(
        (value - l_ref).abs() <= 1e-4 * l_ref.abs(),
        "loss {value} vs {l_ref}"
    );
    let closed = reference.closed_form(&theta);
    let h = 1e-5;
    let mut worst_fd = 0.0f64;
    let mut worst_closed = 0.0f64;
    let gmax = closed.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    for i in 0..theta.len() {
        let mut p = theta.clone();
        p[i] += h;
        let lp = reference.loss(&p);
        p[i] -= 2.0 * h;
        let lm = reference.loss(&p);
        let fd = (lp - lm) / (2.0 * h);
        worst_fd = worst_fd.max((autodiff[i] - fd).abs() / gmax);
        worst_closed = worst_closed.max((autodiff[i] - closed[i]).abs() / gmax);
        assert!(
            (fd - closed[i]).abs() <= 1e-6 * gmax,
            "fd vs closed form at {i}"
        );
    }
    println!(
        "gradient check: {} parameters, max |autodiff − FD| / max|g| = {worst_fd:.2e}, \
         max |autodiff − closed form| / max|g| = {worst_closed:.2e}",
        theta.len()
    );
    assert!(worst_fd < 1e-3 && worst_closed < 1e-3);

    // `residual_units = "torque"`: mean_b ‖r‖² in N·m, summed over joints.
    let torque_cfg = PhysicsConfig {
        residual_units: ResidualUnits::Torque,
        ..cfg.clone()
    };
    // Every draw of this file's tests happens under `seeded_init`'s lock,
    // parameters touched inside it (burn draws lazily): tests run in
    // parallel threads share burn's generator.
    let torque = seeded_init(&d, 6, || {
        let t = Physics::new(&torque_cfg, TaskKind::Reach, false, (OBS, ACT, DOF), &d);
        flat_params(t.pinn());
        t
    });
    let a = policy.deterministic(b.x.clone());
    let v_torque = f64::from(scalar(
        torque
            .penalty(&b, a, &mut Losses::default())
            .expect("penalty on")
            .inner(),
    ));
    let (tw, tb) = linear(&flat_params(torque.pinn()), &mut 0, PINN_IN, DOF);
    let in_torque = Reference {
        pw: tw,
        pb: tb,
        scale: vec![1.0; DOF],
        per_sample: 1.0,
        ..reference
    };
    let l_torque = in_torque.loss(&theta);
    assert!(
        (v_torque - l_torque).abs() <= 1e-4 * l_torque.abs() && l_torque > 100.0 * l_ref,
        "torque units {v_torque} vs {l_torque} (scaled {l_ref})"
    );
}

fn sparse(a: &[[f64; 3]], d: &[[f64; 3]], out: &mut [f32]) {
    for ((a, d), o) in a.iter().zip(d).zip(out) {
        let dist = ((a[0] - d[0]).powi(2) + (a[1] - d[1]).powi(2) + (a[2] - d[2]).powi(2)).sqrt();
        *o = -f32::from(u8::from(dist > 0.05));
    }
}

fn learner(algo: Algo, physics: Option<f32>) -> Learner {
    let mut cfg = TrainConfig::default();
    cfg.run.algo = algo;
    cfg.run.seed = 9;
    cfg.off_policy.learning_starts = 100;
    cfg.off_policy.batch_size = 32;
    cfg.net.actor_hidden = vec![16];
    cfg.net.critic_hidden = vec![16];
    cfg.tqc.n_quantiles = 5;
    cfg.ppo.n_steps = 100;
    cfg.ppo.batch_size = 50;
    cfg.ppo.n_epochs = 2;
    if let Some(l) = physics {
        cfg.physics.enabled = true;
        cfg.physics.lambda = Some(l);
        cfg.physics.pinn_hidden = vec![32];
        // Every update runs the PINN step and the penalty (the default
        // cadence would skip most of these few updates).
        cfg.physics.pinn_every = Some(1);
        cfg.physics.penalty_every = Some(1);
    }
    let dims = EnvDims {
        obs_dim: OBS,
        action_dim: ACT,
        max_episode_steps: 50,
        free_dofs: DOF,
    };
    Learner::new(&cfg, dims, Box::new(sparse)).expect("a CPU learner")
}

fn episodes() -> Vec<Transition> {
    let mut ts = records(200);
    for (i, t) in ts.iter_mut().enumerate() {
        t.episode = (i / 50) as u64;
        t.step = (i % 50) as u32;
        t.truncated = u8::from(i % 50 == 49);
        for k in 0..ACT {
            t.action[k] = wave(i * 5 + k, 0.77) as f32;
        }
        t.next_obs = t.obs;
        t.next_achieved_goal = [t.obs[0], t.obs[1], t.obs[2]];
        t.reward = -1.0;
    }
    ts
}

#[test]
fn lambda_zero_is_the_baseline_bit_for_bit_and_lambda_changes_it() {
    for algo in Algo::ALL {
        let mut base = learner(algo, None);
        let mut zero = learner(algo, Some(0.0));
        let mut on = learner(algo, Some(0.5));
        for t in episodes() {
            base.ingest(&t).expect("valid");
            zero.ingest(&t).expect("valid");
            on.ingest(&t).expect("valid");
        }
        for _ in 0..3 {
            base.train(u64::MAX);
            zero.train(u64::MAX);
            on.train(u64::MAX);
        }
        assert!(base.counters().updates > 0, "{algo}");
        assert_eq!(
            base.policy_weights(),
            zero.policy_weights(),
            "{algo}: λ = 0 is the baseline"
        );
        assert_ne!(
            base.policy_weights(),
            on.policy_weights(),
            "{algo}: λ > 0 acts"
        );
        assert!(on.policy_weights().iter().all(|v| v.is_finite()), "{algo}");
    }
}

/// `physics.batch_rows`: a physics batch of the first k rows makes the
/// penalty and the PINN step read exactly those rows of a larger batch —
/// the same values, gradients and PINN parameters as a batch of only them.
#[test]
fn physics_terms_read_the_rows_the_physics_batch_describes() {
    let d = Device::flex();
    let ad = d.clone().autodiff();
    let spec = PolicySpec {
        kind: PolicyKind::Deterministic,
        input_dim: IN,
        goal_error: false,
        hidden: vec![8],
        action_dim: ACT,
        obs_clip: 10.0,
    };
    let cfg = PhysicsConfig {
        enabled: true,
        lambda: Some(0.5),
        pinn_hidden: vec![16],
        reach_weight: Some(0.0),
        ..PhysicsConfig::default()
    };
    let init = || {
        seeded_init(&d, 9, || {
            let policy = PolicyNet::new(&spec, 0.0, &ad);
            flat_params(&policy);
            let mut physics = Physics::new(&cfg, TaskKind::Reach, false, (OBS, ACT, DOF), &d);
            flat_params(physics.pinn());
            for t in records(8) {
                physics.observe(&t);
            }
            (policy, physics)
        })
    };
    let ts = records(8);
    let (k, whole) = (3, batch(&ts, &d));
    let mut big = whole.clone();
    big.physics = Some(physics_batch(
        ts[..k].iter().map(Row::own),
        ACT,
        DOF,
        false,
        false,
        &d,
    ));
    let small = batch(&ts[..k], &d);
    let mut values = Vec::new();
    for b in [&big, &small] {
        let (policy, mut physics) = init();
        let mut out = Losses::default();
        let loss = physics
            .penalty(b, policy.deterministic(b.x.clone()), &mut out)
            .expect("penalty on");
        let grads = GradientsParams::from_grads(loss.clone().backward(), &policy);
        let g: Vec<f32> = grads
            .get::<2>(policy.mlp.layers[0].weight.id)
            .expect("weight grad")
            .into_data()
            .iter::<f32>()
            .collect();
        let mut stored = b.clone();
        stored.action = Tensor::<2>::from_data(
            TensorData::new(
                (0..b.len * ACT).map(|i| wave(i, 0.37) as f32).collect(),
                [b.len, ACT],
            ),
            &d,
        );
        let p = b.physics.clone().expect("physics");
        physics.train_pinn(&stored, &p, &mut out);
        values.push((scalar(loss.inner()), g, flat_params(physics.pinn())));
    }
    assert_eq!(values[0].0, values[1].0, "penalty");
    assert_eq!(values[0].1, values[1].1, "penalty gradient");
    assert_eq!(values[0].2, values[1].2, "PINN after one step");
    // …and they differ from the whole batch's.
    let (policy, physics) = init();
    let mut out = Losses::default();
    let all = physics
        .penalty(&whole, policy.deterministic(whole.x.clone()), &mut out)
        .expect("penalty on");
    assert_ne!(scalar(all.inner()), values[0].0);
}

/// The cadence: with `penalty_every = k` the penalty joins actor steps
/// 0, k, 2k, … (updates that do not step the actor are not counted) with
/// weight k·λ, and the PINN steps on updates 0, m, 2m, … for `pinn_every = m`.
#[test]
fn the_penalty_joins_every_kth_actor_step_with_weight_k() {
    let d = Device::flex();
    let ad = d.clone().autodiff();
    let spec = linear_policy();
    let cfg = |k: u64| PhysicsConfig {
        enabled: true,
        lambda: Some(0.5),
        pinn_hidden: vec![8],
        pinn_every: Some(2),
        penalty_every: Some(k),
        ..PhysicsConfig::default()
    };
    let (policy, mut every1, mut every3) = seeded_init(&d, 5, || {
        let policy = PolicyNet::new(&spec, 0.0, &ad);
        flat_params(&policy);
        let p1 = Physics::new(&cfg(1), TaskKind::Reach, false, (OBS, ACT, DOF), &d);
        flat_params(p1.pinn());
        let p3 = Physics::new(&cfg(3), TaskKind::Reach, false, (OBS, ACT, DOF), &d);
        flat_params(p3.pinn());
        (policy, p1, p3)
    });
    assert_eq!(every3.cadence(), (2, 3));
    let ts = records(6);
    let b = batch(&ts, &d);
    let value = |p: &Physics| {
        let mut out = Losses::default();
        p.penalty(&b, policy.deterministic(b.x.clone()), &mut out)
            .map(|l| f64::from(scalar(l.inner())))
    };
    // TD3-like: the actor steps on every second update.
    let mut pattern = Vec::new();
    for u in 0..12 {
        let actor_step = u % 2 == 1;
        let plan = every3.plan(actor_step);
        pattern.push((plan.pinn, plan.penalty, value(&every3).is_some()));
    }
    let pinn: Vec<bool> = pattern.iter().map(|p| p.0).collect();
    let penalty: Vec<bool> = pattern.iter().map(|p| p.1).collect();
    assert_eq!(pinn, (0..12).map(|u| u % 2 == 0).collect::<Vec<_>>());
    // actor steps at updates 1, 3, 5, …; the 0th and 3rd of them are penalised
    let expected: Vec<bool> = (0..12).map(|u| u == 1 || u == 7).collect();
    assert_eq!(penalty, expected);
    assert!(
        pattern.iter().all(|p| p.1 == p.2),
        "penalty() follows the plan"
    );
    // On a due step the penalty is k times the every-step one.
    assert!(every1.plan(true).penalty);
    let mut every3 = seeded_init(&d, 6, || {
        let p = Physics::new(&cfg(3), TaskKind::Reach, false, (OBS, ACT, DOF), &d);
        flat_params(p.pinn());
        p
    });
    // Same PINN parameters: load the first one's.
    let dir = std::env::temp_dir().join(format!("piper-cadence-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    every1.save(&dir).expect("save");
    every3.load(&dir).expect("load");
    // The loaded counters continue: the next actor step (the 1st) is not due.
    assert!(!every3.plan(true).penalty);
    assert!(!every3.plan(true).penalty);
    assert!(every3.plan(true).penalty);
    let (v1, v3) = (value(&every1).expect("due"), value(&every3).expect("due"));
    assert!(v1 > 0.0 && (v3 / v1 - 3.0).abs() < 1e-5, "{v1} {v3}");
    // (the loaded tensors may read their files lazily)
    std::fs::remove_dir_all(&dir).ok();
}
