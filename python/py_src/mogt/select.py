"""The selection stage of the paper pipeline (``mogt select``) from Python: CPPG (1, 2, 3),
BEPG, MCPG and their end-grasps from a finished sweep, with the MDP model of the measured
outcomes, Table I and the plots (the same Rust function as the CLI, run with the GIL released).
"""

from __future__ import annotations

import json
import os
import warnings
from typing import Any

from mogt import _mogt
from mogt.sweep import PathLike

__all__ = ["run"]


def run(
    sweep_dir: PathLike,
    out: PathLike = "grasps.json",
    *,
    config: PathLike | None = None,
    eval_trials: int | None = None,
    threads: int | None = None,
) -> dict[str, Any]:
    """Selects the grasp types of the sweep ``sweep_dir`` into ``out`` (grasps.json;
    selection.json, model.json, table1.md and plots/ go beside it), as ``mogt select SWEEP_DIR
    --out OUT [--config FILE] [--eval-trials T] [--threads N]``.

    ``config``: a JSON ``SelectConfig`` file (default: the defaults); ``eval_trials`` overrides
    its field (SFR trials per re-evaluated pre-grasp); ``threads`` (default: all cores) does not
    change the results. Returns what the CLI prints, ``{"out", "grasps": [{"name",
    "pre_grasp_deg", "mean_held", "probs", "trials"}]}``, plus ``"trials"`` and
    ``"complete_trials"``; an incomplete sweep is selected from as it is, with a warning.
    Raises :class:`mogt.MissingFile` for a missing sweep or config, :class:`mogt.InvalidConfig`
    for invalid values.
    """
    text = _mogt.select_run(
        os.fspath(sweep_dir),
        os.fspath(out),
        None if config is None else os.fspath(config),
        None if eval_trials is None else int(eval_trials),
        None if threads is None else int(threads),
    )
    summary: dict[str, Any] = json.loads(text)
    if summary["trials"] < summary["complete_trials"]:
        warnings.warn(
            f"{os.fspath(sweep_dir)} holds {summary['trials']} of {summary['complete_trials']}"
            " trials; selected from what is there",
            RuntimeWarning,
            stacklevel=2,
        )
    return summary
