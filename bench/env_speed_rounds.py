#!/usr/bin/env python3
"""Env steps/s of one or more `piper` binaries beside Gymnasium-Robotics on MuJoCo, in
alternating rounds of one run (the machine's speed drifts; alternation spreads the drift).

Each round runs, for every task: `bench/gym_env_steps.py --json` (MuJoCo 3.11.0), then every
binary's `piper bench env --json`, with the annotation and with `--no-annotation`. Prints the
median over rounds per (implementation, task), its ratio to MuJoCo's median, the range of the
per-round ratios, and the 1-min load at the start and the end.

Usage (repo root; pip install mujoco==3.11.0 gymnasium-robotics):
  python3 bench/env_speed_rounds.py [--rounds 3] [--steps 3000] [--tasks T1,T2] BIN [BIN ...]
"""

import argparse
import json
import os
import statistics
import subprocess
import sys

TASKS = "FetchReach-v4,FetchPush-v4,FetchSlide-v4,FetchPickAndPlace-v4"


def gym(tasks, steps):
    here = os.path.dirname(os.path.abspath(__file__))
    out = subprocess.run([sys.executable, os.path.join(here, "gym_env_steps.py"), "--tasks", tasks,
                          "--steps", str(steps), "--repeats", "1", "--json"],
                         check=True, capture_output=True, text=True).stdout
    return {j["task"]: j["median"] for j in map(json.loads, out.splitlines())}


def piper(binary, tasks, steps, annotate):
    cmd = [binary, "bench", "env", "--tasks", tasks, "--steps", str(steps), "--repeats", "1",
           "--json"] + ([] if annotate else ["--no-annotation"])
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    rows = [json.loads(l) for l in out.splitlines() if l.startswith("{")]
    return {r["task"]: r["median"] for r in rows}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--steps", type=int, default=3000)
    ap.add_argument("--tasks", default=TASKS)
    ap.add_argument("binaries", nargs="+")
    a = ap.parse_args()
    tasks = a.tasks.split(",")
    load0 = open("/proc/loadavg").read().split()[0]
    runs = {}  # (impl, task) -> [steps/s per round]
    for _ in range(a.rounds):
        for t, v in gym(a.tasks, a.steps).items():
            runs.setdefault(("mujoco", t), []).append(v)
        for b in a.binaries:
            for ann in (True, False):
                name = os.path.basename(b) + ("" if ann else " --no-annotation")
                for t, v in piper(b, a.tasks, a.steps, ann).items():
                    runs.setdefault((name, t), []).append(v)
    load1 = open("/proc/loadavg").read().split()[0]
    print(f"{a.rounds} alternating rounds of {a.steps} steps per task; {os.cpu_count()} cores; "
          f"1-min load {load0} -> {load1}")
    print(f"{'implementation':<34}{'task':<24}{'median/s':>10}{'x MuJoCo':>10}{'per round':>16}")
    for name in dict.fromkeys(k[0] for k in runs):
        for t in tasks:
            v, mj = runs[(name, t)], runs[("mujoco", t)]
            ratios = [x / y for x, y in zip(v, mj)]
            print(f"{name:<34}{t:<24}{statistics.median(v):>10.0f}"
                  f"{statistics.median(v) / statistics.median(mj):>10.2f}"
                  f"{min(ratios):>8.2f}-{max(ratios):.2f}")


if __name__ == "__main__":
    main()
