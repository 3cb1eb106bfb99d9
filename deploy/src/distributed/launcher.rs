//! `piper train --actors N`: starts `piper learner` and N `piper actor`
//! processes of one run and supervises them.
//!
//! - A crashed actor (non-zero exit, killed by a signal) is restarted with
//!   exponential backoff (0.5 s, 1 s, 2 s, … up to 30 s; the backoff resets
//!   after a minute of healthy running) and a new `--incarnation`, so its
//!   episodes do not collide with the dead one's. An actor that exits cleanly
//!   is not restarted.
//! - The learner ending successfully ends the run: it has already told the
//!   actors to shut down; stragglers are killed after a grace period. The
//!   launcher adds the restart count to `summary.json` and prints it.
//! - The learner dying ends the run with an error naming its exit status;
//!   the actors are stopped. `piper train --resume` continues from the last
//!   checkpoint.
//! - SIGINT/SIGTERM (caught through iceoryx2): a `Shutdown` command to every
//!   process (the learner checkpoints), then a wait, then SIGKILL for the
//!   ones still running; exit status 0 once the checkpoint is written.
//! - The launcher itself killed (SIGKILL, a crash): every child gets SIGTERM
//!   from the kernel (`PR_SET_PDEATHSIG`) and stops as on Ctrl-C, the learner
//!   with a checkpoint; nothing of the run is left running.
//!
//! Node creation cleans up the shared memory of dead processes of earlier
//! runs, and the learner repeats that every second (dead-node cleanup).

use super::{check_run_name, default_actors, default_run_name, ipc_config};
use crate::train::Args;
use anyhow::{Context, Result, anyhow, bail};
use piper_learner::config::TrainConfig;
use piper_protocol::control::{Command, Control, SenderKind};
use piper_protocol::ipc::{ControlPublisher, PiperNode};
use std::path::Path;
use std::process::{Child, Command as Process, ExitStatus, Stdio};
use std::time::{Duration, Instant};

/// The supervision loop's period.
const POLL: Duration = Duration::from_millis(100);
/// First restart delay; doubled per consecutive crash.
const BACKOFF_START: Duration = Duration::from_millis(500);
/// Longest restart delay.
const BACKOFF_MAX: Duration = Duration::from_secs(30);
/// An actor that ran this long before crashing restarts without delay growth.
const HEALTHY: Duration = Duration::from_secs(60);
/// Restarts of one actor before the run is given up.
const MAX_RESTARTS: u32 = 50;
/// How long actors get to exit after a shutdown request.
const ACTOR_GRACE: Duration = Duration::from_secs(10);
/// How long the learner gets to checkpoint and exit after a shutdown request.
const LEARNER_GRACE: Duration = Duration::from_secs(120);

/// One actor slot.
struct Slot {
    id: u32,
    child: Option<(Child, Instant)>,
    restarts: u32,
    consecutive: u32,
    restart_at: Option<Instant>,
    done: bool,
}

/// What ends supervision.
enum End {
    /// The learner finished the run.
    Finished,
    /// The learner exited with an error or was killed.
    LearnerDied(u32, ExitStatus),
    /// SIGINT/SIGTERM.
    Interrupted,
    /// An actor kept crashing.
    ActorFailing(u32, ExitStatus),
}

struct Launcher {
    exe: std::path::PathBuf,
    run: String,
    config: std::path::PathBuf,
    log_json: bool,
    incarnation_base: u32,
    control: ControlPublisher,
    node: PiperNode,
    seq: u64,
}

impl Launcher {
    fn piper(&self) -> Process {
        let mut c = Process::new(&self.exe);
        if self.log_json {
            c.arg("--log-json");
        }
        c.stdin(Stdio::null()).stdout(Stdio::null());
        crate::process::die_with_parent(&mut c, false);
        c
    }

    fn spawn_actor(&self, slot: &mut Slot) -> Result<()> {
        let incarnation = self.incarnation_base + slot.restarts;
        let mut c = self.piper();
        c.arg("actor")
            .args(["--run", &self.run])
            .arg("--config")
            .arg(&self.config)
            .args(["--actor-id", &slot.id.to_string()])
            .args(["--incarnation", &incarnation.to_string()]);
        let child = c
            .spawn()
            .with_context(|| format!("start actor {} ({})", slot.id, self.exe.display()))?;
        tracing::info!(
            actor = slot.id,
            pid = child.id(),
            incarnation,
            "actor started"
        );
        slot.child = Some((child, Instant::now()));
        slot.restart_at = None;
        Ok(())
    }

    fn shutdown_command(&mut self) {
        self.seq += 1;
        let c = Control::new(SenderKind::Supervisor, 0, self.seq, Command::Shutdown);
        if let Err(e) = self.control.publish(&c) {
            tracing::warn!(error = %e, "could not send the shutdown command");
        }
    }

    /// Asks every process to stop, waits up to the grace periods, kills the rest.
    fn stop_all(&mut self, learner: &mut Option<Child>, slots: &mut [Slot]) {
        let start = Instant::now();
        let mut next_command = start;
        loop {
            let now = Instant::now();
            // A dead learner's full queues block the actors' sends until its
            // node is cleaned up; cleaning frees them to see the shutdown.
            let _ = self.node.cleanup_dead_nodes();
            if now >= next_command {
                self.shutdown_command();
                next_command = now + Duration::from_millis(500);
            }
            if let Some(l) = learner
                && !matches!(l.try_wait(), Ok(None))
            {
                *learner = None;
            }
            for s in slots.iter_mut() {
                if let Some((c, _)) = &mut s.child
                    && !matches!(c.try_wait(), Ok(None))
                {
                    s.child = None;
                }
            }
            let actors_left = slots.iter().any(|s| s.child.is_some());
            let elapsed = now.duration_since(start);
            if actors_left && elapsed > ACTOR_GRACE {
                for s in slots.iter_mut() {
                    if let Some((mut c, _)) = s.child.take() {
                        tracing::warn!(
                            actor = s.id,
                            pid = c.id(),
                            "actor did not stop; killing it"
                        );
                        let _ = c.kill();
                        let _ = c.wait();
                    }
                }
            }
            if let Some(l) = learner
                && elapsed > LEARNER_GRACE
            {
                tracing::warn!(pid = l.id(), "learner did not stop; killing it");
                let _ = l.kill();
                let _ = l.wait();
                *learner = None;
            }
            if learner.is_none() && !slots.iter().any(|s| s.child.is_some()) {
                break;
            }
            std::thread::sleep(POLL);
        }
        let c = self.node.cleanup_dead_nodes();
        if c.cleaned > 0 {
            tracing::info!(cleaned = c.cleaned, "removed dead processes' shared memory");
        }
    }
}

/// Runs the distributed mode of `piper train` on the prepared run directory
/// `out` (its `config.toml` is written).
pub fn launch(args: &Args, cfg: &TrainConfig, out: &Path) -> Result<()> {
    let n = args.actors.unwrap_or_else(default_actors);
    let limit = ipc_config().max_actors;
    if n == 0 || n > limit {
        bail!("--actors {n}: use 1 to {limit} actor processes");
    }
    let run = args.run.clone().unwrap_or_else(|| default_run_name(out));
    check_run_name(&run)?;
    let config = out.join("config.toml");
    let exe = std::env::current_exe().context("locate the piper executable")?;
    let broadcast = args.broadcast_every.to_string();
    let learner_args = {
        let mut v = vec![
            "learner".to_string(),
            "--run".into(),
            run.clone(),
            "--config".into(),
            config.display().to_string(),
            "--out".into(),
            out.display().to_string(),
            "--actors".into(),
            n.to_string(),
            "--broadcast-every".into(),
            broadcast,
        ];
        if args.resume {
            v.push("--resume".into());
        }
        v
    };
    if args.prepare {
        let exe_name = "piper";
        println!(
            "# run directory {} (config.toml written), run name {run}",
            out.display()
        );
        println!("# terminal 1, the learner:");
        println!("{exe_name} {}", learner_args.join(" "));
        for i in 0..n {
            println!("# terminal {}, actor {i}:", i + 2);
            println!(
                "{exe_name} actor --run {run} --config {} --actor-id {i}",
                config.display()
            );
        }
        return Ok(());
    }
    tracing::info!(
        task = %cfg.run.task,
        algo = %cfg.run.algo,
        seed = cfg.run.seed,
        steps = cfg.run.steps,
        actors = n,
        run = %run,
        out = %out.display(),
        "train (distributed)"
    );
    let node = PiperNode::new(&run, "supervisor", &ipc_config())?;
    let cleaned = node.cleanup_dead_nodes();
    if cleaned.cleaned > 0 {
        tracing::info!(
            cleaned = cleaned.cleaned,
            "removed dead processes' shared memory"
        );
    }
    // Installs iceoryx2's SIGINT/SIGTERM handlers, which we poll.
    let _ = node.termination_requested();
    let control = ControlPublisher::control(&node)?;
    let mut l = Launcher {
        exe,
        run,
        config,
        log_json: crate::log_json(),
        // A resumed run's actors get fresh episode numbers too.
        incarnation_base: if args.resume { 1 << 16 } else { 0 },
        control,
        node,
        seq: 0,
    };
    let mut lc = l.piper();
    lc.args(&learner_args);
    let learner = lc
        .spawn()
        .with_context(|| format!("start the learner ({})", l.exe.display()))?;
    let learner_pid = learner.id();
    tracing::info!(pid = learner_pid, "learner started");
    let mut learner = Some(learner);
    let mut slots: Vec<Slot> = (0..n as u32)
        .map(|id| Slot {
            id,
            child: None,
            restarts: 0,
            consecutive: 0,
            restart_at: None,
            done: false,
        })
        .collect();
    for s in &mut slots {
        if let Err(e) = l.spawn_actor(s) {
            l.stop_all(&mut learner, &mut slots);
            return Err(e);
        }
    }
    let end = supervise(&mut l, &mut learner, &mut slots, learner_pid);
    let end = match end {
        Ok(end) => end,
        Err(e) => {
            l.stop_all(&mut learner, &mut slots);
            return Err(e);
        }
    };
    l.stop_all(&mut learner, &mut slots);
    let restarts: u64 = slots.iter().map(|s| u64::from(s.restarts)).sum();
    let resume = format!(
        "continue with `piper train --resume --out {}`",
        out.display()
    );
    match end {
        End::Finished => {
            let summary = patch_summary(out, restarts)?;
            println!("{summary}");
            Ok(())
        }
        End::LearnerDied(pid, status) => {
            let ckpt = out.join("checkpoint");
            if ckpt.exists() {
                bail!(
                    "the learner (pid {pid}) died: {status}; the actors were stopped. The last checkpoint is in {}: {resume}",
                    ckpt.display()
                )
            }
            bail!(
                "the learner (pid {pid}) died: {status} (its error, if any, is above); the actors were stopped; there is no checkpoint to resume from yet"
            )
        }
        // A requested stop is not a failure: exit 0 once the checkpoint is there.
        End::Interrupted if crate::train::checkpoint::dir_to_load(out).is_some() => {
            tracing::info!("run stopped on request with a checkpoint: {resume}");
            Ok(())
        }
        End::Interrupted => bail!("interrupted before the learner wrote a checkpoint"),
        End::ActorFailing(id, status) => bail!(
            "actor {id} crashed {MAX_RESTARTS} times (last: {status}); run stopped: fix the cause, then {resume}"
        ),
    }
}

fn supervise(
    l: &mut Launcher,
    learner: &mut Option<Child>,
    slots: &mut [Slot],
    learner_pid: u32,
) -> Result<End> {
    loop {
        std::thread::sleep(POLL);
        if l.node.termination_requested() {
            tracing::info!("termination signal: stopping the run");
            return Ok(End::Interrupted);
        }
        if let Some(child) = learner
            && let Some(status) = child.try_wait().context("wait for the learner")?
        {
            *learner = None;
            if status.success() {
                tracing::info!("learner finished");
                return Ok(End::Finished);
            }
            tracing::error!(pid = learner_pid, %status, "learner died");
            return Ok(End::LearnerDied(learner_pid, status));
        }
        let now = Instant::now();
        for s in slots.iter_mut() {
            if let Some((child, started)) = &mut s.child
                && let Some(status) = child
                    .try_wait()
                    .with_context(|| format!("wait for actor {}", s.id))?
            {
                let ran = now.duration_since(*started);
                let pid = child.id();
                s.child = None;
                if status.success() {
                    tracing::warn!(actor = s.id, pid, "actor exited cleanly; not restarting it");
                    s.done = true;
                    continue;
                }
                if s.restarts >= MAX_RESTARTS {
                    return Ok(End::ActorFailing(s.id, status));
                }
                if ran >= HEALTHY {
                    s.consecutive = 0;
                }
                let delay = BACKOFF_START
                    .saturating_mul(1u32 << s.consecutive.min(16))
                    .min(BACKOFF_MAX);
                s.consecutive += 1;
                s.restarts += 1;
                s.restart_at = Some(now + delay);
                tracing::warn!(
                    actor = s.id,
                    pid,
                    %status,
                    ran_s = format!("{:.1}", ran.as_secs_f64()),
                    restart_in_s = format!("{:.1}", delay.as_secs_f64()),
                    restarts = s.restarts,
                    "actor crashed; restarting"
                );
                // Free the dead process's ports now rather than at the next node creation.
                let _ = l.node.cleanup_dead_nodes();
            }
            if s.child.is_none() && !s.done && s.restart_at.is_some_and(|t| now >= t) {
                l.spawn_actor(s)?;
            }
        }
    }
}

/// Adds the restart count to `out/summary.json`; returns it as one line.
fn patch_summary(out: &Path, restarts: u64) -> Result<String> {
    let path = out.join("summary.json");
    let text =
        std::fs::read_to_string(&path).with_context(|| format!("read {}", path.display()))?;
    let mut v: serde_json::Value =
        serde_json::from_str(&text).with_context(|| format!("parse {}", path.display()))?;
    let dist = v
        .get_mut("distributed")
        .and_then(|d| d.as_object_mut())
        .ok_or_else(|| anyhow!("{}: no `distributed` section", path.display()))?;
    dist.insert("actor_restarts".into(), restarts.into());
    std::fs::write(&path, serde_json::to_string_pretty(&v)? + "\n")
        .with_context(|| format!("write {}", path.display()))?;
    Ok(serde_json::to_string(&v)?)
}
