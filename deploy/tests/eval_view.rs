//! `piper eval` and `piper view` end to end: a tiny in-process run, its
//! evaluation with `--record`, clear errors for bad paths, and the
//! self-contained page of the recording.

mod common;

use common::{Server, obs_request};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("piper-evalview-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("create the temp dir");
    d
}

fn piper(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_piper"))
        .args(args)
        .output()
        .expect("run piper")
}

fn ok(o: &Output) {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

fn s(p: &Path) -> String {
    p.display().to_string()
}

/// One tiny FetchReach SAC run (600 env steps), trained once for all tests.
fn run_dir() -> &'static Path {
    static RUN: OnceLock<PathBuf> = OnceLock::new();
    RUN.get_or_init(|| {
        let out = tmp("run").join("run");
        ok(&piper(&[
            "train",
            "--inproc",
            "--task",
            "FetchReach-v4",
            "--algo",
            "sac",
            "--seed",
            "1",
            "--steps",
            "600",
            "--eval-episodes",
            "2",
            "--eval-every",
            "600",
            "--out",
            &s(&out),
        ]));
        out
    })
}

/// A recording of 3 episodes of the tiny run, made once.
fn recording() -> &'static (PathBuf, serde_json::Value) {
    static REC: OnceLock<(PathBuf, serde_json::Value)> = OnceLock::new();
    REC.get_or_init(|| {
        let file = tmp("rec").join("episodes.json");
        let o = piper(&[
            "eval",
            "--run",
            &s(run_dir()),
            "--episodes",
            "3",
            "--seed",
            "7",
            "--record",
            &s(&file),
        ]);
        ok(&o);
        let stdout = String::from_utf8_lossy(&o.stdout);
        let line: serde_json::Value =
            serde_json::from_str(stdout.lines().last().expect("a JSON line")).expect("JSON");
        assert_eq!(line["episodes"], 3);
        for k in [
            "success_rate",
            "final_distance_mm",
            "action_smoothness",
            "gripper_jerk",
            "energy_j",
        ] {
            assert!(line[k].as_f64().is_some_and(f64::is_finite), "{k}: {line}");
        }
        // The success rate's 95 % Wilson interval holds the rate.
        let rate = line["success_rate"].as_f64().expect("success_rate");
        let ci = line["success_interval_95"].as_array().expect("an interval");
        let (lo, hi) = (ci[0].as_f64().expect("lo"), ci[1].as_f64().expect("hi"));
        assert!(0.0 <= lo && lo <= rate && rate <= hi && hi <= 1.0, "{line}");
        let text = std::fs::read_to_string(&file).expect("the recording");
        (file, serde_json::from_str(&text).expect("recording JSON"))
    })
}

fn finite3(v: &serde_json::Value) -> bool {
    v.as_array()
        .is_some_and(|a| a.len() == 3 && a.iter().all(|x| x.as_f64().is_some_and(f64::is_finite)))
}

#[test]
fn eval_records_three_episodes_of_fifty_steps() {
    let (_, rec) = recording();
    assert_eq!(rec["task"], "FetchReach-v4");
    assert_eq!(rec["seed"], "7");
    for ep in rec["episodes"].as_array().expect("episodes") {
        let seed = ep["seed"].as_str().expect("a decimal string");
        assert!(seed.parse::<u64>().is_ok(), "{seed}");
    }
    assert!((rec["dt"].as_f64().expect("dt") - 0.04).abs() < 1e-12);
    let bodies = rec["bodies"].as_array().expect("bodies");
    assert!(
        bodies.iter().any(|b| b == "robot0:gripper_link"),
        "{bodies:?}"
    );
    let arm = rec["arm"].as_array().expect("arm");
    assert!(arm.len() >= 8, "the chain base → gripper: {arm:?}");
    assert!(rec["table"]["half_size"].is_array());
    let episodes = rec["episodes"].as_array().expect("episodes");
    assert_eq!(episodes.len(), 3);
    for ep in episodes {
        let steps = ep["steps"].as_array().expect("steps");
        assert_eq!(steps.len(), 50);
        for f in std::iter::once(&ep["initial"]).chain(steps) {
            let pos = f["pos"].as_array().expect("pos");
            assert_eq!(pos.len(), bodies.len());
            assert!(pos.iter().all(finite3), "{f}");
            assert_eq!(f["quat"].as_array().expect("quat").len(), bodies.len());
            assert!(finite3(&f["grip"]) && finite3(&f["goal"]), "{f}");
            assert!(f["is_success"].is_boolean());
        }
        assert!(steps.iter().all(|f| f["reward"].is_f64()));
        assert!(ep["initial"]["reward"].is_null());
    }
    // The grip site is the gripper body's frame offset a little: the
    // recorded poses and the observation agree on where the hand is.
    let g = bodies
        .iter()
        .position(|b| b == "robot0:gripper_link")
        .expect("gripper body");
    let f = &episodes[0]["steps"][10];
    let d: f64 = (0..3)
        .map(|i| (f["pos"][g][i].as_f64().expect("x") - f["grip"][i].as_f64().expect("x")).powi(2))
        .sum::<f64>()
        .sqrt();
    assert!(d < 0.05, "gripper body {d} m from the grip site");
}

#[test]
fn the_same_seed_gives_the_same_evaluation() {
    let a = piper(&["eval", "--run", &s(run_dir()), "--episodes", "2"]);
    let b = piper(&["eval", "--run", &s(run_dir()), "--episodes", "2"]);
    ok(&a);
    ok(&b);
    assert_eq!(a.stdout, b.stdout);
}

#[test]
fn bad_paths_are_clear_errors_naming_them() {
    let missing = tmp("missing").join("no-such-run");
    let o = piper(&["eval", "--run", &s(&missing)]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains(&s(&missing)), "{err}");
    // A run directory without a checkpoint.
    let bare = tmp("bare");
    std::fs::copy(run_dir().join("config.toml"), bare.join("config.toml")).expect("copy");
    let o = piper(&["eval", "--run", &s(&bare)]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains(&s(&bare)) && err.contains("checkpoint"),
        "{err}"
    );
    // A bad --checkpoint.
    let o = piper(&["eval", "--run", &s(run_dir()), "--checkpoint", &s(&bare)]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains(&s(&bare)));
    // A bad configuration.
    std::fs::write(bare.join("config.toml"), "[run]\ntask = 3\n").expect("write");
    let o = piper(&["eval", "--run", &s(&bare)]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains(&s(&bare.join("config.toml"))), "{err}");
    // view: a missing file.
    let o = piper(&["view", &s(&bare.join("nothing.json"))]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("nothing.json"));
}

#[test]
fn view_writes_a_self_contained_page_embedding_the_recording() {
    let (file, rec) = recording();
    let page = file.with_file_name("page.html");
    ok(&piper(&["view", &s(file), "--out", &s(&page)]));
    let html = std::fs::read_to_string(&page).expect("page");
    assert!(
        !html.contains("http://") && !html.contains("https://"),
        "network reference"
    );
    assert!(!html.contains("__PIPER_RECORDING_JSON__"));
    let start = html.find(r#"id="recording">"#).expect("data element") + r#"id="recording">"#.len();
    let end = start + html[start..].find("</script>").expect("end of the data");
    let embedded: serde_json::Value = serde_json::from_str(&html[start..end]).expect("JSON");
    assert_eq!(&embedded, rec);
    assert!(html.contains("<canvas id=\"top\"") && html.contains("<canvas id=\"side\""));
}

#[test]
fn object_tasks_record_the_object() {
    let out = tmp("push").join("run");
    ok(&piper(&[
        "train",
        "--inproc",
        "--task",
        "FetchPush-v4",
        "--algo",
        "sac",
        "--steps",
        "600",
        "--eval-episodes",
        "1",
        "--eval-every",
        "600",
        "--out",
        &s(&out),
    ]));
    let file = out.with_file_name("push.json");
    ok(&piper(&[
        "eval",
        "--run",
        &s(&out),
        "--episodes",
        "1",
        "--record",
        &s(&file),
    ]));
    let rec: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&file).expect("recording")).expect("JSON");
    assert_eq!(rec["has_object"], true);
    let ep = &rec["episodes"][0];
    let steps = ep["steps"].as_array().expect("steps");
    assert_eq!(steps.len(), 50);
    // The object starts on the table (its top at z = 0.4, the box 5 cm).
    let z0 = ep["initial"]["object"][2].as_f64().expect("object z");
    assert!((z0 - 0.425).abs() < 0.01, "object z {z0}");
    assert!(steps.iter().all(|f| finite3(&f["object"])));
}

#[test]
fn act_takes_the_actions_eval_took() {
    let (_, rec) = recording();
    let episode = &rec["episodes"][0];
    let seed: u64 = episode["seed"]
        .as_str()
        .and_then(|s| s.parse().ok())
        .expect("the episode's seed");
    let mut env = Server::start(&["env", "--task", "FetchReach-v4"]);
    let mut act = Server::start(&["act", "--run", &s(run_dir())]);
    let mut reply = env.ask(&serde_json::json!({"cmd": "reset", "seed": seed}));
    for (t, frame) in episode["steps"]
        .as_array()
        .expect("steps")
        .iter()
        .enumerate()
    {
        let action = act.ask(&obs_request(&reply))["action"].clone();
        let ours = action.as_array().expect("an action");
        let recorded = frame["action"].as_array().expect("the recorded action");
        assert_eq!(ours.len(), recorded.len());
        for (a, b) in ours.iter().zip(recorded) {
            let (a, b) = (a.as_f64().expect("f64"), b.as_f64().expect("f64"));
            assert!(
                (a - b).abs() <= 1e-6,
                "step {t}: {action} against {recorded:?}"
            );
        }
        reply = env.ask(&serde_json::json!({"cmd": "step", "action": action}));
    }
}

#[test]
fn act_answers_bad_requests_with_errors_naming_them_and_keeps_serving() {
    let mut act = Server::start(&["act", "--run", &s(run_dir())]);
    let short = act.ask(&serde_json::json!({
        "observation": [0.0, 0.0, 0.0],
        "achieved_goal": [0.0, 0.0, 0.0],
        "desired_goal": [0.0, 0.0, 0.0],
    }));
    let e = short["error"].as_str().expect("an error");
    assert!(
        e.contains("observation has 3 values") && e.contains("10"),
        "{e}"
    );
    let extra = act.ask(&serde_json::json!({
        "observation": vec![0.0; 10],
        "achieved_goal": [0.0, 0.0, 0.0],
        "desired_goal": [0.0, 0.0, 0.0],
        "info": {},
    }));
    let e = extra["error"].as_str().expect("an error");
    assert!(e.contains("unknown field `info`"), "{e}");
    let fine = act.ask(&serde_json::json!({
        "observation": [1.34, 0.75, 0.53, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        "achieved_goal": [1.34, 0.75, 0.53],
        "desired_goal": [1.4, 0.7, 0.6],
    }));
    let a = fine["action"]
        .as_array()
        .expect("an action after the errors");
    assert_eq!(a.len(), 4);
    assert!(a.iter().all(|v| v.as_f64().is_some_and(|x| x.abs() <= 1.0)));
}
