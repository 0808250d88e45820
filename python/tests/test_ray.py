"""mogt.ray on a local 2-node Ray cluster (ray.cluster_utils.Cluster): a sharded sweep merged
by Ray is byte-identical to the serial sweep, through the object store and a shared path."""

from __future__ import annotations

import subprocess
from pathlib import Path

import pytest

import mogt

ray = pytest.importorskip("ray", reason="Ray is not installed (pip install 'mogt[ray]')")
cluster_utils = pytest.importorskip("ray.cluster_utils")

import mogt.ray  # noqa: E402
from test_sweep import mogt_cli, same_tree, tiny_config  # noqa: E402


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
