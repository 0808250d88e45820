"""numpy scalars and arrays are accepted wherever JSON numbers are (configs, options, models)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import mogt
from conftest import MODEL, MODEL_ID


def test_numpy_scalars_in_env_configs() -> None:
    env = gym.make(MODEL_ID, max_steps=np.int64(50), pile_size=np.uint32(20))
    assert env.unwrapped.config["max_steps"] == 50
    assert env.unwrapped.config["pile_size"] == 20
    venv = gym.make_vec(MODEL_ID, num_envs=2, max_steps=np.int32(7))
    assert venv.config["max_steps"] == 7


def test_numpy_scalars_in_reset_options() -> None:
    env = gym.make(MODEL_ID)
    obs, _ = env.reset(seed=0, options={"transferred": np.int64(3)})
    assert obs[0] == 3.0
    venv = gym.make_vec(MODEL_ID, num_envs=2)
    obs, _ = venv.reset(seed=0, options={"transferred": np.int16(4)})
    assert (obs[:, 0] == 4.0).all()


def test_numpy_arrays_in_a_model() -> None:
    model = {
        "n": np.int64(10),
        "actions": [
            {"name": a["name"], "probs": np.asarray(a["probs"], dtype=np.float64)}
            for a in MODEL["actions"]
        ],
    }
    env = gym.make(MODEL_ID, model=model)
    assert env.unwrapped.config["model"]["actions"][0]["probs"] == MODEL["actions"][0]["probs"]
    assert mogt.mdp.evaluate(model, "optimal")["expected_lifts"] == pytest.approx(
        mogt.mdp.evaluate(MODEL, "optimal")["expected_lifts"]
    )


def test_non_finite_and_non_numeric_values_are_still_invalid_config() -> None:
    with pytest.raises(mogt.InvalidConfig, match="JSON"):
        gym.make(MODEL_ID, max_steps=np.float64("nan"))
    with pytest.raises(mogt.InvalidConfig, match="JSON"):
        gym.make(MODEL_ID, max_steps=object())
