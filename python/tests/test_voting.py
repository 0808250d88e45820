"""The voting lift rule from Python: the module installs the estimator loader at import, so a
voting config reaches the model files (docs/estimators.md, "Voting lift rule")."""

from __future__ import annotations

import os
from pathlib import Path

import gymnasium as gym
import pytest

import mogt
from conftest import make_kwargs

ENV_ID = "mogt/Transfer-v0"


def voting_kwargs(models: str, **rule: object) -> dict:
    kw = make_kwargs(ENV_ID)
    kw.pop("lift_rule", None)
    kw["lift"] = {"kind": "voting", "models": models, "target": 2, **rule}
    return kw


def test_voting_config_reaches_the_model_files(tmp_path: Path) -> None:
    # With a loader installed the error is the loader's (the missing models.json), not
    # "no estimator loader is installed".
    with pytest.raises(mogt.InvalidConfig, match="models.json"):
        gym.make(ENV_ID, **voting_kwargs(str(tmp_path / "none")))


def test_bad_voting_parameters_name_the_field(tmp_path: Path) -> None:
    with pytest.raises(mogt.InvalidConfig, match="consecutive"):
        gym.make(ENV_ID, **voting_kwargs(str(tmp_path), consecutive=0))
    with pytest.raises(mogt.InvalidConfig, match="relocate"):
        gym.make(ENV_ID, **voting_kwargs(str(tmp_path), regrasp="elsewhere"))


@pytest.mark.skipif(
    not os.environ.get("MOGT_MODELS"), reason="set MOGT_MODELS to a `mogt train` output"
)
def test_voting_env_steps_with_trained_models() -> None:
    models = os.environ["MOGT_MODELS"]
    never = gym.make(ENV_ID, **voting_kwargs(models, consecutive=100000, max_regrasps=2))
    never.reset(seed=1)
    info = never.step(0)[4]
    # A vote that can never hold re-grasps the maximum number of times.
    assert info["regrasps"] == 2
    env = gym.make(ENV_ID, **voting_kwargs(models, max_regrasps=2))
    env.reset(seed=1)
    assert env.step(0)[4]["regrasps"] <= 2
