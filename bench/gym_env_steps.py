#!/usr/bin/env python3
"""Time Gymnasium-Robotics Fetch*-v4 env.step on MuJoCo (reference for the PIPER Rust env benchmark).

Purpose: measure how many env.step calls per second the reference Python implementation
(gymnasium-robotics on MuJoCo 3.11.0) does, under the same protocol as our Rust env benchmark, so
both can be run side by side in one session on the same (possibly loaded) machine.

Install (mujoco must end up at 3.11.0: gymnasium-robotics pulls a newer mujoco, and with
mujoco >= 3.12 every Fetch env fails to construct, see the Fetch v4 spec (fetch_v4.md) section 0):
  pip install mujoco==3.11.0 gymnasium-robotics
  python3 -c "import mujoco; print(mujoco.__version__)"     # must print 3.11.0

Usage (from the repo root):
  python3 bench/gym_env_steps.py [--tasks FetchReach-v4,FetchPush-v4,...] [--steps 5000]
                                 [--repeats 3] [--json]
  With --json, stdout carries only JSON lines (one per task) and the human table goes to stderr:
  python3 bench/gym_env_steps.py --json > gym_env_steps.jsonl

Protocol (identical for every task, and the same as the Rust benchmark):
  * env = gymnasium.make(task) (after gymnasium.register_envs(gymnasium_robotics)); construction,
    including the model's 200-substep warm-up, is not timed. One env per task, reused by all repeats.
  * Each repeat: env.reset(seed=0) (untimed); actions are drawn up front (untimed) as
    numpy.random.default_rng(0).uniform(-1, 1, size=(steps, 4)), cast to float32 (the action
    space dtype); row i is the action of step i, the same sequence as drawing 4 per step.
  * Timed (time.perf_counter) loop: `steps` env.step(action[i]) calls; whenever an episode ends
    (TimeLimit truncation after 50 steps; `terminated` is always False for Fetch) env.reset is
    called with the next seed (episode k is reset with seed=k, k = 1, 2, ...), including after
    the last step when steps is a multiple of 50. Resets are inside the timing:
    steps/s = steps / elapsed, resets included.
  * `repeats` repeats per task; min / median / max steps/s are reported.
  * os.getloadavg() is printed before and after each task (the machine may be shared).
  * Single process, single thread: OMP/OpenBLAS/MKL/... thread counts are set to 1 before numpy
    is imported (MuJoCo's mj_step is single-threaded without an explicit thread pool).
    No rendering. Python's garbage collector is left as is (env.step allocates per call).
  JSON line per task:
    {"task", "impl": "gymnasium-robotics/mujoco-<version>", "steps", "repeats",
     "steps_per_s": [per repeat], "median", "load_before": [1, 5, 15 min], "load_after": [...]}
"""

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS",
             "NUMEXPR_NUM_THREADS", "VECLIB_MAXIMUM_THREADS", "BLIS_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse  # noqa: E402
import contextlib  # noqa: E402
import io  # noqa: E402
import json  # noqa: E402
import platform  # noqa: E402
import statistics  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
import warnings  # noqa: E402

import numpy as np  # noqa: E402

DEFAULT_TASKS = ["FetchReach-v4", "FetchPush-v4", "FetchSlide-v4", "FetchPickAndPlace-v4"]
REQUIRED_MUJOCO = "3.11.0"


def import_stack():
    try:
        import mujoco
        import gymnasium
        # gymnasium_robotics prints an (irrelevant) Adroit reward-change notice on import
        with warnings.catch_warnings(), contextlib.redirect_stderr(io.StringIO()):
            warnings.simplefilter("ignore")
            import gymnasium_robotics
    except ImportError as e:
        sys.exit(f"missing dependency ({e}); install with: "
                 f"pip install mujoco=={REQUIRED_MUJOCO} gymnasium-robotics")
    if hasattr(gymnasium, "register_envs"):
        gymnasium.register_envs(gymnasium_robotics)
    return mujoco, gymnasium, gymnasium_robotics


def pkg_version(name, module=None):
    try:
        from importlib.metadata import version
        return version(name)
    except Exception:
        return getattr(module, "__version__", "?")


def run_once(env, steps):
    """One timed repeat: returns (steps per second, number of resets in the loop)."""
    env.reset(seed=0)
    actions = np.random.default_rng(0).uniform(-1.0, 1.0, size=(steps, 4)).astype(np.float32)
    step = env.step
    reset = env.reset
    episode = 0
    t0 = time.perf_counter()
    for i in range(steps):
        _, _, terminated, truncated, _ = step(actions[i])
        if terminated or truncated:
            episode += 1
            reset(seed=episode)
    elapsed = time.perf_counter() - t0
    return steps / elapsed, episode


def fmt_load(load):
    return " ".join(f"{x:.2f}" for x in load)


def main():
    ap = argparse.ArgumentParser(description="Time Gymnasium-Robotics Fetch*-v4 env.step on MuJoCo.")
    ap.add_argument("--tasks", default=",".join(DEFAULT_TASKS),
                    help="comma-separated gymnasium ids (default: %(default)s)")
    ap.add_argument("--steps", type=int, default=5000, help="env.step calls per repeat")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--json", action="store_true",
                    help="print one JSON line per task on stdout (human table goes to stderr)")
    args = ap.parse_args()
    tasks = [t.strip() for t in args.tasks.split(",") if t.strip()]
    if args.steps < 1 or args.repeats < 1 or not tasks:
        ap.error("--steps and --repeats must be >= 1 and --tasks non-empty")

    human = sys.stderr if args.json else sys.stdout

    def say(*a):
        print(*a, file=human, flush=True)

    mujoco, gymnasium, gymnasium_robotics = import_stack()
    mj_version = mujoco.__version__
    impl = f"gymnasium-robotics/mujoco-{mj_version}"
    say(f"mujoco {mj_version}  gymnasium {pkg_version('gymnasium', gymnasium)}  "
        f"gymnasium-robotics {pkg_version('gymnasium-robotics', gymnasium_robotics)}  "
        f"numpy {np.__version__}  python {platform.python_version()}  {platform.machine()}  "
        f"cpus={os.cpu_count()}")
    say(f"steps={args.steps} x repeats={args.repeats}, random actions default_rng(0), "
        f"reset on truncation (seed 0, 1, 2, ...), resets timed")
    if mj_version != REQUIRED_MUJOCO:
        say(f"WARNING: mujoco {mj_version} != {REQUIRED_MUJOCO}; Fetch envs fail to construct with "
            f"mujoco >= 3.12 (pip install mujoco=={REQUIRED_MUJOCO})")

    rows = []
    for task in tasks:
        load_before = list(os.getloadavg())
        say(f"\n{task}: loadavg before {fmt_load(load_before)}")
        try:
            env = gymnasium.make(task)
        except Exception as e:  # e.g. AssertionError in set_joint_qpos with mujoco >= 3.12
            say(f"{task}: construction failed: {type(e).__name__}: {e}")
            continue
        rates = []
        for r in range(args.repeats):
            rate, resets = run_once(env, args.steps)
            rates.append(rate)
            say(f"  repeat {r}: {rate:8.1f} steps/s  ({resets} resets)  "
                f"load1 {os.getloadavg()[0]:.2f}")
        env.close()
        load_after = list(os.getloadavg())
        say(f"{task}: loadavg after  {fmt_load(load_after)}")
        med = statistics.median(rates)
        rows.append((task, min(rates), med, max(rates), load_before, load_after))
        if args.json:
            print(json.dumps({
                "task": task, "impl": impl, "steps": args.steps, "repeats": args.repeats,
                "steps_per_s": rates, "median": med,
                "load_before": load_before, "load_after": load_after,
            }), flush=True)

    say(f"\n{impl}: env.step/s ({args.steps} random steps, reset every 50, "
        f"{args.repeats} repeats)")
    say(f"  {'task':22s} {'min':>9s} {'median':>9s} {'max':>9s}   {'load before':>16s}   "
        f"{'load after':>16s}")
    for task, lo, med, hi, lb, la in rows:
        say(f"  {task:22s} {lo:9.1f} {med:9.1f} {hi:9.1f}   {fmt_load(lb):>16s}   {fmt_load(la):>16s}")
    if len(rows) != len(tasks):
        sys.exit(1)


if __name__ == "__main__":
    main()
