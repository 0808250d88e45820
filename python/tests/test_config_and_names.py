"""The resolved config, action names, and mogt.mdp.evaluate against the exact solver."""

from __future__ import annotations

import json
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import mogt
from conftest import ALL_IDS, MODEL, MODEL_ID, make_kwargs

REPO = Path(__file__).resolve().parents[2]


def test_config_shows_the_default_model_and_limits() -> None:
    cfg = gym.make(MODEL_ID).unwrapped.config
    assert cfg["model"] == MODEL  # the built-in default model, not None
    assert cfg["max_steps"] == 100
    # n + the largest lift (BEPG lifts up to 4): the pile never limits a lift.
    assert cfg["pile_size"] == 14
    raw = gym.make(MODEL_ID).unwrapped.raw_config
    assert raw["model"] is None and raw["max_steps"] == 0 and raw["pile_size"] == 0


def test_resolved_config_rebuilds_the_same_env() -> None:
    env = gym.make(MODEL_ID).unwrapped
    again = gym.make(MODEL_ID, **env.config).unwrapped
    assert again.config == env.config
    np.testing.assert_array_equal(_rollout(env), _rollout(again))


def _rollout(env: gym.Env, steps: int = 60) -> np.ndarray:
    """Observations of a fixed action cycle over several seeded episodes."""
    obs, _ = env.reset(seed=3)
    out = [obs]
    for i in range(steps):
        obs, _, terminated, truncated, _ = env.step(i % 4)
        out.append(obs)
        if terminated or truncated:
            out.append(env.reset()[0])
    return np.asarray(out)


def test_model_path_is_resolved_into_the_model(tmp_path: Path) -> None:
    path = tmp_path / "m.json"
    path.write_text(json.dumps(MODEL))
    cfg = gym.make(MODEL_ID, model_path=str(path), max_steps=9).unwrapped.config
    assert cfg["model"] == MODEL and cfg["model_path"] is None and cfg["max_steps"] == 9


@pytest.mark.parametrize("env_id", ALL_IDS)
def test_every_config_has_its_limit_resolved(env_id: str) -> None:
    env = gym.make(env_id, **make_kwargs(env_id)).unwrapped
    assert env.config["max_steps"] == env.max_episode_steps > 0


def test_action_names() -> None:
    env = gym.make(MODEL_ID).unwrapped
    assert env.action_names == ["BEPG", "CPPG1", "CPPG2", "CPPG3"]
    assert len(env.action_names) == env.action_space.n
    other = {"n": 4, "actions": [{"name": "ONE", "probs": [0, 1]}, {"name": "TWO", "probs": [0, 0, 1]}]}
    assert gym.make(MODEL_ID, model=other).unwrapped.action_names == ["ONE", "TWO"]
    assert gym.make_vec(MODEL_ID, num_envs=2, model=other).action_names == ["ONE", "TWO"]
    for env_id in ALL_IDS:
        e = gym.make(env_id, **make_kwargs(env_id)).unwrapped
        names = e.action_names
        if isinstance(e.action_space, gym.spaces.Discrete):
            assert names is not None and len(names) == e.action_space.n, env_id
        else:
            assert names is None, env_id


def test_evaluate_matches_the_exact_solver() -> None:
    sol = mogt.mdp.solve(MODEL, "exact")
    rep = mogt.mdp.evaluate(MODEL, "optimal")
    assert rep["expected_lifts"] == pytest.approx(sol["expected_lifts"], rel=1e-12)
    assert rep["actions"] == sol["policy"]
    # The same policy as names, as indices (numpy too) and as the solution dict.
    names = sol["policy"]
    index = [["BEPG", "CPPG1", "CPPG2", "CPPG3"].index(a) for a in names]
    for policy in (names, index, np.asarray(index), sol):
        r = mogt.mdp.evaluate(MODEL, policy)
        assert r["expected_lifts"] == pytest.approx(sol["expected_lifts"], rel=1e-12)
    # A worse policy is worse; the Monte Carlo cross-check agrees with the exact figure.
    single = mogt.mdp.evaluate(MODEL, ["CPPG1"] * MODEL["n"], episodes=4000, seed=1)
    assert single["expected_lifts"] > sol["expected_lifts"] * 1.2
    mc = single["monte_carlo"]
    assert mc is not None
    lifts = mc["lifts"]
    assert lifts["ci_low"] <= single["expected_lifts"] <= lifts["ci_high"]


def test_evaluate_errors_name_the_problem() -> None:
    with pytest.raises(mogt.InvalidModel, match="NOPE"):
        mogt.mdp.evaluate(MODEL, ["NOPE"] * MODEL["n"])
    with pytest.raises(mogt.InvalidModel, match="out of range"):
        mogt.mdp.evaluate(MODEL, [9] * MODEL["n"])
    with pytest.raises(mogt.InvalidModel):
        mogt.mdp.evaluate(MODEL, ["BEPG"] * 3)
    with pytest.raises(mogt.MissingFile):
        mogt.mdp.evaluate(MODEL, "/no/such/policy.json")


def test_default_model_is_documented_and_differs_from_examples_paper() -> None:
    """The built-in default is not examples/paper.json; docs/python.md states both optima."""
    default = mogt.mdp.solve(mogt.MogtEnv(MODEL_ID).config["model"], "exact")["expected_lifts"]
    assert default == pytest.approx(4.816, abs=5e-4)
    paper_json = REPO / "examples" / "paper.json"
    if paper_json.exists():
        paper = mogt.mdp.solve(json.loads(paper_json.read_text()), "exact")["expected_lifts"]
        assert paper == pytest.approx(5.026, abs=5e-4)
