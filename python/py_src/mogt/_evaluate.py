"""``mogt.mdp.evaluate``: exact statistics of a policy on a MOGT model (``mogt evaluate``)."""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from mogt import _mogt
from mogt._json import dumps


def evaluate(
    model: Mapping[str, Any] | str,
    policy: str | Sequence[str | int] | Mapping[str, Any],
    *,
    episodes: int = 0,
    seed: int = 0,
    max_steps: int = 100_000,
) -> dict[str, Any]:
    """Evaluates a policy on a (plain) MOGT model exactly: the report of ``mogt evaluate``.

    ``policy`` is ``"optimal"``, ``"naive"`` or ``"single"`` (or a policy file path), a
    sequence giving the action of each state ``s = 0..n-1`` by name (``"BEPG"``) or index, or a
    policy-file dict (``{"policy": [...]}``; a ``solve`` result is one). Returns
    ``expected_lifts``, ``expected_transfers``, ``success_probability`` and ``value`` from state
    0 and the per-state ``actions``; with ``episodes > 0`` also a seeded Monte Carlo
    cross-check under ``monte_carlo``. numpy integers are accepted wherever ints are.
    """
    text = model if isinstance(model, str) else dumps(dict(model), "the model", _mogt.InvalidModel)
    if isinstance(policy, str):
        policy_json = json.dumps(policy)
    else:
        if not isinstance(policy, Mapping):
            policy = {"policy": _action_names(text, policy)}
        policy_json = dumps(dict(policy), "the policy", _mogt.InvalidModel)
    return dict(json.loads(_mogt.mdp_evaluate(text, policy_json, episodes, seed, max_steps)))


def _action_names(model_json: str, policy: Sequence[str | int]) -> list[str]:
    """The policy table as action names (indices looked up in the model's action list)."""
    try:
        actions = [a["name"] for a in json.loads(model_json)["actions"]]
    except (ValueError, KeyError, TypeError) as e:
        raise _mogt.InvalidModel(f"the model has no readable `actions` list: {e}") from None
    out: list[str] = []
    for s, a in enumerate(policy):
        if isinstance(a, str):
            out.append(a)
        elif isinstance(a, (int, np.integer)) and not isinstance(a, (bool, np.bool_)):
            if not 0 <= int(a) < len(actions):
                raise _mogt.InvalidModel(
                    f"policy[{s}]: action index {int(a)} is out of range (the model has "
                    f"{len(actions)} actions)"
                )
            out.append(actions[int(a)])
        else:
            raise _mogt.InvalidModel(
                f"policy[{s}]: expected an action name or index, got {type(a).__name__}"
            )
    return out
