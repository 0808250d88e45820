#!/usr/bin/env python3
"""Throughput of the Python binding's native vector env, next to EnvPool and Gymnasium.

In one run on one machine, for num_envs in 1, 16, 64, 256 (env-steps per second, best of
--repeats timed loops):

* ``mogt``      - ``gymnasium.make_vec("mogt/TransferModel-v0", num_envs=N)`` (the native
                  ``MogtVectorEnv``), stepped from Python;
* ``rust``      - the same vector env stepped from Rust alone (``_mogt.bench_rust_vec_step``:
                  same registry env, same autoreset, owned buffers, no Python in the loop);
* ``sync``      - Gymnasium's ``SyncVectorEnv`` over N single ``MogtEnv`` (``vectorization_mode="sync"``);
* ``envpool``   - EnvPool's ``CartPole-v1`` (``env_type="gymnasium"``), if ``envpool`` imports.

Every loop cycles through 16 pre-sampled action batches, so action generation is not timed.
``--physics`` adds the binding overhead on the physics-backed ``mogt/Transfer-v0`` (Python-stepped
vs Rust-stepped), when that id is registered. Results: a Markdown table on stdout and, with
``--json PATH``, the raw figures.

Usage: python benchmarks/python_vector.py [--seconds 0.5] [--repeats 3] [--physics] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
import time
import warnings

import gymnasium as gym
import numpy as np

import mogt
from mogt import _mogt

MODEL_ID = "mogt/TransferModel-v0"
RING = 16
SIZES = (1, 16, 64, 256)


def _steps_for(seconds: float, per_call_s: float) -> int:
    return max(10, int(seconds / max(per_call_s, 1e-9)))


def _time_loop(step, actions: list, steps: int) -> float:
    start = time.perf_counter()
    for t in range(steps):
        step(actions[t % RING])
    return time.perf_counter() - start


def _best(step, actions: list, seconds: float, repeats: int) -> tuple[float, int]:
    """Best seconds-per-call over `repeats` loops sized to last about `seconds` each."""
    probe = _time_loop(step, actions, 50) / 50
    steps = _steps_for(seconds, probe)
    best = min(_time_loop(step, actions, steps) for _ in range(repeats))
    return best / steps, steps


def _ring(space: gym.Space, seed: int) -> list:
    space.seed(seed)
    return [space.sample() for _ in range(RING)]


def bench_mogt(n: int, seconds: float, repeats: int, env_id: str = MODEL_ID, **cfg) -> float:
    venv = gym.make_vec(env_id, num_envs=n, **cfg)
    venv.reset(seed=0)
    per_call, _ = _best(venv.step, _ring(venv.action_space, 1), seconds, repeats)
    return per_call


def bench_sync(n: int, seconds: float, repeats: int) -> float:
    venv = gym.make_vec(MODEL_ID, num_envs=n, vectorization_mode="sync")
    venv.reset(seed=0)
    per_call, _ = _best(venv.step, _ring(venv.action_space, 1), seconds, repeats)
    return per_call


def bench_rust(n: int, seconds: float, repeats: int, env_id: str = MODEL_ID, **cfg) -> float:
    cfg_json = json.dumps(cfg) if cfg else None
    probe = _mogt.bench_rust_vec_step(env_id, cfg_json, n, 50) / 50
    steps = _steps_for(seconds, probe)
    return min(_mogt.bench_rust_vec_step(env_id, cfg_json, n, steps) for _ in range(repeats)) / steps


def bench_envpool(n: int, seconds: float, repeats: int) -> float | None:
    try:
        import envpool  # type: ignore[import-not-found]
    except ImportError:
        return None
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        env = envpool.make("CartPole-v1", env_type="gymnasium", num_envs=n, batch_size=n, seed=0)
        env.reset()
        rng = np.random.default_rng(1)
        actions = [rng.integers(0, 2, size=n).astype(np.int32) for _ in range(RING)]
        per_call, _ = _best(env.step, actions, seconds, repeats)
    env.close()
    return per_call


def _fmt_rate(per_call: float | None, n: int) -> str:
    if per_call is None:
        return "n/a"
    return f"{n / per_call / 1e6:.3f} M"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=0.5, help="length of one timed loop (s)")
    ap.add_argument("--repeats", type=int, default=3, help="timed loops per figure (best kept)")
    ap.add_argument("--sizes", type=int, nargs="*", default=list(SIZES))
    ap.add_argument("--physics", action="store_true", help="also time mogt/Transfer-v0")
    ap.add_argument("--physics-steps", type=int, default=20, help="steps per Transfer-v0 loop")
    ap.add_argument("--json", help="write the raw figures here")
    args = ap.parse_args()

    rows = []
    for n in args.sizes:
        row = {
            "num_envs": n,
            "mogt_s_per_call": bench_mogt(n, args.seconds, args.repeats),
            "rust_s_per_call": bench_rust(n, args.seconds, args.repeats),
            "sync_s_per_call": bench_sync(n, args.seconds, args.repeats),
            "envpool_s_per_call": bench_envpool(n, args.seconds, args.repeats),
        }
        rows.append(row)
        print(f"# measured num_envs={n}", file=sys.stderr)

    print(
        f"mogt {mogt.__version__}, gymnasium {gym.__version__}, numpy {np.__version__}, "
        f"Python {platform.python_version()}, {platform.machine()}"
    )
    print()
    print(
        "| num_envs | mogt make_vec (env-steps/s) | us/call | Rust-stepped (env-steps/s) | "
        "mogt / Rust | Gymnasium sync (env-steps/s) | EnvPool CartPole-v1 (env-steps/s) | "
        "EnvPool us/call | mogt / EnvPool |"
    )
    print("|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for r in rows:
        n = r["num_envs"]
        m, ru, s, e = (
            r["mogt_s_per_call"],
            r["rust_s_per_call"],
            r["sync_s_per_call"],
            r["envpool_s_per_call"],
        )
        vs_e = f"{e / m:.0f}x" if e else "n/a"
        e_us = f"{e * 1e6:.1f}" if e else "n/a"
        print(
            f"| {n} | {_fmt_rate(m, n)} | {m * 1e6:.2f} | {_fmt_rate(ru, n)} | {ru / m:.0%} | "
            f"{_fmt_rate(s, n)} | {_fmt_rate(e, n)} | {e_us} | {vs_e} |"
        )
    one = next((r for r in rows if r["num_envs"] == 1), None)
    if one:
        over = (one["mogt_s_per_call"] - one["rust_s_per_call"]) * 1e6
        print(f"\nPer-call overhead of the binding at num_envs=1: {over:.2f} us "
              f"(Python {one['mogt_s_per_call'] * 1e6:.2f} us - Rust {one['rust_s_per_call'] * 1e6:.2f} us)")

    physics = []
    if args.physics and "mogt/Transfer-v0" in mogt.env_ids():
        # Whole MOGT actions in rapier (tens of ms each): a fixed step count, Python and Rust
        # measurements interleaved so load changes hit both alike; best of 3 each.
        steps = args.physics_steps
        for n in (1, 2):
            venv = gym.make_vec("mogt/Transfer-v0", num_envs=n)
            venv.reset(seed=0)
            ring = _ring(venv.action_space, 1)
            py_t, ru_t = [], []
            for _ in range(3):
                py_t.append(_time_loop(venv.step, ring, steps) / steps)
                ru_t.append(_mogt.bench_rust_vec_step("mogt/Transfer-v0", None, n, steps) / steps)
            py, ru = min(py_t), min(ru_t)
            physics.append({"num_envs": n, "mogt_s_per_call": py, "rust_s_per_call": ru})
            print(
                f"Transfer-v0 num_envs={n}: Python {n / py:.2f} env-steps/s, "
                f"Rust {n / ru:.2f} env-steps/s, Python/Rust {ru / py:.1%}"
            )
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"vector": rows, "physics": physics}, f, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
