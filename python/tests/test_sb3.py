"""Stable-Baselines3 on mogt (docs/sb3.md): make_vec_env with defaults, SB3's check_env,
SubprocVecEnv, and a short PPO run with VecNormalize whose greedy policy is checked against the
exact optimum with mogt.mdp.evaluate. Needs torch: scripts/test-ecosystem.sh installs it."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("torch", reason="torch is not installed: run scripts/test-ecosystem.sh")
sb3 = pytest.importorskip("stable_baselines3", reason="stable-baselines3 is not installed")

import torch  # noqa: E402
from stable_baselines3 import PPO  # noqa: E402
from stable_baselines3.common.env_checker import check_env  # noqa: E402
from stable_baselines3.common.env_util import make_vec_env  # noqa: E402
from stable_baselines3.common.vec_env import SubprocVecEnv, VecNormalize  # noqa: E402

import mogt  # noqa: E402
from conftest import ALL_IDS, MODEL_ID, make_kwargs  # noqa: E402


@pytest.mark.parametrize("env_id", ALL_IDS)
def test_make_vec_env_with_defaults(env_id: str) -> None:
    with warnings.catch_warnings():
        # gymnasium.make warns that the model env has no rgb_array before SB3 falls back.
        warnings.simplefilter("ignore", UserWarning)
        venv = make_vec_env(env_id, n_envs=8 if env_id == MODEL_ID else 2, seed=0)
    obs = venv.reset()
    assert obs.shape == (venv.num_envs, *venv.observation_space.shape)
    obs, rewards, dones, infos = venv.step(np.array([venv.action_space.sample() for _ in range(venv.num_envs)]))
    assert rewards.shape == (venv.num_envs,) and len(infos) == venv.num_envs
    venv.close()


@pytest.mark.parametrize("env_id", ALL_IDS)
def test_sb3_check_env(env_id: str) -> None:
    env = gym.make(env_id, **make_kwargs(env_id))
    check_env(env.unwrapped, warn=True)


def test_subproc_vec_env_matches_the_in_process_env() -> None:
    # Workers start fresh interpreters (forkserver/spawn): "mogt:" makes gymnasium import mogt,
    # which registers the ids, there first (docs/sb3.md).
    venv = make_vec_env(f"mogt:{MODEL_ID}", n_envs=2, seed=3, vec_env_cls=SubprocVecEnv,
                        env_kwargs={"render_mode": None})
    local = make_vec_env(MODEL_ID, n_envs=2, seed=3, env_kwargs={"render_mode": None})
    a, b = venv.reset(), local.reset()
    np.testing.assert_array_equal(a, b)
    for i in range(30):
        act = np.array([i % 4, (i + 1) % 4])
        ra, rb = venv.step(act), local.step(act)
        np.testing.assert_array_equal(ra[0], rb[0])
        np.testing.assert_array_equal(ra[1], rb[1])
    venv.close()


def greedy_table(model: PPO, venv: VecNormalize, config: dict) -> list[int]:
    """The trained policy's deterministic action in each state t = 0..n-1 of the model env
    (observation [t, n, objects left]; a plain model keeps every object it lifts)."""
    n, pile = config["model"]["n"], config["pile_size"]
    obs = np.array([[t, n, pile - t] for t in range(n)], dtype=np.float32)
    actions, _ = model.predict(venv.normalize_obs(obs), deterministic=True)
    return [int(a) for a in actions]


def test_ppo_with_vecnormalize_reaches_the_exact_optimum() -> None:
    """PPO (discount = the model's 0.95) learns a policy within 2 % of the optimal lifts."""
    torch.set_num_threads(1)
    config = gym.make(MODEL_ID).unwrapped.config
    gamma = 0.95
    venv = VecNormalize(make_vec_env(MODEL_ID, n_envs=8, seed=0, env_kwargs={"render_mode": None}),
                        gamma=gamma)
    model = PPO("MlpPolicy", venv, n_steps=256, batch_size=256, learning_rate=1e-3,
                gamma=gamma, ent_coef=0.0, seed=0, verbose=0)
    model.learn(total_timesteps=40_000)
    optimum = mogt.mdp.evaluate(config["model"], "optimal")
    learned = mogt.mdp.evaluate(config["model"], greedy_table(model, venv, config))
    ratio = learned["expected_lifts"] / optimum["expected_lifts"]
    assert ratio <= 1.02, (learned["actions"], optimum["actions"], ratio)
