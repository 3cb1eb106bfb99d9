//! Per-phase timing of the SAC update at [64,64], batch 256 (mirrors `Sac::update`).
use burn::prelude::*;
use piper_learner::algo::entropy::Entropy;
use piper_learner::algo::{Common, Nets};
use piper_learner::noise::{LearnerRng, normal};
use piper_protocol::policy::PolicyKind;
use rand::SeedableRng;
use std::time::Instant;

fn main() {
    piper_learner::alloc::tune_allocator();
    let d = Device::flex();
    let ad = d.clone().autodiff();
    let b = 256;
    let common = Common {
        gamma: 0.95,
        tau: 0.005,
        lr: 1e-3,
        input_dim: 13,
        goal_error: false,
        action_dim: 4,
        actor_hidden: vec![64, 64],
        critic_hidden: vec![64, 64],
        obs_clip: 10.0,
        clip_target: false,
    };
    let mut nets = Nets::new(&common, PolicyKind::SquashedGaussian, 2, 1, &d);
    let mut ent = Entropy::new(1.0, Some(-4.0), 1e-3, &ad);
    let mut rng = LearnerRng::seed_from_u64(0);
    let x = Tensor::<2>::random([b, 13], burn::tensor::Distribution::Default, &d);
    let nx = Tensor::<2>::random([b, 13], burn::tensor::Distribution::Default, &d);
    let act = Tensor::<2>::random([b, 4], burn::tensor::Distribution::Default, &d);
    let r = Tensor::<2>::zeros([b, 1], &d);
    let mut t = [0.0f64; 8];
    let n = 500;
    for it in 0..n + 50 {
        let mut clock = Instant::now();
        let mut lap = |i: usize, t: &mut [f64; 8]| {
            if it >= 50 {
                t[i] += clock.elapsed().as_secs_f64();
            }
            clock = Instant::now();
        };
        let (a_pi, logp) = nets
            .actor
            .sample_squashed(x.clone(), normal(&mut rng, b, 4, &d));
        lap(0, &mut t);
        let alpha = ent.alpha();
        ent.update(logp.clone().inner());
        lap(1, &mut t);
        let (an, lpn) = nets
            .actor
            .valid()
            .sample_squashed(nx.clone(), normal(&mut rng, b, 4, &d));
        let qn = nets.target.min(nx.clone(), an);
        let y = r.clone() + (qn - lpn.mul_scalar(alpha)).mul_scalar(0.95);
        lap(2, &mut t);
        let l = nets.critic.squared_error(x.clone(), act.clone(), y.clone());
        lap(3, &mut t);
        nets.step_critic(l.mul_scalar(0.5), 1e-3);
        lap(4, &mut t);
        let qpi = nets.critic.valid().min(x.clone(), a_pi);
        let al = (logp.mul_scalar(alpha) - qpi).mean();
        lap(5, &mut t);
        nets.step_actor(al, 1e-3);
        lap(6, &mut t);
        nets.update_target(0.005);
        lap(7, &mut t);
    }
    let names = [
        "actor sample (autodiff)",
        "alpha step",
        "target (actor.valid + target critics)",
        "critic forward (autodiff)",
        "critic backward + Adam",
        "critic.valid forward on a_pi",
        "actor backward + Adam",
        "Polyak",
    ];
    let total: f64 = t.iter().sum();
    for (name, v) in names.iter().zip(t) {
        println!("{name:<40} {:>8.1} µs", v * 1e6 / n as f64);
    }
    println!("{:<40} {:>8.1} µs", "total", total * 1e6 / n as f64);
}
