//! `piper env` as another language drives it: JSON lines on stdin/stdout.

use serde_json::Value;
use std::io::Write;
use std::process::{Command, Stdio};

fn session(args: &[&str], requests: &[&str]) -> Vec<Value> {
    let mut child = Command::new(env!("CARGO_BIN_EXE_piper"))
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn piper env");
    {
        let stdin = child.stdin.as_mut().expect("stdin");
        for r in requests {
            writeln!(stdin, "{r}").expect("write");
        }
    }
    let out = child.wait_with_output().expect("wait");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout)
        .expect("utf8")
        .lines()
        .map(|l| serde_json::from_str(l).expect("each reply is one JSON line"))
        .collect()
}

#[test]
fn reset_step_close_and_errors() {
    let replies = session(
        &["env", "--task", "FetchPush-v4"],
        &[
            r#"{"cmd":"step","action":[0,0,0,0]}"#,
            r#"{"cmd":"reset","seed":5,"goal":[1.3,0.7,0.4249],"object":[1.2,0.8]}"#,
            r#"{"cmd":"step","action":[0.5,0,0,0]}"#,
            r#"{"cmd":"step","action":[0.5,0]}"#,
            r#"not json"#,
            r#"{"cmd":"step","action":[0,0,0,0],"extra":1}"#,
            r#"{"cmd":"step","action":[0,0,0,0]}"#,
            r#"{"cmd":"close"}"#,
            r#"{"cmd":"reset","seed":1}"#,
        ],
    );
    assert_eq!(replies.len(), 7, "close ends the session: {replies:?}");
    assert!(
        replies[0]["error"]
            .as_str()
            .expect("error")
            .contains("before reset")
    );
    let reset = &replies[1];
    assert_eq!(reset["observation"].as_array().expect("obs").len(), 25);
    assert_eq!(reset["desired_goal"], serde_json::json!([1.3, 0.7, 0.4249]));
    assert_eq!(reset["achieved_goal"][0].as_f64(), Some(1.2));
    assert_eq!(reset["info"]["is_success"], 0);
    let step = &replies[2];
    assert_eq!(step["reward"], -1.0);
    assert_eq!(step["terminated"], false);
    assert_eq!(step["truncated"], false);
    assert_eq!(step["info"]["is_success"], 0);
    assert!(
        replies[3]["error"]
            .as_str()
            .expect("error")
            .contains("expected 4 values")
    );
    assert!(
        replies[4]["error"]
            .as_str()
            .expect("error")
            .contains("bad request")
    );
    assert!(
        replies[5]["error"]
            .as_str()
            .expect("error")
            .contains("unknown field")
    );
    assert!(
        replies[6]["observation"].is_array(),
        "still serving after errors"
    );
}

#[test]
fn dense_reward_torque_control_and_paper_preset_flags() {
    let replies = session(
        &[
            "env",
            "--task",
            "FetchReach-v4",
            "--reward",
            "dense",
            "--control",
            "torque",
            "--preset",
            "paper",
        ],
        &[
            r#"{"cmd":"reset","seed":0}"#,
            r#"{"cmd":"step","action":[0,0,0,0,0,0,0,0,0]}"#,
        ],
    );
    assert_eq!(replies[0]["observation"].as_array().expect("obs").len(), 10);
    let r = replies[1]["reward"].as_f64().expect("reward");
    assert!(r < 0.0 && r > -1.0, "dense reward −d: {r}");
}
