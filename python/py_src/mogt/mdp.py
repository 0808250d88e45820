"""The MDP-MOGT solvers of the Rust crate ``mogt-mdp``, callable on plain Python dicts."""

from __future__ import annotations

import json
from collections.abc import Mapping
from typing import Any

from mogt import _mogt

SOLVERS = ("vi", "pi", "exact")
"""Solver names: value iteration, policy iteration, exact backward induction (monotone models)."""


def solve(model: Mapping[str, Any] | str, solver: str = "vi") -> dict[str, Any]:
    """Solves an MDP given as the model dict (or JSON text) ``mogt solve`` reads.

    Returns the report dict of ``mogt solve`` (same schema). Raises ``mogt.InvalidModel`` for a
    malformed or inconsistent model, ``mogt.InvalidConfig`` for an unknown solver name and
    ``mogt.SolverError`` when the solver fails.
    """
    if isinstance(model, str):
        text = model
    else:
        try:
            text = json.dumps(model, allow_nan=False)
        except (TypeError, ValueError) as e:
            raise _mogt.InvalidModel(f"the model is not JSON-serialisable: {e}") from None
    if solver not in SOLVERS:
        raise _mogt.InvalidConfig(f"unknown solver {solver!r}; expected one of {SOLVERS}")
    return dict(json.loads(_mogt.mdp_solve(text, solver)))


# Policy evaluation lives in its own module; it is part of this one's API.
from mogt._evaluate import evaluate as evaluate  # noqa: E402
