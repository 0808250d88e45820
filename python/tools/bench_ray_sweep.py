#!/usr/bin/env python3
"""Times `mogt.ray.sweep` on a local Ray cluster with 2 workers (2 nodes of 1 CPU) against 1
worker (1 node of 1 CPU), same sweep, and checks both outputs are byte-identical.

Usage: python python/tools/bench_ray_sweep.py [--trials 10] [--shards 2] [--out DIR]
Prints one JSON line per run and a summary (benchmarks/RESULTS.md, "Ray sweep").
"""

from __future__ import annotations

import argparse
import filecmp
import json
import os
import resource
import shutil
import tempfile
import time
from pathlib import Path

import ray
from ray.cluster_utils import Cluster

import mogt.ray


def run(nodes: int, out: Path, args: argparse.Namespace) -> dict[str, object]:
    c = Cluster(initialize_head=True, head_node_args={"num_cpus": 1, "include_dashboard": False})
    for _ in range(nodes - 1):
        c.add_node(num_cpus=1)
    ray.init(address=c.address, include_dashboard=False, log_to_driver=False)
    try:
        # Warm the workers (imports) so the timing is the sweep's.
        ray.get([ray.remote(num_cpus=1)(lambda: __import__("mogt")).remote() for _ in range(nodes)])
        load0 = os.getloadavg()[0]
        t0 = time.perf_counter()
        r = mogt.ray.sweep(out, grid="small", trials=args.trials, seed=0, shards=args.shards,
                           objects=30)
        secs = time.perf_counter() - t0
    finally:
        ray.shutdown()
        c.shutdown()
    return {"workers": nodes, "seconds": round(secs, 2), "trials": r["merged_trials"],
            "load_before": load0, "load_after": os.getloadavg()[0]}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--trials", type=int, default=10)
    p.add_argument("--shards", type=int, default=2)
    p.add_argument("--out", type=Path, default=None)
    args = p.parse_args()
    root = args.out or Path(tempfile.mkdtemp(prefix="mogt-ray-bench-"))
    results = []
    for nodes in (2, 1):
        out = root / f"workers-{nodes}"
        shutil.rmtree(out, ignore_errors=True)
        results.append(run(nodes, out, args))
        print(json.dumps(results[-1]), flush=True)
    a, b = root / "workers-2", root / "workers-1"
    files = sorted(q.relative_to(a) for q in a.rglob("*") if q.is_file())
    same = files == sorted(q.relative_to(b) for q in b.rglob("*") if q.is_file()) and all(
        filecmp.cmp(a / f, b / f, shallow=False) for f in files
    )
    print(json.dumps({
        "speedup_2_vs_1": round(results[1]["seconds"] / results[0]["seconds"], 2),  # type: ignore[operator]
        "byte_identical": same,
        "cpus_on_machine": os.cpu_count(),
        "driver_max_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss // 1024,
    }))


if __name__ == "__main__":
    main()
