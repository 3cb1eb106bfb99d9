"""MuJoCo's side of the edge-of-reach episode in `actor/tests/fixtures/diverging_push_episode.json`.

The fixture holds a FetchPush-v4 episode (our reset seed, 29 actions) that drives the gripper to
the limit of the arm's reach. This script replays the same actions on Gymnasium-Robotics
FetchPush-v4 (MuJoCo 3.11), with the object moved to where our reset puts it (`object`, which
the gripper never touches) and steps taken substep by substep as in `weld_reference.py`, and
writes MuJoCo's grip-site path and the fastest arm-joint speed after each step into the fixture's
`mujoco` field. `actor/tests/env.rs` (an_episode_at_the_edge_of_the_workspace_stays_finite)
prints ours beside it.

Usage (repo root; pip install mujoco==3.11.0 gymnasium-robotics==1.4.2 numpy):
  python3 bench/edge_reference.py [--fixture actor/tests/fixtures/diverging_push_episode.json]
"""
import argparse, json, os, sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from weld_reference import Sim  # noqa: E402

ARM = ["shoulder_pan", "shoulder_lift", "upperarm_roll", "elbow_flex", "forearm_roll", "wrist_flex", "wrist_roll"]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--fixture", default="actor/tests/fixtures/diverging_push_episode.json")
    args = ap.parse_args()
    with open(args.fixture) as f:
        fx = json.load(f)
    sim = Sim(fx["task"])
    dofs = [sim.m.joint(f"robot0:{j}_joint").dofadr[0] for j in ARM]
    o = sim.reset(0, obj=fx["object"])
    grip, fastest = [], []
    for a in fx["actions"]:
        o, _, _ = sim.step(np.round(np.asarray(a, dtype=np.float64), 6))
        grip.append(np.round(o["observation"][0:3], 6).tolist())
        fastest.append(round(float(np.abs(sim.d.qvel[dofs]).max()), 4))
    fx["mujoco"] = {
        "source": "bench/edge_reference.py (Gymnasium-Robotics FetchPush-v4, MuJoCo 3.11; reset seed 0, object moved to `object`)",
        "grip": grip,
        "max_arm_qd": fastest,
    }
    with open(args.fixture, "w") as f:
        json.dump(fx, f, indent=1)
        f.write("\n")
    print(f"MuJoCo: furthest grip x {max(g[0] for g in grip):.3f} m, fastest arm joint {max(fastest):.2f} rad/s")


if __name__ == "__main__":
    main()
