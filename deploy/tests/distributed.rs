//! The distributed mode end to end, with real processes over iceoryx2 shared
//! memory: `piper train --actors N` learning FetchReach-v4, an actor killed
//! with SIGKILL and restarted, the learner killed and the run resumed, and
//! malformed transitions from a hand-started `piper actor` rejected and
//! counted, never stored.
//!
//! The tests run one at a time (a lock): each starts several processes, and
//! the machine may have only two cores. Every run has its own run name.

use piper_protocol::transition::{Transition, bytes};
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::sync::Mutex;
use std::time::{Duration, Instant};

static SERIAL: Mutex<()> = Mutex::new(());

const PIPER: &str = env!("CARGO_BIN_EXE_piper");
/// FetchReach-v4 dimensions.
const OBS: usize = 10;
const ACT: usize = 4;

fn serial() -> std::sync::MutexGuard<'static, ()> {
    SERIAL.lock().unwrap_or_else(|p| p.into_inner())
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("piper-dist-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// A child process that is killed if the test fails before waiting for it.
struct Proc(Option<Child>);

impl Proc {
    /// Starts `piper args…` with stderr into `log`.
    fn spawn(args: &[&str], log: &Path) -> Proc {
        let err = std::fs::File::create(log).expect("log file");
        let child = Command::new(PIPER)
            .args(args)
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(err)
            .spawn()
            .expect("start piper");
        Proc(Some(child))
    }

    fn pid(&self) -> u32 {
        self.0.as_ref().map_or(0, |c| c.id())
    }

    fn wait(mut self, limit: Duration) -> Output {
        let mut child = self.0.take().expect("child");
        let start = Instant::now();
        while child.try_wait().expect("try_wait").is_none() {
            if start.elapsed() > limit {
                let _ = child.kill();
                let o = child.wait_with_output().expect("output");
                panic!(
                    "piper did not finish within {limit:?}: {}",
                    String::from_utf8_lossy(&o.stderr)
                );
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        let mut o = Output {
            status: child.wait().expect("wait"),
            stdout: Vec::new(),
            stderr: Vec::new(),
        };
        if let Some(mut s) = child.stdout.take() {
            let _ = s.read_to_end(&mut o.stdout);
        }
        o
    }
}

impl Drop for Proc {
    fn drop(&mut self) {
        if let Some(mut c) = self.0.take() {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

/// `piper train` in the distributed mode (its stderr must be drained while
/// it runs: the pipe would fill otherwise, so it goes to a file).
fn train(out: &Path, extra: &[&str]) -> (Proc, PathBuf) {
    let o = out.display().to_string();
    let mut args = vec![
        "train",
        "--task",
        "FetchReach-v4",
        "--algo",
        "sac",
        "--out",
        &o,
    ];
    args.extend(extra);
    std::fs::create_dir_all(out.parent().expect("parent")).expect("tmp");
    let log = out.with_extension("log");
    let err = std::fs::File::create(&log).expect("log file");
    let child = Command::new(PIPER)
        .args(&args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(err)
        .spawn()
        .expect("start piper train");
    (Proc(Some(child)), log)
}

fn ok(o: &Output, log: &Path) {
    assert!(
        o.status.success(),
        "piper failed ({}): {}",
        o.status,
        std::fs::read_to_string(log).unwrap_or_default()
    );
}

fn json(path: &Path) -> serde_json::Value {
    let text =
        std::fs::read_to_string(path).unwrap_or_else(|e| panic!("read {}: {e}", path.display()));
    serde_json::from_str(&text).expect("json")
}

/// The pids of `pid`'s children whose arguments (after the program) start with `args`.
fn children(pid: u32, args: &[&str]) -> Vec<u32> {
    let list =
        std::fs::read_to_string(format!("/proc/{pid}/task/{pid}/children")).unwrap_or_default();
    list.split_whitespace()
        .filter_map(|c| c.parse().ok())
        .filter(|c: &u32| {
            let Ok(cmd) = std::fs::read(format!("/proc/{c}/cmdline")) else {
                return false;
            };
            let words: Vec<&[u8]> = cmd.split(|&x| x == 0).skip(1).collect();
            args.iter()
                .enumerate()
                .all(|(i, a)| words.get(i) == Some(&a.as_bytes()))
        })
        .collect()
}

fn alive(pid: u32) -> bool {
    Path::new(&format!("/proc/{pid}")).exists()
}

fn kill9(pid: u32) {
    let s = Command::new("kill")
        .args(["-9", &pid.to_string()])
        .status()
        .expect("kill");
    assert!(s.success(), "kill -9 {pid}");
}

/// Waits until `f` holds (polling), at most `limit`.
fn until(limit: Duration, what: &str, mut f: impl FnMut() -> bool) {
    let start = Instant::now();
    while !f() {
        assert!(start.elapsed() < limit, "timed out waiting for {what}");
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// Every transition in a checkpoint's `replay.bin` (stored and open episodes).
fn replay_records(path: &Path) -> Vec<Transition> {
    let data = std::fs::read(path).expect("replay.bin");
    let mut at = 8;
    let mut word = || {
        let w = u64::from_le_bytes(data[at..at + 8].try_into().expect("8 bytes")) as usize;
        at += 8;
        w
    };
    let (_m, episodes, _head, _stored, filled) = (word(), word(), word(), word(), word());
    let lengths: Vec<usize> = (0..episodes).map(|_| word()).collect();
    let mut out = Vec::new();
    let mut records = |n: usize, at: &mut usize| {
        for _ in 0..n {
            out.push(bytes::read(&data[*at..*at + bytes::BYTES]).expect("record"));
            *at += bytes::BYTES;
        }
    };
    let mut pos = 8 * (6 + episodes);
    for &l in &lengths[..filled] {
        records(l, &mut pos);
    }
    let word_at = |p: usize| u64::from_le_bytes(data[p..p + 8].try_into().expect("8")) as usize;
    let open = word_at(pos);
    pos += 8;
    for _ in 0..open {
        let len = word_at(pos);
        pos += 8;
        records(len, &mut pos);
    }
    assert_eq!(pos, data.len(), "replay.bin parsed to its end");
    out
}

/// Every record of the replay is well-formed (the learner stored nothing malformed).
fn replay_is_clean(run: &Path) -> usize {
    let records = replay_records(&run.join("checkpoint").join("replay.bin"));
    for t in &records {
        t.validate(OBS, ACT)
            .expect("only valid records in the replay");
    }
    records.len()
}

fn learner_counters(run: &Path) -> serde_json::Value {
    json(&run.join("checkpoint").join("learner.json"))["counters"].clone()
}

#[test]
fn two_actor_processes_learn_reach_with_sac_her() {
    let _s = serial();
    let dir = tmp("learn");
    let (p, log) = train(
        &dir,
        &[
            "--actors",
            "2",
            "--seed",
            "0",
            "--steps",
            "5000",
            "--eval-episodes",
            "20",
            "--eval-every",
            "1000",
        ],
    );
    let o = p.wait(Duration::from_secs(240));
    ok(&o, &log);
    let summary = json(&dir.join("summary.json"));
    let printed: serde_json::Value = serde_json::from_slice(&o.stdout).expect("summary on stdout");
    assert_eq!(printed, summary);
    assert_eq!(summary["env_steps"], 5000);
    assert_eq!(
        summary["updates"], 4001,
        "one update per transition after 1000"
    );
    let success = summary["final_success"].as_f64().expect("final_success");
    assert!(success >= 0.9, "final success {success}: {summary}");
    assert_eq!(summary["rejected"], 0);
    let d = &summary["distributed"];
    assert_eq!(d["actors"], 2);
    assert_eq!(d["actor_restarts"], 0);
    // The queues bound the lag (32 per actor + a 32-record backlog, twice: a
    // record waits in its queue, then behind the drained ones), plus however
    // many updates the learner makes before new weights reach an actor. That
    // delay has no bound on a loaded machine (a descheduled publisher or
    // actor: 271 was seen beside a training), so the mean is held to the
    // queue bound and the max only to a multiple of it, which still catches a
    // backlog that grows without limit.
    let queue_bound = 2 * (32 + 2 * 32) + 32;
    let lag_max = d["policy_lag_max"].as_u64().expect("lag");
    let lag_mean = d["policy_lag_mean"].as_f64().expect("lag mean");
    println!("policy lag: mean {lag_mean:.1}, max {lag_max} (queue bound {queue_bound})");
    assert!(lag_mean <= queue_bound as f64, "policy lag mean {lag_mean}");
    assert!(lag_max <= 4 * queue_bound, "policy lag max {lag_max}");
    // metrics.csv like the in-process trainer's: a row per 1000 steps.
    let metrics = std::fs::read_to_string(dir.join("metrics.csv")).expect("metrics.csv");
    let steps: Vec<&str> = metrics
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap_or(""))
        .collect();
    assert_eq!(steps, ["0", "1000", "2000", "3000", "4000", "5000"]);
    assert!(metrics.starts_with("env_steps,updates,wall_s,success_rate"));
    // Both actors stepped and were reported in the live stats.
    let stderr = std::fs::read_to_string(&log).expect("log");
    for actor in ["actor=0", "actor=1"] {
        assert!(stderr.contains(&format!("actor stats {actor}")), "{stderr}");
    }
    assert!(stderr.contains("learner stats"), "{stderr}");
    assert_eq!(replay_is_clean(&dir), 5000);
    let _ = std::fs::remove_dir_all(&dir);
    let _ = std::fs::remove_file(&log);
}

#[test]
fn a_killed_actor_is_restarted_and_the_run_completes() {
    let _s = serial();
    let dir = tmp("kill-actor");
    let (p, log) = train(
        &dir,
        &[
            "--actors",
            "2",
            "--steps",
            "3000",
            "--eval-episodes",
            "2",
            "--eval-every",
            "1000",
        ],
    );
    let sup = p.pid();
    // Once learning is under way (the 1000-step evaluation is written), kill actor 1.
    until(Duration::from_secs(120), "the first evaluations", || {
        std::fs::read_to_string(dir.join("metrics.csv")).is_ok_and(|m| m.lines().count() >= 3)
    });
    let victim = children(sup, &["actor", "--run"])
        .into_iter()
        .find(|&c| {
            std::fs::read_to_string(format!("/proc/{c}/cmdline"))
                .is_ok_and(|cmd| cmd.contains("--actor-id\x001\x00"))
        })
        .expect("actor 1's process");
    kill9(victim);
    let o = p.wait(Duration::from_secs(180));
    ok(&o, &log);
    let stderr = std::fs::read_to_string(&log).expect("log");
    assert!(stderr.contains("actor crashed; restarting"), "{stderr}");
    assert!(stderr.contains("SIGKILL"), "{stderr}");
    let summary = json(&dir.join("summary.json"));
    assert_eq!(summary["env_steps"], 3000);
    assert_eq!(summary["rejected"], 0, "{summary}");
    assert!(summary["distributed"]["actor_restarts"].as_u64() >= Some(1));
    assert_eq!(summary["distributed"]["rejected_transport"], 0);
    let c = learner_counters(&dir);
    assert_eq!(c["transitions"], 3000);
    assert_eq!(c["rejected_nonfinite"], 0);
    assert_eq!(c["rejected_layout"], 0);
    // The killed actor's half episode is dropped when the restarted one
    // starts (never mixed with it), and only it: its last queued records
    // may arrive after the successor's first ones (a failure once stored
    // 2916: the successor's first episode had been dropped too). Every
    // stored record is valid.
    let stored = replay_is_clean(&dir);
    assert!((3000 - 50..=3000).contains(&stored), "{stored} records");
    let _ = std::fs::remove_dir_all(&dir);
    let _ = std::fs::remove_file(&log);
}

#[test]
fn after_the_learner_is_killed_resume_continues_from_the_checkpoint() {
    let _s = serial();
    let dir = tmp("kill-learner");
    std::fs::create_dir_all(std::env::temp_dir()).expect("tmp");
    let preset = dir.with_extension("toml");
    std::fs::write(&preset, "[run]\ncheckpoint_every = 1000\n").expect("preset");
    let pre = preset.display().to_string();
    let common = [
        "--steps",
        "3000",
        "--eval-episodes",
        "2",
        "--eval-every",
        "1000",
    ];
    let mut args = vec!["--actors", "2", "--preset", &pre];
    args.extend(common);
    let (p, log) = train(&dir, &args);
    let sup = p.pid();
    let trainer = dir.join("checkpoint").join("trainer.json");
    until(Duration::from_secs(120), "the first checkpoint", || {
        std::fs::read_to_string(&trainer)
            .ok()
            .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
            .and_then(|v| v["env_steps"].as_u64())
            .is_some_and(|s| s >= 1000)
    });
    let learner = children(sup, &["learner"]);
    assert_eq!(learner.len(), 1, "one learner child");
    let actors = children(sup, &["actor"]);
    assert_eq!(actors.len(), 2, "two actor children");
    kill9(learner[0]);
    let o = p.wait(Duration::from_secs(60));
    assert!(
        !o.status.success(),
        "the launcher must fail when the learner dies"
    );
    let stderr = std::fs::read_to_string(&log).expect("log");
    assert!(
        stderr.contains("the learner (pid")
            && stderr.contains("died")
            && stderr.contains("--resume"),
        "{stderr}"
    );
    // (`checkpoint.old` if the kill hit the swap of a newer checkpoint.)
    let last = if trainer.exists() {
        trainer
    } else {
        dir.join("checkpoint.old").join("trainer.json")
    };
    let at_kill = json(&last)["env_steps"].as_u64().expect("env_steps");
    assert!(at_kill < 3000);
    // No process of the run is left behind.
    for a in actors {
        assert!(!alive(a), "actor {a} still running");
    }
    // Resume (with one actor this time).
    let mut args = vec!["--resume", "--actors", "1"];
    args.extend(common);
    let (p, log2) = train(&dir, &args);
    let o = p.wait(Duration::from_secs(180));
    ok(&o, &log2);
    let stderr = std::fs::read_to_string(&log2).expect("log");
    assert!(
        stderr.contains(&format!("env_steps={at_kill} resume=true")),
        "the learner resumed at {at_kill}: {stderr}"
    );
    let summary = json(&dir.join("summary.json"));
    assert_eq!(summary["env_steps"], 3000);
    assert_eq!(summary["updates"], 2001, "the update schedule continued");
    let c = learner_counters(&dir);
    assert_eq!(c["transitions"], 3000);
    let metrics = std::fs::read_to_string(dir.join("metrics.csv")).expect("metrics.csv");
    assert!(
        metrics
            .lines()
            .last()
            .is_some_and(|l| l.starts_with("3000,")),
        "{metrics}"
    );
    assert!(metrics.lines().any(|l| l.starts_with("1000,")), "{metrics}");
    // The dead actors' unfinished episodes are dropped when the new actors start.
    let stored = replay_is_clean(&dir);
    assert!((3000 - 2 * 50..=3000).contains(&stored), "{stored} records");
    let _ = std::fs::remove_dir_all(&dir);
    for f in [log, log2, preset] {
        let _ = std::fs::remove_file(f);
    }
}

#[test]
fn malformed_transitions_are_rejected_counted_and_never_stored() {
    let _s = serial();
    let dir = tmp("bad");
    let run = format!("test-bad-{}", std::process::id());
    let o = dir.display().to_string();
    let prep = Command::new(PIPER)
        .args(["train", "--prepare", "--out", &o, "--run", &run])
        .args([
            "--steps",
            "1200",
            "--eval-episodes",
            "2",
            "--eval-every",
            "600",
        ])
        .output()
        .expect("prepare");
    assert!(
        prep.status.success(),
        "{}",
        String::from_utf8_lossy(&prep.stderr)
    );
    let text = String::from_utf8_lossy(&prep.stdout);
    assert!(
        text.contains(&format!("piper learner --run {run}")),
        "{text}"
    );
    assert!(text.contains(&format!("piper actor --run {run}")), "{text}");
    let config = dir.join("config.toml").display().to_string();
    let (llog, alog) = (dir.join("learner.log"), dir.join("actor.log"));
    let learner = Proc::spawn(&["learner", "--run", &run, "--config", &config], &llog);
    let actor = Proc::spawn(
        &[
            "actor",
            "--run",
            &run,
            "--config",
            &config,
            "--actor-id",
            "0",
            "--inject-bad",
            "40",
        ],
        &alog,
    );
    let lo = learner.wait(Duration::from_secs(120));
    ok(&lo, &llog);
    let ao = actor.wait(Duration::from_secs(30));
    ok(&ao, &alog);
    let aerr = std::fs::read_to_string(&alog).expect("actor log");
    assert!(aerr.contains("shutdown by the learner"), "{aerr}");
    let lerr = std::fs::read_to_string(&llog).expect("learner log");
    assert!(lerr.contains("rejected transition"), "{lerr}");
    // The learner printed its summary.
    let printed: serde_json::Value = serde_json::from_slice(&lo.stdout).expect("summary");
    assert_eq!(printed["rejected"], 40);
    let summary = json(&dir.join("summary.json"));
    assert_eq!(summary["rejected"], 40, "{summary}");
    assert_eq!(summary["env_steps"], 1200);
    let d = &summary["distributed"];
    assert_eq!(d["rejected_non_finite"], 20);
    assert_eq!(d["rejected_dimension"], 20);
    // Trained on the 1200 good records only (200 updates after warm-up).
    assert_eq!(summary["updates"], 201);
    let c = learner_counters(&dir);
    assert_eq!(c["transitions"], 1200);
    assert_eq!(replay_is_clean(&dir), 1200);
    let policy = std::fs::read(dir.join("checkpoint").join("policy.f32")).expect("policy");
    assert!(
        policy
            .chunks_exact(4)
            .all(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]).is_finite())
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn an_actor_without_a_learner_fails_with_a_clear_message() {
    let _s = serial();
    let dir = tmp("lonely");
    let o = dir.display().to_string();
    let run = format!("test-lonely-{}", std::process::id());
    let prep = Command::new(PIPER)
        .args(["train", "--prepare", "--out", &o, "--run", &run])
        .output()
        .expect("prepare");
    assert!(prep.status.success());
    let config = dir.join("config.toml").display().to_string();
    let log = dir.join("actor.log");
    let a = Proc::spawn(
        &[
            "actor",
            "--run",
            &run,
            "--config",
            &config,
            "--connect-timeout",
            "1",
        ],
        &log,
    );
    let out = a.wait(Duration::from_secs(30));
    assert!(!out.status.success());
    let err = std::fs::read_to_string(&log).expect("log");
    assert!(
        err.contains("no weights from a learner") && err.contains(&run),
        "{err}"
    );
    let bad = Command::new(PIPER)
        .args(["actor", "--run", "a/b", "--config", &config])
        .output()
        .expect("run");
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("--run"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_run_name_is_reusable_after_its_processes_were_killed() {
    let _s = serial();
    let dir = tmp("reuse");
    let o = dir.display().to_string();
    let run = format!("test-reuse-{}", std::process::id());
    let prepare = |steps: &str| {
        let prep = Command::new(PIPER)
            .args(["train", "--prepare", "--out", &o, "--run", &run])
            .args(["--steps", steps, "--eval-episodes", "1"])
            .args(["--eval-every", "200"])
            .output()
            .expect("prepare");
        assert!(prep.status.success());
    };
    prepare("100000");
    let config = dir.join("config.toml").display().to_string();
    let log = dir.join("first.log");
    let learner = Proc::spawn(&["learner", "--run", &run, "--config", &config], &log);
    let actor = Proc::spawn(&["actor", "--run", &run, "--config", &config], &log);
    // Mid-run (the first evaluation is written), kill both: their shared
    // memory stays behind.
    until(Duration::from_secs(60), "the first evaluation", || {
        std::fs::read_to_string(dir.join("metrics.csv")).is_ok_and(|m| m.lines().count() >= 3)
    });
    kill9(actor.pid());
    kill9(learner.pid());
    drop((actor, learner));
    assert!(
        !dir.join("summary.json").exists(),
        "the first run was killed mid-run"
    );
    std::fs::remove_file(dir.join("metrics.csv")).expect("metrics");
    prepare("400");
    // The same run name again: node creation cleans the dead nodes up.
    let (llog, alog) = (dir.join("learner.log"), dir.join("actor.log"));
    let learner = Proc::spawn(&["learner", "--run", &run, "--config", &config], &llog);
    let actor = Proc::spawn(&["actor", "--run", &run, "--config", &config], &alog);
    ok(&learner.wait(Duration::from_secs(60)), &llog);
    ok(&actor.wait(Duration::from_secs(30)), &alog);
    assert_eq!(json(&dir.join("summary.json"))["env_steps"], 400);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_sigkilled_launcher_leaves_no_process_of_its_run() {
    let _s = serial();
    let dir = tmp("kill-launcher");
    let (p, log) = long_run_evaluating(&dir, "2", 3);
    let sup = p.pid();
    let kids: Vec<u32> = children(sup, &[]);
    assert!(kids.len() >= 3, "learner and 2 actors: {kids:?}");
    kill9(sup);
    let start = Instant::now();
    until(
        Duration::from_secs(10),
        "the run's processes to exit",
        || kids.iter().all(|&k| !alive(k) || is_zombie(k)),
    );
    println!(
        "SIGKILLed launcher: its {} children exited {:.2} s later",
        kids.len(),
        start.elapsed().as_secs_f64()
    );
    assert!(
        start.elapsed() < Duration::from_secs(3),
        "{:?}",
        start.elapsed()
    );
    // The learner stopped as on Ctrl-C: with a checkpoint to resume from.
    assert!(
        dir.join("checkpoint").exists() || dir.join("checkpoint.old").exists(),
        "{}",
        std::fs::read_to_string(&log).unwrap_or_default()
    );
    drop(p);
    let _ = std::fs::remove_dir_all(&dir);
    let _ = std::fs::remove_file(&log);
}

/// Exited but not yet reaped (its parent, the killed launcher, is gone:
/// init reaps it soon).
fn is_zombie(pid: u32) -> bool {
    std::fs::read_to_string(format!("/proc/{pid}/stat")).is_ok_and(|s| {
        s.rsplit(')')
            .next()
            .is_some_and(|r| r.trim_start().starts_with('Z'))
    })
}

#[test]
fn sigterm_to_the_launcher_ends_the_run_with_a_checkpoint_and_exit_0() {
    let _s = serial();
    let dir = tmp("term-launcher");
    let (p, log) = long_run_evaluating(&dir, "1", 4);
    let sup = p.pid();
    let kids = children(sup, &[]);
    let s = Command::new("kill")
        .args(["-TERM", &sup.to_string()])
        .status()
        .expect("kill");
    assert!(s.success());
    let o = p.wait(Duration::from_secs(60));
    ok(&o, &log);
    assert!(kids.iter().all(|&k| !alive(k) || is_zombie(k)), "{kids:?}");
    assert!(
        dir.join("checkpoint").join("trainer.json").exists(),
        "{}",
        std::fs::read_to_string(&log).unwrap_or_default()
    );
    let _ = std::fs::remove_dir_all(&dir);
    let _ = std::fs::remove_file(&log);
}

/// A long `piper train --actors N` run, once `metrics.csv` has `rows` lines
/// (header included): the learner is training and evaluating.
fn long_run_evaluating(dir: &Path, actors: &str, rows: usize) -> (Proc, PathBuf) {
    let run = train(
        dir,
        &[
            "--actors",
            actors,
            "--steps",
            "200000",
            "--eval-episodes",
            "2",
            "--eval-every",
            "1000",
        ],
    );
    until(Duration::from_secs(120), "the first evaluations", || {
        std::fs::read_to_string(dir.join("metrics.csv")).is_ok_and(|m| m.lines().count() >= rows)
    });
    run
}
