//! Goal distance, reward and success of the Fetch tasks (spec `fetch_v4.md`
//! §4, `fetch_env.py::compute_reward` / `_is_success`).
//!
//! `d = ‖achieved − desired‖₂`, computed as `sqrt(dx² + dy² + dz²)` in that
//! order (numpy's `norm(axis=-1)`).
//! - Sparse reward: `-(d > threshold) as f32`, i.e. `-1.0` or **`-0.0`**.
//!   Gym computes `-(d > thr).astype(np.float32)` and so returns negative
//!   zero on success; we reproduce the sign bit so rewards are bit-identical
//!   to gym's. `-0.0 == 0.0`, and adding it to anything leaves that value
//!   unchanged, so only formatting (`-0`) and `to_bits` can tell.
//! - Dense reward: `-d`, rounded to `f32` (gym keeps float64; the replay
//!   buffer stores f32).
//! - Success: `d < threshold` (strict). At exactly `d == threshold` the
//!   sparse reward is already `-0.0` but the episode is not a success — a
//!   boundary quirk of gym that we keep.
//!
//! NaN distances give sparse reward `-0.0`, dense `NaN` and no success, as
//! in gym.

use super::task::RewardType;

/// Euclidean distance `‖a − b‖₂` (`fetch_env.py::goal_distance`).
pub fn goal_distance(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    let dx = a[0] - b[0];
    let dy = a[1] - b[1];
    let dz = a[2] - b[2];
    (dx * dx + dy * dy + dz * dz).sqrt()
}

/// Reward for a goal distance `d` (see the module docs for the values).
pub fn reward_from_distance(d: f64, reward: RewardType, threshold: f64) -> f32 {
    match reward {
        RewardType::Sparse => -f32::from(d > threshold),
        RewardType::Dense => -(d as f32),
    }
}

/// Reward of one (achieved, desired) goal pair:
/// `reward_from_distance(goal_distance(a, b), reward, threshold)`.
pub fn reward_single(a: &[f64; 3], b: &[f64; 3], reward: RewardType, threshold: f64) -> f32 {
    reward_from_distance(goal_distance(a, b), reward, threshold)
}

/// Batched reward (gym's vectorised `compute_reward`, used by HER on
/// relabelled minibatches): `out[i] = reward_single(&achieved[i],
/// &desired[i], reward, threshold)`. Does not allocate.
///
/// # Panics
///
/// If `achieved`, `desired` and `out` do not all have the same length (a
/// programming error of the caller).
pub fn compute_reward(
    achieved: &[[f64; 3]],
    desired: &[[f64; 3]],
    reward: RewardType,
    threshold: f64,
    out: &mut [f32],
) {
    assert!(
        achieved.len() == desired.len() && desired.len() == out.len(),
        "compute_reward: length mismatch (achieved {}, desired {}, out {})",
        achieved.len(),
        desired.len(),
        out.len()
    );
    for ((a, b), r) in achieved.iter().zip(desired).zip(out.iter_mut()) {
        *r = reward_single(a, b, reward, threshold);
    }
}

/// Whether the goal is reached: `goal_distance(a, b) < threshold`
/// (`info["is_success"]`, which gym reports as float32 1.0 / 0.0).
pub fn is_success(a: &[f64; 3], b: &[f64; 3], threshold: f64) -> bool {
    goal_distance(a, b) < threshold
}

#[cfg(test)]
mod tests {
    use super::*;

    const T: f64 = 0.05;

    #[test]
    fn distance() {
        assert_eq!(goal_distance(&[1.0, 2.0, 3.0], &[1.0, 2.0, 3.0]), 0.0);
        assert_eq!(goal_distance(&[0.0; 3], &[3.0, 4.0, 12.0]), 13.0);
        assert_eq!(goal_distance(&[3.0, 4.0, 12.0], &[0.0; 3]), 13.0);
        // sqrt(x·x) == x exactly in IEEE arithmetic.
        assert_eq!(goal_distance(&[0.0; 3], &[0.0, 0.05, 0.0]), 0.05);
    }

    #[test]
    fn boundary_values() {
        let o = [0.0; 3];
        let at = [0.05, 0.0, 0.0];
        let below = [0.05_f64.next_down(), 0.0, 0.0];
        let above = [0.05_f64.next_up(), 0.0, 0.0];

        // Exactly at the threshold: not "> threshold" (reward -0) and not
        // "< threshold" (no success).
        let r = reward_single(&o, &at, RewardType::Sparse, T);
        assert_eq!(r.to_bits(), (-0.0_f32).to_bits());
        assert!(!is_success(&o, &at, T));

        let r = reward_single(&o, &below, RewardType::Sparse, T);
        assert_eq!(r.to_bits(), (-0.0_f32).to_bits());
        assert!(is_success(&o, &below, T));

        assert_eq!(reward_single(&o, &above, RewardType::Sparse, T), -1.0);
        assert!(!is_success(&o, &above, T));

        assert_eq!(
            reward_single(&o, &o, RewardType::Sparse, T).to_bits(),
            (-0.0_f32).to_bits()
        );
        assert!(is_success(&o, &o, T));
        assert_eq!(
            reward_single(&o, &[1.0, 1.0, 1.0], RewardType::Sparse, T),
            -1.0
        );

        assert_eq!(reward_single(&o, &at, RewardType::Dense, T), -0.05_f32);
        assert_eq!(
            reward_single(&o, &[0.0, 3.0, 4.0], RewardType::Dense, T),
            -5.0
        );
        assert_eq!(
            reward_single(&o, &o, RewardType::Dense, T).to_bits(),
            (-0.0_f32).to_bits()
        );
    }

    #[test]
    fn nan_distance() {
        let o = [0.0; 3];
        let n = [f64::NAN, 0.0, 0.0];
        assert_eq!(
            reward_single(&o, &n, RewardType::Sparse, T).to_bits(),
            (-0.0_f32).to_bits()
        );
        assert!(reward_single(&o, &n, RewardType::Dense, T).is_nan());
        assert!(!is_success(&o, &n, T));
    }

    #[test]
    fn batched_equals_single() {
        // Deterministic pseudo-random pairs around the threshold.
        let mut s: u64 = 0x9E37_79B9_7F4A_7C15;
        let mut next = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64 * 0.12 - 0.06
        };
        let n = 257;
        let achieved: Vec<[f64; 3]> = (0..n).map(|_| [next(), next(), next()]).collect();
        let mut desired: Vec<[f64; 3]> = (0..n).map(|_| [next(), next(), next()]).collect();
        desired[0] = achieved[0];
        desired[1] = [achieved[1][0] + 0.05, achieved[1][1], achieved[1][2]];
        for reward in [RewardType::Sparse, RewardType::Dense] {
            let mut out = vec![f32::NAN; n];
            compute_reward(&achieved, &desired, reward, T, &mut out);
            for i in 0..n {
                let want = reward_single(&achieved[i], &desired[i], reward, T);
                assert_eq!(out[i].to_bits(), want.to_bits(), "{reward:?} {i}");
            }
        }
        let mut out = vec![0.0; n];
        compute_reward(&achieved, &desired, RewardType::Sparse, T, &mut out);
        let successes = out.iter().filter(|r| **r == 0.0).count();
        assert!(successes > 0 && successes < n, "{successes}");
        compute_reward(&[], &[], RewardType::Sparse, T, &mut []);
    }

    #[test]
    #[should_panic(expected = "length mismatch")]
    fn batched_length_mismatch_panics() {
        let mut out = [0.0_f32; 2];
        compute_reward(
            &[[0.0; 3]; 2],
            &[[0.0; 3]; 3],
            RewardType::Sparse,
            T,
            &mut out,
        );
    }

    #[test]
    #[should_panic(expected = "length mismatch")]
    fn batched_out_length_mismatch_panics() {
        let mut out = [0.0_f32; 1];
        compute_reward(
            &[[0.0; 3]; 2],
            &[[0.0; 3]; 2],
            RewardType::Sparse,
            T,
            &mut out,
        );
    }
}
