"""Observation-only scripted controllers for FetchPush-v4, FetchPickAndPlace-v4 and FetchSlide-v4,
written and tuned on Gymnasium-Robotics / MuJoCo 3.11 only, then (optionally) run unchanged in
`piper env`.

Protocol
- Episodes seeded 0..N-1 (default 100), 50 steps each. MuJoCo: `env.reset(seed)`, then the
  object x,y and goal MuJoCo sampled are re-applied through the same override reset that
  `bench/weld_reference.py` uses (object free-joint x,y set, its qvel zeroed, goal set,
  mj_forward), and steps are the exact substep reproduction of `env.step`. piper: the paired
  episode is `{"cmd":"reset","seed":S,"goal":goal,"object":object}` with MuJoCo's values.
- The controllers read only `observation` and `desired_goal` (grip = obs[0:3], object = obs[3:6],
  fingers = obs[9:11]); success = ||achieved_goal - desired_goal|| < 0.05 after the last step.
- Push: go (above the table) to a point behind the cube on the goal-cube line, descend to cube
  height, push along the line with a lateral correction, back off and re-approach if the cube
  slips off the fingers. PickAndPlace: open, move above the cube, descend, close, lift, carry to
  the goal and hold. Slide: line up behind the puck as Push does, push it toward the goal at a
  speed read off the puck travel per strike speed measured on MuJoCo first (`calibrate`, seeds
  1000-1019), then hold still while it slides.
- PickAndPlace also prints how far the fingers have closed on the held cube (obs[9] at the last
  step, median and 10-90 % over the episodes both simulators solve). Slide also prints where the
  puck stops against the goal (along the start-goal line and across it) and, with --piper, its
  travel per episode against MuJoCo's.

Usage (repo root; pip install mujoco==3.11.0 gymnasium-robotics==1.4.2 numpy):
  python3 bench/mujoco_scripted.py [--episodes 100] [--tasks push,pnp,slide] [--piper target/release/piper]
  python3 bench/mujoco_scripted.py --strike-curve --piper target/release/piper   # Slide: travel per speed
  python3 bench/mujoco_scripted.py --launch 0.5 --piper target/release/piper     # Slide: launch per episode
"""
import argparse, json, os, subprocess, sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from weld_reference import Sim  # noqa: E402  (override reset + substep stepping)

STEPS = 50
GAIN = 20.0  # action per metre of position error (a = 1 moves ~0.032 m per step)


def p_ctrl(target, grip, gain=GAIN, vmax=1.0):
    a = gain * (np.asarray(target) - grip)
    n = np.abs(a).max()
    return a * (vmax / n) if n > vmax else a


def line_up(ctrl, grip, obj, behind, push_z, tol):
    """Drive the grip to `behind` at `push_z`, lifting over the object (to SAFE_DZ above it)
    when the low path would brush it (`ctrl._low_path_clear`). Returns (action, arrived):
    arrived once within `tol` (xy) and 1 cm (z) of the approach point."""
    a = np.zeros(4)
    far = np.linalg.norm(grip[:2] - behind) > tol
    if far and not ctrl._low_path_clear(grip[:2], behind, obj[:2]):
        safe = obj[2] + ctrl.SAFE_DZ
        if grip[2] < safe - 0.015:
            a[:3] = p_ctrl([grip[0], grip[1], safe + 0.01], grip)
        else:
            a[:3] = p_ctrl([behind[0], behind[1], safe], grip)
        return a, False
    a[:3] = p_ctrl([behind[0], behind[1], push_z], grip)
    return a, not far and abs(grip[2] - push_z) < 0.01


class PushController:
    """State machine on the observation only; `reset()` before each episode."""
    BEHIND = 0.06      # approach point: this far behind the cube centre along the push line
    CONTACT = 0.038    # grip site to cube centre while pushing (0.025 cube + finger half 0.0135)
    SAFE_DZ = 0.08     # travel height above the cube centre while repositioning
    CLEAR = 0.065      # a low path must pass the cube centre at least this far (xy)

    def _low_path_clear(self, p, q, c):
        """Whether the segment p->q stays CLEAR away from the cube centre c (all xy)."""
        v = q - p
        t = np.clip((c - p) @ v / max(v @ v, 1e-12), 0.0, 1.0)
        return np.linalg.norm(p + t * v - c) > self.CLEAR

    def reset(self):
        self.phase = "approach"

    def __call__(self, o, goal):
        grip, obj = o[0:3], o[3:6]
        to_goal = goal[:2] - obj[:2]
        dist = np.linalg.norm(to_goal)
        d = to_goal / dist if dist > 1e-6 else np.array([1.0, 0.0])
        behind = obj[:2] - self.BEHIND * d
        rel = grip[:2] - obj[:2]
        along = rel @ d                       # < 0: behind the cube
        lat = rel @ np.array([-d[1], d[0]])   # sideways offset from the push line
        push_z = obj[2] + 0.002
        a = np.zeros(4)
        if dist < 0.015 or (self.phase == "done" and dist < 0.03):
            self.phase = "done"               # there: stop (the cube slides ~1 cm after a push)
            return a
        if self.phase == "done":
            self.phase = "approach"
        if self.phase == "approach":
            a, arrived = line_up(self, grip, obj, behind, push_z, tol=0.02)
            if arrived:
                self.phase = "push"
            return a
        # push: aim the fingers at contact behind the cube, then beyond it toward the goal.
        if abs(lat) > 0.02 or along > -0.02:
            self.phase = "approach"
            return self(o, goal)
        lead = min(0.5 * dist, 0.03)
        tgt = obj[:2] - self.CONTACT * d + lead * d
        tgt = tgt - 0.5 * lat * np.array([-d[1], d[0]])
        a[:3] = p_ctrl([tgt[0], tgt[1], push_z], grip, vmax=0.8)
        return a


class PickPlaceController:
    GRASP_DZ = 0.0      # grip site relative to the cube centre when closing
    ABOVE_DZ = 0.06

    def reset(self):
        self.phase = "above"
        self.n_close = 0

    def __call__(self, o, goal):
        grip, obj, fing = o[0:3], o[3:6], o[9:11]
        rel = obj - grip
        a = np.zeros(4)
        if self.phase == "above":
            a[:3] = p_ctrl(obj + [0, 0, self.ABOVE_DZ], grip); a[3] = 1.0
            if np.linalg.norm(rel[:2]) < 0.01 and abs(rel[2] + self.ABOVE_DZ) < 0.03:
                self.phase = "descend"
            return a
        if self.phase == "descend":
            a[:3] = p_ctrl(obj + [0, 0, self.GRASP_DZ], grip); a[3] = 1.0
            if np.linalg.norm(rel[:2]) > 0.02:
                self.phase = "above"
            elif abs(rel[2] + self.GRASP_DZ) < 0.008:
                self.phase = "close"
            return a
        if self.phase == "close":
            a[:3] = p_ctrl(obj + [0, 0, self.GRASP_DZ], grip); a[3] = -1.0
            self.n_close += 1
            if self.n_close >= 3:
                self.phase = "carry"
            return a
        # carry (holding): move the cube (not the grip) to the goal.
        if np.linalg.norm(rel) > 0.04 or fing.sum() < 0.01:
            self.phase, self.n_close = "above", 0   # dropped: start over
            return self(o, goal)
        a[:3] = p_ctrl(grip + (goal - obj), grip); a[3] = -1.0
        return a


class SlideController:
    """Strike the puck toward the goal: line up behind it (as Push does), push it along the
    puck-goal line at action speed `v` for PUSH metres of gripper travel past contact, then hold
    still (a = 0) while it slides. `v` comes from the remaining distance through `curve`, the
    puck travel per speed measured on MuJoCo (`calibrate`)."""
    BEHIND = 0.06
    CONTACT = 0.038    # grip site to puck centre at contact (0.025 puck + finger half 0.0135)
    PUSH = 0.06        # gripper travel past contact while pushing
    SAFE_DZ = 0.08
    CLEAR = 0.065
    _low_path_clear = PushController._low_path_clear

    def __init__(self, curve=None, speed=None):
        self.curve, self.speed = curve, speed

    def reset(self):
        self.phase, self.v, self.d, self.start = "approach", None, None, None

    def _speed(self, dist):
        if self.speed is not None:
            return self.speed
        vs, ds = self.curve
        return float(np.interp(dist, ds, vs))

    def __call__(self, o, goal):
        grip, obj = o[0:3], o[3:6]
        a = np.zeros(4)
        if self.phase == "hold":
            return a
        if self.phase == "strike":
            d = self.d
            rel = grip[:2] - self.start[:2]
            along, lat = rel @ d, rel @ np.array([-d[1], d[0]])
            if along > -self.CONTACT + self.PUSH:
                self.phase = "hold"
                return a
            a[:2] = self.v * d - 10.0 * lat * np.array([-d[1], d[0]])
            a[2] = GAIN * (self.start[2] + 0.002 - grip[2])
            return np.clip(a, -1, 1)
        to_goal = goal[:2] - obj[:2]
        dist = np.linalg.norm(to_goal)
        d = to_goal / dist if dist > 1e-6 else np.array([1.0, 0.0])
        behind = obj[:2] - self.BEHIND * d
        push_z = obj[2] + 0.002
        a, arrived = line_up(self, grip, obj, behind, push_z, tol=0.01)
        if arrived and np.abs(o[20:23]).max() < 0.01:
            self.phase, self.d, self.start = "strike", d, obj.copy()
            self.v = self._speed(dist)
        return a


STRIKE_SEEDS = range(1000, 1020)           # calibration episodes, apart from the test seeds 0..N-1
STRIKE_SPEEDS = np.linspace(0.2, 1.0, 9)


def strike_travels(env, starts, v):
    """The puck's travel in each of the episodes `starts` after a strike at speed `v`."""
    return [run(env, SlideController(speed=v), *st)[1] for st in starts]


def calibrate():
    """The puck's mean travel per strike speed on MuJoCo (FetchSlide-v4), for SlideController."""
    mj = MujocoEnv("FetchSlide-v4")
    starts = [(s, *mj.sample(s)) for s in STRIKE_SEEDS]
    speeds = STRIKE_SPEEDS
    travel = [np.mean(strike_travels(mj, starts, v)) for v in speeds]
    # np.interp needs increasing travel: keep the monotone part of the curve.
    keep = [0] + [i for i in range(1, len(speeds)) if travel[i] > max(travel[:i])]
    return np.asarray(speeds)[keep], np.asarray(travel)[keep]


TASKS = {"push": ("FetchPush-v4", PushController), "pnp": ("FetchPickAndPlace-v4", PickPlaceController),
         "slide": ("FetchSlide-v4", SlideController)}


class MujocoEnv:
    def __init__(self, task):
        self.sim = Sim(task)

    def sample(self, seed):
        self.sim.env.reset(seed=seed)
        return self.sim.env.goal.copy(), self.sim.sampled_object()

    def reset(self, seed, goal, obj):
        o = self.sim.reset(seed, goal, obj)
        return o["observation"].copy(), o["desired_goal"].copy(), o["achieved_goal"].copy()

    def step(self, a):
        o, _, _ = self.sim.step(np.round(a, 4))
        return o["observation"].copy(), o["desired_goal"].copy(), o["achieved_goal"].copy()


class JsonLines:
    """A `piper` subcommand that answers one JSON line per request line (`piper env`, `piper act`)."""

    def __init__(self, cmd):
        self.name = " ".join(os.path.basename(c) for c in cmd[:2])
        self.p = subprocess.Popen(cmd, stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)

    def request(self, r):
        self.p.stdin.write(json.dumps(r) + "\n"); self.p.stdin.flush()
        line = self.p.stdout.readline()
        if not line:
            raise RuntimeError(f"{self.name} closed its output")
        o = json.loads(line)
        if "error" in o:
            raise RuntimeError(f"{self.name}: {o['error']}")
        return o

    def close(self):
        try:
            self.p.stdin.write(json.dumps({"cmd": "close"}) + "\n"); self.p.stdin.close()
        except BrokenPipeError:
            pass
        self.p.wait(timeout=30)


class PiperEnv(JsonLines):
    def __init__(self, path, task):
        super().__init__([path, "env", "--task", task])

    def _req(self, r):
        o = self.request(r)
        return np.array(o["observation"]), np.array(o["desired_goal"]), np.array(o["achieved_goal"])

    def reset(self, seed, goal, obj):
        return self._req({"cmd": "reset", "seed": int(seed), "goal": [float(x) for x in goal], "object": [float(x) for x in obj]})

    def step(self, a):
        return self._req({"cmd": "step", "action": [float(x) for x in np.round(a, 4)]})


def run(env, ctrl, seed, goal, obj):
    """One episode: (success, object travel, last observation, achieved goals after reset and
    after each step)."""
    o, g, ag = env.reset(seed, goal, obj)
    ctrl.reset()
    ags = [ag.copy()]
    for _ in range(STEPS):
        o, g, ag = env.step(ctrl(o, g))
        ags.append(ag.copy())
    return float(np.linalg.norm(ag - g) < 0.05), float(np.linalg.norm(ag - ags[0])), o, ags


def strike_curve(piper):
    """FetchSlide: the puck's travel after the same strike at each speed, MuJoCo beside piper
    (paired episodes: the calibration seeds of `calibrate`)."""
    mj, pe = MujocoEnv("FetchSlide-v4"), PiperEnv(piper, "FetchSlide-v4")
    starts = [(s, *mj.sample(s)) for s in STRIKE_SEEDS]
    print(f"strike speed -> puck travel (m), mean ± sd over {len(starts)} paired episodes")
    print(f"{'speed':>5s} {'MuJoCo':>15s} {'piper':>15s} {'ratio':>6s}")
    try:
        for v in STRIKE_SPEEDS:
            a, b = strike_travels(mj, starts, v), strike_travels(pe, starts, v)
            print(f"{v:5.1f} {np.mean(a):7.3f} ± {np.std(a):.3f} {np.mean(b):7.3f} ± {np.std(b):.3f} "
                  f"{np.mean(b) / np.mean(a):6.2f}", flush=True)
    finally:
        pe.close()


def launch_speeds(piper, v):
    """FetchSlide: the puck's launch speed (fastest xy speed over one step, m/s) after a strike
    at speed `v`, per calibration episode, MuJoCo beside piper."""
    mj, pe = MujocoEnv("FetchSlide-v4"), PiperEnv(piper, "FetchSlide-v4")

    def launch(env, st):
        ags = np.array(run(env, SlideController(speed=v), *st)[3])
        return np.linalg.norm(np.diff(ags[:, :2], axis=0), axis=1).max() / 0.04

    print(f"strike speed {v}: puck launch speed (m/s) per episode")
    print(f"{'seed':>5s} {'MuJoCo':>7s} {'piper':>7s} {'ratio':>6s}")
    try:
        for s in STRIKE_SEEDS:
            st = (s, *mj.sample(s))
            a, b = launch(mj, st), launch(pe, st)
            print(f"{s:5d} {a:7.3f} {b:7.3f} {b / a:6.2f}", flush=True)
    finally:
        pe.close()


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--strike-curve", action="store_true",
                    help="FetchSlide only: puck travel per strike speed, MuJoCo beside --piper")
    ap.add_argument("--launch", type=float, default=None, metavar="V",
                    help="FetchSlide only: the puck's launch speed per episode after a strike at V, beside --piper")
    ap.add_argument("--episodes", type=int, default=100)
    ap.add_argument("--tasks", default="push,pnp")
    ap.add_argument("--piper", default=None, help="path of the piper binary (optional)")
    args = ap.parse_args()
    if args.strike_curve:
        if not args.piper:
            ap.error("--strike-curve needs --piper")
        return strike_curve(args.piper)
    if args.launch is not None:
        if not args.piper:
            ap.error("--launch needs --piper")
        return launch_speeds(args.piper, args.launch)
    print(f"{'task':22s} {'episodes':>8s} {'MuJoCo':>8s}" + (f" {'piper':>8s} {'both':>6s} {'only MJ':>8s} {'only piper':>10s}" if args.piper else ""))
    for key in args.tasks.split(","):
        task, C = TASKS[key]
        if key == "slide":
            vs, ds = calibrate()
            print("  strike speed -> puck travel on MuJoCo (m): "
                  + ", ".join(f"{v:.1f}: {d:.3f}" for v, d in zip(vs, ds)), flush=True)
            C = lambda vs=vs, ds=ds: SlideController((vs, ds))
        mj = MujocoEnv(task)
        starts = [mj.sample(s) for s in range(args.episodes)]
        r_mj = [run(mj, C(), s, *starts[s]) for s in range(args.episodes)]
        s_mj = np.array([r[0] for r in r_mj])
        line = f"{task:22s} {args.episodes:8d} {s_mj.mean():8.3f}"
        if args.piper:
            pe = PiperEnv(args.piper, task)
            try:
                r_p = [run(pe, C(), s, *starts[s]) for s in range(args.episodes)]
            finally:
                pe.close()
            s_p = np.array([r[0] for r in r_p])
            lost = [s for s in range(args.episodes) if s_mj[s] > 0 and s_p[s] == 0]
            line += (f" {s_p.mean():8.3f} {np.mean((s_mj > 0) & (s_p > 0)):6.3f} "
                     f"{np.mean((s_mj > 0) & (s_p == 0)):8.3f} {np.mean((s_mj == 0) & (s_p > 0)):10.3f}")
        print(line, flush=True)
        if args.piper and lost:
            print(f"  solved on MuJoCo, not in piper (seeds): {lost}")
        if key == "pnp":
            # How far the fingers close on the held cube (half-width 0.025 m): obs[9], last step.
            both = [s for s in range(args.episodes) if s_mj[s] > 0 and (not args.piper or s_p[s] > 0)]
            w = lambda rs: np.array([rs[s][2][9] for s in both])
            q = lambda x: "median {:.4f}, 10-90 % {:.4f}-{:.4f}".format(*np.percentile(x, [50, 10, 90]))
            msg = f"  finger opening at the last step, {len(both)} episodes solved by both (m): MuJoCo {q(w(r_mj))}"
            if args.piper:
                msg += f"; piper {q(w(r_p))}"
            print(msg)
        if key == "slide":
            # Where the puck stops against the goal, along the start-goal line (+ = beyond it)
            # and across it, and (with piper) its travel against MuJoCo's in the same episode.
            def errors(rs):
                along, across = [], []
                for r, (g, _) in zip(rs, starts):
                    a0, a1, g = np.asarray(r[3][0])[:2], np.asarray(r[3][-1])[:2], np.asarray(g)[:2]
                    u = (g - a0) / np.linalg.norm(g - a0)
                    e = a1 - g
                    along.append(e @ u)
                    across.append(abs(e[0] * u[1] - e[1] * u[0]))
                return np.array(along), np.array(across)
            q3 = lambda x: "median {:+.3f}, 10-90 % {:+.3f}..{:+.3f}".format(*np.percentile(x, [50, 10, 90]))
            for name, rs in [("MuJoCo", r_mj)] + ([("piper", r_p)] if args.piper else []):
                along, across = errors(rs)
                print(f"  {name}: stop beyond the goal along its line (m) {q3(along)}; "
                      f"across it, median {np.median(across):.3f}, 90 % {np.percentile(across, 90):.3f}")
            if args.piper:
                t_mj, t_p = np.array([r[1] for r in r_mj]), np.array([r[1] for r in r_p])
                ratio = t_p / np.maximum(t_mj, 1e-9)
                print("  puck travel, piper / MuJoCo per episode: 10/25/50/75/90 %: "
                      + ", ".join(f"{x:.3f}" for x in np.percentile(ratio, [10, 25, 50, 75, 90]))
                      + f"; means {t_p.mean():.3f} / {t_mj.mean():.3f} m")
        fails = [s for s in range(args.episodes) if s_mj[s] == 0]
        if fails:
            print(f"  MuJoCo failures (seeds): {fails}")


if __name__ == "__main__":
    main()
