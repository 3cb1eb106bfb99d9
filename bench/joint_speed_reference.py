"""How fast the arm's joints move under random actions on Gymnasium-Robotics Fetch*-v4 (MuJoCo
3.11), for `actor/tests/weld.rs` (random_actions_move_the_joints_as_fast_as_on_mujoco) to compare
with ours. The gripper paths are compared step by step elsewhere; this measures the null space:
joint motions that leave the gripper where it is.

Protocol: per task, 100 episodes, `env.reset(seed=episode)`, 50 uniform random actions in
[-1, 1]^4 (numpy default_rng(1)); after each step the largest |q̇| over the 7 arm joints, the
largest |Δq̇|/0.04 s, each arm joint's |q̇|, and the gripper link's tilt from its orientation after
reset (degrees). The percentiles (50, 90, 99, 99.9, 100) of the first two and the tilt, and each
joint's 99th percentile, go to `actor/tests/fixtures/random_joint_speeds_mujoco.json`.

Usage (repo root; pip install mujoco==3.11.0 gymnasium-robotics==1.4.2 numpy):
  python3 bench/joint_speed_reference.py
"""
import datetime, json

import os, sys

import gymnasium as gym
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from edge_reference import ARM  # noqa: E402  (the arm joints, named once)
PCT = [50, 90, 99, 99.9, 100]
OUT = "actor/tests/fixtures/random_joint_speeds_mujoco.json"


def measure(task, episodes=100):
    env = gym.make(task)
    u = env.unwrapped
    dofs = [u.model.joint(f"robot0:{j}_joint").dofadr[0] for j in ARM]
    grip = u.model.body("robot0:gripper_link").id
    rng = np.random.default_rng(1)
    qd_max, qdd_max, qd_all, tilt = [], [], [], []
    for ep in range(episodes):
        env.reset(seed=ep)
        prev = u.data.qvel[dofs].copy()
        q0 = u.data.xquat[grip].copy()
        for _ in range(50):
            env.step(rng.uniform(-1, 1, 4))
            qd = u.data.qvel[dofs].copy()
            qd_max.append(np.abs(qd).max())
            qdd_max.append(np.abs((qd - prev) / 0.04).max())
            qd_all.append(np.abs(qd))
            prev = qd
            dot = min(1.0, abs(float(np.dot(u.data.xquat[grip], q0))))
            tilt.append(2.0 * np.degrees(np.arccos(dot)))
    r = lambda v: [round(float(x), 3) for x in np.percentile(v, PCT)]
    return {
        "task": task, "episodes": episodes, "max_arm_qd": r(qd_max), "max_arm_qdd": r(qdd_max),
        "arm_qd_p99": [round(float(x), 3) for x in np.percentile(np.array(qd_all), 99, axis=0)],
        "gripper_tilt_deg": r(tilt),
    }


def main():
    out = {
        "source": "bench/joint_speed_reference.py, Gymnasium-Robotics Fetch*-v4 on MuJoCo 3.11, "
        + datetime.date.today().isoformat(),
        "percentiles": PCT,
        "tasks": [measure(t) for t in ["FetchReach-v4", "FetchPush-v4"]],
    }
    with open(OUT, "w") as f:
        json.dump(out, f, indent=1)
        f.write("\n")
    for t in out["tasks"]:
        print(t)


if __name__ == "__main__":
    main()
