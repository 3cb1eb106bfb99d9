//! `piper relay`: actors on other hosts.
//!
//! A run's processes share memory on one host; across hosts a relay on
//! each side carries the run's records over zenoh (`docs/notes/zenoh.md`
//! says why a relay and not iceoryx2's own zenoh tunnel: the tunnel drops
//! records under congestion and during outages, and cannot carry the
//! single-publisher weights service).
//!
//! - On the **learner host**, `piper relay --side learner` listens (a zenoh
//!   router with user/password authentication). To the learner it looks
//!   like local actors: one transition publisher per remote actor id, which
//!   it fills from the actor hosts' streams; it forwards the learner's
//!   weights and heartbeats/commands to every actor host, and their actors'
//!   heartbeats and stats back ([`learner_host`]).
//! - On an **actor host**, `piper relay --side actor --host N` connects (a
//!   zenoh client). To the actors it looks like the learner: it takes their
//!   transitions, hands them the weights and republishes the learner's
//!   heartbeats and commands ([`actor_host`]).
//!
//! Transitions are exactly once end to end ([`stream`]): numbered batches,
//! acknowledged only after the learner's queue took every record, held back
//! while the learner host is unreachable and resent when it is reachable
//! again (or when no acknowledgement comes for long), deduplicated at the
//! learner host; the
//! actor host takes records from its actors only while fewer than a window
//! are unacknowledged, so a slow or unreachable learner stalls the actors
//! through their own lossless backpressure. A host whose relay vanishes is
//! reported when its zenoh liveliness token expires (the link lease, 3 s).

pub mod actor_host;
pub mod learner_host;
pub mod stream;
pub mod wire;

use anyhow::{Context, Result, anyhow, bail};
use std::path::{Path, PathBuf};
use std::time::Duration;

/// The zenoh link lease: a silent peer is dropped (and its liveliness
/// token deleted) after this long.
pub const LEASE: Duration = Duration::from_secs(3);
/// Unacknowledged transitions an actor host keeps in flight.
pub const WINDOW: usize = 8 * wire::BATCH_RECORDS;
/// With records in flight and no acknowledgement for this long, an actor
/// host sends them again (it also does at once when the link comes back).
pub const RESEND_AFTER: Duration = Duration::from_secs(10);

/// Which side of the link a relay is on.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Side {
    /// The learner's host: listens for actor hosts.
    Learner,
    /// An actor host: connects to the learner's host.
    Actor,
}

/// Arguments of `piper relay`.
#[derive(clap::Args, Debug, Clone)]
pub struct RelayArgs {
    /// Which host this relay runs on.
    #[arg(long, value_enum)]
    pub side: Side,
    /// Run name (the learner's `--run`).
    #[arg(long)]
    pub run: String,
    /// The run's resolved configuration (`RUN_DIR/config.toml`, copied to
    /// actor hosts): the record and policy dimensions.
    #[arg(long)]
    pub config: PathBuf,
    /// This actor host's number (1, 2, …; the learner's host is 0).
    #[arg(long)]
    pub host: Option<u32>,
    /// Learner side: zenoh endpoint to listen on, e.g. `tcp/10.77.0.1:7447`.
    #[arg(long)]
    pub listen: Option<String>,
    /// Actor side: the learner relay's endpoint, e.g. `tcp/10.77.0.1:7447`.
    #[arg(long)]
    pub connect: Option<String>,
    /// Credentials: on the learner side a file of `user:password` lines
    /// (every actor host that may join; zenoh's dictionary format, no
    /// comments); on an actor side a file whose first line is this host's
    /// `user:password`. Without it the link is open to
    /// anyone who can reach the endpoint.
    #[arg(long)]
    pub credentials: Option<PathBuf>,
    /// A zenoh JSON5 configuration to start from (e.g. for TLS); the flags
    /// above are applied on top.
    #[arg(long)]
    pub zenoh_config: Option<PathBuf>,
    /// Actor side: give up connecting after this many seconds.
    #[arg(long, default_value_t = 30.0)]
    pub connect_timeout: f64,
    /// Exit with an error after this many seconds without a learner heartbeat.
    #[arg(long, default_value_t = 60.0)]
    pub learner_timeout: f64,
    /// Learner side: forward the newest weights at most once per this many
    /// seconds (the learner may broadcast after every update).
    #[arg(long, default_value_t = 0.05)]
    pub weights_every: f64,
    /// Log counters every this many seconds.
    #[arg(long, default_value_t = 5.0)]
    pub stats_every: f64,
}

/// Runs `piper relay`.
pub fn run(args: &RelayArgs) -> Result<()> {
    super::check_run_name(&args.run)?;
    match args.side {
        Side::Learner => {
            if args.host.is_some() || args.connect.is_some() {
                bail!("--side learner takes --listen, not --host or --connect");
            }
            learner_host::run(args)
        }
        Side::Actor => {
            if args.listen.is_some() {
                bail!("--side actor takes --connect, not --listen");
            }
            match args.host {
                Some(0) | None => {
                    bail!("--side actor needs --host N with N ≥ 1 (0 is the learner's host)")
                }
                Some(_) => actor_host::run(args),
            }
        }
    }
}

/// The zenoh configuration of a relay.
pub fn zenoh_config(args: &RelayArgs) -> Result<zenoh::Config> {
    let mut c = match &args.zenoh_config {
        Some(p) => zenoh::Config::from_file(p)
            .map_err(|e| anyhow!("--zenoh-config {}: {e}", p.display()))?,
        None => zenoh::Config::default(),
    };
    let mut set = |key: &str, value: String| -> Result<()> {
        c.insert_json5(key, &value)
            .map_err(|e| anyhow!("zenoh setting {key} = {value}: {e}"))
    };
    let quoted = |s: &str| serde_json::Value::String(s.to_string()).to_string();
    set("scouting/multicast/enabled", "false".into())?;
    set("transport/link/tx/lease", LEASE.as_millis().to_string())?;
    set("transport/link/tx/keep_alive", "4".into())?;
    match args.side {
        Side::Learner => {
            let listen = args
                .listen
                .as_deref()
                .context("--side learner needs --listen ENDPOINT (e.g. tcp/0.0.0.0:7447)")?;
            set("mode", quoted("router"))?;
            set("listen/endpoints", format!("[{}]", quoted(listen)))?;
            if let Some(p) = &args.credentials {
                check_dictionary(p)?;
                set(
                    "transport/auth/usrpwd/dictionary_file",
                    quoted(&p.display().to_string()),
                )?;
            }
        }
        Side::Actor => {
            let connect = args
                .connect
                .as_deref()
                .context("--side actor needs --connect ENDPOINT (the learner relay's --listen)")?;
            super::seconds("--connect-timeout", args.connect_timeout)?;
            set("mode", quoted("client"))?;
            set("connect/endpoints", format!("[{}]", quoted(connect)))?;
            set(
                "connect/timeout_ms",
                ((args.connect_timeout * 1000.0) as u64).to_string(),
            )?;
            set(
                "connect/retry",
                "{period_init_ms: 250, period_max_ms: 1000, period_increase_factor: 2}".into(),
            )?;
            if let Some(p) = &args.credentials {
                let (user, password) = first_credentials(p)?;
                set("transport/auth/usrpwd/user", quoted(&user))?;
                set("transport/auth/usrpwd/password", quoted(&password))?;
            }
        }
    }
    Ok(c)
}

/// Opens the zenoh session of a relay, naming the endpoint in errors.
pub fn open_session(args: &RelayArgs) -> Result<zenoh::Session> {
    use zenoh::Wait;
    let config = zenoh_config(args)?;
    let endpoint = args
        .listen
        .as_deref()
        .or(args.connect.as_deref())
        .unwrap_or("?");
    zenoh::open(config).wait().map_err(|e| {
        anyhow!(
            "relay of run '{}': zenoh session on {endpoint} failed: {e}{}",
            args.run,
            if args.side == Side::Actor {
                " (is the learner's relay running there, and are --credentials right?)"
            } else {
                ""
            }
        )
    })
}

fn read_lines(p: &Path) -> Result<Vec<(String, String)>> {
    let text =
        std::fs::read_to_string(p).with_context(|| format!("--credentials {}", p.display()))?;
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        // zenoh's dictionary format: one user:password per line, blank
        // lines skipped, nothing else (no comments).
        let line = line.trim();
        if line.is_empty() {
            continue;
        }
        let (u, pw) = line.split_once(':').ok_or_else(|| {
            anyhow!(
                "--credentials {} line {}: expected user:password",
                p.display(),
                i + 1
            )
        })?;
        if u.is_empty() || pw.is_empty() {
            bail!(
                "--credentials {} line {}: empty user or password",
                p.display(),
                i + 1
            );
        }
        out.push((u.to_string(), pw.to_string()));
    }
    Ok(out)
}

fn check_dictionary(p: &Path) -> Result<()> {
    if read_lines(p)?.is_empty() {
        bail!("--credentials {}: no user:password line", p.display());
    }
    Ok(())
}

fn first_credentials(p: &Path) -> Result<(String, String)> {
    read_lines(p)?
        .into_iter()
        .next()
        .ok_or_else(|| anyhow!("--credentials {}: no user:password line", p.display()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Parser)]
    struct Cli {
        #[command(flatten)]
        relay: RelayArgs,
    }

    fn args(extra: &[&str]) -> RelayArgs {
        let mut v = vec!["relay", "--run", "r", "--config", "c.toml"];
        v.extend_from_slice(extra);
        Cli::parse_from(v).relay
    }

    #[test]
    fn credentials_files_are_checked_and_named_in_errors() {
        let dir = std::env::temp_dir().join(format!("piper-relay-cred-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("tmp");
        let good = dir.join("good.txt");
        std::fs::write(&good, "host1:s3cret\n\nhost2:other\n").expect("write");
        assert_eq!(
            first_credentials(&good).expect("creds"),
            ("host1".to_string(), "s3cret".to_string())
        );
        let bad = dir.join("bad.txt");
        std::fs::write(&bad, "host1\n").expect("write");
        let err = check_dictionary(&bad).expect_err("no colon");
        assert!(err.to_string().contains("bad.txt line 1"), "{err}");
        let a = args(&[
            "--side",
            "learner",
            "--listen",
            "tcp/127.0.0.1:0",
            "--credentials",
            bad.to_str().expect("utf8"),
        ]);
        assert!(zenoh_config(&a).is_err());
        let a = args(&[
            "--side",
            "actor",
            "--host",
            "1",
            "--connect",
            "tcp/127.0.0.1:7447",
            "--credentials",
            good.to_str().expect("utf8"),
        ]);
        zenoh_config(&a).expect("actor config");
        let a = args(&["--side", "actor", "--host", "1"]);
        let err = zenoh_config(&a).expect_err("no endpoint");
        assert!(err.to_string().contains("--connect"), "{err}");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn sides_take_their_own_flags() {
        let err = run(&args(&["--side", "actor", "--host", "0"])).expect_err("host 0");
        assert!(err.to_string().contains("--host N"), "{err}");
        let err = run(&args(&["--side", "learner", "--host", "2"])).expect_err("host on learner");
        assert!(err.to_string().contains("--listen"), "{err}");
    }
}
