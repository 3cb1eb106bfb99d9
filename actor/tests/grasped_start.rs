//! A grasped start (`ResetOverrides::grasped`) holds the object: closed
//! fingers keep it at the grip site and carry it up, open ones drop it onto
//! the table. Tasks without a working gripper refuse it by name.
//!
//! Gymnasium physics (the 2 kg block) only: the paper's 0.1 kg block is
//! squeezed out of the closed fingers within 4 steps (measured 2026-12-24:
//! the fingers close through it, 0.024 → 0 m, and it drops to the table).
//! rapier's contact softness is relative to the bodies' mass, so the
//! fingers' 700 N squeeze meets a ~20× softer contact on the light block;
//! grasping it is not simulated faithfully yet.

use piper_actor::env::control::ControlMode;
use piper_actor::env::fetch::{EnvConfig, FetchEnv, Observation, Preset, ResetOverrides};

fn env(task: &str, preset: Preset) -> FetchEnv {
    FetchEnv::new(&EnvConfig {
        task: task.parse().expect("task"),
        control: ControlMode::Cartesian,
        preset,
    })
    .expect("env")
}

const GRASPED: ResetOverrides = ResetOverrides {
    goal: None,
    object: None,
    grasped: true,
};

fn grip(o: &Observation) -> [f64; 3] {
    [o.observation[0], o.observation[1], o.observation[2]]
}

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// Steps `n` times with `action`; the last observation.
fn run(e: &mut FetchEnv, action: [f64; 4], n: usize) -> Observation {
    let mut last = e.observation().clone();
    for _ in 0..n {
        last = e.step(&action).expect("step").obs;
    }
    last
}

#[test]
fn closed_fingers_hold_and_lift_the_object_open_ones_drop_it() {
    let preset = Preset::Gymnasium;
    let mut e = env("FetchPickAndPlace-v4", preset);
    let on_table = e
        .reset(3, &ResetOverrides::default())
        .expect("reset")
        .achieved_goal[2];
    let o = e.reset(3, &GRASPED).expect("grasped reset");
    assert!(
        dist(o.achieved_goal, grip(&o)) < 1e-9,
        "{preset:?}: object at {:?}, grip at {:?}",
        o.achieved_goal,
        grip(&o)
    );
    assert!(o.achieved_goal[2] > on_table + 0.05, "starts in the air");
    // Held in place (25 steps, 1 s).
    let o = run(&mut e, [0.0, 0.0, 0.0, -1.0], 25);
    let off = dist(o.achieved_goal, grip(&o));
    assert!(
        off < 0.01,
        "{preset:?}: held object {off} m off the grip site"
    );
    assert!(
        o.achieved_goal[2] > on_table + 0.05,
        "{preset:?}: still in the air"
    );
    // Carried up (10 steps at full speed up: 0.05 m per step commanded).
    let z0 = o.achieved_goal[2];
    let o = run(&mut e, [0.0, 0.0, 1.0, -1.0], 10);
    let off = dist(o.achieved_goal, grip(&o));
    assert!(
        o.achieved_goal[2] > z0 + 0.05,
        "{preset:?}: lifted from {z0} to {}",
        o.achieved_goal[2]
    );
    assert!(
        off < 0.015,
        "{preset:?}: carried object {off} m off the grip site"
    );

    // Opening the fingers drops it onto the table.
    e.reset(3, &GRASPED).expect("grasped reset");
    let o = run(&mut e, [0.0, 0.0, 0.0, 1.0], 25);
    assert!(
        (o.achieved_goal[2] - on_table).abs() < 0.005,
        "{preset:?}: dropped object at z {} (table {on_table})",
        o.achieved_goal[2]
    );
}

#[test]
fn a_grasped_start_is_deterministic_and_a_normal_reset_after_it_is_unchanged() {
    let mut a = env("FetchPickAndPlace-v4", Preset::Gymnasium);
    let mut b = env("FetchPickAndPlace-v4", Preset::Gymnasium);
    let plain = b.reset(5, &ResetOverrides::default()).expect("reset");
    a.reset(5, &GRASPED).expect("grasped");
    let ra = run(&mut a, [0.3, -0.2, 0.5, -1.0], 5);
    let again = a.reset(5, &GRASPED).expect("grasped");
    assert_ne!(again.achieved_goal, plain.achieved_goal);
    let rb = run(&mut a, [0.3, -0.2, 0.5, -1.0], 5);
    assert_eq!(ra, rb);
    assert_eq!(
        a.reset(5, &ResetOverrides::default()).expect("reset"),
        plain
    );
}

#[test]
fn tasks_without_a_working_gripper_refuse_a_grasped_start() {
    for task in ["FetchReach-v4", "FetchPush-v4", "FetchSlide-v4"] {
        let err = env(task, Preset::Gymnasium)
            .reset(0, &GRASPED)
            .expect_err("refused")
            .to_string();
        assert!(
            err.contains(task) && err.contains("grasped start"),
            "{task}: {err}"
        );
    }
}
