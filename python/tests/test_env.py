"""Single envs: Gymnasium's env checker, step types, errors, pickling, rendering."""

from __future__ import annotations

import pickle
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import mogt
from conftest import ALL_IDS, MODEL_ID, assert_same, sample_actions, make_kwargs

# Gymnasium warnings that are advice, not a breach of the Env contract. Anything else the checker
# or the passive checker warns about fails the test.
ADVICE = [
    # Box action spaces outside [-1, 1]: a recommendation for agents, not an API rule.
    r".*symmetric and normalized.*",
    # Unbounded sensor features (Grasp-v0 / Lift-v0): infinite Box bounds are valid; Gymnasium
    # only suggests finite ones.
    r".*Box observation space (minimum|maximum) value is -?infinity.*",
]


def _strict_warnings() -> None:
    warnings.simplefilter("error")
    for pattern in ADVICE:
        warnings.filterwarnings("default", message=pattern)


def test_every_id_is_registered_with_both_entry_points() -> None:
    assert MODEL_ID in ALL_IDS
    for env_id in ALL_IDS:
        spec = gym.spec(env_id)
        # One subclass of MogtEnv per id, whose class-level metadata is that id's.
        assert spec.entry_point == f"mogt.registration:{mogt.registration.class_name(env_id)}"
        assert spec.vector_entry_point == "mogt.vector:MogtVectorEnv"


def test_check_env_passes_without_contract_warnings(env_id: str) -> None:
    with warnings.catch_warnings():
        _strict_warnings()
        env = gym.make(env_id, **make_kwargs(env_id))
        check_env(env.unwrapped)
        env.close()


def test_step_types_and_obs_dtype(env_id: str) -> None:
    env = gym.make(env_id, **make_kwargs(env_id))
    obs, info = env.reset(seed=5)
    assert isinstance(obs, np.ndarray) and obs.dtype == np.float32
    assert obs.shape == env.observation_space.shape
    assert obs in env.observation_space
    assert isinstance(info, dict)
    for a in sample_actions(env.action_space, 5, seed=1):
        obs, reward, terminated, truncated, info = env.step(a)
        assert obs.dtype == np.float32 and obs in env.observation_space
        assert type(reward) is float
        assert type(terminated) is bool and type(truncated) is bool
        assert all(type(v) is float for v in info.values())
        if terminated or truncated:
            break


def test_seeded_episodes_are_deterministic(env_id: str) -> None:
    def run(seed: int) -> list:
        env = gym.make(env_id, **make_kwargs(env_id))
        out = [env.reset(seed=seed)]
        for a in sample_actions(env.action_space, 8, seed=2):
            step = env.step(a)
            out.append(step)
            if step[2] or step[3]:
                break
        return out

    a, b = run(11), run(11)
    assert len(a) == len(b)
    for x, y in zip(a, b):
        assert_same(x[0], y[0])
        assert x[1:] == y[1:]


def test_different_seeds_give_different_episodes() -> None:
    def lifts(seed: int) -> list[float]:
        env = gym.make(MODEL_ID)
        env.reset(seed=seed)
        # CPPG1 lifts at most 2 objects: 4 steps never reach the target of 10.
        return [env.step(1)[4]["lifted"] for _ in range(4)]

    assert len({tuple(lifts(s)) for s in range(1, 6)}) > 1


def test_unseeded_first_reset_draws_a_seed_from_np_random() -> None:
    env = mogt.MogtEnv(MODEL_ID)
    env.reset()
    assert env.np_random is not None


def _model_env() -> mogt.MogtEnv:
    env = mogt.MogtEnv(MODEL_ID)
    env.reset(seed=0)
    return env


@pytest.mark.parametrize(
    "action",
    [-1, 4, 1.0, np.float32(1), "1", None, [1], np.array([1, 2])],
    ids=["negative", "too_large", "float", "np_float", "str", "none", "list", "array"],
)
def test_bad_discrete_actions_raise_invalid_action_and_change_nothing(action) -> None:
    env = _model_env()
    ref = _model_env()
    with pytest.raises(mogt.InvalidAction):
        env.step(action)
    # The env is unchanged: it continues exactly like an env that never saw the bad action.
    assert_same(env.step(2)[0], ref.step(2)[0])


def test_numpy_integer_actions_are_accepted() -> None:
    env, ref = _model_env(), _model_env()
    assert_same(env.step(np.int32(2))[0], ref.step(2)[0])
    assert_same(env.step(np.array(3))[0], ref.step(np.int64(3))[0])


def test_stepping_after_termination_raises_needs_reset() -> None:
    env = mogt.MogtEnv(MODEL_ID)
    with pytest.raises(mogt.NeedsReset):
        env.step(0)  # before the first reset
    env.reset(seed=3)
    for _ in range(1000):
        _, _, terminated, truncated, _ = env.step(3)
        if terminated or truncated:
            break
    assert terminated or truncated
    with pytest.raises(mogt.NeedsReset):
        env.step(0)
    env.reset()
    env.step(0)  # usable again after reset


def test_truncation_by_max_steps() -> None:
    env = mogt.MogtEnv(MODEL_ID, max_steps=2)
    env.reset(seed=0)
    # The default model lifts at most 4 objects a step: 2 steps cannot reach the target of 10.
    flags = [env.step(0)[2:4] for _ in range(2)]
    assert flags[-1] == (False, True)
    assert all(f == (False, False) for f in flags[:-1])


def test_reset_options_unknown_key_is_invalid_config() -> None:
    env = mogt.MogtEnv(MODEL_ID)
    env.reset(options={})
    with pytest.raises(mogt.InvalidConfig):
        env.reset(options={"no_such_option": 1})


def test_pickle_round_trip_rebuilds_from_config(env_id: str) -> None:
    env = gym.make(env_id, **make_kwargs(env_id))
    env.reset(seed=4)
    copy = pickle.loads(pickle.dumps(env))
    assert copy.unwrapped.env_id == env_id
    assert copy.unwrapped.config == env.unwrapped.config
    assert_same(copy.reset(seed=9)[0], env.reset(seed=9)[0])
    a = sample_actions(env.action_space, 1, seed=0)[0]
    s1, s2 = copy.step(a), env.step(a)
    assert_same(s1[0], s2[0])
    assert s1[1:] == s2[1:]


def test_pickled_config_is_kept() -> None:
    env = mogt.MogtEnv(MODEL_ID, max_steps=7)
    copy = pickle.loads(pickle.dumps(env))
    assert copy.config["max_steps"] == 7


def test_render_rgb_array(env_id: str) -> None:
    env = mogt.MogtEnv(env_id, **make_kwargs(env_id))
    if "rgb_array" not in env.metadata["render_modes"]:
        pytest.skip(f"{env_id} has no rgb_array render mode")
    env = mogt.MogtEnv(env_id, render_mode="rgb_array", **make_kwargs(env_id))
    env.reset(seed=0)
    img = env.render()
    assert isinstance(img, np.ndarray) and img.dtype == np.uint8
    assert img.ndim == 3 and img.shape[2] == 3 and img.shape[0] > 0 and img.shape[1] > 0
    assert img.std() > 0  # a picture, not a blank frame
