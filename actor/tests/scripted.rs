//! Seeded evaluation of the scripted controllers (`env::scripted`): 200
//! episodes per task (seeds 0..200, 50 steps, Cartesian control, Gymnasium
//! preset). Success is Gymnasium's convention, `info["is_success"]` of the
//! last step. Prints the success rate, the mean final goal distance and the
//! wall time per task.
//!
//! Run with `cargo test --release -p piper-actor --test scripted -- --nocapture`
//! (a debug build is ~30× slower).

use piper_actor::env::control::ControlMode;
use piper_actor::env::fetch::{EnvConfig, FetchEnv, Observation, Preset, ResetOverrides};
use piper_actor::env::reward::goal_distance;
use piper_actor::env::scripted::Scripted;
use piper_actor::env::task::{RewardType, TaskId, TaskKind};
use std::time::Instant;

const EPISODES: u64 = 200;

/// Success rate and mean final distance of a policy over the seeds.
struct Eval {
    success_rate: f64,
    mean_final_distance: f64,
    seconds: f64,
}

fn env(kind: TaskKind) -> FetchEnv {
    FetchEnv::new(&EnvConfig {
        task: TaskId {
            kind,
            reward: RewardType::Sparse,
        },
        control: ControlMode::Cartesian,
        preset: Preset::Gymnasium,
    })
    .expect("env")
}

/// Runs `EPISODES` episodes (seeds 0..EPISODES) of `policy`, which is told
/// about each episode start through `reset`.
fn evaluate(
    kind: TaskKind,
    mut reset: impl FnMut(),
    mut policy: impl FnMut(&Observation) -> [f64; 4],
) -> Eval {
    let mut env = env(kind);
    let steps = env.params().max_episode_steps;
    let start = Instant::now();
    let mut successes = 0usize;
    let mut distance = 0.0;
    for seed in 0..EPISODES {
        let mut obs = env.reset(seed, &ResetOverrides::default()).expect("reset");
        reset();
        let mut success = false;
        for t in 0..steps {
            let out = env.step(&policy(&obs)).expect("step");
            assert_eq!(out.truncated, t + 1 == steps, "{kind:?} seed {seed}");
            success = out.is_success;
            obs = out.obs;
        }
        successes += usize::from(success);
        distance += goal_distance(&obs.achieved_goal, &obs.desired_goal);
    }
    Eval {
        success_rate: successes as f64 / EPISODES as f64,
        mean_final_distance: distance / EPISODES as f64,
        seconds: start.elapsed().as_secs_f64(),
    }
}

fn scripted(kind: TaskKind) -> Eval {
    let policy = std::cell::RefCell::new(Scripted::new(kind));
    let e = evaluate(
        kind,
        || policy.borrow_mut().reset(),
        |obs| policy.borrow_mut().act(obs),
    );
    println!(
        "{kind:?} scripted: success {:.3} ({} episodes), mean final distance {:.4} m, {:.1} s",
        e.success_rate, EPISODES, e.mean_final_distance, e.seconds
    );
    e
}

#[test]
fn reach() {
    let e = scripted(TaskKind::Reach);
    assert!(e.success_rate >= 0.95, "Reach success {}", e.success_rate);
}

#[test]
fn push() {
    let e = scripted(TaskKind::Push);
    assert!(e.success_rate >= 0.90, "Push success {}", e.success_rate);
}

#[test]
fn pick_and_place() {
    let e = scripted(TaskKind::PickAndPlace);
    assert!(
        e.success_rate >= 0.90,
        "PickAndPlace success {}",
        e.success_rate
    );
}

#[test]
fn slide() {
    let e = scripted(TaskKind::Slide);
    let zero = evaluate(TaskKind::Slide, || {}, |_| [0.0; 4]);
    println!(
        "Slide zero-action: success {:.3}, mean final distance {:.4} m, {:.1} s",
        zero.success_rate, zero.mean_final_distance, zero.seconds
    );
    assert!(
        e.success_rate >= 2.0 * zero.success_rate && e.success_rate > zero.success_rate,
        "Slide success {} vs zero-action {}",
        e.success_rate,
        zero.success_rate
    );
}
