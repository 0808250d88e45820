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


def test_exceptions_also_subclass_the_builtin_they_mean() -> None:
    from gymnasium.error import ResetNeeded

    assert issubclass(mogt.InvalidAction, ValueError)
    assert issubclass(mogt.InvalidConfig, ValueError)
    assert issubclass(mogt.InvalidModel, ValueError)
    assert issubclass(mogt.NeedsReset, ResetNeeded)
    assert issubclass(mogt.MissingFile, FileNotFoundError)
    assert issubclass(mogt.UnknownEnv, LookupError)
    assert issubclass(mogt.UnsupportedRenderMode, mogt.InvalidConfig)
    assert issubclass(mogt.UnsupportedRenderMode, TypeError)
    env = mogt.MogtEnv(MODEL_ID)
    with pytest.raises(ResetNeeded):
        env.step(0)
    env.reset(seed=0)
    with pytest.raises(ValueError):
        env.step(99)


def test_vector_reset_with_non_dict_options_is_invalid_config() -> None:
    venv = gym.make_vec(MODEL_ID, num_envs=2)
    with pytest.raises(mogt.InvalidConfig, match="options"):
        venv.reset(seed=0, options=[1])
    env = gym.make(MODEL_ID)
    with pytest.raises(mogt.InvalidConfig, match="options"):
        env.reset(seed=0, options=[1])


def test_out_of_range_seed_is_invalid_config_and_changes_nothing() -> None:
    env = mogt.MogtEnv(MODEL_ID)
    env.reset(seed=5)
    state = env.np_random.bit_generator.state
    for bad in (2**64, -1, 1.5, True):
        with pytest.raises(mogt.InvalidConfig, match="seed"):
            env.reset(seed=bad)
        assert env.np_random.bit_generator.state == state
    env.reset(seed=2**64 - 1)  # the largest u64 is a valid seed
    venv = mogt.MogtVectorEnv(3, MODEL_ID)
    venv.reset(seed=1)
    state = venv.np_random.bit_generator.state
    for bad in (2**64 - 2, -1, [1, 2]):  # env 2 would get 2**64: out of range
        with pytest.raises(mogt.InvalidConfig, match="seed"):
            venv.reset(seed=bad)
        assert venv.np_random.bit_generator.state == state
    venv.reset(seed=2**64 - 3)


def test_missing_model_path_is_missing_file_and_file_not_found(tmp_path) -> None:
    path = tmp_path / "absent.json"
    with pytest.raises(mogt.MissingFile) as info:
        gym.make(MODEL_ID, model_path=str(path))
    assert isinstance(info.value, FileNotFoundError)
    assert info.value.filename == str(path) and info.value.errno == 2
    assert str(path) in str(info.value)
    e = pickle.loads(pickle.dumps(info.value))
    assert isinstance(e, mogt.MissingFile) and e.filename == str(path)
