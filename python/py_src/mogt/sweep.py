"""The sweep stage of the paper pipeline (``mogt sweep``) from Python: SFR trials from every
pre-grasp of a grid, sharded and merged exactly as the CLI does (the same Rust functions, run
with the GIL released). :mod:`mogt.ray` runs the shards as Ray tasks.
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterable, Mapping
from typing import Any, Union

from mogt import _mogt
from mogt._json import dumps

PathLike = Union[str, "os.PathLike[str]"]
"""A file-system path."""

GRIDS = ("paper", "small")
"""Pre-grasp grids: the paper's 9,000 pre-grasps, or a 480-pre-grasp subset of it."""


def config(
    grid: str = "paper",
    trials: int | None = None,
    objects: int | None = None,
    seed: int | None = None,
    traces: bool = True,
) -> dict[str, Any]:
    """The ``SweepConfig`` that ``mogt sweep --grid G --trials T --objects K --seed S`` runs
    (``None``: the CLI's default, 10 trials, 30 objects, seed 0); ``traces=False`` is
    ``--no-traces``."""
    text = _mogt.sweep_config_json(
        grid,
        None if trials is None else int(trials),
        None if objects is None else int(objects),
        None if seed is None else int(seed),
        bool(traces),
    )
    cfg: dict[str, Any] = json.loads(text)
    return cfg


def parse_shard(shard: str | tuple[int, int] | None) -> tuple[int, int]:
    """``"I/N"`` or ``(I, N)`` as ``(I, N)``; ``None`` is the whole sweep ``(0, 1)``."""
    if shard is None:
        return (0, 1)
    if isinstance(shard, str):
        i, sep, n = shard.partition("/")
        if not sep or not i.strip().isdigit() or not n.strip().isdigit():
            raise _mogt.InvalidConfig(f"shard: expected 'I/N', got {shard!r}")
        return (int(i), int(n))
    index, count = shard
    return (int(index), int(count))


def run(
    out_dir: PathLike,
    sweep_config: Mapping[str, Any] | None = None,
    *,
    shard: str | tuple[int, int] | None = None,
    threads: int | None = None,
) -> dict[str, Any]:
    """Runs the sweep (or one shard ``"I/N"`` of it) into ``out_dir``, as ``mogt sweep --out``.

    ``sweep_config`` defaults to :func:`config` ``()`` (the paper grid). A directory that holds
    the same sweep is resumed. ``threads`` (default: all cores) does not change the records.
    Returns ``{"total", "resumed", "done", "complete"}`` (trial counts of the shard).
    """
    cfg = config() if sweep_config is None else dict(sweep_config)
    index, count = parse_shard(shard)
    text = _mogt.sweep_run(
        os.fspath(out_dir), dumps(cfg, "the sweep config"), index, count, threads
    )
    summary: dict[str, Any] = json.loads(text)
    return summary


def merge(inputs: Iterable[PathLike], out_dir: PathLike) -> int:
    """Merges complete shards (the directories ``run(..., shard=...)`` wrote) into one sweep
    directory, as ``mogt sweep merge``; returns the number of trials merged."""
    return int(_mogt.sweep_merge([os.fspath(p) for p in inputs], os.fspath(out_dir)))
