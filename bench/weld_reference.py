"""Replayable reference episodes of Gymnasium-Robotics Fetch*-v4 on MuJoCo 3.11, written to
`actor/tests/fixtures/weld_mujoco.json` for the Rust tests to replay in `piper env` and compare.

Protocol
- Every episode: `env.reset(seed=S)`; then, if the episode has an object override, the object's
  free joint qpos x,y are set to it (z and quaternion kept as after reset, its 6 qvel zeroed);
  `env.unwrapped.goal` is set to the stored goal; `mj_forward`; the initial observation is read
  again with `env.unwrapped._get_obs()`. The Rust side replays the same episode with
  `{"cmd":"reset","seed":S,"goal":goal,"object":object}` and the stored actions. (Applying the
  override with MuJoCo's own sample changes the trajectory only by ~1e-8 m: it zeroes the object's
  ~1e-6 m/s post-warm-up qvel.) Overrides are rounded to 1e-6 before being applied.
- Actions are rounded to 4 decimals before being applied and are stored as applied.
- Each step is taken substep by substep, reproducing `MujocoRobotEnv.step` exactly: clip to
  [-1,1], `_set_action`, 20 x `mj_step(m, d)` (instead of `mj_step(nstep=20)`), `_step_callback`,
  `_get_obs`. `--check` verifies that this gives bit-identical observations to `env.step`.
- Per episode (T steps): `grip` = observation[0:3] after reset and after each step (T+1);
  `grip_quat` = the gripper link's orientation (`xquat`, w x y z) at the same times (T+1);
  `object_pos` = observation[3:6] (object tasks, T+1, else null); `robot_table_normal[t]` = mean
  over the 20 substeps of step t of the summed normal force (N, `mj_contactForce`, contacts as
  returned after each `mj_step`, i.e. those of that substep's forward pass) of all contacts between
  a robot geom (body name `robot0:*`) and the table geom; `robot_contact[t]` = whether any contact
  between a robot geom and anything other than the permanent base_link-floor contacts was in
  MuJoCo's contact list (distance < margin, i.e. within 1 mm) during any substep of step t.
- Scenarios: free_space, impulse, table_press, table_slide, cube_push, random_reach, random_push,
  puck_strike
  (see `scenarios()`); the summary table printed at the end is comparable with
  the weld measurements behind `actor/src/env/control.rs` (MuJoCo 3.11, FetchPush-v4).

Usage (repo root; pip install mujoco==3.11.0 gymnasium-robotics==1.4.2 numpy):
  python3 bench/weld_reference.py [--out actor/tests/fixtures/weld_mujoco.json] [--check]
  python3 bench/weld_reference.py --scan-cube     # the cube-placement scan behind CUBE_DX
"""
import argparse, datetime, json, os, sys, warnings

warnings.filterwarnings("ignore")
import numpy as np
import mujoco
import gymnasium as gym
import gymnasium_robotics

gym.register_envs(gymnasium_robotics)

N_SUB = 20
# cube_push placement: cube centre at (grip_x + CUBE_DX, grip_y) of the post-reset grip site,
# chosen by --scan-cube: 0.040 gives 187 / 91.5 / 33.1 mm vs the spec's 195 / 91 / 33 (a = 1 / 0.5 / 0.2);
# the cube's near face is then 15 mm ahead of the grip site, ~0.8 mm (inside the 1 mm contact margin)
# from the fingers' front edge. The a = 1 travel is chaotic in dx (+-6 mm between neighbouring mm).
CUBE_DX = 0.040
FAR_OBJECT_DY = 0.25
# puck_strike: the calibration episodes of bench/mujoco_scripted.py (its STRIKE_SEEDS), two speeds.
PUCK_STRIKE_SEEDS = range(1000, 1010)
PUCK_STRIKE_SPEEDS = (1.0, 0.7)  # table_press / table_slide: object moved out of the way to grip + (0, 0.25)

_ENVS = {}


def make(task):
    """One unwrapped env per task (reused; every episode starts with reset)."""
    if task not in _ENVS:
        _ENVS[task] = gym.make(task).unwrapped
    return _ENVS[task]


class Sim:
    """A Fetch env with the override reset and substep-by-substep stepping used by the fixture."""

    def __init__(self, task):
        self.task = task
        self.env = make(task)
        self.m, self.d = self.env.model, self.env.data
        m = self.m
        self.has_object = self.env.has_object
        body = lambda g: mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, m.geom_bodyid[g]) or ""
        self.robot_geoms = {g for g in range(m.ngeom) if body(g).startswith("robot0:") and body(g) != "robot0:mocap"}
        self.table_geoms = {g for g in range(m.ngeom) if body(g) == "table0"}
        self.base_geom = m.geom("robot0:base_link").id
        self.floor_geom = m.geom("floor0").id
        self._f6 = np.zeros(6)
        if self.has_object:
            j = m.joint("object0:joint")
            self.obj_qadr, self.obj_vadr = m.jnt_qposadr[j.id], m.jnt_dofadr[j.id]

    def reset(self, seed, goal=None, obj=None):
        """env.reset(seed); optional object xy / goal overrides; returns the observation dict."""
        o, _ = self.env.reset(seed=seed)
        if obj is not None:
            self.d.qpos[self.obj_qadr:self.obj_qadr + 2] = obj
            self.d.qvel[self.obj_vadr:self.obj_vadr + 6] = 0.0
        if goal is not None:
            self.env.goal = np.array(goal, dtype=np.float64)
        mujoco.mj_forward(self.m, self.d)
        return self.env._get_obs()

    def sampled_object(self):
        return self.d.qpos[self.obj_qadr:self.obj_qadr + 2].copy()

    def step(self, action):
        """One env step reproduced substep by substep; returns obs, mean robot-table normal
        force over the substeps, and whether the robot touched anything (besides base-floor)."""
        m, d, env = self.m, self.d, self.env
        action = np.clip(np.asarray(action, dtype=np.float64), -1.0, 1.0)
        env._set_action(action)
        ftot, touched = 0.0, False
        for _ in range(N_SUB):
            mujoco.mj_step(m, d)
            for i in range(d.ncon):
                c = d.contact[i]
                g1, g2 = c.geom1, c.geom2
                r1, r2 = g1 in self.robot_geoms, g2 in self.robot_geoms
                if not (r1 or r2):
                    continue
                if {g1, g2} == {self.base_geom, self.floor_geom}:
                    continue
                touched = True
                if (r1 and g2 in self.table_geoms) or (r2 and g1 in self.table_geoms):
                    mujoco.mj_contactForce(m, d, i, self._f6)
                    ftot += self._f6[0]
        env._step_callback()
        return env._get_obs(), ftot / N_SUB, touched


def run_episode(name, kind, task, seed, actions, goal=None, obj=None):
    """Run one episode; goal/object None = as sampled by MuJoCo's reset (stored as overrides)."""
    sim = Sim(task)
    actions = np.round(np.asarray(actions, dtype=np.float64), 4)
    if goal is None or (sim.has_object and obj is None):
        sim.env.reset(seed=seed)
        if goal is None:
            goal = sim.env.goal.copy()
        if sim.has_object and obj is None:
            obj = sim.sampled_object()
    # Overrides are rounded to 1e-6 before use, so the stored values are exactly the applied ones.
    goal = [round(float(x), 6) for x in goal]
    obj = None if obj is None else [round(float(x), 6) for x in obj]
    o = sim.reset(seed, goal, obj)
    gb = sim.m.body("robot0:gripper_link").id
    grip, objp, fn, rc = [o["observation"][0:3].copy()], [o["observation"][3:6].copy()], [], []
    quat = [sim.d.xquat[gb].copy()]
    for a in actions:
        o, f, t = sim.step(a)
        grip.append(o["observation"][0:3].copy()); objp.append(o["observation"][3:6].copy())
        quat.append(sim.d.xquat[gb].copy())
        fn.append(f); rc.append(t)
    r6 = lambda a: np.round(np.asarray(a), 6).tolist()
    return {
        "name": name, "kind": kind, "task": task, "seed": int(seed),
        "object": None if obj is None else r6(obj), "goal": r6(goal),
        "actions": actions.tolist(),
        "grip": r6(grip),
        "grip_quat": np.round(np.asarray(quat), 8).tolist(),
        "object_pos": r6(objp) if sim.has_object else None,
        "robot_table_normal": np.round(fn, 3).tolist(),
        "robot_contact": [bool(x) for x in rc],
    }


def initial_grip(task, seed=0):
    return Sim(task).reset(seed)["observation"][0:3].copy()


def scenarios():
    eps = []
    axes = {"x": 0, "y": 1, "z": 2}
    # 1. free_space: constant action along +-x, +-y, +-z at |a| = 1, 0.5, 0.1, 5 steps.
    for ax, i in axes.items():
        for sgn in "+-":
            for mag in (1.0, 0.5, 0.1):
                a = np.zeros(4); a[i] = mag if sgn == "+" else -mag
                eps.append(run_episode(f"free_{ax}{sgn}_{mag}", "free_space", "FetchReach-v4", 0, [a] * 5))
    # 2. impulse: one step at a, then 4 zero steps.
    for ax, sgn in (("x", "+"), ("x", "-"), ("z", "+")):
        for mag in (1.0, 0.5):
            a = np.zeros(4); a[axes[ax]] = mag if sgn == "+" else -mag
            eps.append(run_episode(f"impulse_{ax}{sgn}_{mag}", "impulse", "FetchReach-v4", 0, [a] + [np.zeros(4)] * 4))
    g0 = initial_grip("FetchPush-v4")
    far = [g0[0], g0[1] + FAR_OBJECT_DY]
    # 3. table_press: a = (0,0,-s,0), 6 steps, object far away.
    for s in (1.0, 0.5, 0.25, 0.1):
        eps.append(run_episode(f"press_{s}", "table_press", "FetchPush-v4", 0, [[0, 0, -s, 0]] * 6, obj=far))
    # 4. table_slide: a = (0.5, 0, a_z, 0), 5 steps, object far away.
    for az in (0.0, -0.25, -0.5, -1.0):
        eps.append(run_episode(f"slide_z{az}", "table_slide", "FetchPush-v4", 0, [[0.5, 0, az, 0]] * 5, obj=far))
    # 5. cube_push: cube at grip + (CUBE_DX, 0), a = (s,0,0,0), 6 steps.
    cube = [g0[0] + CUBE_DX, g0[1]]
    for s in (1.0, 0.5, 0.2):
        eps.append(run_episode(f"cube_push_{s}", "cube_push", "FetchPush-v4", 0, [[s, 0, 0, 0]] * 6, obj=cube))
    # 6. random_reach: seeds 0..19, 50 uniform random actions from default_rng(1).
    acts = np.round(np.random.default_rng(1).uniform(-1, 1, size=(20, 50, 4)), 4)
    for e in range(20):
        eps.append(run_episode(f"random_reach_{e}", "random_reach", "FetchReach-v4", e, acts[e]))
    # 7. random_push: seeds 0..199, object/goal as sampled, 50 actions from default_rng(0).
    acts = np.round(np.random.default_rng(0).uniform(-1, 1, size=(200, 50, 4)), 4)
    for e in range(200):
        eps.append(run_episode(f"random_push_{e}", "random_push", "FetchPush-v4", e, acts[e]))
    # 8. puck_strike: FetchSlide seeds PUCK_STRIKE_SEEDS, puck/goal as sampled; the actions are
    #    those bench/mujoco_scripted.py's SlideController takes on MuJoCo when it strikes the
    #    puck at speed v (line up behind it, strike towards the goal, hold still).
    for v in PUCK_STRIKE_SPEEDS:
        for e in PUCK_STRIKE_SEEDS:
            acts = slide_strike_actions(e, v)
            eps.append(run_episode(f"puck_strike_{v}_{e}", "puck_strike", "FetchSlide-v4", e, acts))
    return eps


def slide_strike_actions(seed, speed):
    """The 50 actions of mujoco_scripted.SlideController(speed) on MuJoCo's FetchSlide episode
    `seed` (puck and goal as sampled), as applied (rounded to 4 decimals)."""
    from mujoco_scripted import STEPS, SlideController  # imports this module: import late
    sim = Sim("FetchSlide-v4")
    sim.env.reset(seed=seed)
    goal = [round(float(x), 6) for x in sim.env.goal]
    obj = [round(float(x), 6) for x in sim.sampled_object()]
    o = sim.reset(seed, goal, obj)
    ctrl = SlideController(speed=speed)
    ctrl.reset()
    acts = []
    for _ in range(STEPS):
        a = np.round(np.clip(ctrl(o["observation"], o["desired_goal"]), -1, 1), 4)
        acts.append(a)
        o, _, _ = sim.step(a)
    return acts


def summary(eps):
    by = {}
    for e in eps:
        by.setdefault(e["kind"], []).append(e)
    f = lambda xs: " ".join(f"{x:6.3f}" for x in xs)
    print("\n== free_space (FetchReach, 5 steps): per-step displacement along a / (0.05 a) [contact?]")
    for e in by["free_space"]:
        a = np.array(e["actions"][0]); i = int(np.argmax(np.abs(a)))
        g = np.array(e["grip"]); r = np.diff(g[:, i]) / (0.05 * a[i])
        print(f"  {e['name']:16s} {f(r)}   contact={any(e['robot_contact'])}")
    print("   spec: step 1 0.59-0.61, steps 3-5 0.62-0.66")
    print("\n== impulse (FetchReach, 1 step at a then 4 x 0): per-step displacement / (0.05 a)")
    for e in by["impulse"]:
        a = np.array(e["actions"][0]); i = int(np.argmax(np.abs(a)))
        g = np.array(e["grip"]); r = np.diff(g[:, i]) / (0.05 * a[i])
        print(f"  {e['name']:16s} {f(r)}")
    print("   spec: second step 0.055-0.073, third ~ -0.01")
    print("\n== table_press (FetchPush, 6 steps a_z=-s): robot-table normal force / s (kN) per step (step 1 includes the reset pre-load); grip z travel")
    for e in by["table_press"]:
        s = -e["actions"][0][2]; fn = np.array(e["robot_table_normal"])
        g = np.array(e["grip"])
        print(f"  {e['name']:16s} F/s: {' '.join(f'{x/s/1000:6.2f}' for x in fn)}  (step-0 zero-action baseline not subtracted) "
              f"dz {1000*(g[-1,2]-g[0,2]):+.2f} mm")
    print("   spec: 54.6 kN per unit action")
    print("\n== table_slide (FetchPush, a=(0.5,0,a_z,0), 5 steps): x travel (mm), mean normal force (kN)")
    for e in by["table_slide"]:
        g = np.array(e["grip"])
        print(f"  {e['name']:16s} x {1000*(g[-1,0]-g[0,0]):6.1f} mm  z {1000*(g[-1,2]-g[0,2]):+6.2f} mm  "
              f"F {np.mean(e['robot_table_normal'])/1000:6.2f} kN")
    print("   spec: 80 / 45 / 31 / 22 mm for a_z = 0 / -0.25 / -0.5 / -1")
    print(f"\n== cube_push (FetchPush, cube centre at grip + ({CUBE_DX}, 0), 6 steps a_x = s): cube travel (mm)")
    for e in by["cube_push"]:
        o = np.array(e["object_pos"]); g = np.array(e["grip"])
        print(f"  {e['name']:16s} cube {1000*np.linalg.norm(o[-1,:2]-o[0,:2]):6.1f} mm  grip x {1000*(g[-1,0]-g[0,0]):6.1f} mm")
    print("   spec: 195 / 91 / 33 mm for s = 1 / 0.5 / 0.2")
    rr = by["random_reach"]
    steps = np.concatenate([np.linalg.norm(np.diff(np.array(e["grip"]), axis=0), axis=1) for e in rr])
    print(f"\n== random_reach: {len(rr)} episodes x 50 steps; mean |step| {1000*steps.mean():.2f} mm; "
          f"share of steps with robot contact {np.mean([c for e in rr for c in e['robot_contact']]):.3f}")
    print("\n== puck_strike (FetchSlide, SlideController's strike): launch speed (m/s), travel (mm)")
    for e in by["puck_strike"]:
        o = np.array(e["object_pos"])
        v = np.linalg.norm(np.diff(o[:, :2], axis=0), axis=1).max() / 0.04
        print(f"  {e['name']:18s} launch {v:5.2f}  travel {1000 * np.linalg.norm(o[-1, :2] - o[0, :2]):6.1f}  "
              f"z drop {1000 * (o[0, 2] - o[-1, 2]):5.1f} mm")
    rp = by["random_push"]
    moved = np.array([np.linalg.norm(np.array(e["object_pos"][-1]) - np.array(e["object_pos"][0])) for e in rp])
    print(f"\n== random_push: {len(rp)} episodes; object moved > 1 cm: {np.mean(moved > 0.01):.3f}, "
          f"> 5 cm: {np.mean(moved > 0.05):.3f}   (spec 0.165 / 0.105)")


def check():
    """(a) plain env.reset + manual substep stepping vs env.reset + env.step (expected bit-identical);
    (b) the override reset re-applying MuJoCo's own sampled object/goal (it zeroes the object's
    tiny post-warm-up qvel, so not bit-identical) vs env.step."""
    res = {}
    for task in ("FetchReach-v4", "FetchPush-v4", "FetchPickAndPlace-v4"):
        ref = gym.make(task)
        sim = Sim(task)
        acts = np.round(np.random.default_rng(5).uniform(-1, 1, size=(5, 50, 4)), 4)
        for mode in ("plain", "override"):
            mx = 0.0
            for e in range(5):
                o1, _ = ref.reset(seed=e)
                o2, _ = sim.env.reset(seed=e)
                if mode == "override":
                    goal = sim.env.goal.copy(); obj = sim.sampled_object() if sim.has_object else None
                    o2 = sim.reset(e, goal, obj)
                mx = max(mx, np.abs(o1["observation"] - o2["observation"]).max())
                for a in acts[e]:
                    o1, *_ = ref.step(a); o2, _, _ = sim.step(a)
                    mx = max(mx, np.abs(o1["observation"] - o2["observation"]).max())
            res[(task, mode)] = mx
    print("check: max |obs(env.step) - obs(ours)| over 5 x 50 random steps:")
    for (task, mode), mx in res.items():
        print(f"  {task:22s} {mode:8s} {mx:g}")
    return max(v for (t, m), v in res.items() if m == "plain"), max(v for (t, m), v in res.items() if m == "override")


def scan_cube():
    g0 = initial_grip("FetchPush-v4")
    print("cube dx (m) | travel at a=1 / 0.5 / 0.2 (mm)  [spec 195 / 91 / 33]")
    for dx in np.arange(0.040, 0.0801, 0.0025):
        tr = []
        for s in (1.0, 0.5, 0.2):
            e = run_episode("scan", "cube_push", "FetchPush-v4", 0, [[s, 0, 0, 0]] * 6, obj=[g0[0] + dx, g0[1]])
            o = np.array(e["object_pos"]); tr.append(1000 * np.linalg.norm(o[-1, :2] - o[0, :2]))
        print(f"  {dx:.4f} | {tr[0]:6.1f} {tr[1]:6.1f} {tr[2]:6.1f}")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    ap.add_argument("--out", default=os.path.join(root, "actor/tests/fixtures/weld_mujoco.json"))
    ap.add_argument("--check", action="store_true", help="only verify manual stepping == env.step")
    ap.add_argument("--scan-cube", action="store_true", help="only scan the cube placement")
    args = ap.parse_args()
    if args.check:
        sys.exit(0 if check()[0] == 0 else 1)
    if args.scan_cube:
        scan_cube(); return
    if mujoco.__version__ != "3.11.0":
        print(f"warning: mujoco {mujoco.__version__}, the fixture is defined for 3.11.0", file=sys.stderr)
    exact, over = check()
    eps = scenarios()
    g0 = initial_grip("FetchPush-v4")
    doc = {
        "generated_by": "python3 bench/weld_reference.py",
        "date": datetime.date.today().isoformat(),
        "mujoco": mujoco.__version__,
        "gymnasium_robotics": gymnasium_robotics.__version__,
        "notes": (
            "Reset: env.reset(seed); goal/object overrides rounded to 1e-6 before use and stored as applied; if object given, object free-joint qpos x,y := object (z, quat kept, qvel zeroed); "
            "env.goal := goal; mj_forward; obs re-read. Actions rounded to 4 decimals, stored as applied. "
            "Steps taken as clip, _set_action, 20 x mj_step, _step_callback, _get_obs "
            f"(max |obs difference| to env.step: {exact:g} with plain reset, {over:.2g} with the override reset, which zeroes "
            "the object's ~1e-6 m/s post-warm-up qvel). grip = obs[0:3], object_pos = obs[3:6], T+1 entries "
            "(after reset, then after each step), rounded to 1e-6 m. robot_table_normal[t] = mean over the 20 substeps "
            "of the summed mj_contactForce normal (N, rounded 1e-3) over contacts robot geom (body robot0:*) - table geom. "
            "robot_contact[t] = any robot geom in MuJoCo's contact list (dist < margin) during step t, the permanent "
            "base_link-floor contacts excluded. Kinds: free_space/impulse (Reach seed 0, sampled goal); table_press / "
            f"table_slide (Push seed 0, object at initial grip + (0, {FAR_OBJECT_DY})); cube_push (Push seed 0, cube centre at "
            f"initial grip xy + ({CUBE_DX}, 0) = [{g0[0] + CUBE_DX:.6f}, {g0[1]:.6f}], i.e. cube face "
            f"{1000 * (CUBE_DX - 0.025):.1f} mm ahead of the grip site); random_reach (seeds 0..19, "
            "actions round(default_rng(1).uniform(-1,1,(20,50,4)),4)); random_push (seeds 0..199, object/goal as sampled "
            "by MuJoCo's reset, actions round(default_rng(0).uniform(-1,1,(200,50,4)),4)); puck_strike (FetchSlide seeds "
            f"{PUCK_STRIKE_SEEDS.start}..{PUCK_STRIKE_SEEDS.stop - 1} at strike speeds {PUCK_STRIKE_SPEEDS}, puck/goal as sampled, "
            "the actions of bench/mujoco_scripted.py's SlideController on MuJoCo)."
        ),
        "episodes": eps,
    }
    os.makedirs(os.path.dirname(args.out), exist_ok=True)
    with open(args.out, "w") as fh:
        fh.write("{\n")
        for k, v in doc.items():
            if k != "episodes":
                fh.write(f" {json.dumps(k)}: {json.dumps(v)},\n")
        fh.write(' "episodes": [\n')
        fh.write(",\n".join("  " + json.dumps(e, separators=(",", ":")) for e in eps))
        fh.write("\n ]\n}\n")
    print(f"wrote {args.out}: {len(eps)} episodes, {os.path.getsize(args.out) / 1e6:.2f} MB")
    summary(eps)


if __name__ == "__main__":
    main()
