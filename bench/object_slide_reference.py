"""The FetchSlide puck and the FetchPush cube sliding free on their tables in MuJoCo 3.11,
written to `actor/tests/fixtures/object_slide_mujoco.json` for `actor/tests/object_slide.rs`.

Models: `actor/tests/fixtures/puck_slide.xml` and `cube_slide.xml` (the table0 and object0
bodies of FetchSlide-v4 / FetchPush-v4, MuJoCo's default pyramidal friction cone). Each case:
the object at rest on its table, settled for 0.2 s, then given a horizontal velocity of `speed`
m/s at `angle_deg` to the world x axis (and optionally a spin about z); its x, y every 0.1 s
for 1.2 s.
Why: MuJoCo's pyramidal cone brakes a puck sliding at an angle to the cone's edges (world x, y
for the table) with less than μN and not opposite its velocity, so pucks go farther at 30°
than along an axis (0.66 against 0.51 m from 1 m/s).

Usage (repo root; pip install mujoco==3.11.0 numpy):
  python3 bench/object_slide_reference.py [--out actor/tests/fixtures/object_slide_mujoco.json]
"""
import argparse, datetime, json, os

import mujoco
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
FIXTURES = os.path.join(HERE, "..", "actor", "tests", "fixtures")
CASES = [dict(model="puck_slide.xml", angle_deg=a, speed=0.8, spin=0.0) for a in (0, 15, 30, 45, 60, 90, -30, 135)] + [
    dict(model="puck_slide.xml", angle_deg=30, speed=0.8, spin=5.0), dict(model="puck_slide.xml", angle_deg=0, speed=0.3, spin=0.0)] + [
    dict(model="cube_slide.xml", angle_deg=a, speed=1.5, spin=0.0) for a in (0, 20, 30, 45, 135)]
SETTLE, RECORD_EVERY, RECORDS = 100, 50, 12   # steps of 0.002 s


def run(case):
    m = mujoco.MjModel.from_xml_path(os.path.join(FIXTURES, case["model"]))
    d = mujoco.MjData(m)
    for _ in range(SETTLE):
        mujoco.mj_step(m, d)
    th = np.deg2rad(case["angle_deg"])
    d.qvel[:] = 0
    d.qvel[0:2] = case["speed"] * np.array([np.cos(th), np.sin(th)])
    d.qvel[5] = case["spin"]
    start = dict(qpos=d.qpos.tolist(), qvel=d.qvel.tolist())
    xy = []
    for k in range(RECORDS * RECORD_EVERY):
        mujoco.mj_step(m, d)
        if (k + 1) % RECORD_EVERY == 0:
            xy.append(d.qpos[0:2].tolist())
    return dict(case, start=start, xy=xy)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default=os.path.join(FIXTURES, "object_slide_mujoco.json"))
    args = ap.parse_args()
    cases = [run(c) for c in CASES]
    for c in cases:
        p0, p1 = np.array(c["start"]["qpos"][0:2]), np.array(c["xy"][-1])
        print(f"{c['model']:15s} angle {c['angle_deg']:4d} speed {c['speed']} spin {c['spin']}: travel {np.linalg.norm(p1 - p0):.3f} m, "
              f"direction {np.rad2deg(np.arctan2(*(p1 - p0)[::-1])):6.1f} deg")
    out = dict(generator="bench/puck_slide_reference.py", mujoco=mujoco.__version__,
               date=datetime.date.today().isoformat(), dt=0.002, record_every=RECORD_EVERY, cases=cases)
    with open(args.out, "w") as f:
        json.dump(out, f, indent=1)
    print("wrote", args.out)


if __name__ == "__main__":
    main()
