//! Where a [64,64] SAC update's time goes: per-phase timings of the pieces
//! (plain and autodiff forward passes, backward, Adam, Polyak) at batch 256.
use burn::optim::GradientsParams;
use burn::prelude::*;
use piper_learner::algo::adam;
use piper_learner::nets::critic::Critics;
use piper_learner::nets::params::soft_update;
use std::time::Instant;

fn time(name: &str, n: usize, mut f: impl FnMut()) {
    for _ in 0..20 {
        f();
    }
    let t = Instant::now();
    for _ in 0..n {
        f();
    }
    println!(
        "{name:<40} {:>8.1} µs",
        t.elapsed().as_secs_f64() * 1e6 / n as f64
    );
}

fn main() {
    piper_learner::alloc::tune_allocator();
    let d = Device::flex();
    let ad = d.clone().autodiff();
    let b = 256;
    let x = Tensor::<2>::random([b, 13], burn::tensor::Distribution::Default, &d);
    let a = Tensor::<2>::random([b, 4], burn::tensor::Distribution::Default, &d);
    let crit = Critics::new(2, 13, 4, &[64, 64], 1, &ad);
    let plain = crit.clone().valid();
    let mut opt = adam();
    let mut crit_m = crit.clone();
    time("twin critic forward plain", 2000, || {
        std::hint::black_box(plain.forward(x.clone(), a.clone()));
    });
    time("twin critic forward autodiff", 2000, || {
        std::hint::black_box(crit.forward(x.clone(), a.clone()));
    });
    time("twin critic fwd+bwd", 1000, || {
        let l = crit.forward(x.clone(), a.clone()).square().mean();
        std::hint::black_box(GradientsParams::from_grads(l.backward(), &crit));
    });
    time("twin critic fwd+bwd+adam", 1000, || {
        let l = crit_m.forward(x.clone(), a.clone()).square().mean();
        let g = GradientsParams::from_grads(l.backward(), &crit_m);
        crit_m = opt.step(1e-3, crit_m.clone(), g);
    });
    time("critic.valid()", 5000, || {
        std::hint::black_box(crit.valid());
    });
    let mut tgt = plain.clone();
    time("polyak twin critic", 2000, || {
        tgt = soft_update(tgt.clone(), &crit, 0.005);
    });
    let small = Tensor::<2>::random([b, 4], burn::tensor::Distribution::Default, &d);
    time("elementwise add [256,4] plain", 20000, || {
        std::hint::black_box(small.clone() + small.clone());
    });
    let sad = Tensor::<2>::from_data(small.to_data(), &ad).require_grad();
    time("elementwise add [256,4] autodiff", 20000, || {
        std::hint::black_box(sad.clone() + sad.clone());
    });
    let w = Tensor::<2>::random([64, 64], burn::tensor::Distribution::Default, &d);
    let h = Tensor::<2>::random([b, 64], burn::tensor::Distribution::Default, &d);
    time("matmul [256,64]x[64,64]", 5000, || {
        std::hint::black_box(h.clone().matmul(w.clone()));
    });
    time("cat [256,13]+[256,4]", 5000, || {
        std::hint::black_box(Tensor::cat(vec![x.clone(), a.clone()], 1));
    });
}
