//! Running observation normalisation: `clip((x − μ) / √(σ² + ε), −c, c)`
//! with per-dimension mean and variance updated from batches (Chan et al.'s
//! parallel form of Welford's algorithm, as Stable-Baselines3's
//! `RunningMeanStd`), so it is exact whatever the batch split.

use serde::{Deserialize, Serialize};

/// Per-dimension running mean and variance.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunningNorm {
    mean: Vec<f64>,
    var: Vec<f64>,
    count: f64,
    /// Clip range c of normalised values.
    pub clip: f64,
    /// ε added to the variance.
    pub epsilon: f64,
}

impl RunningNorm {
    /// A normaliser of `dim` values: mean 0, variance 1, count ε (as SB3).
    pub fn new(dim: usize, clip: f64) -> RunningNorm {
        RunningNorm {
            mean: vec![0.0; dim],
            var: vec![1.0; dim],
            count: 1e-4,
            clip,
            epsilon: 1e-8,
        }
    }

    /// Dimension.
    pub fn dim(&self) -> usize {
        self.mean.len()
    }

    /// Current mean.
    pub fn mean(&self) -> &[f64] {
        &self.mean
    }

    /// Current variance.
    pub fn var(&self) -> &[f64] {
        &self.var
    }

    /// Samples seen (plus the initial ε).
    pub fn count(&self) -> f64 {
        self.count
    }

    /// Adds a batch of rows (`batch.len()` a multiple of `dim`).
    ///
    /// # Panics
    /// If `batch.len()` is not a multiple of the dimension (a caller bug).
    pub fn update(&mut self, batch: &[f32]) {
        let d = self.dim();
        assert!(
            d > 0 && batch.len().is_multiple_of(d),
            "batch of {} values is not rows of {d}",
            batch.len()
        );
        let n = (batch.len() / d) as f64;
        if n == 0.0 {
            return;
        }
        for k in 0..d {
            let col = batch.iter().skip(k).step_by(d).map(|&x| f64::from(x));
            let bmean = col.clone().sum::<f64>() / n;
            let bvar = col.map(|x| (x - bmean).powi(2)).sum::<f64>() / n;
            let delta = bmean - self.mean[k];
            let total = self.count + n;
            let m2 = self.var[k] * self.count + bvar * n + delta * delta * self.count * n / total;
            self.mean[k] += delta * n / total;
            self.var[k] = m2 / total;
        }
        self.count += n;
    }

    /// The statistics as the policy's f32 `(μ, s = 1/√(σ² + ε))`, what
    /// [`piper_protocol::policy::normalize_into`] applies.
    pub fn export(&self) -> (Vec<f32>, Vec<f32>) {
        let mean = self.mean.iter().map(|&m| m as f32).collect();
        let scale = self
            .var
            .iter()
            .map(|&v| (1.0 / (v + self.epsilon).sqrt()) as f32)
            .collect();
        (mean, scale)
    }

    /// Normalises rows in place.
    pub fn normalize(&self, rows: &mut [f32]) {
        let d = self.dim();
        for (i, x) in rows.iter_mut().enumerate() {
            let k = i % d;
            let z = (f64::from(*x) - self.mean[k]) / (self.var[k] + self.epsilon).sqrt();
            *x = z.clamp(-self.clip, self.clip) as f32;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn batch_updates_equal_the_population_statistics() {
        let rows: Vec<f32> = (0..300)
            .map(|i| ((i * 37 % 101) as f32) * 0.1 - (i % 3) as f32)
            .collect();
        let mut one = RunningNorm::new(3, 5.0);
        one.update(&rows);
        let mut split = RunningNorm::new(3, 5.0);
        for chunk in rows.chunks(30) {
            split.update(chunk);
        }
        for k in 0..3 {
            let col: Vec<f64> = rows
                .iter()
                .skip(k)
                .step_by(3)
                .map(|&x| f64::from(x))
                .collect();
            let m = col.iter().sum::<f64>() / col.len() as f64;
            let v = col.iter().map(|x| (x - m).powi(2)).sum::<f64>() / col.len() as f64;
            // The ε prior count perturbs the result by O(1e-6).
            assert!(
                (one.mean()[k] - m).abs() < 1e-5 && (one.var()[k] - v).abs() < 1e-4 * v.max(1.0)
            );
            assert!((split.mean()[k] - one.mean()[k]).abs() < 1e-12);
            assert!((split.var()[k] - one.var()[k]).abs() < 1e-10);
        }
    }

    #[test]
    fn normalises_and_clips() {
        let mut n = RunningNorm::new(2, 5.0);
        n.update(&[1.0, 10.0, 3.0, 20.0, 5.0, 30.0]);
        // Column 0: mean 3, variance 8/3; column 1: mean 20, variance 200/3
        // (up to the ε prior count of 1e-4).
        let mut x = [3.0 + (8.0f32 / 3.0).sqrt(), 20.0, 1e6, -1e6];
        n.normalize(&mut x);
        assert!(
            (x[0] - 1.0).abs() < 1e-3,
            "one standard deviation: {}",
            x[0]
        );
        assert!(x[1].abs() < 1e-3, "the mean maps to 0: {}", x[1]);
        assert_eq!(x[2], 5.0);
        assert_eq!(x[3], -5.0);
    }
}
