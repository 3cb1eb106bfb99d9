#!/usr/bin/env python3
"""Steps per second of piper_rl's Gymnasium environments beside Gymnasium-Robotics, in one run.

Compares, on the same machine at the same time (machine load is printed before and after):
  * gymnasium-robotics FetchPush-v4 on MuJoCo 3.11 (gymnasium.make, TimeLimit included);
  * piper_rl `piper/FetchPush-v4` (gymnasium.make), with and without info["annotation"];
  * piper_rl's native vector env, N = 8 per core, counted in env steps (N per call).
Protocol as bench/gym_env_steps.py: actions drawn up front from default_rng(0), uniform in
[-1, 1], float32; reset with seed k after every episode, resets inside the timing.

Needs: pip install ./python mujoco==3.11.0 gymnasium-robotics
Usage: python3 bench/python_env_speed.py [--task FetchPush-v4] [--steps 5000] [--repeats 3] [--json]
"""

import argparse
import json
import os
import statistics
import time

import gymnasium as gym
import numpy as np


def time_single(env, steps, action_dim):
    actions = np.random.default_rng(0).uniform(-1, 1, size=(steps, action_dim)).astype(np.float32)
    env.reset(seed=0)
    episode = 0
    t0 = time.perf_counter()
    for i in range(steps):
        _, _, term, trunc, _ = env.step(actions[i])
        if term or trunc:
            episode += 1
            env.reset(seed=episode)
    return steps / (time.perf_counter() - t0)


def time_vector(vec, steps, n, action_dim):
    calls = max(1, steps // n)
    actions = np.random.default_rng(0).uniform(-1, 1, size=(calls, n, action_dim)).astype(np.float32)
    vec.reset(seed=0)
    t0 = time.perf_counter()
    for i in range(calls):
        vec.step(actions[i])  # autoresets in Rust-side batches
    return calls * n / (time.perf_counter() - t0)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--task", default="FetchPush-v4")
    ap.add_argument("--steps", type=int, default=5000)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--per-core", type=int, default=8)
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args()
    import gymnasium_robotics
    import mujoco
    import piper_rl

    gym.register_envs(gymnasium_robotics)
    cores = os.cpu_count() or 1
    n = a.per_core * cores
    load_before = os.getloadavg()
    runs = {
        "gymnasium-robotics (MuJoCo %s)" % mujoco.__version__: lambda: time_single(gym.make(a.task), a.steps, 4),
        "piper_rl": lambda: time_single(gym.make("piper/" + a.task), a.steps, 4),
        "piper_rl annotate=False": lambda: time_single(gym.make("piper/" + a.task, annotate=False), a.steps, 4),
        f"piper_rl vector N={n} ({a.per_core}/core)": lambda: time_vector(
            piper_rl.make_vec("piper/" + a.task, num_envs=n), a.steps * 4, n, 4),
    }
    rates = {name: [] for name in runs}
    for _ in range(a.repeats):  # interleaved, so a load change hits every row alike
        for name, run in runs.items():
            rates[name].append(run())
    load_after = os.getloadavg()
    base = statistics.median(next(iter(rates.values())))
    rows = [{"env": k, "median_steps_per_s": statistics.median(v), "min": min(v), "max": max(v),
             "vs_gymnasium": statistics.median(v) / base} for k, v in rates.items()]
    if a.json:
        print(json.dumps({"task": a.task, "cores": cores, "load_before": load_before,
                          "load_after": load_after, "rows": rows}))
        return
    print(f"{a.task}, {a.steps} steps x {a.repeats} repeats, {cores} cores, "
          f"load {load_before[0]:.2f} -> {load_after[0]:.2f}")
    print(f"{'env':42} {'median/s':>10} {'min/s':>10} {'max/s':>10} {'x gym':>7}")
    for r in rows:
        print(f"{r['env']:42} {r['median_steps_per_s']:10.0f} {r['min']:10.0f} {r['max']:10.0f} {r['vs_gymnasium']:7.2f}")


if __name__ == "__main__":
    main()
