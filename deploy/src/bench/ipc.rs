//! `piper bench ipc`: the iceoryx2 transport of the distributed mode,
//! measured in one process with one thread per port owner (ports are
//! per-thread), over real shared memory and the production service settings
//! (`IpcConfig::default()`).
//!
//! - Transitions: P publisher threads send `--messages` 1360-byte records in
//!   total to one learner thread that sleeps in the `Waiter` and drains;
//!   rate = messages / (start barrier → last record received). Lossless
//!   check: every record arrives, in order per publisher, none undelivered
//!   or given up. Run 1 → 1 and P → 1.
//! - Weights: the learner thread broadcasts policy vectors of three real
//!   sizes (`PolicySpec::flat_len`) to 2 actor threads blocked in
//!   `WeightsSubscriber::wait_latest`, one broadcast every 10 ms. Latency =
//!   `publish()` call (validation, loan, copy, send, notify) → the actor
//!   holds a validated copy; the first 10 % (page first-touch) are dropped.

use super::load_average;
use anyhow::{Context, Result, bail};
use piper_protocol::ipc::{
    IpcConfig, PiperNode, TransitionPublisher, TransitionSubscriber, Waiter, WeightsPublisher,
    WeightsSubscriber, WeightsUpdate,
};
use piper_protocol::policy::{PolicyKind, PolicySpec};
use piper_protocol::transition::Transition;
use piper_protocol::weights::{Algo, WeightsHeader};
use serde::Serialize;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Barrier, mpsc};
use std::time::{Duration, Instant};

const OBS: usize = 25;
const ACT: usize = 4;
const WEIGHT_SUBSCRIBERS: usize = 2;
const BROADCAST_GAP: Duration = Duration::from_millis(10);

/// Arguments of `piper bench ipc`.
#[derive(clap::Args)]
pub struct IpcArgs {
    /// Transitions per throughput run (split over the publishers).
    #[arg(long, default_value_t = 2_000_000)]
    messages: u64,
    /// Publisher threads of the P → 1 run.
    #[arg(long, default_value_t = 2)]
    publishers: usize,
    /// Repeats of each throughput run.
    #[arg(long, default_value_t = 3)]
    repeats: usize,
    /// Weights broadcasts per size.
    #[arg(long, default_value_t = 200)]
    broadcasts: u64,
    /// One JSON object instead of the tables.
    #[arg(long)]
    json: bool,
}

#[derive(Serialize)]
struct ThroughputRow {
    publishers: usize,
    messages: u64,
    record_bytes: usize,
    rates_per_s: Vec<f64>,
    median_per_s: f64,
    lossless: bool,
    /// Summed over the repeats (lossless: `messages × repeats`).
    received_total: u64,
    gaps_total: u64,
    undelivered_total: u64,
    gave_up_total: u64,
    /// Per run.
    learner_wakeups: u64,
}

#[derive(Serialize)]
struct LatencyRow {
    label: String,
    floats: usize,
    subscribers: usize,
    broadcasts: u64,
    publish_p50_us: f64,
    publish_p99_us: f64,
    latency_p50_us: f64,
    latency_p99_us: f64,
    latency_max_us: f64,
    missed: u64,
}

#[derive(Serialize)]
struct Report {
    machine_cpus: usize,
    load_before: [f64; 3],
    load_after: [f64; 3],
    transitions: Vec<ThroughputRow>,
    weights: Vec<LatencyRow>,
}

fn unique_run(tag: &str) -> String {
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_nanos())
        .unwrap_or(0);
    format!("bench-{tag}-{}-{nanos}", std::process::id())
}

struct PublisherResult {
    sent: u64,
    undelivered: u64,
    gave_up: u64,
}

struct RunResult {
    rate: f64,
    received: u64,
    gaps: u64,
    undelivered: u64,
    gave_up: u64,
    wakeups: u64,
}

fn publisher_thread(
    run: String,
    actor: u32,
    count: u64,
    ready: mpsc::Sender<()>,
    start: Arc<Barrier>,
) -> Result<PublisherResult> {
    let node = PiperNode::new(&run, &format!("actor-{actor}"), &IpcConfig::default())?;
    let mut publisher = TransitionPublisher::new(&node)?;
    let mut t = Transition::zeroed(OBS, ACT);
    t.actor = actor;
    ready.send(()).context("learner gone")?;
    start.wait();
    for step in 0..count {
        t.episode = step;
        t.step = step as u32;
        t.reward = -1.0;
        publisher.send(&t)?;
    }
    publisher.flush()?;
    let c = publisher.counts();
    Ok(PublisherResult {
        sent: c.sent,
        undelivered: c.undelivered,
        gave_up: c.gave_up,
    })
}

/// One throughput run: `publishers` threads → this thread.
fn throughput_once(messages: u64, publishers: usize) -> Result<RunResult> {
    let run = unique_run("tp");
    let node = PiperNode::new(&run, "learner", &IpcConfig::default())?;
    let mut sub = TransitionSubscriber::new(&node, OBS, ACT)?;
    let waiter = Waiter::new(&node)?;
    let start = Arc::new(Barrier::new(publishers + 1));
    let (ready_tx, ready_rx) = mpsc::channel();
    let per = messages / publishers as u64;
    let total = per * publishers as u64;
    let handles: Vec<_> = (0..publishers)
        .map(|a| {
            let (run, ready, start) = (run.clone(), ready_tx.clone(), Arc::clone(&start));
            std::thread::spawn(move || publisher_thread(run, a as u32, per, ready, start))
        })
        .collect();
    for _ in 0..publishers {
        ready_rx
            .recv_timeout(Duration::from_secs(10))
            .context("publisher thread did not start")?;
    }
    // Every publisher exists: connect to all of them before they send.
    sub.connect()?;
    start.wait();
    let t0 = Instant::now();
    let mut next = vec![0u64; publishers];
    let (mut received, mut gaps, mut wakeups) = (0u64, 0u64, 0u64);
    let mut t_last = t0;
    let deadline = t0 + Duration::from_secs(120);
    while received < total && Instant::now() < deadline {
        let wake = waiter.wait(Duration::from_millis(100))?;
        wakeups += 1;
        if wake.signal.is_some() {
            bail!("interrupted");
        }
        let d = sub.drain(usize::MAX, |t| {
            let a = t.actor as usize;
            if t.episode != next[a] {
                gaps += 1;
            }
            next[a] = t.episode + 1;
        })?;
        if d.total() > 0 {
            received += d.accepted as u64;
            t_last = Instant::now();
        }
    }
    let (mut undelivered, mut gave_up, mut sent) = (0, 0, 0);
    for h in handles {
        let r = h
            .join()
            .map_err(|_| anyhow::anyhow!("publisher thread panicked"))??;
        undelivered += r.undelivered;
        gave_up += r.gave_up;
        sent += r.sent;
    }
    if sent != total {
        bail!("publishers sent {sent} of {total}");
    }
    Ok(RunResult {
        rate: received as f64 / (t_last - t0).as_secs_f64().max(1e-9),
        received,
        gaps,
        undelivered,
        gave_up,
        wakeups,
    })
}

fn throughput(messages: u64, publishers: usize, repeats: usize) -> Result<ThroughputRow> {
    let repeats = repeats.max(1);
    let total = messages / publishers as u64 * publishers as u64;
    let mut rates = Vec::new();
    let mut sum = RunResult {
        rate: 0.0,
        received: 0,
        gaps: 0,
        undelivered: 0,
        gave_up: 0,
        wakeups: 0,
    };
    for _ in 0..repeats {
        let r = throughput_once(messages, publishers)?;
        rates.push(r.rate);
        sum.received += r.received;
        sum.gaps += r.gaps;
        sum.undelivered += r.undelivered;
        sum.gave_up += r.gave_up;
        sum.wakeups += r.wakeups;
    }
    let mut sorted = rates.clone();
    sorted.sort_by(f64::total_cmp);
    let n = repeats as u64;
    Ok(ThroughputRow {
        publishers,
        messages: total,
        record_bytes: std::mem::size_of::<Transition>(),
        median_per_s: sorted[sorted.len() / 2],
        rates_per_s: rates,
        lossless: sum.received == total * n
            && sum.gaps == 0
            && sum.undelivered == 0
            && sum.gave_up == 0,
        received_total: sum.received,
        gaps_total: sum.gaps,
        undelivered_total: sum.undelivered,
        gave_up_total: sum.gave_up,
        learner_wakeups: sum.wakeups / n,
    })
}

fn nanos_since(epoch: Instant) -> u64 {
    epoch.elapsed().as_nanos() as u64
}

/// An actor thread: blocks for weights, records when each version became usable.
fn weights_subscriber_thread(
    run: String,
    id: usize,
    layout: u64,
    epoch: Instant,
    ready: mpsc::Sender<()>,
    done: Arc<AtomicBool>,
) -> Result<Vec<(u64, u64)>> {
    let node = PiperNode::new(&run, &format!("actor-{id}"), &IpcConfig::default())?;
    let mut sub = WeightsSubscriber::new(&node, Some(layout))?;
    ready.send(()).context("learner gone")?;
    let mut policy = Vec::new();
    let mut seen = Vec::new();
    while !done.load(Ordering::Relaxed) {
        match sub.wait_latest(&mut policy, Duration::from_millis(100))? {
            WeightsUpdate::New(h) => seen.push((h.policy_version, nanos_since(epoch))),
            WeightsUpdate::Unchanged => {}
            WeightsUpdate::Rejected(e) => bail!("actor {id} rejected weights: {e}"),
        }
    }
    Ok(seen)
}

fn percentile(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let i = ((sorted.len() - 1) as f64 * p).round() as usize;
    sorted[i.min(sorted.len() - 1)]
}

fn weights_latency(
    label: &str,
    spec: &PolicySpec,
    algo: Algo,
    broadcasts: u64,
) -> Result<LatencyRow> {
    let run = unique_run("w");
    let n = spec.flat_len();
    let node = PiperNode::new(&run, "learner", &IpcConfig::default())?;
    let mut publisher = WeightsPublisher::new(&node, n)?;
    let layout = WeightsHeader::for_spec(algo, spec, 0)?.layout_hash;
    let epoch = Instant::now();
    let done = Arc::new(AtomicBool::new(false));
    let (ready_tx, ready_rx) = mpsc::channel();
    let handles: Vec<_> = (0..WEIGHT_SUBSCRIBERS)
        .map(|i| {
            let (run, ready, done) = (run.clone(), ready_tx.clone(), Arc::clone(&done));
            std::thread::spawn(move || {
                weights_subscriber_thread(run, i, layout, epoch, ready, done)
            })
        })
        .collect();
    for _ in 0..WEIGHT_SUBSCRIBERS {
        ready_rx
            .recv_timeout(Duration::from_secs(10))
            .context("actor thread did not start")?;
    }
    let mut weights: Vec<f32> = (0..n).map(|i| (i % 97) as f32 * 1e-3).collect();
    let sent_at: Vec<AtomicU64> = (0..broadcasts).map(|_| AtomicU64::new(0)).collect();
    let mut publish_us = Vec::with_capacity(broadcasts as usize);
    for v in 0..broadcasts {
        weights[0] = v as f32;
        let header = WeightsHeader::for_spec(algo, spec, v)?;
        let t0 = Instant::now();
        sent_at[v as usize].store(nanos_since(epoch), Ordering::Relaxed);
        publisher.publish(&header, &weights)?;
        publish_us.push(t0.elapsed().as_secs_f64() * 1e6);
        std::thread::sleep(BROADCAST_GAP);
    }
    std::thread::sleep(Duration::from_millis(50));
    done.store(true, Ordering::Relaxed);
    let skip = broadcasts / 10;
    let mut latencies = Vec::new();
    let mut missed = 0;
    for h in handles {
        let seen = h
            .join()
            .map_err(|_| anyhow::anyhow!("actor thread panicked"))??;
        missed += broadcasts - seen.len() as u64;
        for (v, t) in seen {
            if v >= skip && v < broadcasts {
                let sent = sent_at[v as usize].load(Ordering::Relaxed);
                latencies.push(t.saturating_sub(sent) as f64 / 1e3);
            }
        }
    }
    latencies.sort_by(f64::total_cmp);
    let mut steady: Vec<f64> = publish_us[skip as usize..].to_vec();
    steady.sort_by(f64::total_cmp);
    Ok(LatencyRow {
        label: label.to_string(),
        floats: n,
        subscribers: WEIGHT_SUBSCRIBERS,
        broadcasts,
        publish_p50_us: percentile(&steady, 0.5),
        publish_p99_us: percentile(&steady, 0.99),
        latency_p50_us: percentile(&latencies, 0.5),
        latency_p99_us: percentile(&latencies, 0.99),
        latency_max_us: latencies.last().copied().unwrap_or(f64::NAN),
        missed,
    })
}

fn spec(input_dim: usize, hidden: &[usize]) -> PolicySpec {
    PolicySpec {
        kind: PolicyKind::SquashedGaussian,
        input_dim,
        goal_error: false,
        hidden: hidden.to_vec(),
        action_dim: ACT,
        obs_clip: 5.0,
    }
}

/// Runs `piper bench ipc`.
pub fn run(a: &IpcArgs) -> Result<()> {
    if a.publishers == 0 || a.messages < a.publishers as u64 {
        bail!("need at least one publisher and one message per publisher");
    }
    let load_before = load_average();
    let mut transitions = vec![throughput(a.messages, 1, a.repeats)?];
    if a.publishers > 1 {
        transitions.push(throughput(a.messages, a.publishers, a.repeats)?);
    }
    // Reach: 10-D observation + 3-D goal; Push/Slide/PickAndPlace: 25 + 3.
    let sizes = [
        ("SAC Reach 13-[64,64]-8", spec(13, &[64, 64]), Algo::Sac),
        ("SAC Push 28-[256,256]-8", spec(28, &[256, 256]), Algo::Sac),
        (
            "TQC Push 28-[512,512,512]-8",
            spec(28, &[512, 512, 512]),
            Algo::Tqc,
        ),
    ];
    let mut weights = Vec::new();
    for (label, s, algo) in &sizes {
        weights.push(weights_latency(label, s, *algo, a.broadcasts.max(10))?);
    }
    let report = Report {
        machine_cpus: std::thread::available_parallelism().map_or(0, |n| n.get()),
        load_before,
        load_after: load_average(),
        transitions,
        weights,
    };
    if a.json {
        println!("{}", serde_json::to_string(&report)?);
        return Ok(());
    }
    println!(
        "piper bench ipc: iceoryx2 0.10, {} CPUs, load {:.2} {:.2} {:.2} -> {:.2} {:.2} {:.2}",
        report.machine_cpus,
        load_before[0],
        load_before[1],
        load_before[2],
        report.load_after[0],
        report.load_after[1],
        report.load_after[2]
    );
    println!(
        "\ntransitions ({} B records, lossless backpressure, {} repeats)",
        std::mem::size_of::<Transition>(),
        a.repeats.max(1)
    );
    println!(
        "{:<8} {:>10} {:>12} {:>12} {:>12} {:>9} {:>8}",
        "pub->sub", "messages", "min/s", "median/s", "max/s", "lossless", "wakeups"
    );
    for r in &report.transitions {
        let min = r.rates_per_s.iter().copied().fold(f64::INFINITY, f64::min);
        let max = r.rates_per_s.iter().copied().fold(0.0, f64::max);
        println!(
            "{:<8} {:>10} {:>12.0} {:>12.0} {:>12.0} {:>9} {:>8}",
            format!("{}->1", r.publishers),
            r.messages,
            min,
            r.median_per_s,
            max,
            if r.lossless { "yes" } else { "NO" },
            r.learner_wakeups
        );
        if !r.lossless {
            println!(
                "         over all repeats: received {} gaps {} undelivered {} gave_up {}",
                r.received_total, r.gaps_total, r.undelivered_total, r.gave_up_total
            );
        }
    }
    println!(
        "\nweights broadcast to {WEIGHT_SUBSCRIBERS} actors every {} ms; latency = publish() -> actor holds a validated copy (steady state)",
        BROADCAST_GAP.as_millis()
    );
    println!(
        "{:<28} {:>8} {:>10} {:>10} {:>10} {:>10} {:>10} {:>7}",
        "policy", "floats", "pub p50us", "pub p99us", "lat p50us", "lat p99us", "lat max", "missed"
    );
    for r in &report.weights {
        println!(
            "{:<28} {:>8} {:>10.0} {:>10.0} {:>10.0} {:>10.0} {:>10.0} {:>7}",
            r.label,
            r.floats,
            r.publish_p50_us,
            r.publish_p99_us,
            r.latency_p50_us,
            r.latency_p99_us,
            r.latency_max_us,
            r.missed
        );
    }
    Ok(())
}
