#!/usr/bin/env python3
"""How much FetchSlide's scripted strike depends on MuJoCo's soft table contact (MuJoCo only).

The MuJoCo-written Slide controller of `bench/mujoco_scripted.py` (calibrated on the unchanged
FetchSlide-v4, strike seeds 1000-1019) is run on episodes 0..N-1 of FetchSlide-v4 with the
table's and floor's geoms given another solref/solimp, through contact priorities that leave
every pair with the robot at the values MuJoCo mixes for it (`set_table`), so that only the
puck's contacts with the table and floor change. Gymnasium's puck-table contact is MuJoCo's default soft contact: solref (0.02, 1),
solimp (0.9, 0.95, 0.001, 0.5, 2). rapier's, in `piper env`, is a rigid contact.

Prints, per setting: scripted success (puck within 5 cm of the goal after 50 steps) and the
puck's mean travel (m).

Needs: pip install mujoco==3.11.0 gymnasium-robotics==1.4.2 numpy
Usage (repo root): python3 bench/slide_table_stiffness.py [--episodes 100]
"""
import argparse
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import mujoco_scripted as ms  # noqa: E402

SETTINGS = [
    ("unchanged", None, None),
    ("the priorities only (check: the same values as unchanged)", (0.02, 1.0), (0.9, 0.95, 0.001, 0.5, 2.0)),
    ("solref (0.01, 1)", (0.01, 1.0), (0.9, 0.95, 0.001, 0.5, 2.0)),
    ("stiff: solref (0.004, 1), solimp (0.99, 0.999, 0.001)", (0.004, 1.0), (0.99, 0.999, 0.001, 0.5, 2.0)),
]


def set_table(env, solref, solimp):
    """The table's and floor's geoms take `solref`/`solimp` at contact priority 1. The robot's
    geoms go to priority 2 with their own parameters mixed (solmix 1 : 1, as MuJoCo mixes them)
    with the default ones that the table and the puck share, so that every robot pair keeps
    exactly the values it had and only the puck's contacts with the table and floor change."""
    m = env.sim.m
    default_ref, default_imp = m.geom_solref[m.geom("object0").id].copy(), m.geom_solimp[m.geom("object0").id].copy()
    for g in sorted(env.sim.robot_geoms):
        m.geom_solref[g] = 0.5 * (m.geom_solref[g] + default_ref)
        m.geom_solimp[g] = 0.5 * (m.geom_solimp[g] + default_imp)
        m.geom_priority[g] = 2
    for g in sorted(env.sim.table_geoms) + [env.sim.floor_geom]:
        m.geom_solref[g] = solref
        m.geom_solimp[g] = solimp
        m.geom_priority[g] = 1


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--episodes", type=int, default=100)
    a = ap.parse_args()
    vs, ds = ms.calibrate()
    print("strike speed -> puck travel, unchanged MuJoCo (m): "
          + ", ".join(f"{v:.1f}: {d:.3f}" for v, d in zip(vs, ds)), flush=True)
    print(f"{'table contact':58s} {'success':>8s} {'travel':>8s}")
    for label, solref, solimp in SETTINGS:
        env = ms.MujocoEnv("FetchSlide-v4")
        if solref is not None:
            set_table(env, solref, solimp)
        starts = [env.sample(s) for s in range(a.episodes)]
        runs = [ms.run(env, ms.SlideController((vs, ds)), s, *starts[s]) for s in range(a.episodes)]
        success = np.mean([r[0] for r in runs])
        travel = np.mean([r[1] for r in runs])
        print(f"{label:58s} {success:8.3f} {travel:8.3f}", flush=True)


if __name__ == "__main__":
    main()
