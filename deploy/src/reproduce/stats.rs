//! Statistics of a few seeds: mean and sample standard deviation, the
//! interquartile mean and its stratified bootstrap interval (rliable's
//! method: Agarwal et al. 2021, "Deep RL at the edge of the statistical
//! precipice"), and the interval of a difference of IQMs.
//!
//! The bootstrap resamples the seeds of each stratum (a task, a cell) with
//! replacement, independently per stratum, pools the resampled scores and
//! takes their IQM; the interval is the percentile interval of those IQMs.
//! Its generator is seeded from a name (the cell and the metric), so the
//! same inputs give the same interval.

use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64;
use serde::Serialize;

/// Bootstrap resamples when not told otherwise.
pub const RESAMPLES: usize = 2000;

/// The interval's coverage.
pub const CONFIDENCE: f64 = 0.95;

/// The mean (NaN of nothing).
pub fn mean(x: &[f64]) -> f64 {
    x.iter().sum::<f64>() / x.len() as f64
}

/// The sample standard deviation (n − 1); `None` below two values.
pub fn std(x: &[f64]) -> Option<f64> {
    if x.len() < 2 {
        return None;
    }
    let m = mean(x);
    let ss: f64 = x.iter().map(|v| (v - m).powi(2)).sum();
    Some((ss / (x.len() - 1) as f64).sqrt())
}

/// The interquartile mean: the mean of the values left after dropping
/// ⌊n/4⌋ from each end of the sorted values (scipy's `trim_mean(x, 0.25)`,
/// which rliable uses).
pub fn iqm(x: &[f64]) -> f64 {
    let mut s = x.to_vec();
    s.sort_by(f64::total_cmp);
    let cut = s.len() / 4;
    mean(&s[cut..s.len() - cut])
}

/// The `q`-quantile (0–1) of sorted values, linearly interpolated
/// (numpy's default).
pub fn quantile(sorted: &[f64], q: f64) -> f64 {
    let pos = q * (sorted.len() - 1) as f64;
    let (lo, hi) = (pos.floor() as usize, pos.ceil() as usize);
    sorted[lo] + (sorted[hi] - sorted[lo]) * (pos - lo as f64)
}

/// The standard normal quantile at (1 + [`CONFIDENCE`]) / 2 (scipy's
/// `norm.ppf(0.975)`).
const Z: f64 = 1.959963984540054;

/// Wilson's score interval of a success rate, `successes` of `n` episodes,
/// at [`CONFIDENCE`] (scipy's `binomtest(k, n).proportion_ci(method =
/// "wilson")`); `None` for no episodes. What one run's evaluation can tell:
/// 31 of 100 is 0.23–0.41.
pub fn wilson_interval(successes: usize, n: usize) -> Option<(f64, f64)> {
    if n == 0 {
        return None;
    }
    let (k, n) = (successes.min(n) as f64, n as f64);
    let p = k / n;
    let z2 = Z * Z;
    let denom = 1.0 + z2 / n;
    let centre = (p + z2 / (2.0 * n)) / denom;
    let half = Z * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt() / denom;
    // At k = 0 (k = n) the lower (upper) end is 0 (1) exactly; the
    // formula leaves a rounding error there.
    let lo = if k == 0.0 { 0.0 } else { centre - half };
    let hi = if k == n { 1.0 } else { centre + half };
    Some((lo, hi))
}

/// A seed from a name (FNV-1a), for reproducible intervals.
pub fn seed_of(name: &str) -> u64 {
    name.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    })
}

/// A point estimate with its interval.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Estimate {
    /// The statistic of the data.
    pub point: f64,
    /// Lower end of the 95 % interval.
    pub low: f64,
    /// Upper end.
    pub high: f64,
}

/// One stratified resample of `strata`, pooled into `out`.
fn resample(strata: &[Vec<f64>], rng: &mut Pcg64, out: &mut Vec<f64>) {
    out.clear();
    for s in strata {
        for _ in 0..s.len() {
            out.push(s[rng.random_range(0..s.len())]);
        }
    }
}

/// The percentile interval of `values`.
fn interval(mut values: Vec<f64>, point: f64) -> Estimate {
    values.sort_by(f64::total_cmp);
    let tail = (1.0 - CONFIDENCE) / 2.0;
    Estimate {
        point,
        low: quantile(&values, tail),
        high: quantile(&values, 1.0 - tail),
    }
}

/// The IQM of the pooled `strata` with its stratified bootstrap interval;
/// `None` if there are no scores.
pub fn iqm_interval(strata: &[Vec<f64>], resamples: usize, name: &str) -> Option<Estimate> {
    let pooled: Vec<f64> = strata.iter().flatten().copied().collect();
    if pooled.is_empty() {
        return None;
    }
    let mut rng = Pcg64::seed_from_u64(seed_of(name));
    let mut buf = Vec::with_capacity(pooled.len());
    let stats = (0..resamples.max(1))
        .map(|_| {
            resample(strata, &mut rng, &mut buf);
            iqm(&buf)
        })
        .collect();
    Some(interval(stats, iqm(&pooled)))
}

/// IQM(`a`) − IQM(`b`) with the interval of the difference: both arms
/// resampled independently, stratum by stratum. `None` if an arm is empty.
pub fn difference_interval(
    a: &[Vec<f64>],
    b: &[Vec<f64>],
    resamples: usize,
    name: &str,
) -> Option<Estimate> {
    let pa: Vec<f64> = a.iter().flatten().copied().collect();
    let pb: Vec<f64> = b.iter().flatten().copied().collect();
    if pa.is_empty() || pb.is_empty() {
        return None;
    }
    let mut rng = Pcg64::seed_from_u64(seed_of(name));
    let (mut ba, mut bb) = (Vec::new(), Vec::new());
    let stats = (0..resamples.max(1))
        .map(|_| {
            resample(a, &mut rng, &mut ba);
            resample(b, &mut rng, &mut bb);
            iqm(&ba) - iqm(&bb)
        })
        .collect();
    Some(interval(stats, iqm(&pa) - iqm(&pb)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn iqm_trims_a_quarter_from_each_end() {
        // 8 values: drop 2 at each end, mean of 3, 4, 5, 6.
        assert_eq!(iqm(&[8.0, 1.0, 7.0, 2.0, 6.0, 3.0, 5.0, 4.0]), 4.5);
        // 5 values: drop 1 at each end.
        assert_eq!(iqm(&[10.0, 0.0, 1.0, 2.0, 3.0]), 2.0);
        assert_eq!(iqm(&[3.0]), 3.0);
        assert_eq!(std(&[1.0, 3.0]), Some(2f64.sqrt()));
        assert_eq!(quantile(&[0.0, 10.0], 0.25), 2.5);
    }

    #[test]
    fn wilson_intervals_are_scipys() {
        // scipy 1.x: binomtest(k, n).proportion_ci(0.95, method="wilson").
        for (k, n, lo, hi) in [
            (31, 100, 0.22779697212376043, 0.4062605571948941),
            (38, 200, 0.14167171527790673, 0.25001238707599854),
            (0, 100, 0.0, 0.03699349820698568),
            (100, 100, 0.9630065017930143, 1.0),
            (46, 100, 0.36560808309024106, 0.5573513967663178),
        ] {
            let (l, h) = wilson_interval(k, n).expect("an interval");
            assert!(
                (l - lo).abs() < 1e-12 && (h - hi).abs() < 1e-12,
                "{k}/{n}: {l} {h}"
            );
        }
        assert_eq!(wilson_interval(0, 3).map(|i| i.0), Some(0.0));
        assert_eq!(wilson_interval(3, 3).map(|i| i.1), Some(1.0));
        assert_eq!(wilson_interval(0, 0), None);
    }

    #[test]
    fn intervals_contain_the_estimate_and_are_reproducible() {
        let s = vec![vec![0.1, 0.5, 0.9, 0.4, 0.6], vec![0.2, 0.3]];
        let e = iqm_interval(&s, 500, "x").expect("scores");
        assert!(e.low <= e.point && e.point <= e.high, "{e:?}");
        assert_eq!(iqm_interval(&s, 500, "x"), Some(e));
        let d = difference_interval(&s, &s, 500, "d").expect("scores");
        assert_eq!(d.point, 0.0);
        assert!(d.low < 0.0 && d.high > 0.0, "{d:?}");
    }
}
