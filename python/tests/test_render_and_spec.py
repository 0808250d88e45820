"""Render modes per id (what SB3's make_vec_env relies on) and the spec's episode limit."""

from __future__ import annotations

import warnings

import gymnasium as gym
import pytest

import mogt
from conftest import ALL_IDS, MODEL_ID, make_kwargs

# The truncation limits of the default configs (docs/env-api.md).
DEFAULT_LIMITS = {
    "mogt/TransferModel-v0": 100,
    "mogt/Transfer-v0": 30,
    "mogt/Grasp-v0": 300,
    "mogt/Lift-v0": 200,
}


def _sb3_style_make(env_id: str, **env_kwargs: object) -> gym.Env:
    """What stable_baselines3.common.env_util.make_vec_env does for a string id: try
    render_mode="rgb_array" first and fall back on TypeError only."""
    kwargs = {"render_mode": "rgb_array", **env_kwargs}
    try:
        return gym.make(env_id, **kwargs)
    except TypeError:
        return gym.make(env_id, **env_kwargs)


@pytest.mark.parametrize("env_id", ALL_IDS)
def test_class_level_metadata_is_per_id(env_id: str) -> None:
    creator = gym.envs.registration.load_env_creator(gym.spec(env_id).entry_point)
    instance_modes = mogt.MogtEnv(env_id, **make_kwargs(env_id)).metadata["render_modes"]
    assert creator.metadata["render_modes"] == instance_modes
    assert issubclass(creator, mogt.MogtEnv)
    assert ("rgb_array" in instance_modes) == (env_id != MODEL_ID)


@pytest.mark.parametrize("env_id", ALL_IDS)
def test_sb3_style_make_with_defaults_works_for_every_id(env_id: str) -> None:
    with warnings.catch_warnings():
        # gymnasium.make warns that the model env lacks rgb_array before the fallback.
        warnings.simplefilter("ignore", UserWarning)
        env = _sb3_style_make(env_id, **make_kwargs(env_id))
    expected = None if env_id == MODEL_ID else "rgb_array"
    assert env.unwrapped.render_mode == expected
    env.reset(seed=0)


def test_unsupported_render_mode_is_invalid_config_and_type_error_with_a_true_message() -> None:
    for mode in ("rgb_array", "human"):
        with pytest.raises(mogt.UnsupportedRenderMode, match="no renderer") as info:
            mogt.MogtEnv(MODEL_ID, render_mode=mode)
        assert isinstance(info.value, mogt.InvalidConfig)
        assert isinstance(info.value, TypeError) and isinstance(info.value, ValueError)
        assert "supported: []" not in str(info.value)
    with pytest.raises(mogt.UnsupportedRenderMode):
        mogt.MogtVectorEnv(2, MODEL_ID, render_mode="rgb_array")
    # gymnasium.make sees from the class metadata that the mode is missing, and warns.
    with pytest.warns(UserWarning, match="render_modes"):
        with pytest.raises(TypeError):
            gym.make(MODEL_ID, render_mode="human")


@pytest.mark.parametrize("env_id", ALL_IDS)
def test_spec_max_episode_steps_is_the_limit_of_the_config(env_id: str) -> None:
    env = gym.make(env_id)
    assert env.spec is not None and env.unwrapped.spec is not None
    assert env.spec.max_episode_steps == DEFAULT_LIMITS[env_id]
    assert env.unwrapped.spec.max_episode_steps == DEFAULT_LIMITS[env_id]
    assert env.unwrapped.max_episode_steps == DEFAULT_LIMITS[env_id]


def test_spec_follows_a_max_steps_override_and_no_time_limit_cuts_it() -> None:
    env = gym.make(MODEL_ID, max_steps=7)
    assert env.spec.max_episode_steps == 7
    # A grasp that never lifts anything: only truncation ends the episode, at 150 steps (a
    # registry TimeLimit of the default 100 would cut it at 100).
    never = {"n": 3, "actions": [{"name": "EMPTY", "probs": [1.0]}]}
    env = gym.make(MODEL_ID, model=never, max_steps=150)
    assert env.spec.max_episode_steps == 150
    env.reset(seed=0)
    steps, truncated, terminated = 0, False, False
    while not (truncated or terminated):
        _, _, terminated, truncated, _ = env.step(0)
        steps += 1
    assert (steps, truncated, terminated) == (150, True, False)
    venv = gym.make_vec(MODEL_ID, num_envs=2, max_steps=33)
    assert venv.spec is not None and venv.spec.max_episode_steps == 33
