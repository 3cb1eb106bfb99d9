#!/usr/bin/env python3
"""Time MuJoCo's joint-space dynamics calls from Python (reference for the PIPER Rust oracle).

For each MJCF model (default: assets/fetch/arm.xml and assets/fetch/push.xml) this sets a
few random joint states and times, per call, in a plain Python loop:

  seq      mj_kinematics + mj_comPos + mj_crb + mj_fullM(into a preallocated nv x nv array)
           + mj_rne(flg_acc=0)                                  (the sequence as specified)
  seq+vel  the same with mj_comVel before mj_rne. NOTE: mj_rne reads d.cvel / d.cdof_dot,
           which only mj_comVel computes; without it qfrc_bias uses stale velocities
           (wrong whenever qvel changed), so `seq+vel` is the correct bias sequence.
  each individual call of the sequence (with valid inputs from a previous full sequence)
  baselines: an empty loop, a no-op Python function noop(m, d), and mujoco.mj_version()
           (cheapest binding call), so per-call Python/binding overhead can be subtracted.

Every measurement is `--iters` calls (default 20000) x `--repeats` (default 5); repeat r
uses random state r % --states. The table reports min and median microseconds per call
and `net` = min - min(noop) (Python-call overhead removed). os.getloadavg() is printed
before and after. `--json` additionally prints one JSON object per line.

Python signatures used (checked against mujoco 3.11.0 docstrings):
  mj_fullM(m, d, dst)            # 3.11: takes MjData (reads d.M), NOT (m, dst, qM)
  mj_rne(m, d, flg_acc, result)  # result: float64 array of length nv

Usage (from the repo root):
  python3 bench/mujoco_dynamics.py [MODEL.xml ...] [--iters N] [--repeats R] [--json]
Requirements: pip install mujoco==3.11.0 numpy
"""

import argparse
import gc
import json
import os
import platform
import statistics
import sys
import time

import mujoco
import numpy as np

REPO_ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))
DEFAULT_MODELS = ["assets/fetch/arm.xml", "assets/fetch/push.xml"]


def random_states(m, n, rng):
    """n random (qpos, qvel): hinge/slide uniform in range (or +-pi / +-0.3), unit quats."""
    out = []
    for _ in range(n):
        qpos = m.qpos0.copy()
        for j in range(m.njnt):
            a = m.jnt_qposadr[j]
            t = m.jnt_type[j]
            lo, hi = m.jnt_range[j]
            lim = bool(m.jnt_limited[j])
            if t == mujoco.mjtJoint.mjJNT_HINGE:
                qpos[a] = rng.uniform(lo, hi) if lim else rng.uniform(-np.pi, np.pi)
            elif t == mujoco.mjtJoint.mjJNT_SLIDE:
                qpos[a] = rng.uniform(lo, hi) if lim else rng.uniform(-0.3, 0.3)
            else:
                k = a
                if t == mujoco.mjtJoint.mjJNT_FREE:
                    qpos[a:a + 3] += rng.uniform(-0.5, 0.5, size=3)
                    k = a + 3
                q = rng.standard_normal(4)
                qpos[k:k + 4] = q / np.linalg.norm(q)
        out.append((qpos, rng.uniform(-2.0, 2.0, size=m.nv)))
    return out


def make_cases(m, d, M, res):
    kin, com, crb, fullM, rne, comvel = (mujoco.mj_kinematics, mujoco.mj_comPos, mujoco.mj_crb,
                                         mujoco.mj_fullM, mujoco.mj_rne, mujoco.mj_comVel)
    version = mujoco.mj_version

    def seq():
        kin(m, d); com(m, d); crb(m, d); fullM(m, d, M); rne(m, d, 0, res)

    def seq_vel():
        kin(m, d); com(m, d); crb(m, d); fullM(m, d, M); comvel(m, d); rne(m, d, 0, res)

    def noop(m_, d_):
        pass

    # (name, callable, args) -- each is called as fn(*args) inside the timing loop
    return [
        ("seq (kin+comPos+crb+fullM+rne0)", seq, ()),
        ("seq+vel (.. +comVel before rne0)", seq_vel, ()),
        ("mj_kinematics", kin, (m, d)),
        ("mj_comPos", com, (m, d)),
        ("mj_crb", crb, (m, d)),
        ("mj_fullM", fullM, (m, d, M)),
        ("mj_comVel", comvel, (m, d)),
        ("mj_rne(flg_acc=0)", rne, (m, d, 0, res)),
        ("baseline: mujoco.mj_version()", version, ()),
        ("baseline: noop(m, d) python", noop, (m, d)),
    ]


def time_loop(fn, args, iters):
    rng_iter = range(iters)
    t0 = time.perf_counter_ns()
    for _ in rng_iter:
        fn(*args)
    return (time.perf_counter_ns() - t0) / iters / 1000.0  # us per call


def time_empty(iters):
    rng_iter = range(iters)
    t0 = time.perf_counter_ns()
    for _ in rng_iter:
        pass
    return (time.perf_counter_ns() - t0) / iters / 1000.0


def bench_model(path, args):
    m = mujoco.MjModel.from_xml_path(path)
    d = mujoco.MjData(m)
    M = np.zeros((m.nv, m.nv))
    res = np.zeros(m.nv)
    states = random_states(m, args.states, np.random.default_rng(args.seed))
    cases = make_cases(m, d, M, res)

    # correctness spot-check of seq+vel against mj_forward
    qpos, qvel = states[0]
    d.qpos[:] = qpos
    d.qvel[:] = qvel
    ref = mujoco.MjData(m)
    ref.qpos[:] = qpos
    ref.qvel[:] = qvel
    mujoco.mj_forward(m, ref)
    cases[1][1]()
    bias_err = float(np.abs(res - ref.qfrc_bias).max())
    # seq without mj_comVel after the velocities changed (cvel/cdof_dot from qvel = 0)
    d.qvel[:] = 0
    mujoco.mj_kinematics(m, d)
    mujoco.mj_comVel(m, d)
    d.qvel[:] = qvel
    cases[0][1]()
    stale_err = float(np.abs(res - ref.qfrc_bias).max())

    results = []
    for name, fn, fargs in cases:
        times = []
        for r in range(args.repeats):
            qpos, qvel = states[r % len(states)]
            d.qpos[:] = qpos
            d.qvel[:] = qvel
            cases[1][1]()  # make every intermediate valid for the individual calls
            times.append(time_loop(fn, fargs, args.iters))
        results.append((name, times))
    empty = [time_empty(args.iters) for _ in range(args.repeats)]
    results.append(("baseline: empty for-loop", empty))
    return m, results, bias_err, stale_err


def main():
    ap = argparse.ArgumentParser(description="Time MuJoCo dynamics calls from Python.")
    ap.add_argument("models", nargs="*", default=DEFAULT_MODELS)
    ap.add_argument("--iters", type=int, default=20000)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--states", type=int, default=4, help="number of random states")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", action="store_true", help="also print JSON lines")
    args = ap.parse_args()

    load0 = os.getloadavg()
    print(f"mujoco {mujoco.__version__}  python {platform.python_version()}  "
          f"{platform.machine()}  cpus={os.cpu_count()}  iters={args.iters} x repeats={args.repeats}")
    print(f"loadavg before: {load0[0]:.2f} {load0[1]:.2f} {load0[2]:.2f}")

    gc_was = gc.isenabled()
    gc.disable()
    try:
        for model in args.models:
            path = model if os.path.isabs(model) else os.path.join(REPO_ROOT, model)
            if not os.path.exists(path):
                path = model
            if not os.path.exists(path):
                print(f"\n{model}: not found, skipped")
                continue
            m, results, bias_err, stale_err = bench_model(path, args)
            noop_min = min(dict(results)["baseline: noop(m, d) python"])
            print(f"\n{model}: nq={m.nq} nv={m.nv} nbody={m.nbody}   "
                  f"|seq+vel bias - mj_forward| = {bias_err:.1e}, "
                  f"|seq (no comVel, stale cvel) bias - mj_forward| = {stale_err:.1e}")
            print(f"  {'call':38s} {'min us':>9s} {'median us':>10s} {'net us':>9s}")
            for name, times in results:
                tmin, tmed = min(times), statistics.median(times)
                print(f"  {name:38s} {tmin:9.3f} {tmed:10.3f} {tmin - noop_min:9.3f}")
                if args.json:
                    print(json.dumps({
                        "model": model, "nv": int(m.nv), "call": name, "iters": args.iters,
                        "repeats": args.repeats, "min_us": tmin, "median_us": tmed,
                        "net_min_us": tmin - noop_min, "all_us": times,
                        "mujoco": mujoco.__version__, "loadavg": list(os.getloadavg()),
                    }))
    finally:
        if gc_was:
            gc.enable()

    load1 = os.getloadavg()
    print(f"\nloadavg after:  {load1[0]:.2f} {load1[1]:.2f} {load1[2]:.2f}")
    print("net = min - min(noop python call). Each MuJoCo binding call additionally costs about "
          "min(mj_version) - min(noop) (pybind11 dispatch); the sequences make 5 / 6 such calls.")


if __name__ == "__main__":
    sys.exit(main())
