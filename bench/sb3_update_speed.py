#!/usr/bin/env python3
"""Time one gradient update of Stable-Baselines3 SAC / sb3-contrib TQC (reference for the PIPER learner).

Purpose: wall time per gradient update of the reference Python implementation, with no env
stepping at all, so it can be compared with the Rust (burn) learner's update time on the same
(possibly loaded) machine in one session.

Install (keep mujoco at 3.11.0 for the other bench scripts; torch from PyPI pulls CUDA wheels,
which are not used here, everything runs on the CPU):
  pip install -c <(printf 'mujoco==3.11.0\\ngymnasium-robotics==1.4.2\\n') torch stable-baselines3 sb3-contrib

Usage (from the repo root):
  python3 bench/sb3_update_speed.py [--configs sac64,sac256,tqc] [--threads 1]
        [--obs-dim 13] [--push-obs-dim 28] [--act-dim 4] [--updates N] [--warmup 20]
        [--repeats 5] [--fill 100000] [--no-raw] [--json]
  With --json, stdout carries only JSON lines (one per config) and the human table goes to stderr.

Configs (hyperparameters as in rl-baselines3-zoo where the zoo sets them, SB3 defaults otherwise):
  sac64   SAC, net_arch [64,64] (actor and both critics), batch 256, gamma 0.95, lr 1e-3,
          tau 0.005, ent_coef 'auto' (zoo sac.yml FetchReach-v1); input --obs-dim (default 13).
  sac256  the same with net_arch [256,256].
  tqc     TQC, net_arch [512,512,512], n_critics 2, n_quantiles 25, top_quantiles_to_drop_per_net 2,
          batch 2048, gamma 0.95, lr 1e-3, tau 0.05, ent_coef 'auto' (zoo tqc.yml FetchPush-v1);
          input --push-obs-dim (default 28). Action dim --act-dim (default 4) for all.

Observation: a flat Box observation with a plain MlpPolicy (FlattenExtractor, a no-op). The
default 13 = FetchReach 10 obs + 3 desired goal, 28 = FetchPush 25 obs + 3 desired goal, i.e.
the actor/critic input PIPER uses. SB3's MultiInputPolicy on the Dict obs would concatenate
achieved_goal too (16 for Reach, 31 for Push): pass --obs-dim 16 --push-obs-dim 31 for that; it
only changes the first layer's fan-in.

Protocol:
  * torch.set_num_threads(--threads) (default 1; also OMP/MKL env vars) before any torch work.
  * The model is built on a dummy env with those spaces (never stepped). Its plain ReplayBuffer
    (buffer_size 1e6, as the zoo) gets its first --fill transitions written directly with random
    data: obs/next_obs ~ N(0,1), actions ~ U(-1,1), rewards in {-1, 0}, dones 0. HER relabelling
    is therefore NOT part of the timing (SB3's HerReplayBuffer sampling would add to it).
  * Timed: model.train(gradient_steps=N, batch_size=B), which includes SB3's replay sampling
    (numpy fancy-index + torch.tensor copy), entropy-coefficient, critic and actor Adam steps and
    the Polyak target update, exactly as in learn(). --warmup updates first (untimed), then
    --repeats timed calls of N updates each; ms/update = elapsed / N per repeat. SB3 and raw
    repeats are interleaved (sb3, raw, sb3, raw, ...) so both see the same machine load.
  * "raw torch" (unless --no-raw): the same update written directly in torch (same nets, losses,
    three Adam optimisers, Polyak update, batch drawn with torch.randint + index from tensors
    that already hold the data), timed the same way: the floor under SB3's Python overhead.
  JSON line per config (and per impl): {"config", "impl": "sb3-<v>" | "raw-torch-<v>", "algo",
    "net_arch", "batch", "obs_dim", "act_dim", "threads", "updates_per_repeat", "ms_per_update":
    [per repeat], "mean", "median", "min", "torch", "load_before", "load_after"}
"""

import argparse
import os
import sys


def _set_thread_env(n):
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS",
                "NUMEXPR_NUM_THREADS", "VECLIB_MAXIMUM_THREADS", "BLIS_NUM_THREADS"):
        os.environ[var] = str(n)


def _pre_parse_threads(argv):
    for i, a in enumerate(argv):
        if a == "--threads" and i + 1 < len(argv):
            return argv[i + 1]
        if a.startswith("--threads="):
            return a.split("=", 1)[1]
    return "1"


_set_thread_env(_pre_parse_threads(sys.argv[1:]))

import json  # noqa: E402
import platform  # noqa: E402
import statistics  # noqa: E402
import time  # noqa: E402
import warnings  # noqa: E402

import numpy as np  # noqa: E402

CONFIGS = {
    # name: algo, net_arch, batch, input ("reach" -> --obs-dim, "push" -> --push-obs-dim), tau, updates
    "sac64": dict(algo="SAC", net_arch=[64, 64], batch=256, inp="reach", tau=0.005, updates=500),
    "sac256": dict(algo="SAC", net_arch=[256, 256], batch=256, inp="reach", tau=0.005, updates=200),
    "tqc": dict(algo="TQC", net_arch=[512, 512, 512], batch=2048, inp="push", tau=0.05, updates=10),
}
GAMMA = 0.95
LR = 1e-3
N_QUANTILES = 25
N_CRITICS = 2
TOP_DROP = 2
BUFFER_SIZE = 1_000_000


def import_stack():
    try:
        import torch
        import gymnasium
        import stable_baselines3
        import sb3_contrib
    except ImportError as e:
        sys.exit(f"missing dependency ({e}); install with: pip install torch stable-baselines3 sb3-contrib")
    return torch, gymnasium, stable_baselines3, sb3_contrib


def make_dummy_env(gymnasium, obs_dim, act_dim):
    spaces = gymnasium.spaces

    class SpacesOnly(gymnasium.Env):
        """Carries the spaces only; the benchmark never steps it."""
        observation_space = spaces.Box(-np.inf, np.inf, (obs_dim,), np.float32)
        action_space = spaces.Box(-1.0, 1.0, (act_dim,), np.float32)

        def reset(self, *, seed=None, options=None):
            super().reset(seed=seed)
            return np.zeros(obs_dim, np.float32), {}

        def step(self, action):
            return np.zeros(obs_dim, np.float32), 0.0, False, False, {}

    return SpacesOnly()


def random_data(fill, obs_dim, act_dim, seed=0):
    rng = np.random.default_rng(seed)
    return dict(
        obs=rng.standard_normal((fill, obs_dim), dtype=np.float32),
        next_obs=rng.standard_normal((fill, obs_dim), dtype=np.float32),
        act=rng.uniform(-1.0, 1.0, (fill, act_dim)).astype(np.float32),
        rew=-(rng.random(fill) < 0.8).astype(np.float32),
        done=np.zeros(fill, np.float32),
    )


def build_sb3(torch, gymnasium, cfg, obs_dim, act_dim, data, fill):
    from stable_baselines3 import SAC
    from stable_baselines3.common.logger import configure
    from sb3_contrib import TQC

    env = make_dummy_env(gymnasium, obs_dim, act_dim)
    common = dict(buffer_size=BUFFER_SIZE, batch_size=cfg["batch"], gamma=GAMMA, learning_rate=LR,
                  tau=cfg["tau"], ent_coef="auto", learning_starts=0, device="cpu", seed=0, verbose=0)
    if cfg["algo"] == "SAC":
        model = SAC("MlpPolicy", env, policy_kwargs=dict(net_arch=list(cfg["net_arch"])), **common)
    else:
        model = TQC("MlpPolicy", env, top_quantiles_to_drop_per_net=TOP_DROP,
                    policy_kwargs=dict(net_arch=list(cfg["net_arch"]), n_critics=N_CRITICS,
                                       n_quantiles=N_QUANTILES), **common)
    model.set_logger(configure(folder=None, format_strings=[]))
    rb = model.replay_buffer
    # ReplayBuffer arrays are (buffer_size, n_envs, ...); write the first `fill` rows directly.
    rb.observations[:fill, 0] = data["obs"]
    rb.next_observations[:fill, 0] = data["next_obs"]
    rb.actions[:fill, 0] = data["act"]
    rb.rewards[:fill, 0] = data["rew"]
    rb.dones[:fill, 0] = data["done"]
    rb.timeouts[:fill, 0] = 0.0
    rb.pos = fill
    rb.full = False
    return model


# ---------------------------------------------------------------- raw torch (same math as SB3)

def build_raw(torch, cfg, obs_dim, act_dim, data, fill):
    nn = torch.nn
    F = torch.nn.functional
    torch.manual_seed(0)
    algo, arch, batch, tau = cfg["algo"], cfg["net_arch"], cfg["batch"], cfg["tau"]
    n_out = N_QUANTILES if algo == "TQC" else 1

    def mlp(i, o):
        layers, d = [], i
        for h in arch:
            layers += [nn.Linear(d, h), nn.ReLU()]
            d = h
        layers.append(nn.Linear(d, o))
        return nn.Sequential(*layers)

    class Actor(nn.Module):
        def __init__(self):
            super().__init__()
            layers, d = [], obs_dim
            for h in arch:
                layers += [nn.Linear(d, h), nn.ReLU()]
                d = h
            self.latent = nn.Sequential(*layers)
            self.mu = nn.Linear(d, act_dim)
            self.log_std = nn.Linear(d, act_dim)

        def action_log_prob(self, obs):
            z = self.latent(obs)
            mean = self.mu(z)
            log_std = torch.clamp(self.log_std(z), -20.0, 2.0)
            std = log_std.exp()
            u = mean + std * torch.randn_like(mean)
            a = torch.tanh(u)
            logp = (-0.5 * ((u - mean) / std) ** 2 - log_std - 0.5 * np.log(2 * np.pi)).sum(1)
            logp = logp - torch.log(1 - a ** 2 + 1e-6).sum(1)
            return a, logp

    actor = Actor()
    critics = nn.ModuleList([mlp(obs_dim + act_dim, n_out) for _ in range(N_CRITICS)])
    targets = nn.ModuleList([mlp(obs_dim + act_dim, n_out) for _ in range(N_CRITICS)])
    targets.load_state_dict(critics.state_dict())
    targets.requires_grad_(False)
    log_alpha = torch.zeros(1, requires_grad=True)
    opt_a = torch.optim.Adam(actor.parameters(), lr=LR)
    opt_c = torch.optim.Adam(critics.parameters(), lr=LR)
    opt_e = torch.optim.Adam([log_alpha], lr=LR)
    target_entropy = -float(act_dim)
    c_params, t_params = list(critics.parameters()), list(targets.parameters())
    obs_t = torch.from_numpy(data["obs"])
    nobs_t = torch.from_numpy(data["next_obs"])
    act_t = torch.from_numpy(data["act"])
    rew_t = torch.from_numpy(data["rew"]).unsqueeze(1)
    done_t = torch.from_numpy(data["done"]).unsqueeze(1)
    if algo == "TQC":
        n_keep = N_QUANTILES * N_CRITICS - TOP_DROP * N_CRITICS
        tau_q = ((torch.arange(N_QUANTILES, dtype=torch.float32) + 0.5) / N_QUANTILES).view(1, 1, -1, 1)

    def q_all(nets, o, a):
        x = torch.cat([o, a], 1)
        return [n(x) for n in nets]

    def update():
        idx = torch.randint(0, fill, (batch,))
        o, no, a = obs_t[idx], nobs_t[idx], act_t[idx]
        r, d = rew_t[idx], done_t[idx]
        a_pi, logp = actor.action_log_prob(o)
        logp = logp.unsqueeze(1)
        alpha = log_alpha.detach().exp()
        e_loss = -(log_alpha * (logp + target_entropy).detach()).mean()
        opt_e.zero_grad()
        e_loss.backward()
        opt_e.step()
        with torch.no_grad():
            na, nlogp = actor.action_log_prob(no)
            nlogp = nlogp.unsqueeze(1)
            if algo == "SAC":
                nq = torch.cat(q_all(targets, no, na), 1).min(1, keepdim=True)[0] - alpha * nlogp
                tq = r + (1 - d) * GAMMA * nq
            else:
                nq = torch.stack(q_all(targets, no, na), 1).reshape(batch, -1)
                nq = torch.sort(nq)[0][:, :n_keep] - alpha * nlogp
                tq = (r + (1 - d) * GAMMA * nq).unsqueeze(1)
        if algo == "SAC":
            c_loss = 0.5 * sum(F.mse_loss(q, tq) for q in q_all(critics, o, a))
        else:
            cq = torch.stack(q_all(critics, o, a), 1)  # (B, n_critics, n_quantiles)
            delta = tq.unsqueeze(-2) - cq.unsqueeze(-1)
            ad = delta.abs()
            huber = torch.where(ad > 1, ad - 0.5, delta ** 2 * 0.5)
            c_loss = (torch.abs(tau_q - (delta.detach() < 0).float()) * huber).mean()
        opt_c.zero_grad()
        c_loss.backward()
        opt_c.step()
        if algo == "SAC":
            q_pi = torch.cat(q_all(critics, o, a_pi), 1).min(1, keepdim=True)[0]
        else:
            q_pi = torch.stack(q_all(critics, o, a_pi), 1).mean(2).mean(1, keepdim=True)
        a_loss = (alpha * logp - q_pi).mean()
        opt_a.zero_grad()
        a_loss.backward()
        opt_a.step()
        with torch.no_grad():
            torch._foreach_mul_(t_params, 1 - tau)
            torch._foreach_add_(t_params, c_params, alpha=tau)
        # SB3 calls .item() on the losses every step (a sync point on GPU, cheap on CPU): do the same
        return c_loss.item() + a_loss.item() + e_loss.item() + alpha.item()

    return update


def fmt_load(load):
    return " ".join(f"{x:.2f}" for x in load)


def main():
    ap = argparse.ArgumentParser(description="Time SB3 SAC/TQC gradient updates (no env stepping).")
    ap.add_argument("--configs", default="sac64,sac256,tqc",
                    help=f"comma-separated subset of {','.join(CONFIGS)} (default: %(default)s)")
    ap.add_argument("--threads", type=int, default=1, help="torch.set_num_threads (default 1)")
    ap.add_argument("--obs-dim", type=int, default=13,
                    help="input size for the SAC (FetchReach) configs (default 13 = 10 obs + 3 goal)")
    ap.add_argument("--push-obs-dim", type=int, default=28,
                    help="input size for the TQC (FetchPush) config (default 28 = 25 obs + 3 goal)")
    ap.add_argument("--act-dim", type=int, default=4)
    ap.add_argument("--updates", type=int, default=0,
                    help="updates per timed repeat (default 0 = per config: sac64 500, sac256 200, tqc 10)")
    ap.add_argument("--warmup", type=int, default=20, help="untimed updates first (default 20)")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--fill", type=int, default=100_000,
                    help="random transitions written into the replay buffer (default 100000)")
    ap.add_argument("--no-raw", action="store_true", help="skip the raw-torch reference")
    ap.add_argument("--json", action="store_true",
                    help="print one JSON line per config and impl on stdout (human table goes to stderr)")
    args = ap.parse_args()
    names = [c.strip() for c in args.configs.split(",") if c.strip()]
    bad = [c for c in names if c not in CONFIGS]
    if bad or not names:
        ap.error(f"unknown config(s) {bad}; choose from {list(CONFIGS)}")
    if min(args.threads, args.obs_dim, args.push_obs_dim, args.act_dim, args.repeats, args.fill) < 1 \
            or args.updates < 0 or args.warmup < 0:
        ap.error("sizes, --threads, --repeats and --fill must be >= 1")
    if args.fill > BUFFER_SIZE:
        ap.error(f"--fill must be <= {BUFFER_SIZE}")

    human = sys.stderr if args.json else sys.stdout

    def say(*a):
        print(*a, file=human, flush=True)

    torch, gymnasium, sb3, sb3c = import_stack()
    torch.set_num_threads(args.threads)
    warnings.filterwarnings("ignore", category=UserWarning)
    say(f"torch {torch.__version__} (threads={torch.get_num_threads()}, "
        f"interop={torch.get_num_interop_threads()})  stable-baselines3 {sb3.__version__}  "
        f"sb3-contrib {sb3c.__version__}  gymnasium {gymnasium.__version__}  numpy {np.__version__}  "
        f"python {platform.python_version()}  {platform.machine()}  cpus={os.cpu_count()}")
    say(f"flat Box obs + MlpPolicy; buffer 1e6 with {args.fill} random transitions; "
        f"warmup {args.warmup} updates, {args.repeats} repeats")

    rows = []
    for name in names:
        cfg = CONFIGS[name]
        obs_dim = args.obs_dim if cfg["inp"] == "reach" else args.push_obs_dim
        updates = args.updates or cfg["updates"]
        data = random_data(args.fill, obs_dim, args.act_dim)
        kinds = ["sb3"] + ([] if args.no_raw else ["raw"])
        load_before = list(os.getloadavg())
        model = build_sb3(torch, gymnasium, cfg, obs_dim, args.act_dim, data, args.fill)
        runners = {"sb3": lambda n: model.train(gradient_steps=n, batch_size=cfg["batch"])}
        if "raw" in kinds:
            update = build_raw(torch, cfg, obs_dim, args.act_dim, data, args.fill)
            runners["raw"] = lambda n: [update() for _ in range(n)]
        for kind in kinds:
            runners[kind](args.warmup)
        ms = {kind: [] for kind in kinds}
        for _ in range(args.repeats):  # interleaved, so both impls see the same machine load
            for kind in kinds:
                t0 = time.perf_counter()
                runners[kind](updates)
                ms[kind].append((time.perf_counter() - t0) * 1e3 / updates)
        load_after = list(os.getloadavg())
        del model, runners
        for kind in kinds:
            impl = (f"sb3-{sb3.__version__}" + (f"/sb3-contrib-{sb3c.__version__}" if cfg["algo"] == "TQC" else "")
                    if kind == "sb3" else f"raw-torch-{torch.__version__}")
            m = ms[kind]
            row = dict(config=name, impl=impl, algo=cfg["algo"], net_arch=cfg["net_arch"],
                       batch=cfg["batch"], obs_dim=obs_dim, act_dim=args.act_dim,
                       threads=torch.get_num_threads(), updates_per_repeat=updates,
                       ms_per_update=m, mean=statistics.mean(m), median=statistics.median(m),
                       min=min(m), torch=torch.__version__,
                       load_before=load_before, load_after=load_after)
            rows.append(row)
            say(f"  {name:7s} {kind:4s} " + " ".join(f"{x:8.3f}" for x in m) +
                f"  ms/update  (load1 {load_before[0]:.2f} -> {load_after[0]:.2f})")
            if args.json:
                print(json.dumps(row), flush=True)

    say(f"\nms per gradient update (torch {torch.__version__}, {torch.get_num_threads()} thread(s), "
        f"{args.repeats} repeats)")
    say(f"  {'config':7s} {'impl':5s} {'algo':4s} {'net_arch':>15s} {'batch':>5s} {'in':>3s} {'act':>3s} "
        f"{'N':>4s} {'mean':>9s} {'median':>9s} {'min':>9s}   {'load before':>16s}")
    for r in rows:
        kind = "raw" if r["impl"].startswith("raw") else "sb3"
        arch = "x".join(str(h) for h in r["net_arch"])
        say(f"  {r['config']:7s} {kind:5s} {r['algo']:4s} {arch:>15s} {r['batch']:5d} {r['obs_dim']:3d} "
            f"{r['act_dim']:3d} {r['updates_per_repeat']:4d} {r['mean']:9.3f} {r['median']:9.3f} "
            f"{r['min']:9.3f}   {fmt_load(r['load_before']):>16s}")


if __name__ == "__main__":
    main()
