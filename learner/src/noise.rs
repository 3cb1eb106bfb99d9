//! Noise for reparameterisation and target smoothing, drawn from our own
//! seeded generator (not burn's process-global one) so runs are reproducible
//! and checkpoints can store the generator state.

use burn::prelude::*;
use piper_protocol::policy::box_muller;
use rand::RngExt;
use rand_pcg::Pcg64;

/// The learner's random generator (serialisable for checkpoints).
pub type LearnerRng = Pcg64;

/// A `[rows, cols]` tensor of standard-normal draws.
pub fn normal(rng: &mut LearnerRng, rows: usize, cols: usize, device: &Device) -> Tensor<2> {
    let n = rows * cols;
    let mut v = Vec::with_capacity(n + 1);
    while v.len() < n {
        let u1: f64 = 1.0 - rng.random::<f64>();
        let (a, b) = box_muller(u1, rng.random::<f64>());
        v.push(a as f32);
        v.push(b as f32);
    }
    v.truncate(n);
    Tensor::<2>::from_data(TensorData::new(v, [rows, cols]), device)
}
