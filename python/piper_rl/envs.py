"""The Gymnasium classes over the native environments (``piper_rl._native``)."""

from __future__ import annotations

import numpy as np
import gymnasium
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from . import _native

_SEED_BOUND = 2**63


def _spaces(core):
    obs = spaces.Dict(
        {
            "observation": spaces.Box(-np.inf, np.inf, shape=(core.obs_dim,), dtype=np.float64),
            "achieved_goal": spaces.Box(-np.inf, np.inf, shape=(3,), dtype=np.float64),
            "desired_goal": spaces.Box(-np.inf, np.inf, shape=(3,), dtype=np.float64),
        }
    )
    act = spaces.Box(-1.0, 1.0, shape=(core.action_dim,), dtype=np.float32)
    return obs, act


def _episode_seed(rng: np.random.Generator) -> int:
    return int(rng.integers(0, _SEED_BOUND))


def _obs_dict(o, ag, dg):
    return {"observation": o, "achieved_goal": ag, "desired_goal": dg}


def _compute_reward(achieved_goal, desired_goal, reward_type, distance_threshold):
    """The reward of goal pairs: arrays (..., 3) give an array (...,); a pair gives a float."""
    ag = np.asarray(achieved_goal, dtype=np.float64)
    dg = np.asarray(desired_goal, dtype=np.float64)
    if ag.shape != dg.shape or ag.shape[-1:] != (3,):
        raise ValueError(f"compute_reward: shapes {ag.shape} and {dg.shape} are not (..., 3) alike")
    r = _native.compute_reward(
        np.ascontiguousarray(ag.reshape(-1, 3)), np.ascontiguousarray(dg.reshape(-1, 3)),
        reward_type, distance_threshold)
    return r.reshape(ag.shape[:-1]) if ag.ndim > 1 else float(r[0])


def _reset_overrides(options):
    options = dict(options or {})
    goal, obj = options.pop("goal", None), options.pop("object", None)
    if options:
        raise ValueError(f"reset options: unknown keys {sorted(options)} (known: goal, object)")
    goal = None if goal is None else [float(x) for x in goal]
    obj = None if obj is None else [float(x) for x in obj]
    return goal, obj


class PiperFetchEnv(gymnasium.Env):
    """One Fetch task (a Gymnasium-Robotics ``GoalEnv``-style environment).

    Args:
        task: ``FetchReach-v4``, ``FetchPush-v4``, ``FetchSlide-v4``,
            ``FetchPickAndPlace-v4`` or a ``…Dense-v4`` variant.
        reward: ``"sparse"`` or ``"dense"`` to override the id's.
        control: ``"cartesian"`` (Gymnasium's action meaning) or ``"torque"``.
        preset: ``"gymnasium"`` (2 kg block, mu 1) or ``"paper"`` (0.1 kg, mu 0.5).
        annotate: put the step's dynamics into ``info["annotation"]``.
    """

    metadata = {"render_modes": [], "render_fps": 25}

    def __init__(self, task="FetchReach-v4", reward=None, control="cartesian",
                 preset="gymnasium", annotate=True, render_mode=None):
        if render_mode is not None:
            raise ValueError("piper_rl environments do not render (use `piper view` on a recording)")
        self.annotate = bool(annotate)
        # Without annotate the native steps skip computing it (same trajectory).
        self._core = _native.Env(task, reward, control, preset, self.annotate)
        self.task = self._core.task
        self.reward_type = self._core.reward_type
        self.distance_threshold = self._core.distance_threshold
        self.observation_space, self.action_space = _spaces(self._core)
        self.dt = self._core.dt

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        episode = seed if seed is not None else _episode_seed(self.np_random)
        goal, obj = _reset_overrides(options)
        o, ag, dg = self._core.reset(int(episode), goal, obj)
        return _obs_dict(o, ag, dg), {}

    def step(self, action):
        a = np.asarray(action, dtype=np.float64)
        if a.shape != self.action_space.shape:
            raise ValueError(f"action: expected shape {self.action_space.shape}, got {a.shape}")
        o, ag, dg, reward, terminated, truncated, success = self._core.step(np.ascontiguousarray(a))
        info = {"is_success": np.float32(success)}
        if self.annotate:
            info["annotation"] = self._core.annotation()
        return _obs_dict(o, ag, dg), float(reward), bool(terminated), bool(truncated), info

    def compute_reward(self, achieved_goal, desired_goal, info=None):
        """The reward of goal pairs: arrays (..., 3) give an array (...,); a pair gives a float."""
        return _compute_reward(achieved_goal, desired_goal, self.reward_type, self.distance_threshold)

    def compute_terminated(self, achieved_goal, desired_goal, info=None):
        """Fetch episodes never terminate (they end by the time limit)."""
        return False

    def compute_truncated(self, achieved_goal, desired_goal, info=None):
        """Truncation is the time limit's (``max_episode_steps``)."""
        return False


class PiperFetchVectorEnv(VectorEnv):
    """N environments of one task stepped together in Rust (threads, no GIL).

    Autoreset as Gymnasium's default (``NEXT_STEP``): the step after an
    episode ended resets that environment and returns its first observation
    with reward 0. Environment i behaves exactly as a single
    ``PiperFetchEnv`` reset with ``seed + i``.
    """

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}

    def __init__(self, task="FetchReach-v4", num_envs=1, reward=None, control="cartesian",
                 preset="gymnasium", threads=None, max_episode_steps=None, **kwargs):
        kwargs.pop("render_mode", None)
        kwargs.pop("annotate", None)
        if kwargs:
            raise ValueError(f"unknown arguments {sorted(kwargs)}")
        self._core = _native.VecEnv(task, int(num_envs), reward, control, preset, threads)
        probe = _native.Env(task, reward, control, preset)
        self.num_envs = int(num_envs)
        self.reward_type = probe.reward_type
        self.distance_threshold = probe.distance_threshold
        self.single_observation_space, self.single_action_space = _spaces(probe)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._rngs = None
        self._autoreset = np.zeros(self.num_envs, dtype=bool)

    def reset(self, *, seed=None, options=None):
        if options:
            raise ValueError("reset options are not supported by the vector environment")
        n = self.num_envs
        if seed is None:
            seeds = [None] * n
        elif isinstance(seed, int):
            seeds = [seed + i for i in range(n)]
        else:
            seeds = list(seed)
            if len(seeds) != n:
                raise ValueError(f"reset: {len(seeds)} seeds for {n} environments")
        if self._rngs is None or seed is not None:
            self._rngs = [gymnasium.utils.seeding.np_random(s)[0] for s in seeds]
        episodes = [s if s is not None else _episode_seed(r) for s, r in zip(seeds, self._rngs)]
        o, ag, dg = self._core.reset([int(e) for e in episodes])
        self._autoreset[:] = False
        return _obs_dict(o, ag, dg), {}

    def step(self, actions):
        a = np.asarray(actions, dtype=np.float64)
        if a.shape != self.action_space.shape:
            raise ValueError(f"actions: expected shape {self.action_space.shape}, got {a.shape}")
        if self._rngs is None:
            raise RuntimeError("step before reset")
        done = self._autoreset.copy()
        if done.any():
            seeds = [_episode_seed(r) if d else 0 for r, d in zip(self._rngs, done)]
            self._core.reset(seeds, done.tolist())
        o, ag, dg, reward, terminated, truncated, success = self._core.step(
            np.ascontiguousarray(a), (~done).tolist())
        self._autoreset = terminated | truncated
        info = {"is_success": success.astype(np.float32), "_is_success": np.ones(self.num_envs, dtype=bool)}
        return _obs_dict(o, ag, dg), reward, terminated, truncated, info

    def compute_reward(self, achieved_goal, desired_goal, info=None):
        """As :meth:`PiperFetchEnv.compute_reward`."""
        return _compute_reward(achieved_goal, desired_goal, self.reward_type, self.distance_threshold)


def make_vec(env_id: str, num_envs: int, **kwargs) -> PiperFetchVectorEnv:
    """The native vector environment of a registered ``piper/…`` id."""
    task = env_id.removeprefix("piper/")
    return PiperFetchVectorEnv(task=task, num_envs=num_envs, **kwargs)
