#!/usr/bin/env python3
"""A policy trained here, run on Gymnasium-Robotics' MuJoCo env and on ours, on the same episodes.

The learned counterpart of `bench/mujoco_scripted.py`: instead of a controller written against
MuJoCo, the trained run's deterministic policy (`piper act --run DIR`, the same action `piper eval`
takes) drives both simulators from the same initial states.

Protocol (as bench/mujoco_scripted.py)
- Episodes seeded 0..N-1 (default 100), 50 steps each. MuJoCo: `env.reset(seed)`, then the object
  x,y and goal MuJoCo sampled are re-applied through the override reset of
  `bench/weld_reference.py`, and steps are its exact substep reproduction of `env.step`. piper:
  the paired episode is `{"cmd":"reset","seed":S,"goal":goal,"object":object}` with MuJoCo's
  values (`piper env`).
- The policy reads each simulator's own observation dict; success = ||achieved_goal -
  desired_goal|| < 0.05 after the last step.
- Prints the success rate on each, the episodes both solve / only one solves, and the final
  distance (median, 10-90 %) on each.

- `--zero-blocked-fingers` (a diagnostic for Push, Slide and Reach, whose gripper is blocked):
  the policy reads 0 for the fingers' positions and velocities (observation[9:11] and [23:25];
  [3:5] and [8:10] on Reach) on both simulators. MuJoCo's blocked fingers report ~1e-3 there,
  ours exactly 0.

- `--write-fixture FILE`: also writes the MuJoCo side (per episode: seed, goal, object, final
  distance, success) as JSON, for a test that replays the policy here without MuJoCo
  (`deploy/tests/policy_transfer.rs`).

Usage (repo root; pip install mujoco==3.11.0 gymnasium-robotics==1.4.2 numpy):
  python3 bench/policy_on_mujoco.py --run RUN_DIR [--checkpoint DIR] [--episodes 100] [--piper target/release/piper] [--zero-blocked-fingers]
"""
import argparse, json, os, sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from mujoco_scripted import STEPS, JsonLines, MujocoEnv, PiperEnv  # noqa: E402


class PolicyServer(JsonLines):
    """`piper act`: observation dict in, deterministic action out."""

    def __init__(self, path, run, checkpoint=None):
        super().__init__([path, "act", "--run", run] + (["--checkpoint", checkpoint] if checkpoint else []))

    def __call__(self, o, ag, g):
        return np.array(self.request({"observation": [float(x) for x in o], "achieved_goal": [float(x) for x in ag],
                                      "desired_goal": [float(x) for x in g]})["action"])


def finger_inputs(obs_dim):
    """Indices of the fingers' positions and velocities in the observation."""
    return [3, 4, 8, 9] if obs_dim == 10 else [9, 10, 23, 24]


def episode(env, policy, seed, goal, obj, zero_fingers=False):
    """Final distance to the goal (m) after STEPS steps of `policy` from the paired reset."""
    o, g, ag = env.reset(seed, goal, obj)
    for _ in range(STEPS):
        if zero_fingers:
            o = o.copy(); o[finger_inputs(len(o))] = 0.0
        o, g, ag = env.step(policy(o, ag, g))
    return float(np.linalg.norm(ag - g))


def task_of(run):
    with open(os.path.join(run, "config.toml")) as f:
        for line in f:
            k, _, v = line.partition("=")
            if k.strip() == "task":
                return v.strip().strip('"')
    raise SystemExit(f"{run}/config.toml: no task")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--run", required=True)
    ap.add_argument("--checkpoint")
    ap.add_argument("--episodes", type=int, default=100)
    ap.add_argument("--piper", default="target/release/piper")
    ap.add_argument("--zero-blocked-fingers", action="store_true")
    ap.add_argument("--write-fixture")
    args = ap.parse_args()
    task = task_of(args.run)
    mj, pe = MujocoEnv(task), PiperEnv(args.piper, task)
    policy = PolicyServer(args.piper, args.run, args.checkpoint)
    d_mj, d_pe, starts = [], [], []
    try:
        for seed in range(args.episodes):
            goal, obj = mj.sample(seed)
            starts.append((seed, [float(x) for x in goal], [float(x) for x in obj]))
            d_mj.append(episode(mj, policy, seed, goal, obj, args.zero_blocked_fingers))
            d_pe.append(episode(pe, policy, seed, goal, obj, args.zero_blocked_fingers))
    finally:
        policy.close(); pe.close()
    command = (f"python3 bench/policy_on_mujoco.py --run {args.run}"
               + (f" --checkpoint {args.checkpoint}" if args.checkpoint else "")
               + f" --episodes {args.episodes}" + (" --zero-blocked-fingers" if args.zero_blocked_fingers else ""))
    if args.write_fixture:
        import datetime, mujoco
        with open(args.write_fixture, "w") as f:
            json.dump({"generated_by": command, "date": datetime.date.today().isoformat(),
                       "mujoco": mujoco.__version__, "task": task, "steps": STEPS,
                       "episodes": [{"seed": k, "goal": g, "object": o, "final_distance": d,
                                     "success": bool(d < 0.05)}
                                    for (k, g, o), d in zip(starts, d_mj)]}, f, indent=1)
    d_mj, d_pe = np.array(d_mj), np.array(d_pe)
    s_mj, s_pe = d_mj < 0.05, d_pe < 0.05
    print(f"# {command} --piper {args.piper}")
    print(f"{'task':22s} {'episodes':>8s} {'MuJoCo':>8s} {'piper':>8s} {'both':>6s} {'only MJ':>8s} {'only piper':>10s}")
    n = args.episodes
    print(f"{task:22s} {n:8d} {s_mj.mean():8.3f} {s_pe.mean():8.3f} {(s_mj & s_pe).mean():6.3f} "
          f"{(s_mj & ~s_pe).mean():8.3f} {(~s_mj & s_pe).mean():10.3f}")
    for name, d in (("MuJoCo", d_mj), ("piper", d_pe)):
        q = np.percentile(d * 1000, [10, 50, 90])
        print(f"  final distance on {name} (mm): median {q[1]:.1f}, 10-90 % {q[0]:.1f}-{q[2]:.1f}")
    print(f"  solved on MuJoCo, not in piper (seeds): {[int(k) for k in np.flatnonzero(s_mj & ~s_pe)]}")
    print(f"  solved in piper, not on MuJoCo (seeds): {[int(k) for k in np.flatnonzero(~s_mj & s_pe)]}")


if __name__ == "__main__":
    main()
