"""How often uniform random actions touch and move the object in FetchPush-v4
(or another task, `--task`):
Gymnasium-Robotics on MuJoCo beside `piper env` (rapier), the same action
sequences, episodes seeded 0..N-1. Exploration on Push depends on it.
Each piper episode starts from the MuJoCo episode's object position and goal
(`reset` overrides), so the two columns are paired episode by episode; the
script also prints the grip positions' largest gap before the first contact
(the arm's tracking of the same actions) and the paired object displacements.

Usage (repo root; pip install mujoco==3.11.0 gymnasium-robotics):
  cargo build --release --bin piper
  python3 bench/push_random_contacts.py [--task FetchSlide-v4] [N=200] [PIPER=target/release/piper]
"""
import json, subprocess, sys
import numpy as np
import gymnasium as gym, gymnasium_robotics
gym.register_envs(gymnasium_robotics)
TASK = "FetchPush-v4"
if len(sys.argv) > 2 and sys.argv[1] == "--task":
    TASK = sys.argv[2]
    del sys.argv[1:3]
print(f"task {TASK}")
N = int(sys.argv[1]) if len(sys.argv) > 1 else 200
rng = np.random.default_rng(0)
acts = rng.uniform(-1, 1, size=(N, 50, 4))

def stats(name, moved, mind):
    moved, mind = np.array(moved), np.array(mind)
    print(f"{name}: moved >1cm {np.mean(moved>0.01):.3f}, >5cm {np.mean(moved>0.05):.3f}; "
          f"closest grip-object <5cm {np.mean(mind<0.05):.3f}, median closest {np.median(mind):.3f} m")

env = gym.make(TASK)
moved, mind, starts, grips = [], [], [], []
for e in range(N):
    o, _ = env.reset(seed=e)
    ag0 = o["achieved_goal"].copy(); d = np.linalg.norm(o["observation"][6:9])
    starts.append((ag0[:2].tolist(), o["desired_goal"].tolist())); g = [o["observation"][0:3].copy()]
    for t in range(50):
        o, *_ = env.step(acts[e, t])
        d = min(d, np.linalg.norm(o["observation"][6:9])); g.append(o["observation"][0:3].copy())
    moved.append(np.linalg.norm(o["achieved_goal"] - ag0)); mind.append(d); grips.append(np.array(g))
stats("gymnasium-robotics/mujoco", moved, mind)
mj_moved = np.array(moved)

p = subprocess.Popen([sys.argv[2] if len(sys.argv) > 2 else "target/release/piper", "env", "--task", TASK], stdin=subprocess.PIPE,
                     stdout=subprocess.PIPE, text=True)
def req(r):
    p.stdin.write(json.dumps(r) + "\n"); p.stdin.flush()
    return json.loads(p.stdout.readline())
moved, mind, gaps = [], [], []
for e in range(N):
    obj, goal = starts[e]
    o = req({"cmd": "reset", "seed": e, "object": obj, "goal": goal})
    ag0 = np.array(o["achieved_goal"]); d = np.linalg.norm(np.array(o["observation"][6:9]))
    gap, free = np.linalg.norm(np.array(o["observation"][0:3]) - grips[e][0]), True
    for t in range(50):
        o = req({"cmd": "step", "action": acts[e, t].tolist()})
        d = min(d, np.linalg.norm(np.array(o["observation"][6:9])))
        free = free and d > 0.06
        if free:
            gap = max(gap, np.linalg.norm(np.array(o["observation"][0:3]) - grips[e][t + 1]))
    moved.append(np.linalg.norm(np.array(o["achieved_goal"]) - ag0)); mind.append(d); gaps.append(gap)
p.stdin.write(json.dumps({"cmd": "close"}) + "\n"); p.stdin.close(); p.wait()
stats("piper env (rapier)", moved, mind)
gaps, moved = np.array(gaps), np.array(moved)
print(f"grip gap to MuJoCo's before contact: median {np.median(gaps)*1000:.1f} mm, 90th pct {np.percentile(gaps, 90)*1000:.1f} mm, max {gaps.max()*1000:.1f} mm")
both = (mj_moved > 0.01) | (moved > 0.01)
print(f"paired displacement where either moved >1 cm ({both.sum()} episodes): MuJoCo median {np.median(mj_moved[both])*1000:.0f} mm, "
      f"piper median {np.median(moved[both])*1000:.0f} mm; piper/MuJoCo ratio median {np.median(moved[both] / np.maximum(mj_moved[both], 1e-3)):.2f}")
