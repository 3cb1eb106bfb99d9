#!/usr/bin/env bash
# Actors on another host, for real: two network namespaces joined by a veth
# pair, each with its own /dev/shm and /tmp/iceoryx2 (a mount namespace), so
# the two "hosts" share nothing but the link. Host L runs the learner, one
# local actor and `piper relay --side learner`; host A runs
# `piper relay --side actor --host 1` and a second actor. A third namespace X
# (an intruder on the same link) tries to join without the credentials.
#
#   deploy/tests/multihost_netns.sh [PIPER_BIN]
#
# Checks: FetchReach-v4 SAC+HER trains to >= 90 % final success; the remote
# actor's transitions reached the learner (summary.json transitions_by_host);
# the link taken down for 10 s and restored: the relay reports the host lost
# and back, the run ends with 0 rejected, no gap or repeat in any relayed
# (actor, env) episode sequence (the relay's sequence_breaks is 0);
# an intruder with wrong or no credentials is refused and nothing of it
# reaches the learner; a run that ends while the link is down still stops
# the far host's actor and relay once the link is back. Prints the link's throughput and weights latency.
# Needs root (CAP_SYS_ADMIN, CAP_NET_ADMIN); where namespaces cannot be
# created it says so and fails. Everything it creates is removed on exit.
set -euo pipefail
cd "$(dirname "$0")/../.."
PIPER=$(realpath "${1:-target/release/piper}")
[ -x "$PIPER" ] || { echo "FAIL: no piper binary at $PIPER"; exit 1; }
ID=$$
L=piperL-$ID A=piperA-$ID X=piperX-$ID
W=$(mktemp -d /tmp/piper-netns-XXXXXX)
RUN=netns-$ID
fail() { echo "FAIL: $*"; for f in "$W"/*.log; do echo "---- $f"; tail -n 25 "$f"; done; exit 1; }

cleanup() {
    set +e
    for f in "$W"/*.pid; do [ -f "$f" ] && kill -TERM -- -"$(cat "$f")" 2>/dev/null; done
    sleep 1
    for f in "$W"/*.pid; do [ -f "$f" ] && kill -KILL -- -"$(cat "$f")" 2>/dev/null; done
    for ns in "$L" "$A" "$X"; do ip netns del "$ns" 2>/dev/null; done
    rm -rf "$W"
}
trap cleanup EXIT INT TERM

if ! ip netns add "$L" 2>"$W/netns.err"; then
    echo "FAIL: cannot create network namespaces here ($(cat "$W/netns.err")); this test needs root"
    exit 1
fi
ip netns add "$A"; ip netns add "$X"
ip link add "vL$ID" type veth peer name "vA$ID"
ip link add "vLx$ID" type veth peer name "vX$ID"
ip link set "vL$ID" netns "$L"; ip link set "vLx$ID" netns "$L"
ip link set "vA$ID" netns "$A"; ip link set "vX$ID" netns "$X"
ip -n "$L" addr add 10.77.0.1/24 dev "vL$ID"; ip -n "$A" addr add 10.77.0.2/24 dev "vA$ID"
ip -n "$L" addr add 10.77.1.1/24 dev "vLx$ID"; ip -n "$X" addr add 10.77.1.2/24 dev "vX$ID"
for ns in "$L" "$A" "$X"; do ip -n "$ns" link set lo up; done
ip -n "$L" link set "vL$ID" up; ip -n "$L" link set "vLx$ID" up
ip -n "$A" link set "vA$ID" up; ip -n "$X" link set "vX$ID" up

# One emulated host: a mount namespace with private /dev/shm and /tmp/iceoryx2
# inside network namespace $1, running script $3 (logs to $W/$2.log).
host() {
    setsid ip netns exec "$1" unshare --mount --propagation private -- sh -c '
        mount -t tmpfs -o size=1g tmpfs /dev/shm
        mkdir -p /tmp/iceoryx2 && mount -t tmpfs tmpfs /tmp/iceoryx2
        exec sh -c "$0"' "$3" >"$W/$2.log" 2>&1 &
    echo $! >"$W/$2.pid"
}

SECRET=$(head -c 12 /dev/urandom | od -An -tx1 | tr -d ' \n')
printf 'host1:%s\n' "$SECRET" >"$W/learner-creds.txt"
printf 'host1:%s\n' "$SECRET" >"$W/host1-creds.txt"
printf 'host1:not-the-secret\n' >"$W/wrong-creds.txt"

# start_run NAME STEPS [PRESET]: the run directory (config.toml), then host
# L (relay, learner, actor 0) and host A (relay, actor 1); logs in $W/NAME-*.log.
start_run() {
    local name=$1 steps=$2 preset=${3:-}
    local run=$RUN-$name dir=$W/$name
    local extra=()
    [ -n "$preset" ] && extra=(--preset "$preset")
    "$PIPER" train --prepare --task FetchReach-v4 --algo sac --seed 42 --steps "$steps" \
        --actors 2 --run "$run" --out "$dir" "${extra[@]}" >"$W/$name-prepare.txt"
    local learner cfg=$dir/config.toml
    learner=$(grep '^piper learner' "$W/$name-prepare.txt" | sed "s|^piper|$PIPER|")
    host "$L" "$name-hostL" "
        $PIPER relay --side learner --run $run --config $cfg --listen tcp/0.0.0.0:7447 \
            --credentials $W/learner-creds.txt --stats-every 2 >$W/$name-relayL.log 2>&1 &
        $learner >$W/$name-learner.log 2>&1 &
        $PIPER actor --run $run --config $cfg --actor-id 0 ${ACTOR_EXTRA:-} >$W/$name-actor0.log 2>&1 &
        wait"
    host "$A" "$name-hostA" "
        $PIPER relay --side actor --host 1 --run $run --config $cfg --connect tcp/10.77.0.1:7447 \
            --credentials $W/host1-creds.txt --stats-every 2 >$W/$name-relayA.log 2>&1 &
        $PIPER actor --run $run --config $cfg --actor-id 1 --learner-timeout 60 ${ACTOR_EXTRA:-} >$W/$name-actor1.log 2>&1 &
        wait"
}

# finish_run NAME: waits for summary.json and the relays' farewell.
finish_run() {
    local end=$((SECONDS + 600))
    until [ -f "$W/$1/summary.json" ]; do
        [ $SECONDS -lt $end ] || fail "$1: no summary.json within 600 s"
        sleep 1
    done
    local hosts="$W/$1-hostL.pid $W/$1-hostA.pid"
    end=$((SECONDS + 30))
    for p in $hosts; do
        while kill -0 "$(cat "$p")" 2>/dev/null; do
            [ $SECONDS -lt $end ] || fail "$1: the processes did not exit after the run"
            sleep 0.5
        done
    done
}

# Long enough (about 50 s at CI's 600 steps/s) that the run is still going
# when the link comes back: checked below, as a flap after the run's end
# tests something else (a host that missed the learner's Shutdown).
start_run fault 30000
CFG=$W/fault/config.toml
RUN_FAULT=$RUN-fault

wait_for() {  # wait_for SECONDS FILE PATTERN
    local end=$((SECONDS + $1))
    until grep -q "$3" "$2" 2>/dev/null; do
        [ $SECONDS -lt $end ] || fail "no '$3' in $(basename "$2") within $1 s"
        sleep 0.5
    done
}

echo "== the remote actor's transitions reach the learner"
wait_for 120 "$W/fault-relayL.log" 'remote actor joined'
wait_for 60 "$W/fault-relayL.log" 'host=1 delivered=[1-9]'
echo "ok: host 1 delivering"

echo "== an intruder without the credentials is refused"
for creds in wrong none; do
    flag=(--credentials "$W/wrong-creds.txt")
    [ $creds = none ] && flag=()
    if ip netns exec "$X" "$PIPER" relay --side actor --host 2 --run "$RUN_FAULT" --config "$CFG" \
        --connect tcp/10.77.1.1:7447 "${flag[@]}" --connect-timeout 5 >"$W/intruder-$creds.log" 2>&1; then
        fail "an intruder with $creds credentials was let in"
    fi
    grep -q 'zenoh session on tcp/10.77.1.1:7447 failed' "$W/intruder-$creds.log" ||
        fail "the intruder ($creds) failed for another reason: $(tail -n 3 "$W/intruder-$creds.log")"
done
grep -q 'host=2' "$W/fault-relayL.log" && fail "the intruder reached the learner's relay"
echo "ok: refused (wrong and no credentials)"

echo "== the link goes down for 10 s"
ip -n "$A" link set "vA$ID" down
down_at=$SECONDS
wait_for 15 "$W/fault-relayL.log" 'actor host lost'
echo "ok: host 1 reported lost after $((SECONDS - down_at)) s"
sleep $((10 - (SECONDS - down_at) > 0 ? 10 - (SECONDS - down_at) : 0))
before=$(grep -c 'actor host joined' "$W/fault-relayL.log")
ip -n "$A" link set "vA$ID" up
end=$((SECONDS + 30))
until [ "$(grep -c 'actor host joined' "$W/fault-relayL.log")" -gt "$before" ]; do
    [ $SECONDS -lt $end ] || fail "host 1 did not come back within 30 s of the link"
    sleep 0.5
done
echo "ok: host 1 back"
[ -f "$W/fault/summary.json" ] &&
    fail "the run ended before the link came back: give the fault run more steps"

echo "== the run finishes"
finish_run fault
python3 - "$W/fault/summary.json" "$W/fault-relayL.log" "$W/fault-relayA.log" <<'PY' || fail "checks above"
import json, re, sys
s = json.load(open(sys.argv[1]))
d = s["distributed"]
by_host = {int(k): v for k, v in d["transitions_by_host"].items()}
print("final success", s["final_success"], "transitions by host", by_host,
      "rejected", d["rejected_transport"])
relay_l = open(sys.argv[2]).read()
relay_a = open(sys.argv[3]).read()
tot = re.findall(r"relay stopped.*host=1 .*", relay_l)
print(tot[-1] if tot else "no learner-host stop line for host 1")
stop = re.findall(r"relay stopped.*", relay_a)
print(stop[-1] if stop else "no actor-host stop line")
ok = True
def check(c, what):
    global ok
    print(("ok: " if c else "FAIL: ") + what)
    ok &= c
check(s["final_success"] >= 0.9, "final success >= 0.9")
check(by_host.get(1, 0) > 0, "the remote host's transitions were ingested")
check(d["rejected_transport"] == 0, "0 rejected")
check(bool(tot) and "sequence_breaks=0" in tot[-1] and "rejected=0" in tot[-1],
      "no gap, repeat or reject in the relayed episode sequences")
check(bool(stop) and "in_flight=0" in stop[-1], "nothing left unacknowledged on the actor host")
sys.exit(0 if ok else 1)
PY
echo "== the run ends while the link is down"
# Host 1 misses the learner's Shutdown; when its link returns (within the
# relays' 10 s farewell) it is told, its actor and relay stop, and what it
# sent after the end is acknowledged, not waited on.
start_run late 4000
wait_for 120 "$W/late-relayL.log" 'host=1 delivered=[1-9]'
ip -n "$A" link set "vA$ID" down
end=$((SECONDS + 120))
until [ -f "$W/late/summary.json" ]; do
    [ $SECONDS -lt $end ] || fail "late: no summary.json within 120 s"
    sleep 0.2
done
ip -n "$A" link set "vA$ID" up
finish_run late
grep -q 'actor stopped: shutdown by the learner' "$W/late-actor1.log" ||
    fail "late: host 1's actor did not stop on the learner's Shutdown"
grep -q 'relay stopped: shutdown by the learner' "$W/late-relayA.log" ||
    fail "late: host 1's relay did not stop on the learner's Shutdown"
echo "ok: host 1 told after the link came back; every process exited"

echo "== throughput: the same two hosts, synthetic actors (copies of one real step) and a learner that keeps up"
# One update per 1000 transitions: the learner is a sink; each host's actor
# publishes as fast as its transport takes records.
printf '[run]\neval_every = 1000000\n[off_policy]\ntrain_freq = 1000\n' >"$W/fast.toml"
ACTOR_EXTRA=--synthetic start_run speed 100000 "$W/fast.toml"
finish_run speed
python3 - "$W/speed/summary.json" "$W/speed-relayA.log" "$(nproc)" "$(cut -d' ' -f1 /proc/loadavg)" <<'PY' || fail "throughput"
import json, re, sys
s = json.load(open(sys.argv[1]))
by_host = {int(k): v for k, v in s["distributed"]["transitions_by_host"].items()}
wall = s["wall_s"]
stop = re.findall(r"relay stopped.*", open(sys.argv[2]).read())[-1]
p50 = re.search(r'weights_ms_p50="([^"]+)"', stop).group(1)
p99 = re.search(r'weights_ms_p99="([^"]+)"', stop).group(1)
print(f"{'host':<28}{'transitions':>12}{'per s':>10}")
print(f"{'0 (shared memory)':<28}{by_host.get(0, 0):>12}{by_host.get(0, 0) / wall:>10.0f}")
print(f"{'1 (relay over the veth)':<28}{by_host.get(1, 0):>12}{by_host.get(1, 0) / wall:>10.0f}")
print(f"weights to host 1: latency p50 {p50} ms, p99 {p99} ms (same clock)")
print(f"one synthetic actor per host, {wall:.0f} s; {sys.argv[3]} cores, load {sys.argv[4]}")
sys.exit(0 if by_host.get(1, 0) > 0 else 1)
PY
echo "multihost netns test: passed"
