"""``mogt reproduce`` from Python: the paper's Tables I-III end to end (docs/reproduce.md), the
same Rust stages as the CLI, run with the GIL released; every stage is cached under the output
directory, so a rerun resumes. :func:`mogt.ray.reproduce` runs its physics evaluation and
transition trials as Ray tasks.
"""

from __future__ import annotations

import json
import os
from typing import Any

from mogt import _mogt
from mogt._json import dumps
from mogt.sweep import PathLike

__all__ = ["SCALES", "DOMAINS", "config", "run", "run_config"]

SCALES = ("quick", "paper")
"""The documented scales: ``quick`` (at most 10 minutes on 2 cores) and ``paper`` (the paper's
counts). The CLI's hidden ``test`` scale (seconds, not a measurement) is accepted too."""

DOMAINS = ("sim", "real", "both")
"""The domains of Tables II-III (``real`` still selects the grasp types in sim)."""


def config(
    scale: str = "quick",
    domain: str = "both",
    seed: int = 0,
    episodes: int | None = None,
    config: PathLike | None = None,
) -> dict[str, Any]:
    """The ``ReproduceConfig`` that ``mogt reproduce --scale S --domain D --seed N
    [--episodes E] [--config FILE]`` runs: the scale's, the JSON file ``config`` laid over it
    (unknown fields rejected), then ``episodes`` physics episodes per Table III cell."""
    text = _mogt.reproduce_config_json(
        str(scale),
        str(domain),
        int(seed),
        None if episodes is None else int(episodes),
        None if config is None else os.fspath(config),
    )
    cfg: dict[str, Any] = json.loads(text)
    return cfg


# `run` takes a parameter named `config` (the CLI's flag), which hides the function there.
_config = config


def run_config(out_dir: PathLike, cfg: dict[str, Any], threads: int = 0) -> dict[str, Any]:
    """Runs (or resumes) the reproduction ``cfg`` (a :func:`config` dict) into ``out_dir``; see
    :func:`run`."""
    text = _mogt.reproduce_run(os.fspath(out_dir), dumps(cfg, "the reproduce config"), threads)
    summary: dict[str, Any] = json.loads(text)
    return summary


def run(
    out_dir: PathLike = "runs/reproduce",
    scale: str = "quick",
    domain: str = "both",
    seed: int = 0,
    episodes: int | None = None,
    config: PathLike | None = None,
    threads: int = 0,
) -> dict[str, Any]:
    """Runs (or resumes) ``mogt reproduce --out OUT_DIR --scale S --domain D --seed N
    [--episodes E] [--config FILE] [--threads T]``: the stages under ``out_dir``, then
    ``report.md``, ``report.json`` and ``figures/``. ``threads`` (0: all cores) does not change
    the results.

    Returns ``{"out", "stages": [{"name", "status", "seconds"}], "report"}``: ``status`` is
    ``"computed"`` or ``"cached"``, ``report`` the contents of ``report.json``. Raises
    :class:`mogt.InvalidConfig` for an unknown scale or domain or an invalid override,
    :class:`mogt.MissingFile` for a missing ``config`` file.
    """
    cfg = _config(scale, domain, seed, episodes, config)
    return run_config(out_dir, cfg, threads)
