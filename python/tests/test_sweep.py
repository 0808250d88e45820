"""mogt.sweep: the sweep stage from Python writes what `mogt sweep` writes, shards merge."""

from __future__ import annotations

import filecmp
import json
import os
import shutil
import subprocess
from pathlib import Path

import pytest

import mogt

REPO = Path(__file__).resolve().parents[2]


def tiny_config(trials: int = 2) -> dict:
    """The small grid cut to 2 x 2 x 3 pre-grasps: a sweep of seconds."""
    cfg = mogt.sweep.config("small", trials=trials, objects=30, seed=0)
    cfg["grid"]["spread"]["stop_deg"] = 60.0
    cfg["grid"]["f12"]["stop_deg"] = 36.0
    cfg["grid"]["f3"]["stop_deg"] = 24.0
    return cfg


def mogt_cli() -> str | None:
    """The `mogt` binary of this checkout (MOGT_CLI, target/release, or PATH), if built."""
    for candidate in (os.environ.get("MOGT_CLI"), str(REPO / "target" / "release" / "mogt")):
        if candidate and Path(candidate).is_file():
            return candidate
    return shutil.which("mogt")


LOCK_FILE = ".mogt.lock"
"""The directory lock (docs/reliability.md): it stays, holding the last writer's pid, so it is
not part of a sweep's data."""


def data_files(d: Path) -> list[Path]:
    """The files under `d`, relative, without the directory lock."""
    return sorted(p.relative_to(d) for p in d.rglob("*") if p.is_file() and p.name != LOCK_FILE)


def same_tree(a: Path, b: Path) -> None:
    """Asserts two directories hold the same data files with the same bytes."""
    files_a = data_files(a)
    files_b = data_files(b)
    assert (a / LOCK_FILE).is_file() and (b / LOCK_FILE).is_file()
    assert files_a == files_b
    for rel in files_a:
        assert filecmp.cmp(a / rel, b / rel, shallow=False), rel


def test_config_matches_the_cli_defaults() -> None:
    cfg = mogt.sweep.config("small", trials=3, objects=12, seed=7)
    assert cfg["trials"] == 3 and cfg["seed"] == 7 and cfg["scene"]["pile"]["count"] == 12
    assert mogt.sweep.config()["trials"] == 10
    with pytest.raises(mogt.InvalidConfig, match="grid"):
        mogt.sweep.config("huge")


def test_shards_merge_into_the_whole_sweep(tmp_path: Path) -> None:
    cfg = tiny_config()
    whole = mogt.sweep.run(tmp_path / "whole", cfg, threads=1)
    assert whole == {"total": 24, "resumed": 0, "done": 24, "complete": True}
    parts = [tmp_path / f"s{i}" for i in range(3)]
    for i, p in enumerate(parts):
        s = mogt.sweep.run(p, cfg, shard=f"{i}/3", threads=2)
        assert s["complete"] and s["total"] == 8
    assert mogt.sweep.merge(parts, tmp_path / "merged") == 24
    same_tree(tmp_path / "whole", tmp_path / "merged")
    # Resuming a finished directory runs nothing.
    assert mogt.sweep.run(tmp_path / "whole", cfg)["resumed"] == 24


@pytest.mark.skipif(mogt_cli() is None, reason="the mogt CLI is not built (cargo build --release)")
def test_python_sweep_is_byte_identical_to_the_cli(tmp_path: Path) -> None:
    cfg = tiny_config()
    cfg_path = tmp_path / "cfg.json"
    cfg_path.write_text(json.dumps(cfg))
    cli = mogt_cli()
    assert cli is not None
    subprocess.run(
        [cli, "sweep", "--config", str(cfg_path), "--out", str(tmp_path / "cli")],
        check=True,
        capture_output=True,
    )
    mogt.sweep.run(tmp_path / "py", cfg)
    same_tree(tmp_path / "cli", tmp_path / "py")


def test_sweep_errors_are_typed(tmp_path: Path) -> None:
    with pytest.raises(mogt.InvalidConfig, match="shard"):
        mogt.sweep.run(tmp_path / "x", tiny_config(), shard="3/2")
    with pytest.raises(mogt.InvalidConfig, match="sweep config"):
        mogt.sweep.run(tmp_path / "x", {"no_such_field": 1})
    with pytest.raises(mogt.InvalidConfig, match="threads"):
        mogt.sweep.run(tmp_path / "x", tiny_config(), threads=0)
    with pytest.raises(mogt.MogtError):
        mogt.sweep.merge([tmp_path / "absent"], tmp_path / "out")
    # A directory holding another sweep is refused, not overwritten.
    mogt.sweep.run(tmp_path / "a", tiny_config(trials=1))
    with pytest.raises(mogt.InvalidConfig, match="different sweep"):
        mogt.sweep.run(tmp_path / "a", tiny_config(trials=2))
