"""Evaluates a POLICY_DIR in Python on its own env: greedy and sampled (PPO) actions next to
uniform random actions, on the same seeded episodes; mean return, success, lifts and steps
per episode with normal 95 % intervals, as a markdown table.

    python python/tools/eval_policy.py runs/grasp-ppo-0 --episodes 200 [--seed 1000]
"""

from __future__ import annotations

import argparse
import math
import time
from typing import Any, Callable

import numpy as np

import mogt


def run(env: Any, actor: Callable[[Any], Any], episodes: int, seed: int) -> dict[str, Any]:
    rows: dict[str, list[float]] = {"return": [], "success": [], "lifts": [], "steps": []}
    start = time.perf_counter()
    for i in range(episodes):
        obs, _ = env.reset(seed=seed + i)
        ret, steps, info = 0.0, 0, {}
        while True:
            obs, r, terminated, truncated, info = env.step(actor(obs))
            ret += float(r)
            steps += 1
            if terminated or truncated:
                break
        rows["return"].append(ret)
        rows["success"].append(float(info.get("success", 0.0)))
        rows["lifts"].append(float(info.get("lifts", steps)))
        rows["steps"].append(float(steps))
    out: dict[str, Any] = {"seconds": time.perf_counter() - start}
    for k, v in rows.items():
        x = np.asarray(v)
        out[k] = (float(x.mean()), 1.96 * float(x.std(ddof=1)) / math.sqrt(len(x)))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("policy_dir")
    ap.add_argument("--episodes", type=int, default=200)
    ap.add_argument("--seed", type=int, default=1000, help="episode i is reset with seed + i")
    args = ap.parse_args()
    pol = mogt.policies.load(args.policy_dir, seed=args.seed)
    env = pol.make_env()
    env.action_space.seed(args.seed)
    actors: dict[str, Callable[[Any], Any]] = {"greedy": lambda o: pol.predict(o)[0]}
    if pol.algo == "ppo":
        actors["sampled"] = lambda o: pol.predict(o, deterministic=False)[0]
    actors["random"] = lambda o: env.action_space.sample()
    print(f"{pol.env_id}, {pol.algo} policy {args.policy_dir}, {args.episodes} episodes\n")
    print("| actions | return | success | lifts | steps | seconds |")
    print("|---|---|---|---|---|---|")
    for name, actor in actors.items():
        r = run(env, actor, args.episodes, args.seed)
        cell = lambda k: f"{r[k][0]:.3f} ± {r[k][1]:.3f}"  # noqa: E731
        print(
            f"| {name} | {cell('return')} | {cell('success')} | {cell('lifts')} | "
            f"{cell('steps')} | {r['seconds']:.1f} |"
        )


if __name__ == "__main__":
    main()
