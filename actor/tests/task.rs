//! Fetch task semantics: the parameter table against `fetch_v4.md` §1/§5,
//! the embedded reset states, and the statistics of the reset sampling.

use piper_actor::env::reward::{compute_reward, is_success, reward_single};
use piper_actor::env::task::{
    OBJECT_QPOS_ADR, RewardType, TaskId, TaskKind, TaskParams, sample_goal, sample_object_xy,
    sample_reset, task_rng,
};

const SEEDS: u64 = 10_000;

fn params(kind: TaskKind) -> TaskParams {
    TaskId {
        kind,
        reward: RewardType::Sparse,
    }
    .params()
}

fn assert_close(got: f64, want: f64, tol: f64, what: &str) {
    assert!(
        (got - want).abs() <= tol,
        "{what}: got {got}, want {want} ± {tol}"
    );
}

#[test]
fn parameter_table_matches_spec() {
    struct Row {
        kind: TaskKind,
        xml: &'static str,
        has_object: bool,
        block_gripper: bool,
        extra_height: f64,
        in_air: bool,
        offset: [f64; 3],
        obj_range: f64,
        target_range: f64,
        slides: [f64; 3],
        object: Option<[f64; 7]>,
        nq_nv_nu: (usize, usize, usize),
        obs: usize,
        // spec §5 table (6 decimals) and height_offset (10 decimals)
        gripper: [f64; 3],
        height: Option<f64>,
    }
    let cube = Some([1.25, 0.53, 0.4, 1.0, 0.0, 0.0, 0.0]);
    let rows = [
        Row {
            kind: TaskKind::Reach,
            xml: "reach.xml",
            has_object: false,
            block_gripper: true,
            extra_height: 0.2,
            in_air: true,
            offset: [0.0; 3],
            obj_range: 0.15,
            target_range: 0.15,
            slides: [0.4049, 0.48, 0.0],
            object: None,
            nq_nv_nu: (15, 15, 0),
            obs: 10,
            gripper: [1.341834, 0.749101, 0.534732],
            height: None,
        },
        Row {
            kind: TaskKind::Push,
            xml: "push.xml",
            has_object: true,
            block_gripper: true,
            extra_height: 0.0,
            in_air: false,
            offset: [0.0; 3],
            obj_range: 0.15,
            target_range: 0.15,
            slides: [0.405, 0.48, 0.0],
            object: cube,
            nq_nv_nu: (22, 21, 0),
            obs: 25,
            gripper: [1.363127, 0.749099, 0.416011],
            height: Some(0.4248922232),
        },
        Row {
            kind: TaskKind::Slide,
            xml: "slide.xml",
            has_object: true,
            block_gripper: true,
            extra_height: -0.02,
            in_air: false,
            offset: [0.4, 0.0, 0.0],
            obj_range: 0.1,
            target_range: 0.3,
            slides: [0.05, 0.48, 0.0],
            object: Some([1.7, 1.1, 0.41, 1.0, 0.0, 0.0, 0.0]),
            nq_nv_nu: (22, 21, 0),
            obs: 25,
            gripper: [1.013271, 0.749153, 0.415500],
            height: Some(0.4199995542),
        },
        Row {
            kind: TaskKind::PickAndPlace,
            xml: "pick_and_place.xml",
            has_object: true,
            block_gripper: false,
            extra_height: 0.2,
            in_air: true,
            offset: [0.0; 3],
            obj_range: 0.15,
            target_range: 0.15,
            slides: [0.405, 0.48, 0.0],
            object: cube,
            nq_nv_nu: (22, 21, 2),
            obs: 25,
            gripper: [1.341934, 0.749101, 0.534732],
            height: Some(0.4248922232),
        },
    ];
    for row in rows {
        for reward in [RewardType::Sparse, RewardType::Dense] {
            let id = TaskId {
                kind: row.kind,
                reward,
            };
            let p = id.params();
            let k = id.to_string();
            assert_eq!(p.id, id);
            assert_eq!(p.reward_type, reward, "{k}");
            assert_eq!(p.model_file, row.xml, "{k}");
            assert!(
                std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                    .join("../assets/fetch")
                    .join(p.model_file)
                    .is_file(),
                "{k}: model file missing"
            );
            assert_eq!(p.has_object, row.has_object, "{k}");
            assert_eq!(p.block_gripper, row.block_gripper, "{k}");
            assert_eq!(p.gripper_extra_height, row.extra_height, "{k}");
            assert_eq!(p.target_in_the_air, row.in_air, "{k}");
            assert_eq!(p.target_offset, row.offset, "{k}");
            assert_eq!(p.obj_range, row.obj_range, "{k}");
            assert_eq!(p.target_range, row.target_range, "{k}");
            assert_eq!(p.distance_threshold, 0.05, "{k}");
            assert_eq!(p.n_substeps, 20, "{k}");
            assert_eq!(p.timestep, 0.002, "{k}");
            assert_close(p.dt(), 0.04, 1e-15, &k);
            assert_eq!(p.max_episode_steps, 50, "{k}");
            assert_eq!(p.obs_dim, row.obs, "{k}");
            assert_eq!(p.goal_dim, 3, "{k}");
            assert_eq!(p.action_dim, 4, "{k}");
            assert_eq!((p.nq, p.nv, p.nu), row.nq_nv_nu, "{k}");
            assert_eq!(p.init_base_slides, row.slides, "{k}");
            assert_eq!(p.init_object_qpos, row.object, "{k}");
            assert_eq!(p.initial_qpos.len(), p.nq, "{k}");
            assert_eq!(p.initial_qvel.len(), p.nv, "{k}");
            assert_close(p.initial_time, 0.4, 1e-12, &k);
            for i in 0..3 {
                assert_close(p.initial_gripper_xpos[i], row.gripper[i], 5e-7, &k);
                // The base slides barely move during the warm-up.
                assert_close(p.initial_qpos[i], row.slides[i], 1e-6, &k);
            }
            match (p.height_offset, row.height) {
                (Some(h), Some(want)) => assert_close(h, want, 5e-11, &k),
                (None, None) => {}
                other => panic!("{k}: height_offset {other:?}"),
            }
            if let Some(obj) = row.object {
                // Object x/y barely moved during the warm-up (< 1e-7 m); its z
                // settled onto the table, matching height_offset (which was
                // read one substep earlier).
                let q = &p.initial_qpos[OBJECT_QPOS_ADR..];
                assert_close(q[0], obj[0], 1e-6, &k);
                assert_close(q[1], obj[1], 1e-6, &k);
                assert_close(q[2], p.height_offset.unwrap_or(f64::NAN), 1e-8, &k);
                assert_close(q[3], 1.0, 1e-9, &k);
            }
        }
    }
}

#[test]
fn reset_state_values_match_spec() {
    // Spec §5: "Push initial arm qpos (dofs 6..12) = [...], torso 0.00126,
    // head_tilt 0.060029, object z 0.424892", and full-precision values of
    // the stored file.
    let p = params(TaskKind::Push);
    let arm = [
        0.011638, -0.580433, -0.004579, 1.42153, 0.001453, 0.69024, 0.007242,
    ];
    for (i, want) in arm.iter().enumerate() {
        assert_close(p.initial_qpos[6 + i], *want, 5e-7, "push arm qpos");
    }
    assert_close(p.initial_qpos[3], 0.00126, 5e-6, "torso");
    assert_close(p.initial_qpos[5], 0.060029, 5e-7, "head tilt");
    assert_close(p.initial_qpos[17], 0.424892, 5e-7, "object z");
    // Bit-exact parse (serde_json float_roundtrip) of a few stored values.
    assert_eq!(p.initial_qpos[7], -0.5804334278563196);
    assert_eq!(p.initial_qvel[9], 0.10969059735857131);
    assert_eq!(p.initial_qpos[19], -5.342076915927073e-19);
    assert_eq!(p.height_offset, Some(0.4248922232488584));
    let s = params(TaskKind::Slide);
    assert_eq!(s.height_offset, Some(0.4199995542266115));
    let r = params(TaskKind::Reach);
    assert_eq!(
        r.initial_gripper_xpos,
        [1.3418337013861898, 0.7491010210236664, 0.5347323744980056]
    );
    // qvel is non-zero: the arm is still moving after the warm-up.
    assert!(p.initial_qvel[6..13].iter().any(|v| v.abs() > 1e-3));
}

#[test]
fn every_stored_number_parses_exactly() {
    // serde_json's float parser (with the features this crate enables) gives
    // the correctly rounded value for every number token in the file.
    let text = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets/fetch/reset_states.json"),
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let mut n = 0;
    for tok in text.split(|c: char| !(c.is_ascii_digit() || "+-.eE".contains(c))) {
        // Keep numbers only (not the `e` of words such as `initial_time`).
        let digits = tok.strip_prefix('-').unwrap_or(tok);
        if !digits.starts_with(|c: char| c.is_ascii_digit()) {
            continue;
        }
        let exact: f64 = tok.parse().unwrap_or_else(|e| panic!("{tok}: {e}"));
        let serde: f64 = serde_json::from_str(tok).unwrap_or_else(|e| panic!("{tok}: {e}"));
        assert_eq!(serde.to_bits(), exact.to_bits(), "{tok}");
        n += 1;
    }
    assert!(n >= 200, "{n} numbers");
}

/// Mean of `n` uniform draws on an interval of half-width `r` lies within
/// 5 standard errors of the centre.
fn mean_tol(r: f64, n: usize) -> f64 {
    5.0 * r / (3.0 * n as f64).sqrt()
}

#[test]
fn object_sampling_statistics() {
    for kind in [TaskKind::Push, TaskKind::Slide, TaskKind::PickAndPlace] {
        let p = params(kind);
        let g = p.initial_gripper_xpos;
        let r = p.obj_range;
        let (mut sum, mut min_norm, mut max_abs) = ([0.0; 2], f64::INFINITY, 0.0_f64);
        for seed in 0..SEEDS {
            let xy = sample_object_xy(&p, &mut task_rng(seed));
            let off = [xy[0] - g[0], xy[1] - g[1]];
            let norm = (off[0] * off[0] + off[1] * off[1]).sqrt();
            min_norm = min_norm.min(norm);
            for i in 0..2 {
                max_abs = max_abs.max(off[i].abs());
                sum[i] += off[i];
            }
        }
        assert!(min_norm >= 0.1, "{kind:?}: min offset {min_norm}");
        assert!(max_abs <= r + 1e-12, "{kind:?}: max |offset| {max_abs}");
        // Fills the square: the extremes come close to ±obj_range.
        assert!(max_abs > 0.99 * r, "{kind:?}: max |offset| {max_abs}");
        for s in sum {
            // The accepted region is symmetric: mean offset ≈ 0.
            assert_close(
                s / SEEDS as f64,
                0.0,
                mean_tol(r, SEEDS as usize),
                "object mean",
            );
        }
    }
}

#[test]
fn goal_sampling_statistics() {
    for kind in TaskKind::ALL {
        let p = params(kind);
        let g = p.initial_gripper_xpos;
        let tr = p.target_range;
        let centre = [g[0] + p.target_offset[0], g[1] + p.target_offset[1], g[2]];
        let mut sum = [0.0; 3];
        let (mut in_air, mut air_sum) = (0usize, 0.0);
        for seed in 0..SEEDS {
            let s = sample_reset(&p, &mut task_rng(seed));
            assert_eq!(s.object_xy.is_some(), p.has_object);
            let goal = s.goal;
            for i in 0..2 {
                assert!(
                    (goal[i] - centre[i]).abs() <= tr + 1e-12,
                    "{kind:?} seed {seed}: goal {goal:?}"
                );
                sum[i] += goal[i];
            }
            match kind {
                TaskKind::Reach => {
                    assert!((goal[2] - centre[2]).abs() <= tr + 1e-12, "{goal:?}");
                    sum[2] += goal[2];
                }
                TaskKind::Push | TaskKind::Slide => {
                    assert_eq!(Some(goal[2]), p.height_offset, "{kind:?}");
                }
                TaskKind::PickAndPlace => {
                    let h = p.height_offset.unwrap_or(f64::NAN);
                    assert!(goal[2] >= h && goal[2] <= h + 0.45, "{goal:?}");
                    if goal[2] != h {
                        in_air += 1;
                        air_sum += goal[2] - h;
                    }
                }
            }
        }
        let n = SEEDS as f64;
        let dims = if kind == TaskKind::Reach { 3 } else { 2 };
        for i in 0..dims {
            assert_close(
                sum[i] / n,
                centre[i],
                mean_tol(tr, SEEDS as usize),
                "goal mean",
            );
        }
        if kind == TaskKind::PickAndPlace {
            let frac = in_air as f64 / n;
            assert_close(frac, 0.5, 5.0 * (0.25 / n).sqrt(), "in-air fraction");
            let mean_height = air_sum / in_air as f64;
            assert_close(mean_height, 0.225, mean_tol(0.225, in_air), "in-air height");
        }
    }
}

#[test]
fn slide_goal_offset() {
    let p = params(TaskKind::Slide);
    let g = p.initial_gripper_xpos;
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for seed in 0..SEEDS {
        let goal = sample_goal(&p, &mut task_rng(seed));
        lo = lo.min(goal[0] - g[0]);
        hi = hi.max(goal[0] - g[0]);
    }
    // x offset ∈ 0.4 ± 0.3, filling the interval.
    assert!((0.1 - 1e-12..0.11).contains(&lo), "{lo}");
    assert!((0.69..=0.7 + 1e-12).contains(&hi), "{hi}");
}

#[test]
fn draw_order_object_then_goal() {
    let p = params(TaskKind::PickAndPlace);
    for seed in [0, 1, 42, 9999] {
        let mut rng = task_rng(seed);
        let xy = sample_object_xy(&p, &mut rng);
        let goal = sample_goal(&p, &mut rng);
        let s = sample_reset(&p, &mut task_rng(seed));
        assert_eq!(s.object_xy, Some(xy));
        assert_eq!(s.goal, goal);
    }
}

#[test]
fn sampling_is_deterministic() {
    for id in TaskId::ALL {
        let p = id.params();
        for seed in [0, 1, 7, u64::MAX] {
            let a: Vec<_> = {
                let mut rng = task_rng(seed);
                (0..20).map(|_| sample_reset(&p, &mut rng)).collect()
            };
            let b: Vec<_> = {
                let mut rng = task_rng(seed);
                (0..20).map(|_| sample_reset(&p, &mut rng)).collect()
            };
            assert_eq!(a, b, "{id} seed {seed}");
        }
        let a = sample_reset(&p, &mut task_rng(1));
        let b = sample_reset(&p, &mut task_rng(2));
        assert_ne!(a, b, "{id}");
    }
    // Sparse and dense variants draw the same samples.
    let s = sample_reset(&TaskId::ALL[6].params(), &mut task_rng(3));
    let d = sample_reset(&TaskId::ALL[7].params(), &mut task_rng(3));
    assert_eq!(s, d);
}

#[test]
fn works_with_dyn_rng() {
    let p = params(TaskKind::Push);
    let mut rng = task_rng(5);
    let dyn_rng: &mut dyn rand::Rng = &mut rng;
    let s = sample_reset(&p, dyn_rng);
    assert_eq!(s, sample_reset(&p, &mut task_rng(5)));
}

#[test]
fn reset_sample_rewards() {
    // The reward module with the task threshold on sampled goals: the
    // initial object is never already at the goal in more than a few cases,
    // and the batched call agrees with the per-element one.
    let p = params(TaskKind::Push);
    let n = 1000;
    let mut achieved = Vec::with_capacity(n);
    let mut desired = Vec::with_capacity(n);
    for seed in 0..n as u64 {
        let s = sample_reset(&p, &mut task_rng(seed));
        let q = p.reset_qpos(&s);
        achieved.push([q[15], q[16], q[17]]);
        desired.push(s.goal);
    }
    for reward in [RewardType::Sparse, RewardType::Dense] {
        let mut out = vec![0.0_f32; n];
        compute_reward(&achieved, &desired, reward, p.distance_threshold, &mut out);
        for i in 0..n {
            let one = reward_single(&achieved[i], &desired[i], reward, p.distance_threshold);
            assert_eq!(out[i].to_bits(), one.to_bits());
            let success = is_success(&achieved[i], &desired[i], p.distance_threshold);
            if reward == RewardType::Sparse {
                assert_eq!(success, out[i] == 0.0);
            }
        }
    }
}
