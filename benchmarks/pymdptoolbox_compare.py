#!/usr/bin/env python3
"""Side-by-side: `mogt solve --solver vi` (whole process) vs pymdptoolbox's ValueIteration
(scipy sparse, epsilon 1e-6) on the same MOGT model, n = 1e3, 4 actions, q = 5, discount 0.95.

Usage: python benchmarks/pymdptoolbox_compare.py [--mogt target/release/mogt] [--n 1000]
Needs numpy, scipy, pymdptoolbox (e.g. a venv: pip install pymdptoolbox scipy numpy) and,
optionally, hyperfine (otherwise a Python loop times the mogt process).

The pymdptoolbox time is measured in-process around ValueIteration(...) construction + run()
only (no interpreter start, import or matrix building), which favours pymdptoolbox.
Prints a JSON summary with wall-clock and CPU-time ratios (CPU time is robust to a loaded
machine, where a short process waits for a core far longer than it runs); both solvers' policies
and values are checked against each other.
"""
import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np
import scipy.sparse as sp

# --- compatibility shim: pymdptoolbox 4.0b3 (2015) predates numpy 2 and scipy >= 1.11. -----
# With numpy 2.4 / scipy 1.16 the only old API it touches is `matrix.A1` (np.matrix still
# exists), so nothing must be patched; the shim restores removed numpy aliases should a future
# release drop more, and silences scipy's warning about its `matrix >= 0` stochasticity check.
import warnings  # noqa: E402

for alias, real in (("float", float), ("int", int), ("bool", bool)):
    if alias not in np.__dict__:
        setattr(np, alias, real)
warnings.filterwarnings("ignore", category=sp.SparseEfficiencyWarning)
import mdptoolbox.mdp  # noqa: E402

BENCH_ACTIONS = [
    ("BEPG", [0.06, 0.16, 0.16, 0.42, 0.15, 0.05]),
    ("CPPG1", [0.24, 0.52, 0.20, 0.03, 0.005, 0.005]),
    ("CPPG2", [0.03, 0.22, 0.51, 0.20, 0.03, 0.01]),
    ("CPPG3", [0.01, 0.08, 0.28, 0.38, 0.21, 0.04]),
]


def model_json(n, discount=0.95):
    """The same model as benchmarks/solve.rs::bench_model."""
    return {
        "n": n,
        "actions": [{"name": a, "probs": p} for a, p in BENCH_ACTIONS],
        "discount": discount,
    }


def expand(model):
    """MODEL.json -> pymdptoolbox P (list of A csr S x S) and R (S x A), from the rules in docs/mdp.md.
    States 0..n-1 transient, n goal, n+1 failure (both absorbing, reward 0)."""
    n = model["n"]
    goal_r = model.get("goal_reward", 100000.0)
    pen = model.get("overshoot_penalty", -1000.0)
    rule = model.get("overshoot_reward", "penalty")
    terminal = model.get("semantics", "return") == "terminal"
    S = n + 2
    P, R = [], np.zeros((S, len(model["actions"])))
    for a, act in enumerate(model["actions"]):
        rows, cols, vals = [], [], []
        for s in range(n):
            for k, p in enumerate(act["probs"]):
                if p == 0.0:
                    continue
                t = s + k
                if t < n:
                    nxt, r = t, -(n - t)
                elif t == n:
                    nxt, r = n, goal_r
                else:
                    d = n - s
                    r = {"penalty": pen, "state": -d, "state+penalty": -d + pen}[rule]
                    nxt = n + 1 if terminal else s
                rows.append(s), cols.append(nxt), vals.append(p)
                R[s, a] += p * r
        for s in (n, n + 1):
            rows.append(s), cols.append(s), vals.append(1.0)
        P.append(sp.csr_matrix((vals, (rows, cols)), shape=(S, S)))
    return P, R


def time_pymdptoolbox(P, R, discount, repeats):
    """Median wall and CPU seconds of ValueIteration(...) + run()."""
    wall, cpu, vi = [], [], None
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        vi = mdptoolbox.mdp.ValueIteration(P, R, discount, epsilon=1e-6, max_iter=100000)
        vi.run()
        wall.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    return statistics.median(wall), statistics.median(cpu), vi


def time_mogt(mogt, model_path, runs):
    """Times `mogt solve MODEL --solver vi` printing SOLUTION.json to stdout (hyperfine sends it
    to /dev/null), the contract's default mode; `--out` adds an atomic file write + rename."""
    cmd = [mogt, "solve", model_path, "--solver", "vi"]
    if shutil.which("hyperfine"):
        with tempfile.NamedTemporaryFile(suffix=".json", delete=False) as f:
            export = f.name
        subprocess.run(
            ["hyperfine", "-N", "--warmup", "5", "--runs", str(runs), "--export-json", export,
             " ".join(cmd)],
            check=True, stdout=subprocess.DEVNULL,
        )
        with open(export) as f:
            res = json.load(f)["results"][0]
        os.unlink(export)
        return res["median"], res["user"] + res["system"], "hyperfine -N (median wall, mean CPU)"
    times, cpu = [], []
    for _ in range(runs):
        t0 = time.perf_counter()
        r0 = os.times()
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
        r1 = os.times()
        times.append(time.perf_counter() - t0)
        cpu.append((r1.children_user - r0.children_user) + (r1.children_system - r0.children_system))
    return statistics.median(times), statistics.mean(cpu), "python subprocess loop (median wall)"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--mogt", default=os.path.join(
        os.environ.get("CARGO_TARGET_DIR", "target"), "release", "mogt"))
    ap.add_argument("--n", type=int, default=1000)
    ap.add_argument("--repeats", type=int, default=5, help="pymdptoolbox runs (median)")
    ap.add_argument("--runs", type=int, default=300, help="mogt process runs (median)")
    args = ap.parse_args()

    model = model_json(args.n)
    tmp = tempfile.mkdtemp()
    model_path = os.path.join(tmp, "model.json")
    out_path = os.path.join(tmp, "solution.json")
    with open(model_path, "w") as f:
        json.dump(model, f)

    P, R = expand(model)
    py_time, py_cpu, vi = time_pymdptoolbox(P, R, model["discount"], args.repeats)
    mogt_time, mogt_cpu, how = time_mogt(args.mogt, model_path, args.runs)
    subprocess.run([args.mogt, "solve", model_path, "--solver", "vi", "--out", out_path], check=True)
    with open(out_path) as f:
        sol = json.load(f)

    names = [a for a, _ in BENCH_ACTIONS]
    ours_v = np.array(sol["values"])
    theirs_v = np.array(vi.V[: args.n])
    theirs_pi = [names[a] for a in vi.policy[: args.n]]
    # pymdptoolbox guarantees an epsilon-optimal policy: its values are within its own bound.
    max_rel = float(np.max(np.abs(ours_v - theirs_v) / np.maximum(1.0, np.abs(ours_v))))
    same_policy = sum(a == b for a, b in zip(sol["policy"], theirs_pi))
    summary = {
        "n": args.n,
        "pymdptoolbox_value_iteration_s": py_time,
        "pymdptoolbox_iterations": int(vi.iter),
        "mogt_solve_vi_process_s": mogt_time,
        "mogt_timing": how,
        "mogt_iterations": sol["iterations"],
        "speedup": py_time / mogt_time,
        "pymdptoolbox_cpu_s": py_cpu,
        "mogt_process_cpu_s": mogt_cpu,
        "speedup_cpu": py_cpu / mogt_cpu,
        "load_average_1min": os.getloadavg()[0],
        "cpu_count": os.cpu_count(),
        "max_relative_value_difference": max_rel,
        "states_with_same_action": f"{same_policy}/{args.n}",
        "numpy": np.__version__,
        "scipy": __import__("scipy").__version__,
    }
    summary["target_300x_wall_met"] = summary["speedup"] >= 300
    print(json.dumps(summary, indent=2))
    # Non-zero only when the two solvers disagree; the speed verdict is in the summary.
    sys.exit(0 if max_rel < 1e-4 else 1)


if __name__ == "__main__":
    main()
