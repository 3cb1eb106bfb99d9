//! Replay buffer with hindsight experience replay (HER).
//!
//! Episodes are stored whole (a transition becomes sampleable when its
//! episode ends) in a ring of fixed-size [`Transition`] slots, `max_len`
//! slots per episode, so memory is bounded by `capacity × 1 216 bytes`
//! (1e6 transitions ≈ 1.26 GB). Goals are relabelled at sample time with the
//! `future` strategy: with probability `1 − 1/(1 + k)` (k = 4 → 0.8) the
//! desired goal of a sampled step t is replaced by the achieved goal after a
//! uniformly drawn step j ∈ [t, T) of the same episode, and the reward is
//! recomputed by the environment's batched reward function — what
//! Stable-Baselines3's `HerReplayBuffer` does.
//!
//! Optionally a share of each minibatch comes from episodes drawn in
//! proportion to the energy they put into the object ([`energy`]); the rest
//! is uniform.
//!
//! With `n_step = n > 1` a row's reward is the discounted sum of the next
//! `k = min(n, T − t)` rewards (fewer if a step terminates), each recomputed
//! for the row's goal, and the row bootstraps from the state after step
//! `t + k − 1` with weight `γ^(k−1)` (the TD target multiplies by the
//! remaining `γ`): n-step HER.

pub mod energy;

use crate::batch::Row;
use energy::{SumTree, trajectory_energy};
use piper_protocol::transition::{GOAL, Transition, bytes};
use rand::{Rng, RngExt};
use std::collections::HashMap;

/// First bytes of a saved buffer.
const MAGIC: &[u8; 8] = b"PIPERRB1";

/// How rewards are recomputed for relabelled goals:
/// `reward(achieved, desired, out)` over a batch (the env's `compute_reward`).
pub type RewardFn = dyn Fn(&[[f64; GOAL]], &[[f64; GOAL]], &mut [f32]) + Send + Sync;

/// Replay configuration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReplayConfig {
    /// Transitions kept (rounded down to whole episodes of `max_len`).
    pub capacity: usize,
    /// Longest episode (Fetch: 50).
    pub max_len: usize,
    /// HER relabelling ratio k (0 disables HER).
    pub her_k: usize,
    /// Share of each minibatch drawn from episodes in proportion to their
    /// trajectory energy ([`energy`]); 0 = uniform (SB3).
    pub energy_share: f64,
    /// Clip of each step's energy gain (J/kg).
    pub energy_clip: f64,
    /// Rewards summed per row before bootstrapping (1 = one-step targets).
    pub n_step: usize,
    /// The discount of those sums (unused when `n_step` is 1).
    pub gamma: f64,
}

impl ReplayConfig {
    /// A uniform buffer (no energy prioritisation).
    pub fn uniform(capacity: usize, max_len: usize, her_k: usize) -> ReplayConfig {
        ReplayConfig {
            capacity,
            max_len,
            her_k,
            energy_share: 0.0,
            energy_clip: 0.5,
            n_step: 1,
            gamma: 0.0,
        }
    }
}

/// A sampled batch: which stored transitions, the goal each is trained
/// with and its reward. Nothing is copied out of the buffer; read the
/// batch with [`Replay::rows`].
#[derive(Clone, Debug, Default)]
pub struct Batch {
    /// Slot of each sampled transition.
    pub slots: Vec<usize>,
    /// The desired goal each is trained with (relabelled or its own).
    pub goals: Vec<[f32; GOAL]>,
    /// The reward for that goal (with n-step returns, the discounted sum).
    pub rewards: Vec<f32>,
    /// The slot whose next state each row bootstraps from (its own slot
    /// with one-step targets).
    pub bootstrap_slots: Vec<usize>,
    /// `γ^(k−1)` of a k-step row (1 with one-step targets).
    pub bootstrap: Vec<f32>,
    /// Which of them were relabelled.
    pub relabelled: Vec<bool>,
    /// Scratch reused across samples: the slot whose achieved goal
    /// relabels each row (if it is relabelled), the reward inputs, and the
    /// rewards of the later steps of n-step rows.
    achieved_from: Vec<Option<usize>>,
    achieved: Vec<[f64; GOAL]>,
    desired: Vec<[f64; GOAL]>,
    later: Vec<f32>,
}

/// Asks for the cache lines an update reads first from a stored record
/// (header, observations, goals and action: its first 320 bytes).
#[inline]
fn prefetch(t: &Transition) {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::{_MM_HINT_T0, _mm_prefetch};
        let p = (t as *const Transition).cast::<i8>();
        for line in 0..5 {
            // SAFETY: SSE is part of the x86_64 baseline, and a prefetch is a
            // hint that never faults, whatever the address.
            unsafe { _mm_prefetch::<_MM_HINT_T0>(p.wrapping_add(64 * line)) };
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = t;
}

/// The replay buffer.
pub struct Replay {
    config: ReplayConfig,
    slots: Vec<Transition>,
    /// Length of the episode in each episode slot (0 = empty).
    lengths: Vec<usize>,
    /// Next episode slot to write.
    head: usize,
    /// Episodes being collected, per (actor, env).
    open: HashMap<(u32, u32), Vec<Transition>>,
    stored: usize,
    /// Episode slots written at least once.
    filled: usize,
    /// Trajectory energy of each episode slot.
    energy: SumTree,
    reward: Box<RewardFn>,
}

impl Replay {
    /// An empty buffer.
    pub fn new(config: ReplayConfig, reward: Box<RewardFn>) -> Replay {
        let episodes = (config.capacity / config.max_len.max(1)).max(1);
        Replay {
            slots: Vec::with_capacity(episodes * config.max_len),
            lengths: vec![0; episodes],
            head: 0,
            open: HashMap::new(),
            stored: 0,
            filled: 0,
            energy: SumTree::new(episodes),
            config,
            reward,
        }
    }

    /// Transitions that can be sampled (complete episodes).
    pub fn len(&self) -> usize {
        self.stored
    }

    /// Whether nothing can be sampled yet.
    pub fn is_empty(&self) -> bool {
        self.stored == 0
    }

    /// Bytes of transition storage at full capacity.
    pub fn capacity_bytes(&self) -> usize {
        self.lengths.len() * self.config.max_len * std::mem::size_of::<Transition>()
    }

    /// Adds a (validated) transition; the episode is committed when its last
    /// step (`truncated` or `terminated`) arrives or it reaches `max_len`.
    pub fn push(&mut self, t: Transition) {
        let key = (t.actor, t.env);
        let ep = self.open.entry(key).or_default();
        let continues = ep
            .last()
            .is_none_or(|l| l.episode == t.episode && l.step + 1 == t.step);
        if !continues {
            if t.step != 0 {
                // A step is missing, or this is a straggler of an episode no
                // longer open: a dead actor's last records can arrive after
                // its restarted successor's first ones (iceoryx2 keeps order
                // per publisher, not across them). Dropped; the open episode
                // is kept, and one with a gap never completes: it is
                // replaced by the next episode's step 0.
                return;
            }
            // A new episode started before the old one ended (an actor
            // restart, possibly reusing the episode number): the
            // unfinished one is dropped, never half-stored.
            ep.clear();
        }
        if ep.is_empty() && t.step != 0 {
            // The rest of an episode whose beginning was lost: not stored.
            return;
        }
        let done = t.truncated != 0 || t.terminated != 0;
        ep.push(t);
        if done || ep.len() >= self.config.max_len {
            let ep = self.open.remove(&key).unwrap_or_default();
            self.commit(&ep);
        }
    }

    fn commit(&mut self, ep: &[Transition]) {
        let m = self.config.max_len;
        let slot = self.head;
        let base = slot * m;
        if self.slots.len() < base + m {
            self.slots.resize(base + m, Transition::zeroed(0, 0));
        }
        self.slots[base..base + ep.len()].copy_from_slice(ep);
        self.stored = self.stored - self.lengths[slot] + ep.len();
        self.lengths[slot] = ep.len();
        self.energy
            .set(slot, trajectory_energy(ep, self.config.energy_clip));
        self.head = (self.head + 1) % self.lengths.len();
        self.filled = (self.filled + 1).min(self.lengths.len());
    }

    /// Writes the whole buffer (stored and open episodes) to `path`.
    pub fn save(&self, path: &std::path::Path) -> std::io::Result<()> {
        let mut b = Vec::with_capacity(64 + (self.slots.len() + 64) * bytes::BYTES);
        b.extend_from_slice(MAGIC);
        let m = self.config.max_len;
        for v in [m, self.lengths.len(), self.head, self.stored, self.filled] {
            b.extend_from_slice(&(v as u64).to_le_bytes());
        }
        for &l in &self.lengths {
            b.extend_from_slice(&(l as u64).to_le_bytes());
        }
        for (e, &l) in self.lengths.iter().enumerate().take(self.filled) {
            for t in &self.slots[e * m..e * m + l] {
                bytes::write(t, &mut b);
            }
        }
        let mut open: Vec<_> = self.open.iter().collect();
        open.sort_by_key(|(k, _)| **k);
        b.extend_from_slice(&(open.len() as u64).to_le_bytes());
        for (_, ep) in open {
            b.extend_from_slice(&(ep.len() as u64).to_le_bytes());
            for t in ep {
                bytes::write(t, &mut b);
            }
        }
        std::fs::write(path, b)
    }

    /// Replaces the contents with what [`Replay::save`] wrote to `path`
    /// (same `capacity` and `max_len`).
    pub fn load(&mut self, path: &std::path::Path) -> std::io::Result<()> {
        let data = std::fs::read(path)?;
        let mut r = Reader {
            rest: data
                .strip_prefix(MAGIC.as_slice())
                .ok_or_else(|| bad_data(path, "not a PIPER replay file"))?,
            path,
        };
        let (m, episodes) = (r.word()?, r.word()?);
        if m != self.config.max_len || episodes != self.lengths.len() {
            return Err(bad_data(
                path,
                "written with another capacity or episode length",
            ));
        }
        let (head, stored, filled) = (r.word()?, r.word()?, r.word()?);
        let lengths = (0..episodes)
            .map(|_| r.word())
            .collect::<Result<Vec<_>, _>>()?;
        if head >= episodes || filled > episodes || lengths.iter().any(|&l| l > m) {
            return Err(bad_data(path, "inconsistent header"));
        }
        let mut slots = Vec::with_capacity(filled * m);
        for &l in &lengths[..filled] {
            slots.extend(r.records(l)?);
            slots.resize(slots.len() + m - l, Transition::zeroed(0, 0));
        }
        let mut open = HashMap::new();
        for _ in 0..r.word()? {
            let len = r.word()?;
            let ep = r.records(len)?;
            if let Some(f) = ep.first() {
                open.insert((f.actor, f.env), ep);
            }
        }
        let mut energy = SumTree::new(episodes);
        for (e, &l) in lengths.iter().enumerate().take(filled) {
            energy.set(
                e,
                trajectory_energy(&slots[e * m..e * m + l], self.config.energy_clip),
            );
        }
        self.slots = slots;
        self.lengths = lengths;
        self.energy = energy;
        (self.head, self.stored, self.filled, self.open) = (head, stored, filled, open);
        Ok(())
    }

    /// Samples `n` transitions, relabelling goals with HER 'future'. Each is
    /// drawn uniformly over stored transitions, or, with probability
    /// `energy_share` (while some episode has energy), from an episode drawn
    /// in proportion to its trajectory energy, at a uniform step of it.
    /// Empty if nothing is stored.
    pub fn sample(&self, n: usize, rng: &mut impl Rng, out: &mut Batch) {
        out.slots.clear();
        out.goals.clear();
        out.relabelled.clear();
        out.achieved.clear();
        out.desired.clear();
        out.rewards.clear();
        out.bootstrap_slots.clear();
        out.bootstrap.clear();
        if self.stored == 0 {
            return;
        }
        let m = self.config.max_len;
        let p_future = if self.config.her_k == 0 {
            0.0
        } else {
            1.0 - 1.0 / (1.0 + self.config.her_k as f64)
        };
        // Slots fill in order, so the filled ones are 0..filled. First all
        // the draws (each record's first lines prefetched, so the misses of
        // a batch scattered over the buffer overlap), then the reads.
        let filled = self.filled;
        let future = &mut out.achieved_from;
        future.clear();
        let energy_total = self.energy.total();
        let energy_share = if energy_total > 0.0 {
            self.config.energy_share
        } else {
            0.0
        };
        while out.slots.len() < n {
            let (e, t) = if energy_share > 0.0 && rng.random::<f64>() < energy_share {
                let e = self.energy.find(rng.random::<f64>() * energy_total);
                (e, rng.random_range(0..self.lengths[e]))
            } else {
                // Uniform over transitions: draw a slot position, reject empty ones.
                let e = rng.random_range(0..filled);
                let t = rng.random_range(0..m);
                if t >= self.lengths[e] {
                    continue;
                }
                (e, t)
            };
            let len = self.lengths[e];
            let relabel = rng.random::<f64>() < p_future;
            let goal_slot = relabel.then(|| e * m + rng.random_range(t..len));
            prefetch(&self.slots[e * m + t]);
            out.slots.push(e * m + t);
            future.push(goal_slot);
            out.relabelled.push(relabel);
        }
        for (&slot, &goal_slot) in out.slots.iter().zip(future.iter()) {
            let tr = &self.slots[slot];
            let goal = match goal_slot {
                Some(j) => self.slots[j].next_achieved_goal,
                None => tr.desired_goal,
            };
            out.achieved.push(tr.next_achieved_goal.map(f64::from));
            out.desired.push(goal.map(f64::from));
            out.goals.push(goal);
        }
        out.rewards.resize(n, 0.0);
        (self.reward)(&out.achieved, &out.desired, &mut out.rewards);
        out.bootstrap_slots.extend_from_slice(&out.slots);
        out.bootstrap.resize(n, 1.0);
        if self.config.n_step > 1 {
            self.n_step_returns(out);
        }
    }

    /// Turns the one-step rows of `out` into n-step rows: the rewards of
    /// steps `t + 1 … t + k − 1` for each row's goal (one batched call),
    /// summed with `γ^j` onto its first reward; the bootstrap slot and weight.
    fn n_step_returns(&self, out: &mut Batch) {
        let m = self.config.max_len;
        let n = self.config.n_step;
        let rows = out.slots.len();
        // The later steps of every row, after its first (already rewarded).
        out.achieved.clear();
        out.desired.clear();
        for (i, &slot) in out.slots.iter().enumerate() {
            let (e, t) = (slot / m, slot % m);
            let goal = out.goals[i].map(f64::from);
            let mut k = 1;
            while k < n && t + k < self.lengths[e] && self.slots[slot + k - 1].terminated == 0 {
                out.achieved
                    .push(self.slots[slot + k].next_achieved_goal.map(f64::from));
                out.desired.push(goal);
                k += 1;
            }
            out.bootstrap_slots[i] = slot + k - 1;
        }
        out.later.clear();
        out.later.resize(out.achieved.len(), 0.0);
        (self.reward)(&out.achieved, &out.desired, &mut out.later);
        let mut next = 0;
        for i in 0..rows {
            let k = out.bootstrap_slots[i] - out.slots[i] + 1;
            let mut ret = f64::from(out.rewards[i]);
            let mut discount = 1.0;
            for r in &out.later[next..next + k - 1] {
                discount *= self.config.gamma;
                ret += discount * f64::from(*r);
            }
            next += k - 1;
            out.rewards[i] = ret as f32;
            out.bootstrap[i] = discount as f32;
        }
    }

    /// The rows of a batch [`Replay::sample`] drew from this buffer.
    pub fn rows<'a>(
        &'a self,
        batch: &'a Batch,
    ) -> impl ExactSizeIterator<Item = Row<'a>> + Clone + 'a {
        batch
            .slots
            .iter()
            .zip(&batch.goals)
            .zip(&batch.rewards)
            .zip(batch.bootstrap_slots.iter().zip(&batch.bootstrap))
            .map(|(((&slot, goal), &reward), (&last, &bootstrap))| Row {
                t: &self.slots[slot],
                goal,
                reward,
                next: &self.slots[last],
                bootstrap,
            })
    }
}

fn bad_data(path: &std::path::Path, what: &str) -> std::io::Error {
    std::io::Error::new(
        std::io::ErrorKind::InvalidData,
        format!("{}: {what}", path.display()),
    )
}

/// Reads the little-endian words and records of a saved buffer.
struct Reader<'a> {
    rest: &'a [u8],
    path: &'a std::path::Path,
}

impl Reader<'_> {
    fn take(&mut self, n: usize) -> std::io::Result<&[u8]> {
        let (h, t) = self
            .rest
            .split_at_checked(n)
            .ok_or_else(|| bad_data(self.path, "truncated"))?;
        self.rest = t;
        Ok(h)
    }

    fn word(&mut self) -> std::io::Result<usize> {
        let mut a = [0u8; 8];
        a.copy_from_slice(self.take(8)?);
        Ok(u64::from_le_bytes(a) as usize)
    }

    fn records(&mut self, n: usize) -> std::io::Result<Vec<Transition>> {
        let path = self.path;
        let h = self.take(n.saturating_mul(bytes::BYTES))?;
        h.chunks_exact(bytes::BYTES)
            .map(|c| bytes::read(c).ok_or_else(|| bad_data(path, "truncated record")))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    fn sparse(a: &[[f64; 3]], d: &[[f64; 3]], out: &mut [f32]) {
        for ((a, d), o) in a.iter().zip(d).zip(out) {
            let dist =
                ((a[0] - d[0]).powi(2) + (a[1] - d[1]).powi(2) + (a[2] - d[2]).powi(2)).sqrt();
            *o = -f32::from(u8::from(dist > 0.05));
        }
    }

    /// Episode `ep` of env `env`: the achieved goal after step t is (ep, t, env).
    fn episode(env: u32, ep: u64, len: usize) -> Vec<Transition> {
        (0..len)
            .map(|t| {
                let mut tr = Transition::zeroed(25, 4);
                tr.env = env;
                tr.episode = ep;
                tr.step = t as u32;
                tr.next_achieved_goal = [ep as f32, t as f32, env as f32];
                tr.desired_goal = [100.0, 100.0, 100.0];
                tr.reward = -1.0;
                tr.truncated = u8::from(t + 1 == len);
                tr
            })
            .collect()
    }

    /// A 3-step row sums the rewards of steps t, t+1, t+2 for its own
    /// (possibly relabelled) goal with γ^j, and bootstraps after step t+2
    /// with γ²; near the episode's end it stops at the last step. Checked
    /// against the per-step reward of each row, recomputed here.
    #[test]
    fn n_step_rows_sum_the_rewards_for_their_goal_and_stop_at_the_episode_end() {
        let gamma = 0.9;
        let cfg = ReplayConfig {
            n_step: 3,
            gamma,
            ..ReplayConfig::uniform(1000, 50, 4)
        };
        let mut r = Replay::new(cfg, Box::new(sparse));
        for ep in 0..4 {
            for t in episode(1, ep, 50) {
                r.push(t);
            }
        }
        let mut b = Batch::default();
        r.sample(2000, &mut rand_pcg::Pcg64::seed_from_u64(5), &mut b);
        let (mut short, mut reached) = (0, 0);
        for row in r.rows(&b) {
            let t = row.t.step as usize;
            let k = 3.min(50 - t);
            assert_eq!(row.next.episode, row.t.episode);
            assert_eq!(
                row.next.step as usize,
                t + k - 1,
                "bootstraps after step t + k − 1"
            );
            let mut want = 0.0;
            for j in 0..k {
                let mut rj = [0.0f32];
                // The achieved goal after step t + j (see `episode`).
                let ag = [row.t.episode as f64, (t + j) as f64, 1.0];
                sparse(&[ag], &[row.goal.map(f64::from)], &mut rj);
                want += gamma.powi(j as i32) * f64::from(rj[0]);
                reached += usize::from(rj[0] == 0.0);
            }
            assert!(
                (f64::from(row.reward) - want).abs() < 1e-6,
                "{} vs {want}",
                row.reward
            );
            let w = gamma.powi(k as i32 - 1) as f32;
            assert!((row.bootstrap - w).abs() < 1e-7, "{} vs {w}", row.bootstrap);
            short += usize::from(k < 3);
        }
        assert!(short > 0, "some rows start within 2 steps of the end");
        assert!(
            reached > 0,
            "some relabelled goals are reached within the window"
        );
    }

    /// One-step rows (the default) bootstrap from their own transition with
    /// weight 1, so the batch is what it was before n-step returns existed.
    #[test]
    fn one_step_rows_bootstrap_from_their_own_transition() {
        let mut r = Replay::new(ReplayConfig::uniform(1000, 50, 4), Box::new(sparse));
        for t in episode(1, 0, 50) {
            r.push(t);
        }
        let mut b = Batch::default();
        r.sample(200, &mut rand_pcg::Pcg64::seed_from_u64(6), &mut b);
        for row in r.rows(&b) {
            assert!(std::ptr::eq(row.next, row.t));
            assert_eq!(row.bootstrap, 1.0);
        }
    }

    #[test]
    fn an_interrupted_episode_is_dropped_even_under_the_same_number() {
        let mut r = Replay::new(ReplayConfig::uniform(500, 50, 0), Box::new(sparse));
        // 20 steps of episode 3, then a restarted actor begins episode 3 again.
        for t in episode(1, 3, 50).into_iter().take(20) {
            r.push(t);
        }
        for t in episode(1, 3, 50) {
            r.push(t);
        }
        assert_eq!(r.len(), 50, "only the complete episode is stored");
        // A gap inside an episode also drops what came before it.
        let mut gap = episode(2, 0, 50);
        gap.remove(10);
        for t in gap {
            r.push(t);
        }
        assert_eq!(r.len(), 50);
    }

    #[test]
    fn a_dead_actors_stragglers_do_not_cost_its_successor_an_episode() {
        let mut r = Replay::new(ReplayConfig::uniform(500, 50, 0), Box::new(sparse));
        // Actor 1 dies 30 steps into episode 4; its successor (incarnation 1:
        // episodes from 1 << 32) starts, and the dead one's last queued
        // records arrive in the middle of the successor's first episode.
        let old = episode(1, 4, 50);
        let new = episode(1, 1 << 32, 50);
        for t in &old[..25] {
            r.push(*t);
        }
        for t in &new[..10] {
            r.push(*t);
        }
        for t in &old[25..30] {
            r.push(*t);
        }
        for t in &new[10..] {
            r.push(*t);
        }
        assert_eq!(r.len(), 50, "the successor's episode is stored whole");
        let mut b = Batch::default();
        r.sample(200, &mut rand_pcg::Pcg64::seed_from_u64(3), &mut b);
        assert!(
            r.rows(&b).all(|row| row.t.episode == 1 << 32),
            "never mixed"
        );
    }

    #[test]
    fn save_and_load_restore_the_exact_buffer() {
        let cfg = ReplayConfig::uniform(150, 50, 4);
        let mut r = Replay::new(cfg, Box::new(sparse));
        // 4 episodes into 3 slots (wraps), plus half an open episode.
        for ep in 0..4 {
            for t in episode(2, ep, 50) {
                r.push(t);
            }
        }
        for t in episode(3, 9, 50).into_iter().take(20) {
            r.push(t);
        }
        let dir = std::env::temp_dir().join(format!("piper-replay-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("tmp");
        let path = dir.join("replay.bin");
        r.save(&path).expect("save");
        let mut back = Replay::new(cfg, Box::new(sparse));
        back.load(&path).expect("load");
        assert_eq!(back.len(), r.len());
        let (mut b1, mut b2) = (Batch::default(), Batch::default());
        r.sample(500, &mut rand_pcg::Pcg64::seed_from_u64(5), &mut b1);
        back.sample(500, &mut rand_pcg::Pcg64::seed_from_u64(5), &mut b2);
        let rows = |r: &Replay, b: &Batch| -> Vec<(Transition, [f32; GOAL], f32)> {
            r.rows(b).map(|x| (*x.t, *x.goal, x.reward)).collect()
        };
        assert_eq!(rows(&r, &b1), rows(&back, &b2));
        // The open episode survives: finishing it commits 50 steps.
        for t in episode(3, 9, 50).into_iter().skip(20) {
            back.push(t);
        }
        assert_eq!(back.lengths.iter().filter(|&&l| l == 50).count(), 3);
        assert_eq!(back.head, 2);
        // Corrupt files are errors naming the file.
        std::fs::write(&path, b"nonsense").expect("write");
        let err = back.load(&path).expect_err("bad magic");
        assert!(err.to_string().contains("replay.bin"), "{err}");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn her_future_relabels_within_the_episode_and_recomputes_rewards() {
        let mut r = Replay::new(ReplayConfig::uniform(1000, 50, 4), Box::new(sparse));
        for ep in 0..5 {
            for t in episode(1, ep, 50) {
                r.push(t);
            }
        }
        assert_eq!(r.len(), 250);
        let mut rng = rand_pcg::Pcg64::seed_from_u64(0);
        let mut b = Batch::default();
        r.sample(20_000, &mut rng, &mut b);
        let mut relabelled = 0;
        let mut successes = 0;
        for (row, &rel) in r.rows(&b).zip(&b.relabelled) {
            let (t, goal) = (row.t, row.goal);
            if rel {
                relabelled += 1;
                // The new goal is a future achieved goal of the same episode.
                assert_eq!(goal[0], t.episode as f32);
                assert!(goal[1] >= t.step as f32 && goal[1] < 50.0);
                let expect = if goal[1] == t.step as f32 { 0.0 } else { -1.0 };
                assert_eq!(row.reward, expect, "reward recomputed");
                successes += usize::from(row.reward == 0.0);
            } else {
                assert_eq!(*goal, [100.0; 3]);
                assert_eq!(row.reward, -1.0);
            }
            // The stored transition itself is untouched.
            assert_eq!(t.desired_goal, [100.0; 3]);
        }
        let frac = relabelled as f64 / b.slots.len() as f64;
        assert!((frac - 0.8).abs() < 0.01, "future_p = 0.8: {frac}");
        assert!(successes > 0);
    }

    #[test]
    fn only_whole_episodes_are_sampled_and_memory_is_bounded() {
        let mut r = Replay::new(ReplayConfig::uniform(100, 50, 0), Box::new(sparse));
        for t in episode(0, 0, 50).into_iter().take(30) {
            r.push(t);
        }
        assert_eq!(r.len(), 0, "episode still open");
        // A restarted actor begins a new episode: the unfinished one is dropped.
        for t in episode(0, 1, 50) {
            r.push(t);
        }
        assert_eq!(r.len(), 50);
        for ep in 2..6 {
            for t in episode(0, ep, 50) {
                r.push(t);
            }
        }
        assert_eq!(r.len(), 100, "two episode slots");
        assert_eq!(r.capacity_bytes(), 100 * 1360);
        let mut b = Batch::default();
        r.sample(500, &mut rand_pcg::Pcg64::seed_from_u64(1), &mut b);
        assert!(
            r.rows(&b).all(|row| row.t.episode >= 4),
            "only the newest two episodes remain"
        );
    }

    #[test]
    fn energy_share_draws_that_share_from_episodes_that_moved_the_object() {
        let cfg = ReplayConfig {
            energy_share: 0.5,
            ..ReplayConfig::uniform(1000, 50, 4)
        };
        let mut r = Replay::new(cfg, Box::new(sparse));
        // 20 episodes; the object rests in all but episode 7, where it is
        // set moving at 1 cm per step (an energy of ½ (0.01/0.04)² J/kg).
        for ep in 0..20 {
            let mut steps = episode(1, ep, 50);
            for (t, tr) in steps.iter_mut().enumerate() {
                let x = |k: usize| if ep == 7 { 0.01 * k as f32 } else { 0.0 };
                tr.achieved_goal = [x(t), 0.0, 0.0];
                tr.next_achieved_goal = [x(t + 1), 0.0, 0.0];
            }
            for t in steps {
                r.push(t);
            }
        }
        let mut b = Batch::default();
        r.sample(20_000, &mut rand_pcg::Pcg64::seed_from_u64(2), &mut b);
        let moved = r.rows(&b).filter(|row| row.t.episode == 7).count();
        // Half the rows come from the one moving episode, plus its 1/20 of the rest.
        let expect = 0.5 + 0.5 / 20.0;
        let got = moved as f64 / 20_000.0;
        assert!((got - expect).abs() < 0.01, "{got} vs {expect}");
        // Steps of the drawn episode are uniform: both halves are sampled.
        assert!(r.rows(&b).any(|row| row.t.episode == 7 && row.t.step < 25));
        assert!(r.rows(&b).any(|row| row.t.episode == 7 && row.t.step >= 25));
        // The scores are rebuilt on load: the same draws from a reloaded buffer.
        let dir = std::env::temp_dir().join(format!("piper-replay-e-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("tmp");
        let path = dir.join("replay.bin");
        r.save(&path).expect("save");
        let mut back = Replay::new(cfg, Box::new(sparse));
        back.load(&path).expect("load");
        let mut b2 = Batch::default();
        back.sample(20_000, &mut rand_pcg::Pcg64::seed_from_u64(2), &mut b2);
        assert_eq!(b.slots, b2.slots);
        let _ = std::fs::remove_dir_all(&dir);
        // With no energy anywhere the draw is uniform, whatever the share.
        let mut still = Replay::new(cfg, Box::new(sparse));
        for ep in 0..4 {
            for mut t in episode(1, ep, 50) {
                t.next_achieved_goal = t.achieved_goal;
                still.push(t);
            }
        }
        assert_eq!(still.energy.total(), 0.0);
        still.sample(4000, &mut rand_pcg::Pcg64::seed_from_u64(4), &mut b);
        let first = still.rows(&b).filter(|row| row.t.episode == 0).count();
        assert!((first as f64 / 4000.0 - 0.25).abs() < 0.03);
    }
}
