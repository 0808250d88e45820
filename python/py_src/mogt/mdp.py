"""The MDP-MOGT solvers of the Rust crate ``mogt-mdp``, callable on plain Python dicts."""

from __future__ import annotations

import json
from collections.abc import Mapping
from typing import Any

from mogt import _mogt

SOLVERS = ("vi", "pi", "exact")
"""Solver names: value iteration, policy iteration, exact backward induction (monotone models)."""

DEFAULT_SOLVER: str = _mogt.mdp_default_solver()
"""The solver used when none is named: the same as ``mogt solve``'s (``"exact"``)."""


def solve(model: Mapping[str, Any] | str, solver: str | None = None) -> dict[str, Any]:
    """Solves an MDP given as the model dict (or JSON text) ``mogt solve`` reads.

    Both MODEL.json forms are accepted: the paper's model, and the pile-aware model (one with a
    top-level ``source``), whose report gives the policy and values per (transferred, left).
    ``solver`` defaults to :data:`DEFAULT_SOLVER`, as in ``mogt solve``.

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
    if solver is not None and solver not in SOLVERS:
        raise _mogt.InvalidConfig(f"unknown solver {solver!r}; expected one of {SOLVERS}")
    return dict(json.loads(_mogt.mdp_solve(text, solver)))


# Policy evaluation lives in its own module; it is part of this one's API.
from mogt._evaluate import evaluate as evaluate  # noqa: E402
