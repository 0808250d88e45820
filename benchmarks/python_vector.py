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


def _ring(space: gym.Space, seed: int) -> list:
    space.seed(seed)
    return [space.sample() for _ in range(RING)]


class _Loop:
    """One timed variant: a step function and its ring of action batches."""

    def __init__(self, step, actions: list, steps: int, prepare=None) -> None:
        self.step, self.actions, self.steps, self.prepare = step, actions, steps, prepare
        self.best = float("inf")

    def run(self) -> None:
        if self.prepare is not None:
            self.prepare()  # untimed, as the Rust loop's reset
        self.best = min(self.best, _time_loop(self.step, self.actions, self.steps) / self.steps)


def _sized(step, actions: list, seconds: float) -> int:
    probe = _time_loop(step, actions, 50) / 50
    return _steps_for(seconds, probe)


def mogt_loop(n: int, seconds: float, env_id: str = MODEL_ID, mode: str | None = None) -> _Loop:
    if mode == "sync":
        venv = gym.make_vec(env_id, num_envs=n, vectorization_mode="sync")
    else:
        venv = gym.make_vec(env_id, num_envs=n)
    venv.reset(seed=0)
    ring = _ring(venv.action_space, 1)
    return _Loop(venv.step, ring, _sized(venv.step, ring, seconds), lambda: venv.reset(seed=0))


class _RustLoop(_Loop):
    """The same vector env stepped by `_mogt.bench_rust_vec_step` (no Python in the loop): same
    seeds (reset(seed=0) before each loop), same ring of action batches, same step count."""

    def __init__(self, n: int, python: _Loop, env_id: str = MODEL_ID) -> None:
        self.env_id, self.n = env_id, n
        self.flat = np.concatenate([np.asarray(a) for a in python.actions], axis=0)
        super().__init__(None, python.actions, python.steps)

    def run(self) -> None:
        t = _mogt.bench_rust_vec_step(self.env_id, None, self.n, self.steps, 0, self.flat)
        self.best = min(self.best, t / self.steps)


def envpool_loop(n: int, seconds: float) -> _Loop | None:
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
    return _Loop(env.step, actions, _sized(env.step, actions, seconds))


def measure(n: int, seconds: float, repeats: int) -> dict:
    """Best seconds per call of each variant; the variants take turns in every round, so a load
    change on the (shared) machine hits all of them alike."""
    mogt_l = mogt_loop(n, seconds)
    loops = {
        "mogt": mogt_l,
        "rust": _RustLoop(n, mogt_l),
        "sync": mogt_loop(n, seconds / 4, mode="sync"),
        "envpool": envpool_loop(n, seconds),
    }
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for _ in range(repeats):
            for loop in loops.values():
                if loop is not None:
                    loop.run()
    return {
        "num_envs": n,
        **{f"{k}_s_per_call": (v.best if v is not None else None) for k, v in loops.items()},
    }


def _fmt_rate(per_call: float | None, n: int) -> str:
    if per_call is None:
        return "n/a"
    return f"{n / per_call / 1e6:.3f} M"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=0.3, help="length of one timed loop (s)")
    ap.add_argument("--repeats", type=int, default=5, help="rounds per figure (best kept)")
    ap.add_argument("--sizes", type=int, nargs="*", default=list(SIZES))
    ap.add_argument("--physics", action="store_true", help="also time mogt/Transfer-v0")
    ap.add_argument("--physics-steps", type=int, default=20, help="steps per Transfer-v0 loop")
    ap.add_argument("--json", help="write the raw figures here")
    args = ap.parse_args()

    rows = []
    for n in args.sizes:
        rows.append(measure(n, args.seconds, args.repeats))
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
            ring = _ring(venv.action_space, 1)
            python = _Loop(venv.step, ring, steps, lambda v=venv: v.reset(seed=0))
            rust = _RustLoop(n, python, env_id="mogt/Transfer-v0")
            for _ in range(3):
                python.run()
                rust.run()
            py, ru = python.best, rust.best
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
