"""Side by side: mogt's burn PPO / DQN (`mogt train-policy`) and Stable-Baselines3's on
`mogt/TransferModel-v0`, same network sizes, envs and hyper-parameters where both have them.

SB3 trains one run of `--steps` env steps, paused every `--chunk` steps (its schedules span
the whole run); at each pause its greedy policy is scored exactly (`mogt.mdp.evaluate` on the
env's model) beside the cumulative training wall time. mogt (fast enough for it) trains one
fresh run per budget `--chunk`, 2 `--chunk`, ... `--steps`, each scored the same way with its
own wall time (process start included). The output gives steps per second (of the longest
run) and the wall time to the first greedy policy within `--tol` (relative) of the VI
optimum's expected lifts.

    python python/tools/bench_sb3_vs_burn.py --algo ppo --steps 200000 --chunk 20000
    python python/tools/bench_sb3_vs_burn.py --algo dqn --steps 200000 --chunk 20000

Needs torch and stable-baselines3 (`.venv-eco` of scripts/test-ecosystem.sh) and the release
`mogt` binary (`cargo build --release`; `--mogt PATH` to point elsewhere). Prints one JSON
document; benchmarks/RESULTS.md records the figures with the command and the machine's load.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import tempfile
import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from stable_baselines3.common.callbacks import BaseCallback

import mogt

MODEL_ENV = "mogt/TransferModel-v0"
ENV_ID = MODEL_ENV  # --env replaces it
N_ENVS = 16
ENV_KWARGS: dict[str, Any] = {}
SB3_DEFAULTS = False  # --sb3 defaults


def greedy_table_sb3(model: Any, venv: Any, config: dict[str, Any]) -> list[int]:
    """The SB3 policy's deterministic action in each state t (observation [t, n, left])."""
    n, pile = config["model"]["n"], config["pile_size"]
    obs = np.array([[t, n, pile - t] for t in range(n)], dtype=np.float32)
    if hasattr(venv, "normalize_obs"):
        obs = venv.normalize_obs(obs)
    actions, _ = model.predict(obs, deterministic=True)
    return [int(a) for a in actions]


def sb3_learner(algo: str, gamma: float, seed: int) -> tuple[Any, Any]:
    """SB3's PPO or DQN configured as mogt's defaults (docs/policies.md), or with SB3's own
    defaults (`--sb3 defaults`: its MlpPolicy is the same [64, 64] network)."""
    from stable_baselines3 import DQN, PPO
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import VecNormalize

    base = make_vec_env(ENV_ID, n_envs=N_ENVS, seed=seed,
                        env_kwargs={"render_mode": None, **ENV_KWARGS})
    if SB3_DEFAULTS:
        venv = VecNormalize(base, gamma=gamma, norm_obs=algo == "ppo")
        cls = PPO if algo == "ppo" else DQN
        return cls("MlpPolicy", venv, gamma=gamma, seed=seed, verbose=0), venv
    if algo == "ppo":
        venv = VecNormalize(base, gamma=gamma, clip_obs=10.0, clip_reward=10.0)
        model = PPO(
            "MlpPolicy", venv, n_steps=64, batch_size=256, n_epochs=4,
            learning_rate=lambda p: 1e-3 * p, gamma=gamma, gae_lambda=0.95, clip_range=0.2,
            vf_coef=0.5, ent_coef=0.0, max_grad_norm=0.5, seed=seed, verbose=0,
            policy_kwargs={"net_arch": {"pi": [64, 64], "vf": [64, 64]}},
        )
    else:
        venv = VecNormalize(base, gamma=gamma, norm_obs=False, clip_reward=10.0)
        model = DQN(
            "MlpPolicy", venv, learning_rate=lambda p: 1e-4 + (1e-3 - 1e-4) * p,
            buffer_size=100_000, batch_size=128, learning_starts=2_000, train_freq=1,
            gradient_steps=1, target_update_interval=250 * N_ENVS, gamma=gamma,
            exploration_fraction=0.3, exploration_initial_eps=1.0, exploration_final_eps=0.05,
            seed=seed, verbose=0, policy_kwargs={"net_arch": [64, 64]},
        )
    return model, venv


def run_sb3(algo: str, steps: int, chunk: int, seed: int, config: dict[str, Any],
            optimum: float, tol: float) -> dict[str, Any]:
    import torch

    gamma = float(config["model"].get("discount", 0.95)) if "model" in config else 0.99
    model, venv = sb3_learner(algo, gamma, seed)
    points, wall, done = [], 0.0, 0
    while done < steps:
        t0 = time.perf_counter()
        # With reset_num_timesteps=False SB3 adds num_timesteps to the total it is given, so
        # `steps - done` keeps the learning-rate and exploration schedules of one whole run.
        model.learn(total_timesteps=steps - done, reset_num_timesteps=False,
                    callback=StopAt(done + chunk))
        wall += time.perf_counter() - t0
        done = int(model.num_timesteps)
        regret = None
        if ENV_ID == MODEL_ENV:
            table = greedy_table_sb3(model, venv, config)
            regret = mogt.mdp.evaluate(config["model"], table)["expected_lifts"] / optimum - 1.0
        points.append({"steps": done, "wall_s": wall, "regret_rel": regret})
    return summary(f"sb3-{algo}", points, tol, {"torch_threads": torch.get_num_threads()})


class StopAt(BaseCallback):
    """Stops `learn` once `num_timesteps` reaches `stop` (one chunk of the whole run)."""

    def __init__(self, stop: int) -> None:
        super().__init__()
        self.stop = stop

    def _on_step(self) -> bool:
        return self.num_timesteps < self.stop


def run_burn(binary: str, algo: str, steps: int, chunk: int, seed: int, tol: float,
             out: Path) -> dict[str, Any]:
    """One fresh `mogt train-policy` run per budget chunk, 2 chunk, ... steps: its schedules
    (learning rate, exploration) span its own budget, so each point is what a user who asked
    for that many steps gets, and its wall time is that run's alone."""
    points = []
    for budget in range(chunk, steps + 1, chunk):
        cmd = [binary, "train-policy", "--env", ENV_ID, "--algo", algo, "--steps", str(budget),
               "--envs", str(N_ENVS), "--seed", str(seed), "--out", str(out / str(budget))]
        if ENV_KWARGS:
            cmd += ["--config", json.dumps(ENV_KWARGS)]
        t0 = time.perf_counter()
        res = subprocess.run(cmd, check=True, capture_output=True, text=True)
        wall = time.perf_counter() - t0
        doc = json.loads(res.stdout[: res.stdout.index("\n}\n") + 2])
        regret = doc["regret"]["lifts_relative"] if "regret" in doc else None
        points.append({"steps": budget, "wall_s": wall, "regret_rel": regret})
    return summary(f"burn-{algo}", points, tol, {})


def summary(name: str, points: list[dict[str, Any]], tol: float,
            extra: dict[str, Any]) -> dict[str, Any]:
    last = points[-1]
    reached = next((p for p in points
                    if p["regret_rel"] is not None and p["regret_rel"] <= tol), None)
    return {
        "learner": name,
        "steps": last["steps"],
        "wall_s": last["wall_s"],
        "steps_per_s": last["steps"] / last["wall_s"],
        "final_regret_rel": last["regret_rel"],
        "wall_s_to_optimum": reached["wall_s"] if reached else None,
        "steps_to_optimum": reached["steps"] if reached else None,
        "points": points,
        **extra,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--algo", choices=["ppo", "dqn"], required=True)
    ap.add_argument("--steps", type=int, default=200_000)
    ap.add_argument("--chunk", type=int, default=20_000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--tol", type=float, default=0.01)
    ap.add_argument("--mogt", default=str(Path(__file__).resolve().parents[2]
                                          / "target" / "release" / "mogt"))
    ap.add_argument("--only", choices=["burn", "sb3"], default=None)
    ap.add_argument("--env", default=MODEL_ENV, help="env id (regret only on the model env)")
    ap.add_argument("--config", default="{}", help="the env's config as inline JSON")
    ap.add_argument("--sb3", choices=["matched", "defaults"], default="matched",
                    help="SB3 with mogt's hyper-parameters, or with SB3's own defaults")
    a = ap.parse_args()
    global ENV_ID, ENV_KWARGS, SB3_DEFAULTS
    ENV_ID, ENV_KWARGS, SB3_DEFAULTS = a.env, json.loads(a.config), a.sb3 == "defaults"
    config = gym.make(ENV_ID, **ENV_KWARGS).unwrapped.config
    optimum = (mogt.mdp.evaluate(config["model"], "optimal")["expected_lifts"]
               if ENV_ID == MODEL_ENV else float("nan"))
    results = []
    with tempfile.TemporaryDirectory() as tmp:
        if a.only != "sb3":
            results.append(run_burn(a.mogt, a.algo, a.steps, a.chunk, a.seed, a.tol,
                                    Path(tmp) / "pol"))
        if a.only != "burn":
            results.append(run_sb3(a.algo, a.steps, a.chunk, a.seed, config, optimum, a.tol))
    print(json.dumps({"env": ENV_ID, "algo": a.algo, "sb3": a.sb3, "n_envs": N_ENVS,
                      "optimum_lifts": optimum,
                      "load_avg": os.getloadavg(), "results": results}, indent=1))


if __name__ == "__main__":
    main()
