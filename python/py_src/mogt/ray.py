"""Scale-out on Ray (``pip install mogt[ray]``): the shards of a sweep as Ray tasks, merged into
the directory ``mogt sweep`` writes, and the transition trials and physics evaluation of
``mogt reproduce`` as Ray tasks (:func:`reproduce`). Ray schedules; mogt adds no scheduler of its
own.

Shard results reach the driver one of two ways (docs/ray.md):

- through Ray's object store (default): each task runs its shard in a private temporary
  directory and returns the files' bytes; the driver writes them out and merges. Works on any
  cluster, no shared file system needed.
- through a shared path (``shared_dir=``): each task writes its shard to
  ``shared_dir/shard-I-of-N`` on a file system every node sees (NFS, a single machine) and
  returns only the path.

:func:`register_rllib` registers every id with RLlib so that an env runner with
``num_envs_per_env_runner=N`` and ``gym_env_vectorize_mode="vector_entry_point"`` steps the
native :class:`mogt.MogtVectorEnv` (N envs in one Rust call) instead of N Python envs.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from pathlib import Path
from typing import Any

from mogt import _mogt
from mogt import reproduce as _reproduce
from mogt import sweep as _sweep
from mogt._json import dumps

__all__ = ["register_rllib", "reproduce", "run_shard", "run_unit", "sweep"]


def _ray() -> Any:
    try:
        import ray
    except ImportError as e:  # pragma: no cover - exercised only without the extra
        raise ImportError("mogt.ray needs Ray: pip install 'mogt[ray]'") from e
    return ray


def _read_tree(root: Path) -> dict[str, bytes]:
    """Every file under ``root``, by path relative to it."""
    return {
        p.relative_to(root).as_posix(): p.read_bytes()
        for p in sorted(root.rglob("*"))
        if p.is_file()
    }


def _write_tree(root: Path, files: dict[str, bytes]) -> None:
    for rel, data in files.items():
        path = root / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(data)


def run_shard(
    config_json: str, index: int, count: int, shared_dir: str | None, threads: int
) -> tuple[dict[str, Any], str | dict[str, bytes]]:
    """The body of one Ray task: runs shard ``index`` of ``count``; returns its summary and
    either the shard directory (``shared_dir`` given) or the shard's files."""
    name = f"shard-{index}-of-{count}"
    cfg = dict(json.loads(config_json))
    if shared_dir is not None:
        out = Path(shared_dir) / name
        summary = _sweep.run(out, cfg, shard=(index, count), threads=threads)
        return summary, str(out)
    with tempfile.TemporaryDirectory(prefix=f"mogt-{name}-") as tmp:
        summary = _sweep.run(tmp, cfg, shard=(index, count), threads=threads)
        return summary, _read_tree(Path(tmp))


def sweep(
    out_dir: str | os.PathLike[str],
    grid: str = "small",
    trials: int = 10,
    seed: int = 0,
    shards: int = 2,
    objects: int = 30,
    *,
    sweep_config: dict[str, Any] | None = None,
    shared_dir: str | os.PathLike[str] | None = None,
    cpus_per_shard: int = 1,
    traces: bool = True,
) -> dict[str, Any]:
    """Runs a sweep as ``shards`` Ray tasks and merges them into ``out_dir``, which then holds
    exactly what ``mogt sweep --grid G --trials T --seed S --objects K --out OUT_DIR`` writes.

    Uses the Ray cluster this process is connected to (``ray.init(address=...)``; Ray starts a
    local one if none). ``sweep_config`` (a full ``SweepConfig`` dict, see
    :func:`mogt.sweep.config`) replaces grid / trials / seed / objects / traces. Each task asks
    Ray for ``cpus_per_shard`` CPUs and runs that many threads. ``shared_dir``: pass shards
    through that path instead of the object store. Returns ``{"out", "merged_trials",
    "shards"}`` (the shard summaries).
    """
    ray = _ray()
    if not isinstance(shards, int) or isinstance(shards, bool) or shards < 1:
        raise _mogt.InvalidConfig(f"shards must be a positive integer, got {shards!r}")
    if cpus_per_shard < 1:
        raise _mogt.InvalidConfig(f"cpus_per_shard must be >= 1, got {cpus_per_shard!r}")
    cfg = sweep_config or _sweep.config(grid, trials, objects, seed, traces)
    config_json = dumps(cfg, "the sweep config")
    out = Path(out_dir)
    task = ray.remote(num_cpus=cpus_per_shard)(run_shard)
    shared = None if shared_dir is None else os.fspath(shared_dir)
    refs = [task.remote(config_json, i, shards, shared, cpus_per_shard) for i in range(shards)]
    results = ray.get(refs)
    out.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=".mogt-shards-", dir=out.parent))
    try:
        inputs: list[str] = []
        for i, (_, payload) in enumerate(results):
            if isinstance(payload, str):
                inputs.append(payload)
            else:
                shard_dir = staging / f"shard-{i}-of-{shards}"
                _write_tree(shard_dir, payload)
                inputs.append(str(shard_dir))
        merged = _sweep.merge(inputs, out)
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    return {"out": str(out), "merged_trials": merged, "shards": [s for s, _ in results]}


def run_unit(out_dir: str, config_json: str, unit_json: str, threads: int) -> str:
    """The body of one reproduce Ray task: runs one unit (a domain's transition trials or one
    Table III cell) of the run ``config_json`` into its file under ``out_dir``; returns the
    file's path."""
    return _mogt.reproduce_unit(out_dir, config_json, unit_json, threads)


REPRODUCE_FAN_OUT = ("transitions", "evaluate")
"""The stages of ``mogt reproduce`` whose units run as Ray tasks, in run order."""


def reproduce(
    out_dir: str | os.PathLike[str] = "runs/reproduce",
    scale: str = "quick",
    domain: str = "both",
    seed: int = 0,
    episodes: int | None = None,
    *,
    config: str | os.PathLike[str] | None = None,
    cpus_per_task: int = 1,
    threads: int = 0,
) -> dict[str, Any]:
    """Runs ``mogt reproduce --out OUT_DIR --scale S --domain D --seed N [--episodes E]
    [--config FILE]`` with its transition trials (one task per domain) and physics evaluation
    (one task per Table III cell) as Ray tasks; ``out_dir`` then holds what the serial run
    writes (bit for bit but for wall times). The other stages (sweep, select, estimator
    training, solve, report) run in this process on ``threads`` workers (0: all cores).

    ``out_dir`` must be on a path every node sees (one machine, NFS): the tasks read the
    trained estimators and solved policies there and write their files there. Each task asks
    Ray for ``cpus_per_task`` CPUs and runs that many threads (the results do not depend on
    it). Rerunning resumes: finished stages and units are kept. Returns what
    :func:`mogt.reproduce.run` returns, plus ``"ray_units"``: the units run per stage.
    """
    ray = _ray()
    if not isinstance(cpus_per_task, int) or isinstance(cpus_per_task, bool) or cpus_per_task < 1:
        raise _mogt.InvalidConfig(f"cpus_per_task must be a positive integer, got {cpus_per_task!r}")
    cfg = _reproduce.config(scale, domain, seed, episodes, config)
    config_json = dumps(cfg, "the reproduce config")
    # Absolute: the tasks do not run in this process's working directory, and the stages
    # record the paths they read (the serial run given the same path writes the same files).
    out = os.path.abspath(os.fspath(out_dir))
    task = ray.remote(num_cpus=cpus_per_task)(run_unit)
    units: dict[str, int] = {}
    for stage in REPRODUCE_FAN_OUT:
        pending = json.loads(_mogt.reproduce_prepare(out, config_json, stage, threads))
        refs = [task.remote(out, config_json, json.dumps(u), cpus_per_task) for u in pending]
        ray.get(refs)
        units[stage] = len(pending)
    summary = _reproduce.run_config(out, cfg, threads)
    summary["ray_units"] = units
    return summary


def _rllib_creator(env_id: str) -> Any:
    """The RLlib env creator of ``env_id``: a native vector env when RLlib asks for
    ``num_envs``, else a single env."""

    def create(env_config: Any) -> Any:
        from mogt.registration import env_class
        from mogt.vector import MogtVectorEnv

        cfg = dict(env_config or {})
        num_envs = cfg.pop("num_envs", None)
        if num_envs is None:
            return env_class(env_id)(env_id=env_id, **cfg)
        # RLlib keeps per-env slices of the returned arrays in its episodes, so they must not
        # be the buffers the next step overwrites.
        cfg.setdefault("copy", True)
        return MogtVectorEnv(int(num_envs), env_id, **cfg)

    return create


def register_rllib(env_ids: list[str] | None = None) -> list[str]:
    """Registers ``env_ids`` (default: every mogt id) with RLlib's env registry under their
    Gymnasium ids; returns the ids. Configure the algorithm with
    ``.environment("mogt/TransferModel-v0", env_config={...})`` and
    ``.env_runners(num_envs_per_env_runner=64, gym_env_vectorize_mode="vector_entry_point")``
    to sample from the native vector env (docs/rllib.md)."""
    _ray()
    from ray.tune.registry import register_env

    from mogt.registration import env_ids as all_ids

    ids = list(env_ids) if env_ids is not None else all_ids()
    for env_id in ids:
        register_env(env_id, _rllib_creator(env_id))
    return ids
