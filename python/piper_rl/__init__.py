"""PIPER's Fetch manipulation tasks (rapier3d, written in Rust) as Gymnasium environments.

Importing the package registers, for each task, ``piper/<Task>-v4`` and its
dense-reward variant ``piper/<Task>Dense-v4``::

    import gymnasium as gym
    import piper_rl  # noqa: F401  (registers the environments)

    env = gym.make("piper/FetchPush-v4")                     # Gymnasium's physics
    env = gym.make("piper/FetchPush-v4", preset="paper")     # 0.1 kg block, mu 0.5
    env = gym.make("piper/FetchReach-v4", control="torque")  # joint torques
    vec = piper_rl.make_vec("piper/FetchPush-v4", num_envs=8)  # N envs stepped in Rust

Observations are Gymnasium-Robotics' Dict (``observation``,
``achieved_goal``, ``desired_goal``, float64), actions Box(-1, 1, float32);
``compute_reward`` works on batches (what HER calls). Each step's ``info``
has ``is_success`` and, unless ``annotate=False``, ``annotation``: the
dynamics of the step as NumPy arrays (``M``, ``b``, ``A``, ``c``, ``tau``,
``qdd_obs``, ``q``, ``qd``, ``grip_jacobian``, ``free_dofs``).
"""

import gymnasium

from ._native import compute_reward as _native_compute_reward  # noqa: F401
from .envs import PiperFetchEnv, PiperFetchVectorEnv, make_vec

__all__ = ["PiperFetchEnv", "PiperFetchVectorEnv", "make_vec", "TASKS", "ENV_IDS"]

#: The four tasks.
TASKS = ("FetchReach", "FetchPush", "FetchSlide", "FetchPickAndPlace")

#: Every registered id.
ENV_IDS = tuple(f"piper/{t}{r}-v4" for t in TASKS for r in ("", "Dense"))


def _register():
    for env_id in ENV_IDS:
        if env_id in gymnasium.registry:
            continue
        gymnasium.register(
            id=env_id,
            entry_point="piper_rl.envs:PiperFetchEnv",
            vector_entry_point="piper_rl.envs:PiperFetchVectorEnv",
            kwargs={"task": env_id.removeprefix("piper/")},
            max_episode_steps=50,
        )


_register()
