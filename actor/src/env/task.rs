//! Physics-independent task semantics of the Gymnasium-Robotics `Fetch*-v4`
//! environments (spec `fetch_v4.md` §1, §4, §5): task ids, the per-task
//! parameter table, the stored post-warm-up reset states, and the reset-time
//! sampling of the object position and the goal.
//!
//! # Random numbers
//!
//! Gymnasium draws from `numpy.random.Generator(PCG64(SeedSequence(seed)))`.
//! We use [`TaskRng`] (`rand_pcg::Pcg64`, seeded with
//! [`SeedableRng::seed_from_u64`], see [`task_rng`]) and do **not** reproduce
//! numpy's stream: a given seed gives different numbers here than in gym.
//! What is reproduced is the distribution and the draw order: every uniform
//! variate is computed with numpy's formula `low + (high - low) · u`, `u` a
//! 53-bit uniform in `[0, 1)` (the same construction as numpy's
//! `next_double`), and the variates are drawn in gym's order (see
//! [`sample_reset`]).

use std::collections::BTreeMap;
use std::f64::consts::SQRT_2;
use std::fmt;
use std::str::FromStr;
use std::sync::OnceLock;

use rand::{Rng, RngExt, SeedableRng};
use serde::Deserialize;

/// The generator used for reset sampling (PCG XSL-RR 128/64, the algorithm
/// of numpy's `PCG64`; seeded differently, see the module docs).
pub type TaskRng = rand_pcg::Pcg64;

/// A [`TaskRng`] seeded from a `u64` with [`SeedableRng::seed_from_u64`].
/// The same seed always gives the same stream (on every platform).
pub fn task_rng(seed: u64) -> TaskRng {
    TaskRng::seed_from_u64(seed)
}

pub use piper_protocol::fetch::TaskKind;

/// Reward variant (`reward_type` of the gym env).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum RewardType {
    /// `-(d > threshold)`: −1 until the goal is reached, then (−)0.
    Sparse,
    /// `-d`, the negative goal distance (`Fetch*Dense-v4`).
    Dense,
}

impl RewardType {
    /// `"sparse"` or `"dense"` (Gymnasium-Robotics' `reward_type`).
    pub fn name(self) -> &'static str {
        match self {
            RewardType::Sparse => "sparse",
            RewardType::Dense => "dense",
        }
    }
}

impl FromStr for RewardType {
    type Err = String;

    /// `"sparse"` or `"dense"`.
    fn from_str(s: &str) -> Result<Self, String> {
        [RewardType::Sparse, RewardType::Dense]
            .into_iter()
            .find(|r| r.name() == s)
            .ok_or_else(|| format!("reward type '{s}' is not sparse or dense"))
    }
}

/// A registered environment id, e.g. `FetchPush-v4` or `FetchPushDense-v4`.
///
/// Parse with [`str::parse`]; [`fmt::Display`] prints the canonical id, so
/// `id.to_string().parse() == Ok(id)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct TaskId {
    /// Which task.
    pub kind: TaskKind,
    /// Which reward.
    pub reward: RewardType,
}

impl TaskId {
    /// The eight registered ids, sparse then dense for each task.
    pub const ALL: [TaskId; 8] = {
        let mut all = [TaskId {
            kind: TaskKind::Reach,
            reward: RewardType::Sparse,
        }; 8];
        let mut i = 0;
        while i < 4 {
            all[2 * i].kind = TaskKind::ALL[i];
            all[2 * i + 1].kind = TaskKind::ALL[i];
            all[2 * i + 1].reward = RewardType::Dense;
            i += 1;
        }
        all
    };

    /// The task's parameters (spec §1 and §5) with the stored reset state.
    ///
    /// The dense variant has the same parameters as the sparse one except
    /// [`TaskParams::reward_type`] (and [`TaskParams::id`]).
    ///
    /// # Panics
    ///
    /// Only if the reset-state data embedded at build time
    /// (`assets/fetch/reset_states.json`) is malformed, which the crate's
    /// tests rule out.
    pub fn params(&self) -> TaskParams {
        TaskParams::new(*self)
    }
}

impl fmt::Display for TaskId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let dense = match self.reward {
            RewardType::Sparse => "",
            RewardType::Dense => "Dense",
        };
        write!(f, "Fetch{}{dense}-v4", self.kind.name())
    }
}

/// Error of parsing a [`TaskId`]: the string is not one of the eight ids.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error(
    "unknown Fetch task id {0:?}; valid ids: FetchReach-v4, FetchPush-v4, FetchSlide-v4, \
     FetchPickAndPlace-v4, FetchReachDense-v4, FetchPushDense-v4, FetchSlideDense-v4, \
     FetchPickAndPlaceDense-v4"
)]
pub struct ParseTaskIdError(pub String);

impl FromStr for TaskId {
    type Err = ParseTaskIdError;

    /// Exact, case-sensitive match of one of the eight registered ids.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        TaskId::ALL
            .into_iter()
            .find(|id| id.to_string() == s)
            .ok_or_else(|| ParseTaskIdError(s.to_owned()))
    }
}

/// qpos address of `object0:joint` (free joint: x, y, z, qw, qx, qy, qz) in
/// the object tasks; its dof address is the same (15..21).
pub const OBJECT_QPOS_ADR: usize = 15;

/// Per-task parameters: the constructor arguments of `MujocoFetch<Task>Env`
/// (spec §1), the common constants, and the reset state stored after the
/// construction warm-up (spec §5, `assets/fetch/reset_states.json`).
#[derive(Debug, Clone, PartialEq)]
pub struct TaskParams {
    /// The id these parameters belong to.
    pub id: TaskId,
    /// Reward variant (from the id).
    pub reward_type: RewardType,
    /// Model file, relative to `assets/fetch/`: `reach.xml`, `push.xml`,
    /// `slide.xml` or `pick_and_place.xml`.
    pub model_file: &'static str,
    /// Whether there is an object (`object0`); false only for Reach.
    pub has_object: bool,
    /// Fingers held closed (gripper action ignored, finger qpos zeroed after
    /// every step); false only for PickAndPlace.
    pub block_gripper: bool,
    /// Height added to the warm-up mocap target (m); used only by the
    /// construction warm-up, which we replace by the stored reset state.
    pub gripper_extra_height: f64,
    /// Whether half of the goals are lifted above the table (only has an
    /// effect with an object, i.e. PickAndPlace).
    pub target_in_the_air: bool,
    /// Added to object-task goals before the height is set (Slide: `[0.4, 0, 0]`).
    pub target_offset: [f64; 3],
    /// Half-width (m) of the square the object's initial x/y offset from
    /// the gripper is drawn from (unused by Reach).
    pub obj_range: f64,
    /// Half-width (m) of the cube the goal offset is drawn from.
    pub target_range: f64,
    /// Success / sparse-reward distance threshold (m): 0.05.
    pub distance_threshold: f64,
    /// Physics substeps per env step: 20.
    pub n_substeps: usize,
    /// Physics timestep (s): 0.002.
    pub timestep: f64,
    /// TimeLimit of the registration: 50 steps.
    pub max_episode_steps: usize,
    /// Observation length: 10 (Reach) or 25.
    pub obs_dim: usize,
    /// Goal length: 3.
    pub goal_dim: usize,
    /// Action length: 4 (dx, dy, dz, gripper), each in [−1, 1].
    pub action_dim: usize,
    /// Number of generalised coordinates of the full MuJoCo model (15 or 22).
    pub nq: usize,
    /// Number of degrees of freedom (15 or 21).
    pub nv: usize,
    /// Number of actuators (2 for PickAndPlace, else 0).
    pub nu: usize,
    /// The constructor's `initial_qpos` for `robot0:slide0/1/2` (the base
    /// position set before the warm-up; informational, already contained in
    /// [`TaskParams::initial_qpos`]).
    pub init_base_slides: [f64; 3],
    /// The constructor's `initial_qpos` for `object0:joint` (before the
    /// warm-up); `None` for Reach.
    pub init_object_qpos: Option<[f64; 7]>,
    /// Simulation time after the warm-up, restored at every reset (≈ 0.4 s).
    pub initial_time: f64,
    /// qpos at every reset before the object is placed (MuJoCo layout, full
    /// model, length [`TaskParams::nq`]).
    pub initial_qpos: Vec<f64>,
    /// qvel at every reset (non-zero: the arm is still moving after the
    /// warm-up; length [`TaskParams::nv`]).
    pub initial_qvel: Vec<f64>,
    /// Position of the `robot0:grip` site after the warm-up: the centre of
    /// the object and goal sampling.
    pub initial_gripper_xpos: [f64; 3],
    /// z of the object's site after the warm-up: the goal height of the
    /// object tasks (on the table). `Some` exactly when
    /// [`TaskParams::has_object`].
    pub height_offset: Option<f64>,
}

impl TaskParams {
    fn new(id: TaskId) -> TaskParams {
        let (model_file, gripper_extra_height, target_in_the_air) = match id.kind {
            TaskKind::Reach => ("reach.xml", 0.2, true),
            TaskKind::Push => ("push.xml", 0.0, false),
            TaskKind::Slide => ("slide.xml", -0.02, false),
            TaskKind::PickAndPlace => ("pick_and_place.xml", 0.2, true),
        };
        let has_object = id.kind.has_object();
        let block_gripper = !id.kind.gripper_opens();
        let (target_offset, obj_range, target_range) = match id.kind {
            TaskKind::Slide => ([0.4, 0.0, 0.0], 0.1, 0.3),
            _ => ([0.0; 3], 0.15, 0.15),
        };
        let init_base_slides = match id.kind {
            TaskKind::Reach => [0.4049, 0.48, 0.0],
            TaskKind::Slide => [0.05, 0.48, 0.0],
            TaskKind::Push | TaskKind::PickAndPlace => [0.405, 0.48, 0.0],
        };
        let init_object_qpos = match id.kind {
            TaskKind::Reach => None,
            TaskKind::Slide => Some([1.7, 1.1, 0.41, 1.0, 0.0, 0.0, 0.0]),
            TaskKind::Push | TaskKind::PickAndPlace => Some([1.25, 0.53, 0.4, 1.0, 0.0, 0.0, 0.0]),
        };
        let (nq, nv, obs_dim) = if has_object {
            (22, 21, 25)
        } else {
            (15, 15, 10)
        };
        let nu = if id.kind == TaskKind::PickAndPlace {
            2
        } else {
            0
        };

        let state = reset_state(id.kind, nq, nv, has_object);
        TaskParams {
            id,
            reward_type: id.reward,
            model_file,
            has_object,
            block_gripper,
            gripper_extra_height,
            target_in_the_air,
            target_offset,
            obj_range,
            target_range,
            distance_threshold: 0.05,
            n_substeps: piper_protocol::fetch::SUBSTEPS,
            timestep: piper_protocol::fetch::TIMESTEP,
            max_episode_steps: 50,
            obs_dim,
            goal_dim: 3,
            action_dim: 4,
            nq,
            nv,
            nu,
            init_base_slides,
            init_object_qpos,
            initial_time: state.initial_time,
            initial_qpos: state.initial_qpos.clone(),
            initial_qvel: state.initial_qvel.clone(),
            initial_gripper_xpos: state.initial_gripper_xpos,
            height_offset: state.height_offset,
        }
    }

    /// Control period `n_substeps · timestep` = 0.04 s (gym's `dt`).
    pub fn dt(&self) -> f64 {
        self.timestep * self.n_substeps as f64
    }

    /// Robot dofs that move, the leading ones of the 7 arm joints and 2
    /// fingers: 7 when the task locks the fingers, else 9.
    pub fn free_dofs(&self) -> usize {
        if self.block_gripper {
            super::control::ARM
        } else {
            super::control::N
        }
    }

    /// The qpos of a reset: [`TaskParams::initial_qpos`] with the object's
    /// x/y replaced by `sample.object_xy` (z and orientation stay those of
    /// the stored state), as `_reset_sim` does. For Reach (or
    /// `object_xy == None`) this is `initial_qpos` unchanged.
    pub fn reset_qpos(&self, sample: &ResetSample) -> Vec<f64> {
        let mut qpos = self.initial_qpos.clone();
        if self.has_object
            && let Some(xy) = sample.object_xy
            && let Some(slot) = qpos.get_mut(OBJECT_QPOS_ADR..OBJECT_QPOS_ADR + 2)
        {
            slot.copy_from_slice(&xy);
        }
        qpos
    }
}

/// One task's entry of `assets/fetch/reset_states.json`.
#[derive(Debug, Deserialize)]
struct ResetState {
    initial_qpos: Vec<f64>,
    initial_qvel: Vec<f64>,
    initial_time: f64,
    initial_gripper_xpos: [f64; 3],
    height_offset: Option<f64>,
}

/// The reset states of spec §5 (Gymnasium-Robotics 1.4.2 on MuJoCo 3.11.0),
/// keyed by the sparse id (`FetchPush-v4`, ...).
const RESET_STATES_JSON: &str = include_str!("../../../assets/fetch/reset_states.json");

fn reset_states() -> &'static BTreeMap<String, ResetState> {
    static STATES: OnceLock<BTreeMap<String, ResetState>> = OnceLock::new();
    STATES.get_or_init(|| match serde_json::from_str(RESET_STATES_JSON) {
        Ok(states) => states,
        Err(e) => panic!("embedded assets/fetch/reset_states.json is malformed: {e}"),
    })
}

/// The stored reset state of `kind`, checked against the model sizes.
fn reset_state(kind: TaskKind, nq: usize, nv: usize, has_object: bool) -> &'static ResetState {
    let key = TaskId {
        kind,
        reward: RewardType::Sparse,
    }
    .to_string();
    let Some(state) = reset_states().get(&key) else {
        panic!("assets/fetch/reset_states.json has no entry {key:?}");
    };
    if state.initial_qpos.len() != nq
        || state.initial_qvel.len() != nv
        || state.height_offset.is_some() != has_object
    {
        panic!(
            "assets/fetch/reset_states.json entry {key:?} does not fit the model: qpos {} (nq {nq}), \
             qvel {} (nv {nv}), height_offset {:?} (has_object {has_object})",
            state.initial_qpos.len(),
            state.initial_qvel.len(),
            state.height_offset
        );
    }
    state
}

/// `low + (high - low) · u`, `u` uniform in `[0, 1)` with 53 random bits:
/// numpy's `Generator.uniform(low, high)` arithmetic.
fn uniform<R: Rng + ?Sized>(rng: &mut R, low: f64, high: f64) -> f64 {
    low + (high - low) * rng.random::<f64>()
}

/// The object's initial x/y (`_reset_sim`): `initial_gripper_xpos[:2] +
/// U(-obj_range, obj_range)` per axis (x drawn first), redrawn (both axes)
/// while the distance from `initial_gripper_xpos[:2]` is below 0.1 m.
///
/// The rejection test uses `(gripper + offset) − gripper`, like gym, so the
/// returned position itself is ≥ 0.1 m away. Only meaningful for tasks with
/// an object ([`sample_reset`] calls it only then).
///
/// # Panics
///
/// If `p.obj_range · √2 ≤ 0.1` (no offset could be accepted; gym would loop
/// forever). Never for the parameters of [`TaskId::params`].
pub fn sample_object_xy(p: &TaskParams, rng: &mut (impl Rng + ?Sized)) -> [f64; 2] {
    assert!(
        p.obj_range * SQRT_2 > 0.1,
        "obj_range {} admits no object offset of norm >= 0.1",
        p.obj_range
    );
    let [gx, gy, _] = p.initial_gripper_xpos;
    loop {
        let x = gx + uniform(rng, -p.obj_range, p.obj_range);
        let y = gy + uniform(rng, -p.obj_range, p.obj_range);
        let (dx, dy) = (x - gx, y - gy);
        if (dx * dx + dy * dy).sqrt() >= 0.1 {
            return [x, y];
        }
    }
}

/// The goal of a reset (`_sample_goal`, spec §5), drawing in gym's order.
///
/// - Reach: `initial_gripper_xpos + U(-target_range, target_range, 3)`.
/// - Object tasks: `initial_gripper_xpos + U(-tr, tr, 3) + target_offset`,
///   then `z = height_offset`; if `target_in_the_air` (PickAndPlace), a coin
///   `U(0, 1) < 0.5` and, only when it succeeds, `z += U(0, 0.45)`.
///
/// # Panics
///
/// If `p.has_object` but `p.height_offset` is `None` (inconsistent
/// hand-made parameters; never for [`TaskId::params`]).
pub fn sample_goal(p: &TaskParams, rng: &mut (impl Rng + ?Sized)) -> [f64; 3] {
    let tr = p.target_range;
    let mut goal = p.initial_gripper_xpos;
    for g in &mut goal {
        *g += uniform(rng, -tr, tr);
    }
    if p.has_object {
        for (g, off) in goal.iter_mut().zip(p.target_offset) {
            *g += off;
        }
        let Some(height_offset) = p.height_offset else {
            panic!("TaskParams with has_object need height_offset");
        };
        goal[2] = height_offset;
        if p.target_in_the_air && uniform(rng, 0.0, 1.0) < 0.5 {
            goal[2] += uniform(rng, 0.0, 0.45);
        }
    }
    goal
}

/// Everything a reset draws.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ResetSample {
    /// Object x/y ([`sample_object_xy`]); `None` for Reach.
    pub object_xy: Option<[f64; 2]>,
    /// Goal ([`sample_goal`]).
    pub goal: [f64; 3],
}

/// A full reset draw in gym's order: the object position (object tasks;
/// rejection loop) and then the goal. Apply it with
/// [`TaskParams::reset_qpos`].
///
/// # Panics
///
/// As [`sample_object_xy`] and [`sample_goal`] (never for the parameters of
/// [`TaskId::params`]).
pub fn sample_reset(p: &TaskParams, rng: &mut (impl Rng + ?Sized)) -> ResetSample {
    let object_xy = p.has_object.then(|| sample_object_xy(p, rng));
    let goal = sample_goal(p, rng);
    ResetSample { object_xy, goal }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ids_round_trip() {
        let names = [
            "FetchReach-v4",
            "FetchReachDense-v4",
            "FetchPush-v4",
            "FetchPushDense-v4",
            "FetchSlide-v4",
            "FetchSlideDense-v4",
            "FetchPickAndPlace-v4",
            "FetchPickAndPlaceDense-v4",
        ];
        for (id, name) in TaskId::ALL.iter().zip(names) {
            assert_eq!(id.to_string(), name);
            assert_eq!(name.parse::<TaskId>(), Ok(*id));
        }
        let push_dense: TaskId = "FetchPushDense-v4"
            .parse()
            .unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(push_dense.kind, TaskKind::Push);
        assert_eq!(push_dense.reward, RewardType::Dense);
    }

    #[test]
    fn bad_ids_rejected() {
        for bad in [
            "",
            "FetchPush-v3",
            "FetchPush-v1",
            "fetchpush-v4",
            "FetchPush",
            " FetchPush-v4",
            "FetchPush-v4 ",
            "FetchPushDense",
            "FetchDensePush-v4",
            "FetchPickandPlace-v4",
            "gymnasium_robotics/FetchPush-v4",
        ] {
            let err = bad.parse::<TaskId>().err();
            assert_eq!(err, Some(ParseTaskIdError(bad.to_owned())), "{bad:?}");
        }
        let msg = ParseTaskIdError("x".into()).to_string();
        for id in TaskId::ALL {
            assert!(msg.contains(&id.to_string()), "{msg}");
        }
    }

    #[test]
    fn reset_qpos_places_object() {
        let p = TaskId::ALL[2].params();
        let s = ResetSample {
            object_xy: Some([1.1, 0.6]),
            goal: [0.0; 3],
        };
        let q = p.reset_qpos(&s);
        assert_eq!(&q[15..17], &[1.1, 0.6]);
        assert_eq!(&q[..15], &p.initial_qpos[..15]);
        assert_eq!(&q[17..], &p.initial_qpos[17..]);
        let reach = TaskId::ALL[0].params();
        assert_eq!(reach.reset_qpos(&s), reach.initial_qpos);
    }
}
