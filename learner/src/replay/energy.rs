//! Energy-based episode prioritisation (Zhao & Tresp, "Energy-Based
//! Hindsight Experience Prioritization", CoRL 2018).
//!
//! An episode in which the object never moves teaches a goal-conditioned
//! critic nothing about pushing: HER relabels it with goals the object
//! already sits at. Such episodes are most of what early exploration
//! collects on Push, Slide and PickAndPlace (the object moves in ~16 % of
//! random episodes), so a uniform minibatch holds few informative rows.
//! This module scores each stored episode by the work done on the object and
//! lets the replay draw episodes in proportion to that score.
//!
//! With `p_k` the achieved goal (the object's position) after step `k`
//! (`p_0` before the first step), `Δt` the control period and unit mass:
//!
//! ```text
//! E_k  = g · max(z_k − z_0, 0) + ½ ‖(p_k − p_{k−1}) / Δt‖²      (J/kg, k ≥ 1)
//! ΔE_k = clip(E_k − E_{k−1}, 0, clip)                            (E_0 = 0)
//! E(τ) = Σ_k ΔE_k
//! ```
//!
//! Only gains of energy count (the object being set in motion or lifted),
//! each step's clipped so that one violent impact does not dominate.
//! Sampling is proportional to `E(τ)` through a Fenwick tree of episode
//! scores (O(log n) to update and to draw).

use piper_protocol::fetch::CONTROL_PERIOD;
use piper_protocol::transition::{GOAL, Transition};

/// Standard gravity (m/s²), as MuJoCo's default `gravity`.
const G: f64 = 9.81;

/// The trajectory energy `E(τ)` of an episode (J/kg), from its achieved
/// goals, each step's energy gain clipped to `[0, clip]`.
pub fn trajectory_energy(ep: &[Transition], clip: f64) -> f64 {
    let Some(first) = ep.first() else {
        return 0.0;
    };
    let pos = |p: &[f32; GOAL]| p.map(f64::from);
    let start = pos(&first.achieved_goal);
    let (mut prev_pos, mut prev_e, mut total) = (start, 0.0, 0.0);
    for t in ep {
        let p = pos(&t.next_achieved_goal);
        let v2: f64 = (0..GOAL)
            .map(|i| ((p[i] - prev_pos[i]) / CONTROL_PERIOD).powi(2))
            .sum();
        let e = G * (p[2] - start[2]).max(0.0) + 0.5 * v2;
        total += (e - prev_e).clamp(0.0, clip);
        (prev_pos, prev_e) = (p, e);
    }
    total
}

/// Non-negative weights over `n` items with O(log n) update and
/// proportional draw (a Fenwick / binary indexed tree of partial sums).
#[derive(Clone, Debug)]
pub struct SumTree {
    /// `tree[i]` (1-based) holds the sum of the `i & −i` weights ending at i.
    tree: Vec<f64>,
    weights: Vec<f64>,
}

impl SumTree {
    /// `n` weights, all 0.
    pub fn new(n: usize) -> SumTree {
        SumTree {
            tree: vec![0.0; n + 1],
            weights: vec![0.0; n],
        }
    }

    /// Sets weight `i` (negative or non-finite values count as 0).
    pub fn set(&mut self, i: usize, w: f64) {
        let w = if w.is_finite() { w.max(0.0) } else { 0.0 };
        let delta = w - self.weights[i];
        self.weights[i] = w;
        let mut j = i + 1;
        while j < self.tree.len() {
            self.tree[j] += delta;
            j += j & j.wrapping_neg();
        }
    }

    /// Weight `i`.
    pub fn get(&self, i: usize) -> f64 {
        self.weights[i]
    }

    /// The sum of all weights.
    pub fn total(&self) -> f64 {
        let mut j = self.weights.len();
        let mut s = 0.0;
        while j > 0 {
            s += self.tree[j];
            j -= j & j.wrapping_neg();
        }
        s
    }

    /// The item `i` whose cumulative range `[W_{<i}, W_{≤i})` holds `u`
    /// (`0 ≤ u < total`): a draw with probability `w_i / total` when `u` is
    /// uniform. Never returns an item of weight 0.
    pub fn find(&self, mut u: f64) -> usize {
        let n = self.weights.len();
        let mut pos = 0;
        let mut step = n.next_power_of_two();
        while step > 0 {
            let next = pos + step;
            if next <= n && self.tree[next] <= u {
                u -= self.tree[next];
                pos = next;
            }
            step >>= 1;
        }
        // Rounding can land on a trailing zero weight: step back to the
        // last item that has weight.
        let mut i = pos.min(n.saturating_sub(1));
        while i > 0 && self.weights[i] == 0.0 {
            i -= 1;
        }
        i
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};

    fn path(points: &[[f32; 3]]) -> Vec<Transition> {
        points
            .windows(2)
            .enumerate()
            .map(|(k, w)| {
                let mut t = Transition::zeroed(25, 4);
                t.step = k as u32;
                t.achieved_goal = w[0];
                t.next_achieved_goal = w[1];
                t
            })
            .collect()
    }

    #[test]
    fn a_resting_object_has_no_energy_and_a_push_has_its_kinetic_energy() {
        let still = path(&[[1.3, 0.7, 0.425]; 6]);
        assert_eq!(trajectory_energy(&still, 0.5), 0.0);
        // Set in motion at 2 mm per 0.04 s step (0.05 m/s), then stopped:
        // the gain is ½ v² once; stopping loses energy and counts 0.
        let push = path(&[
            [1.3, 0.7, 0.425],
            [1.302, 0.7, 0.425],
            [1.304, 0.7, 0.425],
            [1.304, 0.7, 0.425],
        ]);
        let v = 0.002 / CONTROL_PERIOD;
        let e = trajectory_energy(&push, 0.5);
        assert!((e - 0.5 * v * v).abs() < 1e-6, "{e}");
        // Lifting by 5 cm and holding: g·Δz, plus the kinetic gain of the lift.
        let lift = path(&[[1.3, 0.7, 0.425], [1.3, 0.7, 0.475], [1.3, 0.7, 0.475]]);
        let v = 0.05 / CONTROL_PERIOD;
        let e = trajectory_energy(&lift, 100.0);
        assert!((e - (G * 0.05 + 0.5 * v * v)).abs() < 1e-4, "{e}");
        // Each step's gain is clipped.
        assert!((trajectory_energy(&lift, 0.1) - 0.1).abs() < 1e-12);
    }

    #[test]
    fn the_sum_tree_draws_in_proportion_to_the_weights() {
        let mut t = SumTree::new(7);
        for (i, w) in [0.0, 1.0, 0.0, 3.0, 0.0, 0.0, 4.0].into_iter().enumerate() {
            t.set(i, w);
        }
        t.set(3, 2.0); // an update replaces, not adds
        assert!((t.total() - 7.0).abs() < 1e-12);
        let mut rng = rand_pcg::Pcg64::seed_from_u64(3);
        let mut counts = [0usize; 7];
        let n = 70_000;
        for _ in 0..n {
            counts[t.find(rng.random::<f64>() * t.total())] += 1;
        }
        for (i, &c) in counts.iter().enumerate() {
            let expect = t.get(i) / 7.0;
            let got = c as f64 / n as f64;
            assert!((got - expect).abs() < 0.01, "item {i}: {got} vs {expect}");
        }
        // Edges: u = 0 and u just below the total land on weighted items.
        assert_eq!(t.find(0.0), 1);
        assert_eq!(t.find(7.0 - 1e-12), 6);
        t.set(6, f64::NAN);
        assert_eq!(t.get(6), 0.0);
        assert_eq!(t.find(2.999_999), 3);
    }
}
