"""The piper_rl Gymnasium environments: API conformance, equality with `piper env`,
batched rewards, the vector environment, and errors on bad input."""

import json
import os
import pathlib
import subprocess

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import piper_rl
from piper_rl import PiperFetchEnv, PiperFetchVectorEnv

REPO = pathlib.Path(__file__).resolve().parents[2]
PIPER = pathlib.Path(os.environ.get("PIPER_BIN", REPO / "target" / "release" / "piper"))


@pytest.mark.parametrize("env_id", piper_rl.ENV_IDS)
def test_every_registered_env_passes_gymnasiums_checker(env_id):
    env = gym.make(env_id)
    check_env(env.unwrapped, skip_render_check=True)
    assert env.spec.max_episode_steps == 50
    obs, _ = env.reset(seed=0)
    assert set(obs) == {"observation", "achieved_goal", "desired_goal"}
    assert env.observation_space["observation"].shape == obs["observation"].shape


def test_options_select_the_variant():
    torque = gym.make("piper/FetchReach-v4", control="torque")
    assert torque.action_space.shape[0] > 4
    paper = gym.make("piper/FetchPush-v4", preset="paper")
    paper.reset(seed=1)
    dense = gym.make("piper/FetchReach-v4", reward="dense")
    dense.reset(seed=1)
    _, r, *_ = dense.step(np.zeros(4, dtype=np.float32))
    assert r < 0 and r != -1.0
    with pytest.raises(ValueError, match="preset"):
        gym.make("piper/FetchPush-v4", preset="moon")


class PiperEnvServer:
    """`piper env` over its JSON-lines pipe (the reference for bit equality)."""

    def __init__(self, task):
        assert PIPER.exists(), f"{PIPER} is missing: build it with `cargo build --release --bin piper` or set PIPER_BIN"
        self.p = subprocess.Popen([str(PIPER), "env", "--task", task], stdin=subprocess.PIPE,
                                  stdout=subprocess.PIPE, text=True)

    def ask(self, req):
        self.p.stdin.write(json.dumps(req) + "\n")
        self.p.stdin.flush()
        reply = json.loads(self.p.stdout.readline())
        assert "error" not in reply, reply
        return reply

    def close(self):
        self.p.stdin.write('{"cmd":"close"}\n')
        self.p.stdin.close()
        self.p.wait(timeout=10)


@pytest.mark.parametrize("task", ["FetchReach-v4", "FetchPush-v4", "FetchPickAndPlace-v4"])
def test_observations_equal_piper_env_bit_for_bit(task):
    env = PiperFetchEnv(task)
    server = PiperEnvServer(task)
    rng = np.random.default_rng(5)
    try:
        for seed in (0, 42):
            obs, _ = env.reset(seed=seed)
            ref = server.ask({"cmd": "reset", "seed": seed})
            for key in obs:
                np.testing.assert_array_equal(obs[key], np.array(ref[key]), err_msg=key)
            for _ in range(50):
                a = rng.uniform(-1, 1, 4)
                obs, r, term, trunc, info = env.step(a)
                ref = server.ask({"cmd": "step", "action": a.tolist()})
                for key in obs:
                    np.testing.assert_array_equal(obs[key], np.array(ref[key]), err_msg=key)
                assert (r, term, trunc) == (ref["reward"], ref["terminated"], ref["truncated"])
                assert info["is_success"] == ref["info"]["is_success"]
    finally:
        server.close()


@pytest.mark.parametrize("task", ["FetchPush-v4", "FetchReachDense-v4"])
def test_batched_compute_reward_equals_the_step_rewards(task):
    env = PiperFetchEnv(task, annotate=False)
    rng = np.random.default_rng(0)
    ag, dg, rewards = [], [], []
    seed = 0
    while len(rewards) < 1024:
        env.reset(seed=seed)
        seed += 1
        for _ in range(50):
            obs, r, *_ = env.step(rng.uniform(-1, 1, 4))
            ag.append(obs["achieved_goal"])
            dg.append(obs["desired_goal"])
            rewards.append(r)
    ag, dg, rewards = np.array(ag[:1024]), np.array(dg[:1024]), np.array(rewards[:1024])
    batch = env.compute_reward(ag, dg, {})
    assert batch.shape == (1024,)
    np.testing.assert_array_equal(batch.astype(np.float64), rewards)
    assert np.array_equal(np.signbit(batch), np.signbit(rewards)), "sparse success is -0.0, as in Gymnasium"
    assert env.compute_reward(ag[0], dg[0], {}) == rewards[0]
    assert env.compute_reward(ag.reshape(32, 32, 3), dg.reshape(32, 32, 3), {}).shape == (32, 32)
    if task == "FetchPush-v4":
        assert set(np.unique(batch)) <= {-1.0, 0.0}


def test_the_vector_env_gives_the_trajectories_of_single_envs():
    n, seed, steps = 4, 7, 120  # past two episode ends: autoresets
    vec = PiperFetchVectorEnv("FetchPush-v4", num_envs=n)
    singles = [PiperFetchEnv("FetchPush-v4", annotate=False) for _ in range(n)]
    vobs, _ = vec.reset(seed=seed)
    sobs = [e.reset(seed=seed + i)[0] for i, e in enumerate(singles)]
    rng = np.random.default_rng(1)
    ended = [False] * n
    for t in range(steps):
        actions = rng.uniform(-1, 1, (n, 4))
        vobs, vr, vterm, vtrunc, vinfo = vec.step(actions)
        for i, e in enumerate(singles):
            if ended[i]:
                o, _ = e.reset()
                r, term, trunc = 0.0, False, False
            else:
                o, r, term, trunc, _ = e.step(actions[i])
            ended[i] = term or trunc
            for key in o:
                np.testing.assert_array_equal(vobs[key][i], o[key], err_msg=f"{key} env {i} step {t}")
            assert (vr[i], vterm[i], vtrunc[i]) == (r, term, trunc), f"env {i} step {t}"
    assert vinfo["is_success"].shape == (n,)


def test_bad_actions_raise_and_the_env_stays_usable():
    env = gym.make("piper/FetchPush-v4")
    env.reset(seed=0)
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros(3))
    with pytest.raises(ValueError, match="action"):
        env.step(np.array([0.0, np.nan, 0.0, 0.0]))
    with pytest.raises(ValueError, match="unknown task"):
        PiperFetchEnv("FetchFly-v4")
    obs, r, *_ = env.step(np.zeros(4))
    assert np.all(np.isfinite(obs["observation"]))
    vec = PiperFetchVectorEnv("FetchReach-v4", num_envs=2)
    vec.reset(seed=0)
    with pytest.raises(ValueError, match="shape"):
        vec.step(np.zeros((3, 4)))
    with pytest.raises(ValueError, match="inf"):
        vec.step(np.array([[0.0, 0.0, 0.0, 0.0], [np.inf, 0.0, 0.0, 0.0]]))
    vec.step(np.zeros((2, 4)))


def test_the_annotation_closes_the_step():
    """info["annotation"]: M q̈_obs + b − τ ≈ 0 over the free joints (the record the learner uses)."""
    env = PiperFetchEnv("FetchReach-v4")
    env.reset(seed=3)
    rng = np.random.default_rng(2)
    worst = 0.0
    for _ in range(20):
        *_, info = env.step(rng.uniform(-1, 1, 4))
        a = info["annotation"]
        free = a["free_dofs"]
        r = a["M"] @ a["qdd_obs"] + a["b"] - a["tau"]
        scale = np.abs(a["tau"][free]).max() + 1.0
        worst = max(worst, np.abs(r[free]).max() / scale)
        assert a["A"].shape == (9, 4) and a["grip_jacobian"].shape == (3, 9)
        assert not free[7:].any(), "Reach blocks the fingers"
    assert worst < 0.05, worst


def test_gymnasium_make_vec_uses_the_native_vector_env():
    vec = gym.make_vec("piper/FetchPush-v4", num_envs=3, vectorization_mode="vector_entry_point")
    assert isinstance(vec, PiperFetchVectorEnv) and vec.num_envs == 3
    obs, _ = vec.reset(seed=1)
    single, _ = PiperFetchEnv("FetchPush-v4").reset(seed=2)
    np.testing.assert_array_equal(obs["observation"][1], single["observation"])
