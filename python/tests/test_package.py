"""Packaging: stubs match the native module, py.typed ships, helpers of the native module."""

from __future__ import annotations

import ast
import importlib.resources
import json

import gymnasium as gym
import numpy as np
import pytest

import mogt
from mogt import _mogt
from conftest import ALL_IDS, MODEL_ID, make_kwargs


def test_stubs_and_py_typed_ship_and_match_the_native_module() -> None:
    files = importlib.resources.files("mogt")
    assert (files / "py.typed").is_file()
    stub = ast.parse((files / "_mogt.pyi").read_text())
    declared = {
        node.name if not isinstance(node, ast.AnnAssign) else node.target.id
        for node in stub.body
        if isinstance(node, (ast.FunctionDef, ast.ClassDef, ast.AnnAssign))
    }
    public = {name for name in dir(_mogt) if not name.startswith("__") or name == "__version__"}
    assert declared == public


def test_version_and_ids() -> None:
    assert mogt.__version__.count(".") == 2
    assert MODEL_ID in mogt.env_ids()
    assert all(i.startswith("mogt/") and i[-3:-1] == "-v" for i in mogt.env_ids())


def test_default_and_test_configs_are_json_objects_that_build_envs() -> None:
    for env_id in ALL_IDS:
        default = json.loads(_mogt.default_config_json(env_id))
        assert isinstance(default, dict)
        mogt.MogtEnv(env_id, **make_kwargs(env_id))
    with pytest.raises(mogt.UnknownEnv):
        _mogt.default_config_json("mogt/Nope-v0")


def test_rust_timing_helper() -> None:
    seconds = _mogt.bench_rust_vec_step(MODEL_ID, None, 4, 100)
    assert isinstance(seconds, float) and 0.0 < seconds < 5.0
    with pytest.raises(mogt.UnknownEnv):
        _mogt.bench_rust_vec_step("mogt/Nope-v0", None, 4, 10)
    ring = np.tile(np.array([0, 1, 2, 3]), 3)  # 3 batches of 4 envs
    assert _mogt.bench_rust_vec_step(MODEL_ID, None, 4, 30, 0, ring) > 0.0
    with pytest.raises(mogt.InvalidAction):
        _mogt.bench_rust_vec_step(MODEL_ID, None, 4, 30, 0, ring[:5])
    with pytest.raises(mogt.InvalidAction):
        _mogt.bench_rust_vec_step(MODEL_ID, None, 4, 30, 0, np.full(8, 9))


@pytest.mark.parametrize("env_id", ALL_IDS)
def test_box_actions_reject_nan_float64_and_wrong_shapes(env_id: str) -> None:
    env = gym.make(env_id, **make_kwargs(env_id)).unwrapped
    space = env.action_space
    if not isinstance(space, gym.spaces.Box):
        pytest.skip(f"{env_id} has a {type(space).__name__} action space")
    env.reset(seed=0)
    good = space.sample()
    nan = good.copy()
    nan.flat[0] = np.nan
    for bad in (nan, good.astype(np.float64), np.append(good.ravel(), 0.0).astype(np.float32)):
        with pytest.raises(mogt.InvalidAction):
            env.step(bad)
    env.step(good)
