"""Shared helpers of the mogt Python tests."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest

import mogt
from mogt import _mogt

ALL_IDS = mogt.env_ids()
MODEL_ID = "mogt/TransferModel-v0"


def make_kwargs(env_id: str) -> dict:
    """The env's small, fast test config (from the Rust registry) as make() kwargs."""
    cfg = json.loads(_mogt.test_config_json(env_id))
    return cfg if isinstance(cfg, dict) else {}


def sample_actions(space: gym.Space, n: int, seed: int) -> list:
    """n actions sampled from ``space`` with a fixed seed."""
    space.seed(seed)
    return [space.sample() for _ in range(n)]


@pytest.fixture(params=ALL_IDS)
def env_id(request: pytest.FixtureRequest) -> str:
    """Every registered id."""
    return request.param


def assert_same(a, b) -> None:
    """Bitwise-equal arrays (or equal scalars)."""
    np.testing.assert_array_equal(np.asarray(a), np.asarray(b))


# The paper-like default model of TransferModel-v0 (envs' DEFAULT_MODEL_JSON), given explicitly
# so tests that compare the env with the solver use one model whatever the default becomes.
MODEL = {
    "n": 10,
    "actions": [
        {"name": "BEPG", "probs": [0.06, 0.16, 0.16, 0.42, 0.20]},
        {"name": "CPPG1", "probs": [0.20, 0.70, 0.10]},
        {"name": "CPPG2", "probs": [0.15, 0.25, 0.50, 0.10]},
        {"name": "CPPG3", "probs": [0.10, 0.20, 0.25, 0.35, 0.10]},
    ],
}
