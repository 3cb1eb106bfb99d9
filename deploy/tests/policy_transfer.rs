//! A policy trained here, on the episodes MuJoCo ran it on: the learned
//! counterpart of the weld fixtures. `fixtures/pnp_policy/` is a CrossQ
//! FetchPickAndPlace policy (the `reduced` preset, seed 42, 500k env steps,
//! no demonstrations, env physics revision 3; its config.toml, policy.f32
//! and trainer.json). `fixtures/pnp_policy_mujoco.json` is what it did on
//! Gymnasium-Robotics' FetchPickAndPlace-v4 (MuJoCo 3.11.0) from 100 reset
//! seeds, each with the goal and object MuJoCo sampled, written by
//! `python3 bench/policy_on_mujoco.py --run deploy/tests/fixtures/pnp_policy
//! --episodes 100 --write-fixture deploy/tests/fixtures/pnp_policy_mujoco.json`
//! (2026-12-25). Here the same policy (`piper act`) runs in `piper env` from
//! the same resets, and the outcomes must agree with MuJoCo's episode by
//! episode. When it was written: success 0.46 on MuJoCo and 0.46 here, the
//! same outcome in 98 of the 100 episodes.

mod common;

use common::{Server, obs_request};
use serde_json::{Value, json};

const FIXTURE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/pnp_policy");
const MUJOCO: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/tests/fixtures/pnp_policy_mujoco.json"
);

fn distance(a: &Value, b: &Value) -> f64 {
    (0..3)
        .map(|k| {
            let d = a[k].as_f64().expect("a coordinate") - b[k].as_f64().expect("a coordinate");
            d * d
        })
        .sum::<f64>()
        .sqrt()
}

#[test]
fn a_pick_and_place_policy_does_here_what_it_did_on_mujoco() {
    let text = std::fs::read_to_string(MUJOCO).expect("the MuJoCo fixture");
    let mujoco: Value = serde_json::from_str(&text).expect("fixture JSON");
    let task = mujoco["task"].as_str().expect("task");
    let steps = mujoco["steps"].as_u64().expect("steps");
    let episodes = mujoco["episodes"].as_array().expect("episodes");
    let mut env = Server::start(&["env", "--task", task]);
    let mut act = Server::start(&["act", "--run", FIXTURE]);
    let (mut ours, mut theirs, mut agree) = (0usize, 0usize, 0usize);
    for ep in episodes {
        let mut reply = env.ask(&json!({
            "cmd": "reset",
            "seed": ep["seed"],
            "goal": ep["goal"],
            "object": ep["object"],
        }));
        for _ in 0..steps {
            // Actions rounded to 1e-4, as the fixture's MuJoCo episodes took them.
            let action: Vec<f64> = act.ask(&obs_request(&reply))["action"]
                .as_array()
                .expect("an action")
                .iter()
                .map(|a| (a.as_f64().expect("f64") * 1e4).round() / 1e4)
                .collect();
            reply = env.ask(&json!({"cmd": "step", "action": action}));
        }
        let here = distance(&reply["achieved_goal"], &reply["desired_goal"]) < 0.05;
        let there = ep["success"].as_bool().expect("success");
        ours += usize::from(here);
        theirs += usize::from(there);
        agree += usize::from(here == there);
    }
    let n = episodes.len();
    eprintln!("success here {ours}/{n}, on MuJoCo {theirs}/{n}; same outcome in {agree}/{n}");
    // The policy lifts in about half the episodes: both outcomes are common,
    // so agreement is not won by a policy that always fails (or succeeds).
    assert!(
        theirs >= n / 4 && theirs <= 3 * n / 4,
        "fixture: {theirs}/{n}"
    );
    assert!(
        ours.abs_diff(theirs) <= n / 10,
        "success here {ours}/{n} against MuJoCo's {theirs}/{n}"
    );
    assert!(
        agree * 100 >= 85 * n,
        "the same outcome in only {agree} of {n} paired episodes"
    );
}
