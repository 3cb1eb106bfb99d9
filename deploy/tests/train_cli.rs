//! `piper train --inproc` end to end: the run directory's files, exact
//! resume from a checkpoint, and clear errors for bad configurations.

use std::path::{Path, PathBuf};
use std::process::Command;

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("piper-train-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// `piper train --inproc` FetchReach SAC seed 3 (4 evaluation episodes
/// every 500 steps) into `out`, plus `extra`.
fn train_command(out: &Path, extra: &[&str]) -> Command {
    let mut args = vec![
        "train",
        "--inproc",
        "--task",
        "FetchReach-v4",
        "--algo",
        "sac",
        "--seed",
        "3",
        "--eval-episodes",
        "4",
        "--eval-every",
        "500",
        "--out",
    ];
    let o = out.display().to_string();
    args.push(&o);
    args.extend(extra);
    let mut c = Command::new(env!("CARGO_BIN_EXE_piper"));
    c.args(&args);
    c
}

fn train(out: &Path, extra: &[&str]) -> std::process::Output {
    train_command(out, extra).output().expect("run piper train")
}

fn ok(o: &std::process::Output) {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// metrics.csv without the wall-clock column.
fn metrics(dir: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(dir.join("metrics.csv")).expect("metrics.csv");
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    let wall = header
        .iter()
        .position(|c| *c == "wall_s")
        .expect("wall_s column");
    lines
        .map(|l| {
            let mut cells: Vec<&str> = l.split(',').collect();
            cells.remove(wall);
            cells.join(",")
        })
        .collect()
}

#[test]
fn resume_continues_exactly_where_the_checkpoint_left_off() {
    let (whole, split) = (tmp("whole"), tmp("split"));
    ok(&train(&whole, &["--steps", "2000"]));
    ok(&train(&split, &["--steps", "1500"]));
    // As if the interrupted run had evaluated past its last checkpoint: the
    // resumed run drops that row instead of repeating its step.
    let csv = split.join("metrics.csv");
    let mut text = std::fs::read_to_string(&csv).expect("metrics.csv");
    let last = text.lines().last().expect("a row").to_string();
    let cells: Vec<&str> = last.splitn(2, ',').collect();
    text.push_str(&format!("2000,{}\n", cells[1]));
    std::fs::write(&csv, text).expect("write metrics.csv");
    ok(&train(&split, &["--steps", "2000", "--resume"]));
    let steps: Vec<u64> = metrics(&split)
        .iter()
        .map(|l| {
            l.split(',')
                .next()
                .and_then(|c| c.parse().ok())
                .expect("env_steps")
        })
        .collect();
    assert!(steps.windows(2).all(|w| w[0] < w[1]), "env_steps {steps:?}");
    // Same policy bits (500 updates after the resume: the optimizer state
    // came back too), same replay, counters and generator, same evaluations.
    for f in ["policy.f32", "replay.bin", "learner.json"] {
        let a = std::fs::read(whole.join("checkpoint").join(f)).expect("whole");
        let b = std::fs::read(split.join("checkpoint").join(f)).expect("split");
        assert!(a == b, "{f} differs after resume");
    }
    assert_eq!(metrics(&whole), metrics(&split));
    // The run directory has what the README promises.
    let summary: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(whole.join("summary.json")).expect("summary.json"),
    )
    .expect("json");
    for key in [
        "steps_to_95",
        "final_success",
        "final_distance_mm",
        "wall_s",
        "env_steps",
        "updates",
    ] {
        assert!(summary.get(key).is_some(), "summary lacks {key}");
    }
    assert_eq!(summary["env_steps"], 2000);
    assert_eq!(summary["updates"], 1000);
    let config = std::fs::read_to_string(whole.join("config.toml")).expect("config.toml");
    assert!(config.contains("batch_size = 256"), "{config}");
    // A second fresh run into a used directory is refused.
    let again = train(&whole, &["--steps", "100"]);
    assert!(!again.status.success());
    assert!(String::from_utf8_lossy(&again.stderr).contains("--resume"));
    let _ = std::fs::remove_dir_all(&whole);
    let _ = std::fs::remove_dir_all(&split);
}

#[test]
fn bad_presets_and_flags_are_clear_errors() {
    let dir = tmp("bad");
    std::fs::create_dir_all(&dir).expect("tmp");
    let preset = dir.join("p.toml");
    std::fs::write(&preset, "[off_policy]\nbatch_sise = 64\n").expect("write");
    let p = preset.display().to_string();
    let o = train(&dir.join("run"), &["--preset", &p]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("batch_sise") && err.contains("p.toml"),
        "{err}"
    );
    let o = Command::new(env!("CARGO_BIN_EXE_piper"))
        .args(["train", "--algo", "dqn"])
        .output()
        .expect("run");
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("dqn"));
    let o = Command::new(env!("CARGO_BIN_EXE_piper"))
        .args(["train", "--task", "FetchFly-v4"])
        .output()
        .expect("run");
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("FetchFly"));
    let _ = std::fs::remove_dir_all(&dir);
}

/// SIGTERM stops an in-process run at the next episode boundary with a
/// checkpoint, exit status 0 and a summary that says it was interrupted;
/// `--resume` then finishes it.
#[test]
fn sigterm_checkpoints_an_in_process_run() {
    let out = tmp("sigterm");
    let mut child = train_command(&out, &["--steps", "1000000"])
        .stderr(std::process::Stdio::null())
        .stdout(std::process::Stdio::null())
        .spawn()
        .expect("start piper train");
    // Wait until it trains (the evaluations at 0, 500 and 1000 steps).
    let t0 = std::time::Instant::now();
    let rows = || std::fs::read_to_string(out.join("metrics.csv")).map_or(0, |t| t.lines().count());
    // header + the evaluations at 0, 500, 1000
    while rows() < 4 {
        assert!(t0.elapsed().as_secs() < 120, "no progress");
        std::thread::sleep(std::time::Duration::from_millis(200));
    }
    // SAFETY: kill(2) on our own child's pid.
    unsafe { libc::kill(child.id() as libc::pid_t, libc::SIGTERM) };
    let status = child.wait().expect("wait");
    assert!(status.success(), "{status}");
    assert!(out.join("checkpoint").join("policy.f32").exists());
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).expect("summary"))
            .expect("json");
    assert!(
        summary["interrupted"]
            .as_str()
            .is_some_and(|s| s.contains("15")),
        "an interrupted run says so: {summary}"
    );
    let trainer: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out.join("checkpoint").join("trainer.json")).expect("trainer"),
    )
    .expect("json");
    let at = trainer["env_steps"].as_u64().expect("env_steps");
    assert!(at >= 1000 && at.is_multiple_of(50), "checkpoint at {at}");
    ok(&train(
        &out,
        &["--steps", &(at + 100).to_string(), "--resume"],
    ));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).expect("summary"))
            .expect("json");
    assert!(summary.get("interrupted").is_none(), "{summary}");
    assert_eq!(summary["env_steps"].as_u64(), Some(at + 100));
    let _ = std::fs::remove_dir_all(&out);
}

/// `piper train --inproc` of CrossQ on FetchReach, seed 1, 50 evaluation
/// episodes every 1000 steps, into `run` (with `extra` arguments); returns
/// the best evaluation's success.
fn crossq_reach_best(run: &Path, steps: u64, extra: &[&std::ffi::OsStr]) -> f64 {
    let o = Command::new(env!("CARGO_BIN_EXE_piper"))
        .args(["train", "--inproc", "--task", "FetchReach-v4"])
        .args([
            "--algo",
            "crossq",
            "--seed",
            "1",
            "--steps",
            &steps.to_string(),
        ])
        .args(["--eval-every", "1000", "--eval-episodes", "50"])
        .args(extra)
        .arg("--out")
        .arg(run)
        .output()
        .expect("run piper train");
    ok(&o);
    let summary: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(run.join("summary.json")).expect("summary.json"),
    )
    .expect("summary is JSON");
    let best = summary["best_success"].as_f64().expect("best_success");
    eprintln!("CrossQ FetchReach seed 1, {steps} steps {extra:?}: best success {best}");
    best
}

/// CrossQ learns FetchReach: within 4000 steps its best evaluation (50
/// episodes every 1000 steps) reaches 90 % success (seed 0 reached 95 % at
/// 3000 steps in the README's run; this is seed 1, a run it was not tuned on).
#[test]
fn crossq_learns_fetch_reach_in_4000_steps() {
    let out = tmp("crossq-reach");
    let best = crossq_reach_best(&out, 4000, &[]);
    assert!(best >= 0.9, "best success {best}");
    let _ = std::fs::remove_dir_all(&out);
}

/// `net.goal_error`: the actors (in-process workers), the learner's batches
/// and `piper eval` all build the input `[obs, g, ag − g]`; a mismatch in any
/// of them would leave the greedy policy at chance.
#[test]
fn the_goal_error_input_learns_fetch_reach_and_evaluates() {
    let out = tmp("goal-error-reach");
    std::fs::create_dir_all(&out).expect("tmp");
    let preset = out.join("preset.toml");
    std::fs::write(&preset, "[net]\ngoal_error = true\n").expect("preset");
    let run = out.join("run");
    let best = crossq_reach_best(&run, 3000, &["--preset".as_ref(), preset.as_os_str()]);
    assert!(best >= 0.9, "best success {best}");
    let o = Command::new(env!("CARGO_BIN_EXE_piper"))
        .args(["eval", "--episodes", "20", "--run"])
        .arg(&run)
        .output()
        .expect("run piper eval");
    ok(&o);
    let eval: serde_json::Value = serde_json::from_slice(&o.stdout).expect("eval JSON");
    let success = eval["success_rate"].as_f64().expect("success_rate");
    assert!(success >= 0.9, "piper eval: {eval}");
    let _ = std::fs::remove_dir_all(&out);
}
