//! Noise for reparameterisation and target smoothing, drawn from our own
//! seeded generator (not burn's process-global one) so runs are reproducible
//! and checkpoints can store the generator state.

use burn::prelude::*;
use rand::RngExt;
use rand_distr::StandardNormal;
use rand_pcg::Pcg64;

/// The learner's random generator (serialisable for checkpoints).
pub type LearnerRng = Pcg64;

/// A `[rows, cols]` tensor of standard-normal draws (rand_distr's ziggurat
/// sampler in f32: a few ns a draw, where the f64 Box–Muller transform's
/// logarithm, square root and sine/cosine took 3–4 % of a SAC [64, 64]
/// update).
pub fn normal(rng: &mut LearnerRng, rows: usize, cols: usize, device: &Device) -> Tensor<2> {
    let v: Vec<f32> = (0..rows * cols)
        .map(|_| rng.sample(StandardNormal))
        .collect();
    Tensor::<2>::from_data(TensorData::new(v, [rows, cols]), device)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    /// The draws are standard normal (mean 0, variance 1, tails as
    /// N(0, 1)'s) and a seed gives the same tensor twice.
    #[test]
    fn draws_are_standard_normal_and_seeded() {
        let device = Device::default();
        let draw = |seed: u64| {
            let mut rng = LearnerRng::seed_from_u64(seed);
            normal(&mut rng, 1000, 100, &device)
                .into_data()
                .try_to_vec::<f32>()
                .expect("f32")
        };
        let v = draw(7);
        assert_eq!(v, draw(7), "same seed, same draws");
        assert_ne!(v, draw(8), "another seed, other draws");
        let n = v.len() as f64;
        let mean = v.iter().map(|&x| f64::from(x)).sum::<f64>() / n;
        let var = v
            .iter()
            .map(|&x| (f64::from(x) - mean).powi(2))
            .sum::<f64>()
            / n;
        let beyond_2 = v.iter().filter(|x| x.abs() > 2.0).count() as f64 / n;
        // 1e5 draws: the standard errors are 0.003 (mean), 0.0045 (variance)
        // and 0.0007 (P(|x| > 2) = 0.0455)
        assert!(mean.abs() < 0.015, "mean {mean}");
        assert!((var - 1.0).abs() < 0.025, "variance {var}");
        assert!((beyond_2 - 0.0455).abs() < 0.004, "P(|x| > 2) {beyond_2}");
    }
}
