"""mogt.select and mogt.reproduce: the CLI's select and reproduce stages from Python, on the
reproduce command's hidden `test` scale (seconds), with the GIL released and typed errors."""

from __future__ import annotations

import json
import subprocess
import threading
import time
from pathlib import Path

import pytest

import mogt
from test_sweep import data_files, mogt_cli, same_tree

TEST_SCALE = mogt.reproduce.config("test", "sim", seed=3)
"""The configuration `mogt reproduce --scale test --domain sim --seed 3` runs."""


@pytest.fixture(scope="module")
def sweep_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The test scale's sweep (64 pre-grasps x 2 trials, 12 objects)."""
    d = tmp_path_factory.mktemp("sweep") / "sweep"
    mogt.sweep.run(d, TEST_SCALE["sweep"])
    return d


@pytest.fixture(scope="module")
def select_config(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The test scale's selection config as a `--config` file."""
    p = tmp_path_factory.mktemp("cfg") / "select.json"
    p.write_text(json.dumps(TEST_SCALE["select"]))
    return p


def test_select_writes_what_the_cli_writes(sweep_dir: Path, select_config: Path, tmp_path: Path) -> None:
    out = tmp_path / "py" / "grasps.json"
    summary = mogt.select.run(sweep_dir, out, config=select_config, threads=2)
    assert summary["out"] == str(out)
    assert summary["trials"] == summary["complete_trials"] == 128
    names = [g["name"] for g in summary["grasps"]]
    assert {"bepg", "mcpg"} <= set(names), names
    for g in summary["grasps"]:
        assert abs(sum(g["probs"]) - 1.0) < 1e-9 and g["trials"] == TEST_SCALE["select"]["eval_trials"]
    for name in ("grasps.json", "selection.json", "model.json", "table1.md"):
        assert (out.parent / name).stat().st_size > 0, name
    cli = mogt_cli()
    if cli is None:
        pytest.skip("the mogt CLI is not built (cargo build --release)")
    cli_out = tmp_path / "cli" / "grasps.json"
    printed = subprocess.run(
        [cli, "select", str(sweep_dir), "--out", str(cli_out), "--config", str(select_config)],
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    expected = json.loads(printed)
    assert {k: v for k, v in summary.items() if k != "out" and "trials" not in k} == {
        k: v for k, v in expected.items() if k != "out"
    }
    assert data_files(out.parent) == data_files(cli_out.parent)
    for rel in data_files(out.parent):
        assert (out.parent / rel).read_bytes() == (cli_out.parent / rel).read_bytes(), rel


def test_select_errors_are_typed(sweep_dir: Path, select_config: Path, tmp_path: Path) -> None:
    with pytest.raises(mogt.MissingFile) as missing:
        mogt.select.run(tmp_path / "no-sweep", tmp_path / "g.json")
    assert isinstance(missing.value, FileNotFoundError)
    with pytest.raises(mogt.MissingFile):
        mogt.select.run(sweep_dir, tmp_path / "g.json", config=tmp_path / "absent.json")
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"no_such_field": 1}))
    with pytest.raises(mogt.InvalidConfig, match="no_such_field") as invalid:
        mogt.select.run(sweep_dir, tmp_path / "g.json", config=bad)
    assert isinstance(invalid.value, ValueError)
    with pytest.raises(mogt.InvalidConfig, match="threads"):
        mogt.select.run(sweep_dir, tmp_path / "g.json", threads=0)
    # Nothing was written by the refused calls.
    assert not (tmp_path / "g.json").exists()


def test_select_warns_on_an_incomplete_sweep(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    # The native call as it answers for an interrupted sweep (64 of 128 trials).
    answer = {"out": "g.json", "grasps": [], "trials": 64, "complete_trials": 128}
    monkeypatch.setattr(mogt.select._mogt, "select_run", lambda *a: json.dumps(answer))
    with pytest.warns(RuntimeWarning, match="64 of 128"):
        assert mogt.select.run(tmp_path, "g.json") == answer


def test_reproduce_config_follows_the_cli_flags(tmp_path: Path) -> None:
    quick = mogt.reproduce.config()
    assert quick["scale"] == "quick" and quick["domains"] == ["sim", "real"]
    assert mogt.reproduce.config("test", "real", episodes=7)["evaluation"]["episodes"] == 7
    patch = tmp_path / "over.json"
    patch.write_text(json.dumps({"evaluation": {"max_steps": 9}}))
    over = mogt.reproduce.config("test", "sim", config=patch)
    assert over["evaluation"]["max_steps"] == 9
    assert over["evaluation"]["episodes"] == TEST_SCALE["evaluation"]["episodes"]


def test_reproduce_errors_are_typed(tmp_path: Path) -> None:
    with pytest.raises(mogt.InvalidConfig, match="scale") as e:
        mogt.reproduce.run(tmp_path / "r", scale="fast")
    assert isinstance(e.value, ValueError)
    with pytest.raises(mogt.InvalidConfig, match="domain"):
        mogt.reproduce.run(tmp_path / "r", scale="test", domain="moon")
    with pytest.raises(mogt.MissingFile) as missing:
        mogt.reproduce.run(tmp_path / "r", scale="test", config=tmp_path / "absent.json")
    assert isinstance(missing.value, FileNotFoundError)
    patch = tmp_path / "bad.json"
    patch.write_text(json.dumps({"evaluation": {"episode": 7}}))
    with pytest.raises(mogt.InvalidConfig, match="episode"):
        mogt.reproduce.run(tmp_path / "r", scale="test", config=patch)
    with pytest.raises(mogt.InvalidConfig, match="episodes"):
        mogt.reproduce.run(tmp_path / "r", scale="test", episodes=0)
    assert not (tmp_path / "r").exists(), "refused before any stage ran"


def test_reproduce_runs_the_stages_with_the_gil_released(tmp_path: Path) -> None:
    out = tmp_path / "run"
    result: dict = {}
    ticks = 0

    def work() -> None:
        result.update(mogt.reproduce.run(out, scale="test", domain="sim", seed=3, threads=2))

    t = threading.Thread(target=work)
    t.start()
    while t.is_alive():
        ticks += 1
        time.sleep(0.01)
    t.join()
    # The run takes seconds; a held GIL would have stopped this loop for all of them.
    assert ticks > 50, ticks
    stages = [(s["name"], s["status"]) for s in result["stages"]]
    assert [n for n, _ in stages] == [
        "sweep", "select", "dataset", "train", "transitions", "solve", "evaluate"
    ]
    assert all(s == "computed" for _, s in stages)
    assert result["report"] == json.loads((out / "report.json").read_text())
    assert {r["domain"] for r in result["report"]["table3"]} == {"sim"}
    # A rerun takes every stage from the cache and writes the same report.
    before = (out / "report.json").read_bytes()
    again = mogt.reproduce.run(out, scale="test", domain="sim", seed=3)
    assert {s["status"] for s in again["stages"]} == {"cached"}
    assert (out / "report.json").read_bytes() == before
    cli = mogt_cli()
    if cli is not None:
        # The CLI on the same directory finds every stage cached: the same configuration.
        printed = subprocess.run(
            [cli, "reproduce", "--scale", "test", "--domain", "sim", "--seed", "3", "--out", str(out)],
            check=True,
            capture_output=True,
            text=True,
        ).stdout
        assert "Computed" not in printed, printed
        assert (out / "report.json").read_bytes() == before
