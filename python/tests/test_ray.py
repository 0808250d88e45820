"""mogt.ray on a local 2-node Ray cluster (ray.cluster_utils.Cluster): a sharded sweep merged
by Ray is byte-identical to the serial sweep, through the object store and a shared path, and
a reproduction whose transition trials and physics cells ran as Ray tasks writes what the
serial `mogt reproduce` writes."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import pytest

import mogt

ray = pytest.importorskip("ray", reason="Ray is not installed (pip install 'mogt[ray]')")
cluster_utils = pytest.importorskip("ray.cluster_utils")

import mogt.ray  # noqa: E402
from test_sweep import data_files, mogt_cli, same_tree, tiny_config  # noqa: E402


@pytest.fixture(scope="module")
def cluster():  # type: ignore[no-untyped-def]
    """Two Ray nodes of one CPU each on this machine (Ray picks the node address)."""
    c = cluster_utils.Cluster(
        initialize_head=True,
        head_node_args={"num_cpus": 1, "include_dashboard": False},
    )
    c.add_node(num_cpus=1)
    ray.init(address=c.address, include_dashboard=False, log_to_driver=False)
    try:
        yield c
    finally:
        ray.shutdown()
        c.shutdown()


def test_two_shard_small_sweep_is_byte_identical_to_the_serial_sweep(cluster, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    """The acceptance case: the small grid (480 pre-grasps), 30 objects, seed 0, 2 shards; one
    trial per pre-grasp to keep the test short (benchmarks/RESULTS.md times 10 trials)."""
    assert len(ray.nodes()) == 2
    cfg = mogt.sweep.config("small", trials=1, objects=30, seed=0)
    serial = tmp_path / "serial"
    cli = mogt_cli()
    if cli is not None:
        subprocess.run(
            [cli, "sweep", "--grid", "small", "--trials", "1", "--objects", "30", "--seed", "0",
             "--out", str(serial)],
            check=True,
            capture_output=True,
        )
    else:
        mogt.sweep.run(serial, cfg)
    out = mogt.ray.sweep(tmp_path / "ray", grid="small", trials=1, seed=0, shards=2, objects=30)
    assert out["merged_trials"] == 480
    assert [s["total"] for s in out["shards"]] == [240, 240]
    same_tree(serial, tmp_path / "ray")
    # Nothing of the staging is left beside the output.
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ray", "serial"]


def test_shared_dir_mode_and_more_shards_than_nodes(cluster, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    cfg = tiny_config()
    mogt.sweep.run(tmp_path / "serial", cfg)
    shared = tmp_path / "shared"
    out = mogt.ray.sweep(tmp_path / "ray", sweep_config=cfg, shards=3, shared_dir=shared)
    assert out["merged_trials"] == 24
    same_tree(tmp_path / "serial", tmp_path / "ray")
    assert sorted(p.name for p in shared.iterdir()) == [f"shard-{i}-of-3" for i in range(3)]


def test_bad_arguments_raise_before_any_task(cluster, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(mogt.InvalidConfig, match="shards"):
        mogt.ray.sweep(tmp_path / "x", shards=0)
    with pytest.raises(mogt.InvalidConfig, match="grid"):
        mogt.ray.sweep(tmp_path / "x", grid="huge")


WALL_TIMES = {"seconds", "wall_s_per_episode", "train_seconds", "samples_per_second"}
"""The fields of a reproduce directory that hold wall times (they differ run to run)."""


def without_wall_times(value: object) -> object:
    """A JSON document without its wall-time fields."""
    if isinstance(value, dict):
        return {k: without_wall_times(v) for k, v in value.items() if k not in WALL_TIMES}
    if isinstance(value, list):
        return [without_wall_times(v) for v in value]
    return value


def same_run(a: Path, b: Path) -> list[str]:
    """Asserts two reproduce directories hold the same files, byte for byte but for wall
    times; returns the files that differ in wall times only."""
    assert data_files(a) == data_files(b)
    timed = []
    for rel in data_files(a):
        x, y = (a / rel).read_bytes(), (b / rel).read_bytes()
        if x != y:
            assert rel.suffix == ".json", rel
            assert without_wall_times(json.loads(x)) == without_wall_times(json.loads(y)), rel
            timed.append(rel.as_posix())
    return timed


def test_reproduce_units_as_ray_tasks_write_the_serial_run(cluster, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    """Both domains on the `test` scale: 2 transitions tasks, 12 physics-cell tasks."""
    out = tmp_path / "run"
    args = ["--scale", "test", "--domain", "both", "--seed", "5", "--out", str(out)]
    cli = mogt_cli()
    if cli is not None:
        subprocess.run([cli, "reproduce", *args], check=True, capture_output=True)
    else:
        mogt.reproduce.run(out, scale="test", domain="both", seed=5)
    # The stages record the paths they read: the Ray run gets the same one.
    out.rename(tmp_path / "serial")
    result = mogt.ray.reproduce(out, scale="test", domain="both", seed=5)
    assert result["ray_units"] == {"transitions": 2, "evaluate": 12}
    status = {s["name"]: s["status"] for s in result["stages"]}
    # Each fan-out stage is finished locally from the tasks' files: transitions when the
    # evaluation was prepared, the evaluation by the final run.
    assert status["transitions"] == "cached" and status["evaluate"] == "computed"
    assert (out / "report.json").read_bytes() == (tmp_path / "serial" / "report.json").read_bytes()
    timed = same_run(tmp_path / "serial", out)
    allowed = (
        "stage.json",
        "evaluate/",
        "models/",
        "models_counterfactual/",
        "models_real_only/",
        "models_real_only_counterfactual/",
    )
    assert all(any(a in t for a in allowed) for t in timed), timed
    # A rerun finds every unit done.
    again = mogt.ray.reproduce(out, scale="test", domain="both", seed=5)
    assert again["ray_units"] == {"transitions": 0, "evaluate": 0}
    assert {s["status"] for s in again["stages"]} == {"cached"}


def test_reproduce_bad_arguments_raise_before_any_task(cluster, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(mogt.InvalidConfig, match="cpus_per_task"):
        mogt.ray.reproduce(tmp_path / "r", scale="test", cpus_per_task=0)
    with pytest.raises(mogt.InvalidConfig, match="scale"):
        mogt.ray.reproduce(tmp_path / "r", scale="fast")
    assert not (tmp_path / "r").exists()
