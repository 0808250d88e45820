"""mogt.mdp.solve: the `mogt solve` schema, solver agreement, errors."""

from __future__ import annotations

import copy
import json

import numpy as np
import pytest

import mogt
from conftest import MODEL, MODEL_ID

REPORT_KEYS = set(
    "policy values expected_lifts expected_transfers success_probability solver iterations residual".split()
)


@pytest.mark.parametrize("solver", ["vi", "pi", "exact"])
def test_solve_returns_the_solution_schema(solver: str) -> None:
    report = mogt.mdp.solve(MODEL, solver)
    assert set(report) == REPORT_KEYS
    assert report["solver"] == solver
    assert len(report["policy"]) == MODEL["n"] == len(report["values"])
    names = {a["name"] for a in MODEL["actions"]}
    assert set(report["policy"]) <= names
    assert 0.0 <= report["success_probability"] <= 1.0
    assert report["expected_lifts"] >= report["expected_transfers"] > 0
    assert report["residual"] < 1e-6


def test_solvers_agree_and_json_text_is_accepted() -> None:
    vi, pi, ex = (mogt.mdp.solve(MODEL, s) for s in ("vi", "pi", "exact"))
    assert vi["policy"] == pi["policy"] == ex["policy"]
    np.testing.assert_allclose(vi["values"], ex["values"], atol=1e-6)
    np.testing.assert_allclose(pi["values"], ex["values"], atol=1e-9)
    assert mogt.mdp.solve(json.dumps(MODEL), "exact") == ex


def test_expected_lifts_match_the_env_under_the_solved_policy() -> None:
    """The solver's expected lifts from state 0 agree with the model-backed env's Monte Carlo."""
    import gymnasium as gym

    report = mogt.mdp.solve(MODEL, "exact")
    names = [a["name"] for a in MODEL["actions"]]
    table = np.array([names.index(a) for a in report["policy"]] + [0] * 8)
    n = 256
    venv = gym.make_vec(MODEL_ID, num_envs=n, autoreset_mode="SameStep", model=MODEL)
    obs, _ = venv.reset(seed=7)
    lifts: list[float] = []
    while len(lifts) < 4000:
        obs, _, te, tr, info = venv.step(table[obs[:, 0].astype(np.int64)])
        done = te | tr
        lifts.extend(info["final_info"]["lifts"][done].tolist() if done.any() else [])
    mean = float(np.mean(lifts))
    sem = float(np.std(lifts) / np.sqrt(len(lifts)))
    assert abs(mean - report["expected_lifts"]) < 4 * sem + 1e-9, (mean, report["expected_lifts"])


@pytest.mark.parametrize(
    "mutate, field",
    [
        (lambda m: m["actions"][0].__setitem__("probs", [0.5, 0.6]), "probs"),
        (lambda m: m.__setitem__("n", 0), "n"),
        (lambda m: m.__setitem__("actions", []), "actions"),
        (lambda m: m.__setitem__("unknown_field", 1), "unknown_field"),
        (lambda m: m["actions"][1].__setitem__("probs", [-0.1, 1.1]), "probs"),
    ],
    ids=["probs_sum", "n_zero", "no_actions", "unknown_field", "negative_prob"],
)
def test_invalid_models_raise_invalid_model_naming_the_field(mutate, field: str) -> None:
    bad = copy.deepcopy(MODEL)
    mutate(bad)
    with pytest.raises(mogt.InvalidModel, match=field):
        mogt.mdp.solve(bad, "vi")


def test_non_json_models_and_unknown_solvers() -> None:
    with pytest.raises(mogt.InvalidModel):
        mogt.mdp.solve("{not json", "vi")
    with pytest.raises(mogt.InvalidModel):
        mogt.mdp.solve({"n": float("nan"), "actions": []}, "vi")
    with pytest.raises(mogt.InvalidConfig, match="solver"):
        mogt.mdp.solve(MODEL, "magic")
    with pytest.raises(mogt.InvalidConfig, match="solver"):
        mogt._mogt.mdp_solve(json.dumps(MODEL), "magic")


PILE_MODEL = {
    "n": 4,
    "source": 6,
    "actions": [
        {"name": "B", "probs": [0.06, 0.16, 0.16, 0.42, 0.20], "drop_probability": 0.1},
        {"name": "C", "probs": [0.2, 0.8]},
    ],
}


def test_the_default_solver_is_the_clis() -> None:
    assert mogt.mdp.DEFAULT_SOLVER == "exact"
    assert mogt.mdp.solve(MODEL) == mogt.mdp.solve(MODEL, "exact")
    assert mogt.mdp.solve(MODEL)["solver"] == "exact"


@pytest.mark.parametrize("solver", [None, "vi", "pi", "exact"])
def test_pile_models_are_solved_per_transferred_and_left(solver: str | None) -> None:
    report = mogt.mdp.solve(PILE_MODEL, solver)
    assert report["solver"] == (solver or "exact")
    # One row per objects transferred (0..n-1), one entry per objects left (0..source).
    assert len(report["policy"]) == PILE_MODEL["n"]
    assert all(len(row) == PILE_MODEL["source"] + 1 for row in report["policy"])
    assert {a for row in report["policy"] for a in row if a is not None} <= {"B", "C"}
    # Objects dropped on the way make failure possible: success is likely but not certain.
    assert 0.5 < report["success_probability"] < 1.0


def test_pile_solvers_agree_and_bad_pile_models_raise() -> None:
    vi, ex = (mogt.mdp.solve(PILE_MODEL, s) for s in ("vi", "exact"))
    assert vi["policy"] == ex["policy"]
    np.testing.assert_allclose(vi["values"], ex["values"], atol=1e-6)
    bad = copy.deepcopy(PILE_MODEL)
    bad["source"] = 2
    with pytest.raises(mogt.InvalidModel, match="source"):
        mogt.mdp.solve(bad)
