//! In-process tests over real shared memory. Every test uses its own run
//! name (pid + nanoseconds + counter), so tests and concurrent runs of the
//! suite never share a service.

use super::*;
use crate::control::{Command, Control, SenderKind};
use crate::policy::{PolicyKind, PolicySpec};
use crate::stats::ActorStats;
use crate::transition::{Transition, TransitionError};
use crate::weights::{Algo, WeightsError, WeightsHeader};
use std::sync::atomic::{AtomicU32, Ordering};
use std::time::Instant;

const OBS: usize = 25;
const ACT: usize = 4;

fn unique_run(tag: &str) -> String {
    static N: AtomicU32 = AtomicU32::new(0);
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .expect("clock after 1970")
        .as_nanos();
    format!(
        "test-{tag}-{}-{nanos}-{}",
        std::process::id(),
        N.fetch_add(1, Ordering::Relaxed)
    )
}

fn node(run: &str, name: &str) -> PiperNode {
    PiperNode::new(run, name, &IpcConfig::default()).expect("node")
}

fn record(actor: u32, step: u32) -> Transition {
    let mut t = Transition::zeroed(OBS, ACT);
    t.actor = actor;
    t.step = step;
    t.reward = -(step as f32);
    t.obs[OBS - 1] = step as f32 * 0.5;
    t
}

fn spec() -> PolicySpec {
    PolicySpec {
        kind: PolicyKind::SquashedGaussian,
        input_dim: 28,
        goal_error: false,
        hidden: vec![16, 16],
        action_dim: ACT,
        obs_clip: 5.0,
    }
}

fn weights(version: u64) -> (WeightsHeader, Vec<f32>) {
    let s = spec();
    let h = WeightsHeader::for_spec(Algo::Sac, &s, version).expect("header");
    let w = (0..s.flat_len())
        .map(|i| i as f32 + version as f32 * 1e-3)
        .collect();
    (h, w)
}

#[test]
fn transitions_round_trip_in_order_and_lossless() {
    let run = unique_run("rt");
    let n = node(&run, "learner");
    let mut sub = TransitionSubscriber::new(&n, OBS, ACT).expect("subscriber");
    let waiter = Waiter::new(&n).expect("waiter");
    let mut publ = TransitionPublisher::new(&n).expect("publisher");
    assert!(publ.learner_present());
    assert_eq!(sub.publishers(), 1);

    let mut got = Vec::new();
    let mut step = 0;
    for _round in 0..10 {
        // Stay below the queue size: this single thread is also the reader.
        for _ in 0..1000 {
            assert_eq!(publ.send(&record(7, step)).expect("send"), 1);
            step += 1;
        }
        publ.flush().expect("flush");
        let wake = waiter.wait(Duration::from_secs(1)).expect("wait");
        assert!(wake.data > 0 && !wake.timed_out, "{wake:?}");
        let d = sub.drain_into(&mut got, usize::MAX).expect("drain");
        assert_eq!(
            d,
            Drained {
                accepted: 1000,
                rejected: 0
            }
        );
    }
    assert_eq!(got.len(), 10_000);
    for (i, t) in got.iter().enumerate() {
        assert_eq!(*t, record(7, i as u32));
    }
    assert_eq!(sub.accepted(), 10_000);
    let c = publ.counts();
    assert_eq!((c.sent, c.undelivered, c.gave_up), (10_000, 0, 0));
    // Drained and notifications consumed: the next wait sleeps to its timeout.
    let t0 = Instant::now();
    let wake = waiter.wait(Duration::from_millis(150)).expect("wait");
    assert!(wake.timed_out, "{wake:?}");
    assert!(t0.elapsed() >= Duration::from_millis(140));
    // A drain limit is honoured.
    for s in 0..10 {
        publ.send(&record(7, s)).expect("send");
    }
    assert_eq!(sub.drain(4, |_| {}).expect("drain").accepted, 4);
    assert_eq!(sub.drain(100, |_| {}).expect("drain").accepted, 6);
}

/// An actor that refills its queue as fast as the learner drains it (here:
/// from inside the drain) must not starve another: iceoryx2 serves the first
/// publisher with data, the drain's round robin serves both.
#[test]
fn a_fast_actor_does_not_starve_another() {
    let run = unique_run("fair");
    let learner = node(&run, "learner");
    let (na, nb) = (node(&run, "actor-0"), node(&run, "actor-1"));
    let mut sub = TransitionSubscriber::new(&learner, OBS, ACT).expect("subscriber");
    let mut fast = TransitionPublisher::new(&na).expect("publisher");
    let mut slow = TransitionPublisher::new(&nb).expect("publisher");
    sub.connect().expect("connect");
    for s in 0..4 {
        assert_eq!(fast.send(&record(0, s)).expect("send"), 1);
        assert_eq!(slow.send(&record(1, s)).expect("send"), 1);
    }
    let mut next = 4;
    let mut order = Vec::new();
    let d = sub
        .drain(200, |t| {
            order.push(t.actor);
            if t.actor == 0 {
                fast.send(&record(0, next)).expect("refill");
                next += 1;
            }
        })
        .expect("drain");
    assert_eq!(d.accepted, 200);
    let first_slow = order.iter().position(|&a| a == 1);
    assert!(
        first_slow.is_some_and(|i| i <= 16),
        "the second actor waited behind {first_slow:?} records of the first"
    );
    assert_eq!(
        order.iter().filter(|&&a| a == 1).count(),
        4,
        "all of actor 1's records"
    );
}

#[test]
fn invalid_transitions_are_counted_not_returned() {
    let run = unique_run("rej");
    let n = node(&run, "learner");
    let mut sub = TransitionSubscriber::new(&n, OBS, ACT).expect("subscriber");
    let mut publ = TransitionPublisher::new(&n).expect("publisher");
    let good = record(1, 0);
    let mut nan = record(1, 1);
    nan.mass[40] = f32::NAN;
    let mut inf = record(1, 2);
    inf.obs[3] = f32::INFINITY;
    let wrong_dims = Transition::zeroed(10, ACT);
    let wrong_action = Transition::zeroed(OBS, 9);
    let mut old = record(1, 3);
    old.layout_version = 0;
    for t in [&good, &nan, &wrong_dims, &inf, &wrong_action, &old, &good] {
        publ.send(t).expect("send");
    }
    let mut got = Vec::new();
    let d = sub.drain_into(&mut got, usize::MAX).expect("drain");
    assert_eq!(
        d,
        Drained {
            accepted: 2,
            rejected: 5
        }
    );
    assert_eq!(got, vec![good, good]);
    assert_eq!(
        sub.rejects(),
        RejectCounts {
            version: 1,
            dimension: 2,
            non_finite: 2
        }
    );
    assert_eq!(sub.rejects().total(), 5);
    assert!(matches!(
        sub.last_reject(),
        Some(TransitionError::Version { got: 0, .. })
    ));
}

#[test]
fn a_wedged_learner_does_not_block_an_actor_forever() {
    let run = unique_run("bp");
    let cfg = IpcConfig {
        transition_buffer: 8,
        backpressure_timeout: Duration::from_millis(50),
        ..IpcConfig::default()
    };
    let n = PiperNode::new(&run, "both", &cfg).expect("node");
    let mut sub = TransitionSubscriber::new(&n, OBS, ACT).expect("subscriber");
    let mut publ = TransitionPublisher::new(&n).expect("publisher");
    // Connected, but never reading (a wedged learner).
    sub.connect().expect("connect");
    for s in 0..8 {
        assert_eq!(publ.send(&record(0, s)).expect("send"), 1);
    }
    // The queue is full and nobody reads: the ninth send waits for the
    // timeout, then gives the record up instead of blocking.
    let t0 = Instant::now();
    publ.send(&record(0, 8)).expect("send returns");
    let dt = t0.elapsed();
    assert!(
        dt >= Duration::from_millis(50) && dt < Duration::from_secs(2),
        "{dt:?}"
    );
    let c = publ.counts();
    assert_eq!((c.gave_up, c.slow_sends), (1, 1), "{c:?}");
    // The learner recovers: the first 8 are there, in order.
    let mut got = Vec::new();
    sub.drain_into(&mut got, usize::MAX).expect("drain");
    assert_eq!(
        got.iter().map(|t| t.step).collect::<Vec<_>>(),
        (0..8).collect::<Vec<_>>()
    );
    assert_eq!(publ.send(&record(0, 9)).expect("send"), 1);
}

#[test]
fn weights_late_subscriber_gets_only_the_latest() {
    let run = unique_run("w");
    let n = node(&run, "learner");
    let mut wpub = WeightsPublisher::new(&n, spec().flat_len()).expect("publisher");
    for v in 1..=3 {
        let (h, w) = weights(v);
        wpub.publish(&h, &w).expect("publish");
    }
    // Invalid weights never leave the learner.
    let (h, mut w) = weights(4);
    w[5] = f32::NAN;
    assert!(matches!(
        wpub.publish(&h, &w),
        Err(IpcError::Weights(WeightsError::NonFinite { index: 5, .. }))
    ));
    assert!(matches!(
        wpub.publish(&h, &w[1..]),
        Err(IpcError::Weights(WeightsError::ParamCount { .. }))
    ));

    let actor = node(&run, "actor");
    let mut wsub = WeightsSubscriber::new(&actor, Some(h.layout_hash)).expect("subscriber");
    let mut current = Vec::new();
    // History reaches a late subscriber when the publisher updates its
    // connections (the learner does so on a hello, or on its next publish).
    assert_eq!(
        wsub.try_latest(&mut current).expect("poll"),
        WeightsUpdate::Unchanged
    );
    wpub.update_connections().expect("update");
    let (h3, w3) = weights(3);
    assert_eq!(
        wsub.try_latest(&mut current).expect("poll"),
        WeightsUpdate::New(h3)
    );
    assert_eq!(current, w3);
    assert_eq!(
        wsub.try_latest(&mut current).expect("poll"),
        WeightsUpdate::Unchanged
    );
    // Several broadcasts while the actor is busy: it sees only the newest.
    for v in 5..=9 {
        let (h, w) = weights(v);
        assert_eq!(wpub.publish(&h, &w).expect("publish"), 1);
    }
    match wsub.try_latest(&mut current).expect("poll") {
        WeightsUpdate::New(h) => assert_eq!(h.policy_version, 9),
        other => panic!("expected v9, got {other:?}"),
    }
    assert_eq!(current, weights(9).1);
    assert_eq!(
        wsub.try_latest(&mut current).expect("poll"),
        WeightsUpdate::Unchanged
    );

    // An actor expecting another layout rejects (and keeps its vector).
    let mut picky = WeightsSubscriber::new(&actor, Some(h.layout_hash ^ 1)).expect("subscriber");
    wpub.update_connections().expect("update");
    let mut mine = vec![1.0; 3];
    assert!(matches!(
        picky.try_latest(&mut mine).expect("poll"),
        WeightsUpdate::Rejected(WeightsError::LayoutHash { .. })
    ));
    assert_eq!(mine, vec![1.0; 3]);
    assert_eq!(picky.rejected(), 1);
    assert_eq!(wpub.subscribers(), 2);
}

#[test]
fn handshake_between_threads_is_lossless() {
    let run = unique_run("hs");
    let n_records = 20_000u32;
    let (ready_tx, ready_rx) = std::sync::mpsc::channel();
    let learner_run = run.clone();
    let learner = std::thread::spawn(move || {
        let n = node(&learner_run, "learner");
        let mut sub = TransitionSubscriber::new(&n, OBS, ACT).expect("subscriber");
        let waiter = Waiter::new(&n).expect("waiter");
        let mut wpub = WeightsPublisher::new(&n, spec().flat_len()).expect("publisher");
        let (h, w) = weights(0);
        wpub.publish(&h, &w).expect("initial weights");
        ready_tx.send(()).expect("ready");
        let mut steps = Vec::with_capacity(n_records as usize);
        let deadline = Instant::now() + Duration::from_secs(20);
        let mut hellos = 0;
        while steps.len() < n_records as usize && Instant::now() < deadline {
            let wake = waiter.wait(Duration::from_millis(100)).expect("wait");
            if wake.needs_connect() {
                hellos += wake.hello;
                sub.connect().expect("connect");
                wpub.update_connections().expect("update");
            }
            sub.drain(usize::MAX, |t| steps.push(t.step))
                .expect("drain");
        }
        (steps, hellos)
    });
    ready_rx.recv().expect("learner up");
    let n = node(&run, "actor-0");
    let mut publ = TransitionPublisher::new(&n).expect("publisher");
    let mut wsub = WeightsSubscriber::new(&n, None).expect("subscriber");
    publ.hello().expect("hello");
    let mut policy = Vec::new();
    match wsub
        .wait_latest(&mut policy, Duration::from_secs(10))
        .expect("wait")
    {
        WeightsUpdate::New(h) => assert_eq!(h.policy_version, 0),
        other => panic!("no initial weights: {other:?}"),
    }
    assert_eq!(policy, weights(0).1);
    for s in 0..n_records {
        assert_eq!(publ.send(&record(0, s)).expect("send"), 1);
    }
    publ.flush().expect("flush");
    let (steps, hellos) = learner.join().expect("learner thread");
    assert_eq!(hellos, 1);
    assert_eq!(steps, (0..n_records).collect::<Vec<_>>());
    assert_eq!(publ.counts().undelivered, 0);
}

#[test]
fn runs_with_different_names_do_not_collide() {
    let (run_a, run_b) = (unique_run("a"), unique_run("b"));
    let (na, nb) = (node(&run_a, "a"), node(&run_b, "b"));
    let mut sub_a = TransitionSubscriber::new(&na, OBS, ACT).expect("subscriber a");
    let mut sub_b = TransitionSubscriber::new(&nb, OBS, ACT).expect("subscriber b");
    let mut pub_a = TransitionPublisher::new(&na).expect("publisher a");
    assert_eq!(pub_a.send(&record(1, 1)).expect("send"), 1);
    assert_eq!(sub_b.publishers(), 0);
    assert_eq!(sub_b.drain(usize::MAX, |_| {}).expect("drain b").total(), 0);
    assert_eq!(
        sub_a.drain(usize::MAX, |_| {}).expect("drain a").accepted,
        1
    );
    // One weights publisher per run, but each run has its own.
    let _wa = WeightsPublisher::new(&na, 10).expect("weights a");
    let _wb = WeightsPublisher::new(&nb, 10).expect("weights b");
    assert!(
        WeightsPublisher::new(&na, 10).is_err(),
        "a second learner in run a"
    );
    // Run names are checked.
    assert!(matches!(
        PiperNode::new("a/b", "x", &IpcConfig::default()),
        Err(IpcError::RunName(_))
    ));
}

#[test]
fn stats_heartbeat_and_control_records() {
    let run = unique_run("rec");
    let n = node(&run, "all");
    let mut stats_sub = ActorStatsSubscriber::actor_stats(&n).expect("stats sub");
    let stats_pub = ActorStatsPublisher::actor_stats(&n).expect("stats pub");
    let mut s = ActorStats::new(2);
    s.env_steps = 1234;
    s.steps_per_s = 800.0;
    assert_eq!(stats_pub.publish(&s).expect("publish"), 1);
    let mut bad = s;
    bad.steps_per_s = f64::NAN;
    stats_pub.publish(&bad).expect("publish");
    assert_eq!(stats_sub.try_receive().expect("receive"), Some(s));
    assert_eq!(stats_sub.try_receive().expect("receive"), None);
    assert_eq!(stats_sub.rejected(), 1);

    let mut hb_sub = ControlSubscriber::heartbeat(&n).expect("hb sub");
    let mut ctl_sub = ControlSubscriber::control(&n).expect("ctl sub");
    let hb = ControlPublisher::heartbeat(&n).expect("hb pub");
    let ctl = ControlPublisher::control(&n).expect("ctl pub");
    for seq in 0..3 {
        hb.publish(&Control::heartbeat(SenderKind::Actor, 2, seq))
            .expect("hb");
    }
    ctl.publish(&Control::new(SenderKind::Learner, 0, 0, Command::Shutdown))
        .expect("shutdown");
    let mut seqs = Vec::new();
    assert_eq!(hb_sub.drain(|c| seqs.push(c.seq)).expect("drain"), 3);
    assert_eq!(seqs, vec![0, 1, 2]);
    let c = ctl_sub.try_receive().expect("receive").expect("a command");
    assert_eq!(c.command(), Some(Command::Shutdown));
    assert_eq!(c.sender(), Some(SenderKind::Learner));
    // Lossy: a queue never blocks the sender, it keeps the newest.
    for seq in 0..200 {
        hb.publish(&Control::heartbeat(SenderKind::Actor, 2, seq))
            .expect("hb");
    }
    let mut seqs = Vec::new();
    hb_sub.drain(|c| seqs.push(c.seq)).expect("drain");
    assert_eq!(seqs.len(), IpcConfig::default().record_buffer);
    assert_eq!(seqs.last(), Some(&199));
}

#[test]
fn dead_node_cleanup_is_callable() {
    let run = unique_run("clean");
    let n = node(&run, "x");
    let r = n.cleanup_dead_nodes();
    assert_eq!(r.failed, 0);
    assert!(!n.termination_requested());
}

/// Runs in a child process (see below): SIGTERM after the first wait is
/// caught by iceoryx2 and reported by the waiter instead of killing us.
fn signal_child() {
    let run = unique_run("sig");
    let n = node(&run, "learner");
    let waiter = Waiter::new(&n).expect("waiter");
    let first = waiter.wait(Duration::from_millis(10)).expect("wait");
    assert!(first.timed_out && first.signal.is_none(), "{first:?}");
    let status = std::process::Command::new("kill")
        .args(["-TERM", &std::process::id().to_string()])
        .status()
        .expect("kill");
    assert!(status.success());
    // The signal may land on another thread: then it is noticed when the
    // current wait times out.
    let t0 = Instant::now();
    let mut wake = Wake::default();
    while wake.signal.is_none() && t0.elapsed() < Duration::from_secs(5) {
        wake = waiter.wait(Duration::from_millis(200)).expect("wait");
    }
    assert!(wake.signal.is_some(), "{wake:?}");
    assert!(
        t0.elapsed() < Duration::from_millis(1000),
        "{:?}",
        t0.elapsed()
    );
    assert!(n.termination_requested());
    // Latched: later waits report it at once.
    let t1 = Instant::now();
    assert!(
        waiter
            .wait(Duration::from_secs(2))
            .expect("wait")
            .signal
            .is_some()
    );
    assert!(t1.elapsed() < Duration::from_millis(100));
    println!("SIGNAL-CHILD-OK {:?}", wake.signal);
}

#[test]
fn sigterm_is_reported_by_the_waiter() {
    if std::env::var_os("PIPER_IPC_SIGNAL_CHILD").is_some() {
        signal_child();
        return;
    }
    let exe = std::env::current_exe().expect("test binary");
    let out = std::process::Command::new(exe)
        .args([
            "--exact",
            "ipc::tests::sigterm_is_reported_by_the_waiter",
            "--nocapture",
        ])
        .env("PIPER_IPC_SIGNAL_CHILD", "1")
        .output()
        .expect("child");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success() && stdout.contains("SIGNAL-CHILD-OK"),
        "child failed: {:?}\n{stdout}\n{}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
}
