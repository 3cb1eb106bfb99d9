"""How often uniform random actions touch and move the object in FetchPush-v4:
Gymnasium-Robotics on MuJoCo beside `piper env` (rapier), the same action
sequences, episodes seeded 0..N-1. Exploration on Push depends on it.

Usage (repo root; pip install mujoco==3.11.0 gymnasium-robotics):
  cargo build --release --bin piper
  python3 bench/push_random_contacts.py [N=200] [PIPER=target/release/piper]
"""
import json, subprocess, sys
import numpy as np
import gymnasium as gym, gymnasium_robotics
gym.register_envs(gymnasium_robotics)
N = int(sys.argv[1]) if len(sys.argv) > 1 else 200
rng = np.random.default_rng(0)
acts = rng.uniform(-1, 1, size=(N, 50, 4))

def stats(name, moved, mind):
    moved, mind = np.array(moved), np.array(mind)
    print(f"{name}: moved >1cm {np.mean(moved>0.01):.3f}, >5cm {np.mean(moved>0.05):.3f}; "
          f"closest grip-object <5cm {np.mean(mind<0.05):.3f}, median closest {np.median(mind):.3f} m")

env = gym.make("FetchPush-v4")
moved, mind = [], []
for e in range(N):
    o, _ = env.reset(seed=e)
    ag0 = o["achieved_goal"].copy(); d = np.linalg.norm(o["observation"][6:9])
    for t in range(50):
        o, *_ = env.step(acts[e, t])
        d = min(d, np.linalg.norm(o["observation"][6:9]))
    moved.append(np.linalg.norm(o["achieved_goal"] - ag0)); mind.append(d)
stats("gymnasium-robotics/mujoco", moved, mind)

p = subprocess.Popen([sys.argv[2] if len(sys.argv) > 2 else "target/release/piper", "env", "--task", "FetchPush-v4"], stdin=subprocess.PIPE,
                     stdout=subprocess.PIPE, text=True)
def req(r):
    p.stdin.write(json.dumps(r) + "\n"); p.stdin.flush()
    return json.loads(p.stdout.readline())
moved, mind = [], []
for e in range(N):
    o = req({"cmd": "reset", "seed": e})
    ag0 = np.array(o["achieved_goal"]); d = np.linalg.norm(np.array(o["observation"][6:9]))
    for t in range(50):
        o = req({"cmd": "step", "action": acts[e, t].tolist()})
        d = min(d, np.linalg.norm(np.array(o["observation"][6:9])))
    moved.append(np.linalg.norm(np.array(o["achieved_goal"]) - ag0)); mind.append(d)
p.stdin.write(json.dumps({"cmd": "close"}) + "\n"); p.stdin.close(); p.wait()
stats("piper env (rapier)", moved, mind)
