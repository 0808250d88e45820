#!/usr/bin/env python3
"""RLlib env-runner sampling throughput on `mogt/TransferModel-v0` with 64 envs per env
runner: the native `MogtVectorEnv` (gym_env_vectorize_mode="vector_entry_point", through
`mogt.ray.register_rllib`) against RLlib's own gymnasium vectorisation ("sync": a
`SyncVectorEnv` of 64 `MogtEnv`). Needs torch and ray[rllib] (scripts/test-ecosystem.sh's venv).

Usage: python python/tools/bench_rllib_sampling.py [--steps 20000] [--repeats 3]
Prints one JSON line per mode and repeat (benchmarks/RESULTS.md, "RLlib sampling").
"""

from __future__ import annotations

import argparse
import json
import os
import time

import ray
from ray.rllib.algorithms.ppo import PPOConfig

import mogt.ray


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--steps", type=int, default=20_000)
    p.add_argument("--repeats", type=int, default=3)
    args = p.parse_args()
    ray.init(address="local", num_cpus=2, include_dashboard=False, log_to_driver=False)
    mogt.ray.register_rllib()
    for mode in ("vector_entry_point", "sync"):
        algo = (
            PPOConfig()
            .environment("mogt/TransferModel-v0")
            .env_runners(num_env_runners=0, num_envs_per_env_runner=64, gym_env_vectorize_mode=mode)
            .training(train_batch_size_per_learner=1024, minibatch_size=256, num_epochs=1)
            .build_algo()
        )
        runner = algo.env_runner
        runner.sample(num_timesteps=2_000)  # warm-up
        for r in range(args.repeats):
            t0 = time.perf_counter()
            runner.sample(num_timesteps=args.steps)
            secs = time.perf_counter() - t0
            print(json.dumps({
                "mode": mode,
                "env": type(runner.env.unwrapped).__name__,
                "repeat": r,
                "env_steps_per_s": round(args.steps / secs, 1),
                "load": os.getloadavg()[0],
            }), flush=True)
        algo.stop()
    ray.shutdown()


if __name__ == "__main__":
    main()
