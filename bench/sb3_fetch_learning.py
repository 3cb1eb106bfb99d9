#!/usr/bin/env python3
"""Train Stable-Baselines3 on Gymnasium-Robotics Fetch*-v4 (reference learning curves for PIPER).

Purpose: sample efficiency and wall time of the reference Python stack (SB3 + HER on MuJoCo
3.11.0) under one evaluation protocol, to put next to PIPER's own trainer.

Install (mujoco must stay at 3.11.0: with mujoco >= 3.12 every Fetch env fails to construct):
  pip install -c <(printf 'mujoco==3.11.0\\ngymnasium-robotics==1.4.2\\n') \\
      mujoco==3.11.0 gymnasium-robotics torch stable-baselines3 sb3-contrib

Usage (from the repo root; the machine may be shared, so nice it):
  nice -n 19 python3 bench/sb3_fetch_learning.py --algo {sac,td3,ppo} [--seed 0] [--steps N]
        [--eval-episodes 100] [--eval-every 1000] [--threads 1] [--json out.json|-] [--csv out.csv|-]
  e.g. nice -n 19 python3 bench/sb3_fetch_learning.py --algo sac --steps 6000 --eval-episodes 20
  The contact tasks: --algo {sac-contact,tqc-contact} [--env FetchPush-v4] --eval-every 20000

Hyperparameters (rl-baselines3-zoo, hyperparams/*.yml; the zoo lists FetchReach-v1, the v4 env
is the same task on the mujoco bindings):
  sac  FetchReach-v4, zoo sac.yml FetchReach-v1: MultiInputPolicy, n_timesteps 20000, buffer 1e6,
       batch 256, gamma 0.95, lr 1e-3, learning_starts 1000, ent_coef 'auto', net_arch [64,64],
       normalize: True, HerReplayBuffer(goal_selection_strategy='future', n_sampled_goal=4).
       SB3 defaults otherwise: tau 0.005, train_freq 1, gradient_steps 1, 2 critics.
  td3  FetchReach-v4. The zoo has no TD3 Fetch entry any more; its old her.yml (before SB3 1.1)
       had a commented-out TD3 FetchReach-v1: n_timesteps 25000, buffer 1e6, batch 256,
       gamma 0.95, lr 1e-3, learning_starts 1000 (no net_arch or noise listed). Used here: those,
       plus what the SAC entry has (net_arch [64,64], normalize: True, the same HER settings) and
       NormalActionNoise(sigma 0.1). SB3 defaults otherwise: tau 0.005, policy_delay 2,
       target_policy_noise 0.2, target_noise_clip 0.5, train_freq 1, gradient_steps 1.
  ppo  FetchReachDense-v4 (reward = -distance). The zoo has no PPO Fetch entry; "zoo-like" set
       used here: MultiInputPolicy, 4 envs (DummyVecEnv) x n_steps 256 (1024 per rollout),
       batch 64, n_epochs 10, gamma 0.95, gae_lambda 0.95, lr 3e-4, clip 0.2, ent_coef 0,
       net_arch pi [64,64] vf [64,64], normalize: True; n_timesteps 200000 by default.
  normalize: True is the zoo's VecNormalize(norm_obs=True, norm_reward=True, gamma=gamma) on the
  training env (--no-norm-reward turns the reward part off). --net-arch overrides net_arch.

Evaluation protocol (every --eval-every env steps, counted over all training envs):
  * --eval-episodes separate eval envs of the same id, reset with the fixed seeds 1000000 + i
    (the same goals at every evaluation, for every algo and training seed), stepped in lockstep
    with one batched deterministic model.predict per step on observations normalised with the
    training VecNormalize statistics (frozen; not updated by evaluation).
  * An episode is the env's 50 steps (TimeLimit). success = info["is_success"] at its last step;
    distance = |achieved_goal - desired_goal| at its last step, reported in mm.
  * Evaluation wall time is excluded from train_wall_s; total_wall_s includes it.
  Reported: first env step at which eval success >= 0.95 (and train_wall_s then), final success,
  final mean distance (mm), wall times. --json writes the summary with the whole curve, --csv the
  curve (one row per evaluation); '-' means stdout (the human log then goes to stderr).
"""

import argparse
import os
import sys


def _pre_parse_threads(argv):
    for i, a in enumerate(argv):
        if a == "--threads" and i + 1 < len(argv):
            return argv[i + 1]
        if a.startswith("--threads="):
            return a.split("=", 1)[1]
    return "1"


for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS",
             "NUMEXPR_NUM_THREADS", "VECLIB_MAXIMUM_THREADS", "BLIS_NUM_THREADS"):
    os.environ[_var] = _pre_parse_threads(sys.argv[1:])

import contextlib  # noqa: E402
import csv  # noqa: E402
import io  # noqa: E402
import json  # noqa: E402
import platform  # noqa: E402
import time  # noqa: E402
import warnings  # noqa: E402

import numpy as np  # noqa: E402

REQUIRED_MUJOCO = "3.11.0"
EVAL_SEED_BASE = 1_000_000
SUCCESS_THRESHOLD = 0.95

HER_KWARGS = dict(goal_selection_strategy="future", n_sampled_goal=4)
ALGOS = {
    "sac": dict(env_id="FetchReach-v4", steps=20_000, n_envs=1, net_arch=[64, 64],
                kwargs=dict(buffer_size=1_000_000, batch_size=256, gamma=0.95, learning_rate=1e-3,
                            learning_starts=1000, ent_coef="auto")),
    "td3": dict(env_id="FetchReach-v4", steps=25_000, n_envs=1, net_arch=[64, 64], noise_sigma=0.1,
                kwargs=dict(buffer_size=1_000_000, batch_size=256, gamma=0.95, learning_rate=1e-3,
                            learning_starts=1000)),
    # The contact tasks at the sizes of PIPER's `reduced` presets (deploy/presets/slide.toml
    # sac-reduced, tqc-reduced; without what SB3 lacks: epsilon-random actions, TD-target clipping,
    # energy-based episode prioritisation, the goal-error input): FetchSlide-v4 unless --env.
    "sac-contact": dict(env_id="FetchSlide-v4", steps=500_000, n_envs=1, net_arch=[256, 256],
                        kwargs=dict(buffer_size=1_000_000, batch_size=256, gamma=0.98, learning_rate=1e-3,
                                    learning_starts=1000, ent_coef="auto", tau=0.01)),
    "tqc-contact": dict(env_id="FetchSlide-v4", steps=500_000, n_envs=1, net_arch=[256, 256],
                        kwargs=dict(buffer_size=1_000_000, batch_size=512, gamma=0.95, learning_rate=1e-3,
                                    learning_starts=1000, ent_coef="auto", tau=0.05, train_freq=2,
                                    top_quantiles_to_drop_per_net=2)),
    "ppo": dict(env_id="FetchReachDense-v4", steps=200_000, n_envs=4, net_arch=[64, 64],
                kwargs=dict(n_steps=256, batch_size=64, n_epochs=10, gamma=0.95, gae_lambda=0.95,
                            learning_rate=3e-4, clip_range=0.2, ent_coef=0.0)),
}


def import_stack():
    try:
        import mujoco
        import gymnasium
        import torch
        import stable_baselines3
        with warnings.catch_warnings(), contextlib.redirect_stderr(io.StringIO()):
            warnings.simplefilter("ignore")
            import gymnasium_robotics  # prints an irrelevant Adroit reward-change notice on import
    except ImportError as e:
        sys.exit(f"missing dependency ({e}); install with: pip install mujoco=={REQUIRED_MUJOCO} "
                 f"gymnasium-robotics torch stable-baselines3 sb3-contrib")
    if hasattr(gymnasium, "register_envs"):
        gymnasium.register_envs(gymnasium_robotics)
    return mujoco, gymnasium, torch, stable_baselines3, gymnasium_robotics


def pkg_version(name, module=None):
    try:
        from importlib.metadata import version
        return version(name)
    except Exception:
        return getattr(module, "__version__", "?")


class Evaluator:
    """N envs stepped in lockstep with one batched deterministic predict per step."""

    def __init__(self, gymnasium, env_id, n):
        self.envs = [gymnasium.make(env_id) for _ in range(n)]

    def run(self, model, vecnorm):
        n = len(self.envs)
        obs = [env.reset(seed=EVAL_SEED_BASE + i)[0] for i, env in enumerate(self.envs)]
        active = np.ones(n, bool)
        success = np.zeros(n)
        dist = np.zeros(n)
        while active.any():
            idx = np.flatnonzero(active)
            batch = {k: np.stack([obs[i][k] for i in idx]) for k in obs[idx[0]]}
            if vecnorm is not None:
                batch = vecnorm.normalize_obs(batch)
            actions, _ = model.predict(batch, deterministic=True)
            for j, i in enumerate(idx):
                o, _, terminated, truncated, info = self.envs[i].step(actions[j])
                obs[i] = o
                if terminated or truncated:
                    active[i] = False
                    success[i] = float(info.get("is_success", 0.0))
                    dist[i] = float(np.linalg.norm(o["achieved_goal"] - o["desired_goal"]))
        return float(success.mean()), float(dist.mean() * 1000.0)

    def close(self):
        for env in self.envs:
            env.close()


def main():
    ap = argparse.ArgumentParser(description="Train SB3 (HER) on Gymnasium-Robotics Fetch*-v4.")
    ap.add_argument("--algo", required=True, choices=sorted(ALGOS))
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--steps", type=int, default=0,
                    help="env steps (default 0 = zoo budget: sac 20000, td3 25000, ppo 200000; "
                         "sac-contact, tqc-contact 500000)")
    ap.add_argument("--eval-episodes", type=int, default=100)
    ap.add_argument("--eval-every", type=int, default=1000, help="env steps between evaluations")
    ap.add_argument("--threads", type=int, default=1, help="torch.set_num_threads (default 1)")
    ap.add_argument("--net-arch", default="", help="override hidden sizes, e.g. 256,256")
    ap.add_argument("--env", default="", help="override the env id, e.g. FetchPush-v4 (sac-contact, tqc-contact)")
    ap.add_argument("--no-norm-reward", action="store_true",
                    help="VecNormalize observations only (the zoo normalises rewards too)")
    ap.add_argument("--json", metavar="PATH", help="write the summary (with the curve) as JSON; '-' = stdout")
    ap.add_argument("--csv", metavar="PATH", help="write the eval curve as CSV; '-' = stdout")
    args = ap.parse_args()
    if args.eval_episodes < 1 or args.eval_every < 1 or args.threads < 1 or args.steps < 0:
        ap.error("--eval-episodes, --eval-every and --threads must be >= 1, --steps >= 0")
    if args.json == "-" and args.csv == "-":
        ap.error("only one of --json and --csv can go to stdout")

    human = sys.stderr if "-" in (args.json, args.csv) else sys.stdout

    def say(*a):
        print(*a, file=human, flush=True)

    mujoco, gymnasium, torch, sb3, gr = import_stack()
    from stable_baselines3 import PPO, SAC, TD3, HerReplayBuffer
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.monitor import Monitor
    from stable_baselines3.common.noise import NormalActionNoise
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    torch.set_num_threads(args.threads)
    spec = ALGOS[args.algo]
    env_id = args.env or spec["env_id"]
    steps = args.steps or spec["steps"]
    net_arch = [int(x) for x in args.net_arch.split(",")] if args.net_arch else list(spec["net_arch"])
    kwargs = dict(spec["kwargs"])
    gamma = kwargs["gamma"]
    versions = dict(python=platform.python_version(), torch=torch.__version__,
                    stable_baselines3=sb3.__version__, sb3_contrib=pkg_version("sb3-contrib"),
                    gymnasium=gymnasium.__version__, gymnasium_robotics=pkg_version("gymnasium-robotics", gr),
                    mujoco=mujoco.__version__, numpy=np.__version__)
    say("  ".join(f"{k} {v}" for k, v in versions.items()) +
        f"  threads={torch.get_num_threads()}  cpus={os.cpu_count()}")
    if mujoco.__version__ != REQUIRED_MUJOCO:
        say(f"WARNING: mujoco {mujoco.__version__} != {REQUIRED_MUJOCO} (Fetch fails with >= 3.12)")

    def make_env():
        return Monitor(gymnasium.make(env_id))

    venv = DummyVecEnv([make_env for _ in range(spec["n_envs"])])
    venv = VecNormalize(venv, norm_obs=True, norm_reward=not args.no_norm_reward, gamma=gamma)
    common = dict(policy_kwargs=dict(net_arch=net_arch), seed=args.seed, device="cpu", verbose=0)
    if args.algo in ("sac", "sac-contact"):
        model = SAC("MultiInputPolicy", venv, replay_buffer_class=HerReplayBuffer,
                    replay_buffer_kwargs=dict(HER_KWARGS), **kwargs, **common)
    elif args.algo == "tqc-contact":
        from sb3_contrib import TQC
        model = TQC("MultiInputPolicy", venv, replay_buffer_class=HerReplayBuffer,
                    replay_buffer_kwargs=dict(HER_KWARGS), **kwargs, **common)
    elif args.algo == "td3":
        n_act = venv.action_space.shape[0]
        kwargs["action_noise"] = NormalActionNoise(np.zeros(n_act), spec["noise_sigma"] * np.ones(n_act))
        model = TD3("MultiInputPolicy", venv, replay_buffer_class=HerReplayBuffer,
                    replay_buffer_kwargs=dict(HER_KWARGS), **kwargs, **common)
    else:
        common["policy_kwargs"] = dict(net_arch=dict(pi=net_arch, vf=list(net_arch)))
        model = PPO("MultiInputPolicy", venv, **kwargs, **common)

    shown = {k: (v if not hasattr(v, "__call__") and not isinstance(v, NormalActionNoise) else repr(v))
             for k, v in kwargs.items()}
    if args.algo == "td3":
        shown["action_noise"] = f"NormalActionNoise(sigma={spec['noise_sigma']})"
    config = dict(algo=args.algo, env_id=env_id, seed=args.seed, steps=steps, n_envs=spec["n_envs"],
                  net_arch=net_arch, her=(HER_KWARGS if args.algo != "ppo" else None),
                  vecnormalize=dict(norm_obs=True, norm_reward=not args.no_norm_reward, gamma=gamma),
                  hyperparams=shown, eval_episodes=args.eval_episodes, eval_every=args.eval_every,
                  threads=torch.get_num_threads())
    say(f"{args.algo.upper()} on {env_id}: {steps} steps, net_arch {net_arch}, {json.dumps(shown)}"
        + (f", HER {HER_KWARGS}" if args.algo != "ppo" else "")
        + f"; eval {args.eval_episodes} det. episodes every {args.eval_every} steps")

    evaluator = Evaluator(gymnasium, env_id, args.eval_episodes)
    curve = []
    t_start = time.perf_counter()
    eval_time = [0.0]

    class EvalCallback(BaseCallback):
        def __init__(self):
            super().__init__()
            self.next_eval = args.eval_every

        def _on_step(self):
            if self.num_timesteps >= self.next_eval:
                t0 = time.perf_counter()
                succ, dist_mm = evaluator.run(self.model, venv)
                dt = time.perf_counter() - t0
                eval_time[0] += dt
                train_wall = t0 - t_start - (eval_time[0] - dt)
                curve.append(dict(step=int(self.num_timesteps), success=succ, distance_mm=dist_mm,
                                  train_wall_s=train_wall, eval_wall_s=dt, load1=os.getloadavg()[0]))
                say(f"  step {self.num_timesteps:7d}  success {succ:6.3f}  dist {dist_mm:7.1f} mm  "
                    f"train {train_wall:7.1f} s  eval {dt:5.2f} s  load1 {os.getloadavg()[0]:.2f}")
                while self.next_eval <= self.num_timesteps:
                    self.next_eval += args.eval_every
            return True

    load_before = list(os.getloadavg())
    model.learn(total_timesteps=steps, callback=EvalCallback())
    total_wall = time.perf_counter() - t_start
    load_after = list(os.getloadavg())
    evaluator.close()

    first = next((c for c in curve if c["success"] >= SUCCESS_THRESHOLD), None)
    last = curve[-1] if curve else None
    summary = dict(
        config=config, versions=versions,
        steps_to_95=(first["step"] if first else None),
        train_wall_s_to_95=(first["train_wall_s"] if first else None),
        final_success=(last["success"] if last else None),
        final_distance_mm=(last["distance_mm"] if last else None),
        env_steps_done=int(model.num_timesteps),
        train_wall_s=total_wall - eval_time[0], eval_wall_s=eval_time[0], total_wall_s=total_wall,
        load_before=load_before, load_after=load_after, curve=curve)

    say(f"\n{args.algo.upper()} {env_id} seed {args.seed}: "
        f"first success >= {SUCCESS_THRESHOLD:.0%} at "
        + (f"{first['step']} env steps (train {first['train_wall_s']:.1f} s)" if first else "never")
        + (f"; final success {last['success']:.3f}, final distance {last['distance_mm']:.1f} mm" if last else "")
        + f"; {model.num_timesteps} env steps, train {summary['train_wall_s']:.1f} s + eval "
        f"{eval_time[0]:.1f} s = {total_wall:.1f} s; load {' '.join(f'{x:.2f}' for x in load_before)}"
        f" -> {' '.join(f'{x:.2f}' for x in load_after)}")

    if args.json:
        text = json.dumps(summary, indent=None if args.json == "-" else 1)
        if args.json == "-":
            print(text, flush=True)
        else:
            with open(args.json, "w") as f:
                f.write(text + "\n")
    if args.csv:
        fields = ["algo", "env_id", "seed", "step", "success", "distance_mm", "train_wall_s",
                  "eval_wall_s", "load1"]
        f = sys.stdout if args.csv == "-" else open(args.csv, "w", newline="")
        w = csv.DictWriter(f, fieldnames=fields)
        w.writeheader()
        for c in curve:
            w.writerow(dict(algo=args.algo, env_id=env_id, seed=args.seed, **c))
        if f is not sys.stdout:
            f.close()


if __name__ == "__main__":
    main()
