"""The exception tree and the mapping of Rust errors onto it."""

from __future__ import annotations

import pickle

import gymnasium as gym
import pytest

import mogt
from conftest import MODEL_ID


def test_exception_tree() -> None:
    assert issubclass(mogt.MogtError, Exception)
    for cls in (
        mogt.InvalidAction,
        mogt.NeedsReset,
        mogt.InvalidModel,
        mogt.InvalidConfig,
        mogt.UnknownEnv,
        mogt.SolverError,
    ):
        assert issubclass(cls, mogt.MogtError), cls
        assert cls.__module__ == "mogt"
    assert not issubclass(mogt.InvalidAction, mogt.NeedsReset)


def test_exceptions_pickle() -> None:
    e = pickle.loads(pickle.dumps(mogt.InvalidAction("bad")))
    assert isinstance(e, mogt.InvalidAction) and str(e) == "bad"


def test_unknown_env_names_the_registered_ids() -> None:
    with pytest.raises(mogt.UnknownEnv, match="TransferModel-v0"):
        mogt.MogtEnv("mogt/NoSuchEnv-v0")


def test_unknown_config_field_is_invalid_config_naming_it() -> None:
    with pytest.raises(mogt.InvalidConfig, match="no_such_field"):
        gym.make(MODEL_ID, no_such_field=3)
    with pytest.raises(mogt.InvalidConfig, match="no_such_field"):
        gym.make_vec(MODEL_ID, num_envs=2, no_such_field=3)


def test_wrong_config_type_and_non_json_config() -> None:
    with pytest.raises(mogt.InvalidConfig, match="TransferModel-v0"):
        gym.make(MODEL_ID, max_steps="ten")
    with pytest.raises(mogt.InvalidConfig, match="JSON"):
        gym.make(MODEL_ID, max_steps=object())


def test_invalid_model_in_env_config_is_invalid_model_or_config() -> None:
    bad = {"n": 3, "actions": [{"name": "A", "probs": [0.5, 0.6]}]}
    with pytest.raises((mogt.InvalidModel, mogt.InvalidConfig)):
        gym.make(MODEL_ID, model=bad)


def test_bad_render_mode_and_num_envs() -> None:
    with pytest.raises(mogt.InvalidConfig, match="render_mode"):
        mogt.MogtEnv(MODEL_ID, render_mode="human")
    with pytest.raises(mogt.InvalidConfig, match="num_envs"):
        mogt.MogtVectorEnv(0, MODEL_ID)
    with pytest.raises(mogt.InvalidConfig, match="autoreset_mode"):
        mogt.MogtVectorEnv(2, MODEL_ID, autoreset_mode="sometimes")
