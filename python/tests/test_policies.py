"""mogt.policies: train with burn from Python, load a POLICY_DIR, act in a Gymnasium loop."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import mogt
from conftest import MODEL_ID, make_kwargs

# State t = 0, 1, goal 2: "one" always lifts 1, "two" lifts 0 or 2 with probability 1/2 each.
THREE = {
    "model": {
        "n": 2,
        "actions": [
            {"name": "one", "probs": [0.0, 1.0]},
            {"name": "two", "probs": [0.5, 0.0, 0.5]},
        ]
    }
}


@pytest.fixture(scope="module")
def q_policy(tmp_path_factory: pytest.TempPathFactory) -> mogt.policies.LearnedPolicy:
    out = tmp_path_factory.mktemp("pol") / "q"
    return mogt.policies.train(MODEL_ID, "q", out, config=THREE, steps=40_000, envs=4, seed=1)


@pytest.fixture(scope="module")
def box_policy(tmp_path_factory: pytest.TempPathFactory) -> mogt.policies.LearnedPolicy:
    out = tmp_path_factory.mktemp("pol") / "ppo-grasp"
    hyper = {"hidden": [8], "n_steps": 8, "minibatch": 8, "epochs": 2}
    cfg = make_kwargs("mogt/Grasp-v0")
    return mogt.policies.train(
        "mogt/Grasp-v0", "ppo", out, config=cfg, steps=64, envs=2, seed=3, hyper=hyper
    )


def test_trained_q_policy_is_value_iterations_optimum(q_policy: mogt.policies.LearnedPolicy) -> None:
    assert (q_policy.algo, q_policy.env_id, q_policy.discrete) == ("q", MODEL_ID, True)
    assert q_policy.info["steps_done"] == 40_000 and q_policy.info["complete"]
    assert q_policy.env_config == THREE
    optimum = mogt.mdp.solve(THREE["model"])["policy"]
    names = [a["name"] for a in THREE["model"]["actions"]]
    env = q_policy.make_env()
    for t in range(2):
        obs = np.array([t, 2, 4 - t], dtype=np.float32)  # m = high[2] - t
        action = q_policy.act(obs)
        assert isinstance(action, int)
        assert names[action] == optimum[t], (t, action, optimum)
    # A Gymnasium loop with SB3's predict signature reaches the goal.
    obs, _ = env.reset(seed=0)
    for _ in range(50):
        action, state = q_policy.predict(obs)
        assert state is None
        obs, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            break
    assert terminated


def test_batched_actions_equal_one_by_one(q_policy: mogt.policies.LearnedPolicy) -> None:
    batch = np.array([[0, 2, 3], [1, 2, 2], [0, 2, 3]], dtype=np.float32)
    many = q_policy.act(batch)
    assert many.dtype == np.int64 and many.shape == (3,)
    assert list(many) == [q_policy.act(row) for row in batch]
    with pytest.raises(mogt.InvalidConfig, match="acts greedily only"):
        q_policy.predict(batch[0], deterministic=False)


def test_box_ppo_policy_acts_in_bounds_and_samples_reproducibly(
    box_policy: mogt.policies.LearnedPolicy, tmp_path: Path
) -> None:
    assert (box_policy.algo, box_policy.discrete, box_policy.action_width) == ("ppo", False, 4)
    env = box_policy.make_env()
    obs, _ = env.reset(seed=0)
    greedy = box_policy.act(obs)
    assert greedy.shape == (4,) and greedy.dtype == np.float32
    assert env.action_space.contains(greedy)
    assert np.array_equal(box_policy.act(obs), greedy)
    a = mogt.policies.load(box_policy.path, seed=7)
    b = mogt.policies.load(box_policy.path, seed=7)
    draws = [a.predict(obs, deterministic=False)[0] for _ in range(3)]
    assert all(np.array_equal(x, b.predict(obs, deterministic=False)[0]) for x in draws)
    assert not np.array_equal(draws[0], draws[1]), "each draw has its own stream"
    assert all(env.action_space.contains(x) for x in draws)
    batch = np.stack([obs, obs])
    assert box_policy.act(batch).shape == (2, 4)
    # A sampled episode runs to its end.
    for _ in range(20):
        obs, _, terminated, truncated, _ = env.step(a.predict(obs, deterministic=False)[0])
        if terminated or truncated:
            break
    assert terminated or truncated


def test_bad_inputs_raise_typed_errors(q_policy: mogt.policies.LearnedPolicy, tmp_path: Path) -> None:
    with pytest.raises(mogt.MissingFile) as missing:
        mogt.policies.load(tmp_path / "nowhere")
    assert isinstance(missing.value, FileNotFoundError)
    bad = tmp_path / "bad"
    bad.mkdir()
    (bad / "policy.json").write_text("{not json")
    with pytest.raises(mogt.InvalidModel, match="policy.json"):
        mogt.policies.load(bad)
    with pytest.raises(mogt.InvalidConfig, match="obs"):
        q_policy.act(np.zeros(4, dtype=np.float32))
    with pytest.raises(mogt.InvalidConfig, match="algo"):
        mogt.policies.train(MODEL_ID, "sac", tmp_path / "x", config=THREE, steps=10)
    # Another run's options in the same directory are refused, naming the directory.
    with pytest.raises(mogt.InvalidConfig, match="resume"):
        mogt.policies.train(MODEL_ID, "q", q_policy.path, config=THREE, steps=40_000, seed=2)
    info = json.loads((Path(q_policy.path) / "policy.json").read_text())
    assert info["seed"] == 1, "the refused run left the directory as it was"
