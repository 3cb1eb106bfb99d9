//! Running observation normalisation: `clip((x − μ) / √(σ² + ε), −c, c)`
//! with per-dimension mean and variance updated from batches (Chan et al.'s
//! parallel form of Welford's algorithm, as Stable-Baselines3's
//! `RunningMeanStd`), so it is exact whatever the batch split.
//!
//! A dimension whose every sample so far was the same value normalises to
//! 0 (its scale is 0): it carries no information, and the network's weights
//! on it never received a gradient. Scaled by `1/√(σ² + ε)` instead, where
//! σ² only decays as the prior count over the samples (1e-4/n), any
//! deviation at deployment saturates at ±c. Measured (`python3
//! bench/policy_on_mujoco.py`, README "A policy trained here, on MuJoCo"):
//! three FetchPush policies trained here (0.82–0.91 on 100 paired episodes
//! here) reached 0.18–0.40 on Gymnasium-Robotics' MuJoCo env, whose blocked
//! fingers report positions and velocities of ~10⁻³ where ours report
//! exactly 0, and 0.87–0.93 with those four inputs zeroed. On data whose
//! constant dimensions are exactly 0 (the blocked fingers) training is
//! unchanged: `(0 − 0)·s` is 0 with either scale.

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
    /// Smallest and largest value seen per dimension (empty until the first
    /// update, and in a normaliser saved before they were kept, which then
    /// treats every dimension as varying).
    #[serde(default)]
    lo: Vec<f64>,
    #[serde(default)]
    hi: Vec<f64>,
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
            lo: Vec::new(),
            hi: Vec::new(),
        }
    }

    /// Whether every sample of dimension `k` so far had the same value.
    pub fn is_constant(&self, k: usize) -> bool {
        self.lo
            .get(k)
            .zip(self.hi.get(k))
            .is_some_and(|(l, h)| l == h)
    }

    /// `1/√(σ² + ε)` of dimension `k`, or 0 if it has been constant.
    fn scale(&self, k: usize) -> f64 {
        if self.is_constant(k) {
            0.0
        } else {
            1.0 / (self.var[k] + self.epsilon).sqrt()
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
        if self.lo.is_empty() && self.count <= 1e-4 {
            self.lo = vec![f64::INFINITY; d];
            self.hi = vec![f64::NEG_INFINITY; d];
        }
        if self.lo.len() == d {
            for (i, &x) in batch.iter().enumerate() {
                let k = i % d;
                self.lo[k] = self.lo[k].min(f64::from(x));
                self.hi[k] = self.hi[k].max(f64::from(x));
            }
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

    /// The statistics as the policy's f32 `(μ, s = 1/√(σ² + ε))` (s = 0 for
    /// a constant dimension), what [`piper_protocol::policy::normalize_into`]
    /// applies.
    pub fn export(&self) -> (Vec<f32>, Vec<f32>) {
        let mean = self.mean.iter().map(|&m| m as f32).collect();
        let scale = (0..self.dim()).map(|k| self.scale(k) as f32).collect();
        (mean, scale)
    }

    /// Normalises rows in place.
    pub fn normalize(&self, rows: &mut [f32]) {
        let d = self.dim();
        for (i, x) in rows.iter_mut().enumerate() {
            let k = i % d;
            let z = if self.is_constant(k) {
                0.0
            } else {
                (f64::from(*x) - self.mean[k]) / (self.var[k] + self.epsilon).sqrt()
            };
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
    fn a_dimension_that_never_varied_is_ignored_at_deployment() {
        // Column 0 varies, column 1 is always 0 (a blocked finger), column 2
        // always 2.5.
        let mut n = RunningNorm::new(3, 5.0);
        let rows: Vec<f32> = (0..100_000)
            .flat_map(|i| [(i % 1000) as f32 * 0.01, 0.0, 2.5])
            .collect();
        for chunk in rows.chunks(3 * 256) {
            n.update(chunk);
        }
        assert!(!n.is_constant(0) && n.is_constant(1) && n.is_constant(2));
        // Another simulator's blocked finger reports 1e-3: normalised to 0,
        // where 1/√(σ² + ε) would have sent it to the clip.
        let mut x = [5.0, 1e-3, 2.5];
        n.normalize(&mut x);
        assert_eq!((x[1], x[2]), (0.0, 0.0));
        assert!(1e-3 / (n.var()[1] + n.epsilon).sqrt() > n.clip);
        let (_, scale) = n.export();
        assert_eq!((scale[1], scale[2]), (0.0, 0.0));
        assert!(scale[0] > 0.0);
        // One different value and it is a dimension like any other.
        n.update(&[0.0, 1e-3, 2.5]);
        assert!(!n.is_constant(1) && n.export().1[1] > 0.0);
    }

    #[test]
    fn a_normaliser_saved_without_ranges_keeps_every_dimension() {
        let mut n = RunningNorm::new(2, 5.0);
        n.update(&[1.0, 0.0, 2.0, 0.0]);
        let mut json: serde_json::Value = serde_json::to_value(&n).expect("serialise");
        let obj = json
            .as_object_mut()
            .expect("a struct serialises as an object");
        obj.remove("lo");
        obj.remove("hi");
        let old: RunningNorm = serde_json::from_value(json).expect("deserialise");
        assert!(!old.is_constant(1));
        let (_, scale) = old.export();
        assert!(
            scale[1] > 1.0,
            "the scale it was trained with: {}",
            scale[1]
        );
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
