//! Running the matrix: each run is a `piper train --inproc` child process
//! (this executable) writing its own run directory, up to `jobs` at once.
//!
//! A finished run is skipped; an unfinished one with a checkpoint is
//! resumed (`--resume`); one without starts over. The children get their
//! own process group (a terminal's Ctrl-C reaches this process only) and
//! SIGTERM when this process dies (`PR_SET_PDEATHSIG`). On SIGINT/SIGTERM
//! the children get SIGTERM and are waited for: each writes a checkpoint at
//! its next episode boundary and exits (in-process training resumes from it
//! exactly), and rerunning the same command continues the reproduction.

use super::run_dir;
use anyhow::{Context, Result, bail};
use piper_learner::config::TrainConfig;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// How often the progress lines are logged.
const PROGRESS_EVERY: Duration = Duration::from_secs(15);

/// One run to bring to its end.
#[derive(Clone, Debug)]
pub struct Job {
    /// Its directory name (for the logs).
    pub name: String,
    /// Its run directory.
    pub dir: PathBuf,
    /// Its configuration.
    pub config: TrainConfig,
}

/// `config` as one of `jobs` trainings at once runs it: with automatic
/// threads (`net.threads = 0`) and more than one job, each child takes its
/// share of the cores (at least one) instead of all of them (on 2 cores, two
/// CrossQ trainings side by side ran 1.2× faster per update with one thread
/// each than with two; README "Learner threads").
pub fn with_thread_share(config: &TrainConfig, jobs: usize) -> TrainConfig {
    let mut c = config.clone();
    if c.net.threads == 0 && jobs > 1 {
        let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
        c.net.threads = (cores / jobs).max(1);
    }
    c
}

/// What a job needs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Start {
    Skip,
    Resume,
    Fresh,
}

/// Whether `job` is finished, resumable or to start, checking that an
/// existing run directory holds the same configuration.
fn start_of(job: &Job) -> Result<Start> {
    let cfg_path = job.dir.join("config.toml");
    if !cfg_path.exists() {
        return Ok(Start::Fresh);
    }
    let text = std::fs::read_to_string(&cfg_path)
        .with_context(|| format!("read {}", cfg_path.display()))?;
    let old = TrainConfig::from_toml(&text, &cfg_path.display().to_string())?;
    if !super::same_experiment(&old, &job.config) {
        bail!(
            "{} holds a run with another configuration than this reproduction's \
             (another --budget or a changed preset?): choose another --out or remove it",
            job.dir.display()
        );
    }
    if run_dir::summary_env_steps(&job.dir)?.is_some_and(|s| s >= job.config.run.steps) {
        return Ok(Start::Skip);
    }
    Ok(
        if crate::train::checkpoint::dir_to_load(&job.dir).is_some() {
            Start::Resume
        } else {
            Start::Fresh
        },
    )
}

/// The `piper train` child of `job`: the configuration goes in as a preset
/// file (`<dir>/reproduce.toml`, the whole resolved configuration, laid
/// over the zoo preset it replaces entirely).
fn spawn(exe: &Path, job: &Job, start: Start) -> Result<Child> {
    std::fs::create_dir_all(&job.dir).with_context(|| format!("create {}", job.dir.display()))?;
    let preset = job.dir.join("reproduce.toml");
    std::fs::write(&preset, job.config.to_toml())
        .with_context(|| format!("write {}", preset.display()))?;
    let check = crate::train::preset::resolve(
        &job.config.run.task,
        job.config.run.algo,
        &preset.display().to_string(),
    )?;
    if check != job.config {
        bail!(
            "{}: the preset file does not reproduce the configuration (a bug)",
            preset.display()
        );
    }
    let log_path = job.dir.join("train.log");
    let log = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(&log_path)
        .with_context(|| format!("open {}", log_path.display()))?;
    let mut c = Command::new(exe);
    c.args(["train", "--inproc", "--task", &job.config.run.task])
        .args(["--algo", job.config.run.algo.name()])
        .args(["--seed", &job.config.run.seed.to_string()])
        .arg("--preset")
        .arg(&preset)
        .arg("--out")
        .arg(&job.dir)
        .stdin(Stdio::null())
        .stdout(log.try_clone().context("train.log")?)
        .stderr(log);
    if start == Start::Resume {
        c.arg("--resume");
    }
    crate::process::die_with_parent(&mut c, true);
    c.spawn()
        .with_context(|| format!("start {} train for {}", exe.display(), job.name))
}

/// How running the jobs ended.
#[derive(Debug)]
pub struct Outcome {
    /// Runs trained to their end now.
    pub completed: usize,
    /// Runs that were already finished.
    pub skipped: usize,
    /// Runs whose child failed, with its log file.
    pub failed: Vec<(String, PathBuf)>,
    /// Runs whose own process was stopped (signalled alone) before their
    /// budget: they keep a checkpoint and resume on the next call.
    pub stopped: Vec<String>,
    /// The signal that interrupted the reproduction, if one did.
    pub interrupted: Option<i32>,
}

/// How a child that exited ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Ended {
    /// Its summary reaches the budget.
    Finished,
    /// It exited cleanly before the budget (it was sent SIGTERM on its own
    /// and saved a checkpoint).
    Stopped,
    /// It failed.
    Failed,
}

/// Classifies `job`'s exited child from its exit status and its summary.
fn ended(job: &Job, success: bool) -> Ended {
    if !success {
        return Ended::Failed;
    }
    match run_dir::summary_env_steps(&job.dir) {
        Ok(Some(s)) if s >= job.config.run.steps => Ended::Finished,
        Ok(Some(_)) => Ended::Stopped,
        _ => Ended::Failed,
    }
}

struct Running {
    job: usize,
    child: Child,
    started_at_steps: u64,
}

/// Runs `jobs` with up to `parallel` children of `exe` at once.
pub fn run(exe: &Path, jobs: &[Job], parallel: usize) -> Result<Outcome> {
    crate::process::catch_stop_signals()?;
    let mut pending = Vec::new();
    let mut outcome = Outcome {
        completed: 0,
        skipped: 0,
        failed: Vec::new(),
        stopped: Vec::new(),
        interrupted: None,
    };
    for (i, job) in jobs.iter().enumerate() {
        match start_of(job)? {
            Start::Skip => outcome.skipped += 1,
            s => pending.push((i, s)),
        }
    }
    // Steps still to go, counted from each run's last evaluation as the
    // progress below is.
    let total_steps: u64 = pending
        .iter()
        .map(|&(i, _)| {
            let job = &jobs[i];
            job.config
                .run
                .steps
                .saturating_sub(run_dir::last_eval_steps(&job.dir))
        })
        .sum();
    tracing::info!(
        runs = jobs.len(),
        finished = outcome.skipped,
        to_run = pending.len(),
        resumed = pending.iter().filter(|(_, s)| *s == Start::Resume).count(),
        jobs = parallel,
        "reproduce: runs"
    );
    pending.reverse();
    let mut running: Vec<Running> = Vec::new();
    let (t0, mut last_progress) = (Instant::now(), Instant::now());
    let mut done_steps = 0u64;
    loop {
        if let Some(sig) = crate::process::stop_requested() {
            outcome.interrupted = Some(sig);
            for r in &running {
                // SAFETY: kill(2) on our own child's pid.
                unsafe { libc::kill(r.child.id() as libc::pid_t, libc::SIGTERM) };
            }
            for r in &mut running {
                let _ = r.child.wait();
            }
            tracing::warn!(
                signal = sig,
                stopped = running.len(),
                "reproduce: interrupted; every run keeps its last checkpoint: rerun the same command to continue"
            );
            return Ok(outcome);
        }
        while running.len() < parallel.max(1) {
            let Some((i, start)) = pending.pop() else {
                break;
            };
            let job = &jobs[i];
            tracing::info!(run = %job.name, resume = start == Start::Resume, steps = job.config.run.steps, "run: start");
            let child = spawn(exe, job, start)?;
            running.push(Running {
                job: i,
                child,
                started_at_steps: run_dir::last_eval_steps(&job.dir),
            });
        }
        if running.is_empty() {
            break;
        }
        let mut k = 0;
        while k < running.len() {
            let r = &mut running[k];
            match r.child.try_wait().context("wait for a run")? {
                None => k += 1,
                Some(status) => {
                    let job = &jobs[r.job];
                    done_steps += job.config.run.steps.saturating_sub(r.started_at_steps);
                    let log = job.dir.join("train.log");
                    match ended(job, status.success()) {
                        Ended::Finished => {
                            outcome.completed += 1;
                            tracing::info!(run = %job.name, "run: finished");
                        }
                        Ended::Stopped => {
                            tracing::warn!(
                                run = %job.name,
                                env_steps = run_dir::last_eval_steps(&job.dir),
                                of = job.config.run.steps,
                                log = %log.display(),
                                "run: stopped before its budget (its process was signalled); \
                                 it keeps its checkpoint: rerun the same command to continue"
                            );
                            outcome.stopped.push(job.name.clone());
                        }
                        Ended::Failed => {
                            tracing::error!(run = %job.name, %status, log = %log.display(), "run: failed");
                            outcome.failed.push((job.name.clone(), log));
                        }
                    }
                    running.swap_remove(k);
                }
            }
        }
        if last_progress.elapsed() >= PROGRESS_EVERY {
            last_progress = Instant::now();
            let mut now_steps = done_steps;
            for r in &running {
                let job = &jobs[r.job];
                let at = run_dir::last_eval_steps(&job.dir);
                now_steps += at.saturating_sub(r.started_at_steps);
                tracing::info!(
                    run = %job.name,
                    env_steps = at,
                    of = job.config.run.steps,
                    progress = format!("{:.0}%", 100.0 * at as f64 / job.config.run.steps.max(1) as f64),
                    "run: progress"
                );
            }
            let elapsed = t0.elapsed().as_secs_f64();
            let eta = (now_steps > 0)
                .then(|| elapsed * total_steps.saturating_sub(now_steps) as f64 / now_steps as f64);
            tracing::info!(
                runs_done = outcome.completed + outcome.failed.len(),
                runs_left = pending.len() + running.len(),
                env_steps = now_steps,
                of = total_steps,
                elapsed = format_duration(elapsed),
                eta = eta.map_or("unknown".to_string(), format_duration),
                "reproduce: progress"
            );
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    Ok(outcome)
}

/// `1h02m03s`-style durations.
fn format_duration(s: f64) -> String {
    let s = s.max(0.0).round() as u64;
    match (s / 3600, s / 60 % 60, s % 60) {
        (0, 0, sec) => format!("{sec}s"),
        (0, m, sec) => format!("{m}m{sec:02}s"),
        (h, m, sec) => format!("{h}h{m:02}m{sec:02}s"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parallel_jobs_share_the_cores_and_explicit_threads_stay() {
        let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
        let auto = TrainConfig::default();
        assert_eq!(auto.net.threads, 0);
        assert_eq!(with_thread_share(&auto, 1).net.threads, 0);
        assert_eq!(with_thread_share(&auto, 2).net.threads, (cores / 2).max(1));
        assert_eq!(with_thread_share(&auto, 64).net.threads, 1);
        let mut three = auto.clone();
        three.net.threads = 3;
        assert_eq!(with_thread_share(&three, 2).net.threads, 3);
    }

    fn job(dir: &Path) -> Job {
        let toml = "[run]\ntask = \"FetchReach-v4\"\nalgo = \"sac\"\nsteps = 1000\n";
        Job {
            name: "FetchReach-v4-sac-baseline-42".into(),
            dir: dir.to_path_buf(),
            config: TrainConfig::from_toml(toml, "test").expect("config"),
        }
    }

    #[test]
    fn a_clean_exit_short_of_the_budget_is_stopped_not_finished() {
        let dir = std::env::temp_dir().join(format!("piper-runner-ended-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("mkdir");
        let j = job(&dir);
        assert_eq!(ended(&j, true), Ended::Failed, "no summary at all");
        std::fs::write(
            dir.join("summary.json"),
            r#"{"env_steps":600,"interrupted":"signal 15"}"#,
        )
        .expect("write");
        assert_eq!(ended(&j, true), Ended::Stopped);
        assert_eq!(ended(&j, false), Ended::Failed);
        std::fs::write(dir.join("summary.json"), r#"{"env_steps":1000}"#).expect("write");
        assert_eq!(ended(&j, true), Ended::Finished);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
