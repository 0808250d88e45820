"""A short training smoke test: tabular Q-learning on the native vector env beats random."""

from __future__ import annotations

import gymnasium as gym
import numpy as np

from conftest import MODEL, MODEL_ID

N = 64


def _evaluate(policy: np.ndarray | None, seed: int, episodes: int = 512) -> tuple[float, float]:
    """Mean episode return and its standard error for a table policy over obs[0] (the objects
    already transferred); None: uniform random actions."""
    venv = gym.make_vec(MODEL_ID, num_envs=N, autoreset_mode="SameStep", model=MODEL)
    rng = np.random.default_rng(seed)
    obs, _ = venv.reset(seed=seed)
    ret = np.zeros(N)
    finished: list[float] = []
    while len(finished) < episodes:
        s = obs[:, 0].astype(np.int64)
        a = rng.integers(0, 4, size=N) if policy is None else policy[s]
        obs, r, te, tr, _ = venv.step(a)
        ret += r
        done = te | tr
        finished.extend(ret[done].tolist())
        ret[done] = 0.0
    x = np.asarray(finished)
    return float(x.mean()), float(x.std(ddof=1) / np.sqrt(len(x)))


def _q_learning(steps: int, seed: int) -> np.ndarray:
    """Undiscounted one-step Q-learning, epsilon-greedy, on 64 envs at once."""
    venv = gym.make_vec(MODEL_ID, num_envs=N, autoreset_mode="SameStep", model=MODEL)
    n_states = int(venv.single_observation_space.high[0]) + 1
    q = np.zeros((n_states, 4))
    rng = np.random.default_rng(seed)
    obs, _ = venv.reset(seed=seed)
    alpha, eps = 0.1, 0.2
    for _ in range(steps):
        s = obs[:, 0].astype(np.int64)
        greedy = q[s].argmax(axis=1)
        a = np.where(rng.random(N) < eps, rng.integers(0, 4, size=N), greedy)
        obs, r, te, tr, _ = venv.step(a)
        # SAME_STEP: where an episode ended, obs is already the next episode's first state.
        s2 = obs[:, 0].astype(np.int64)
        target = r + q[s2].max(axis=1) * ~(te | tr)
        np.add.at(q, (s, a), alpha * (target - q[s, a]))
    return q.argmax(axis=1)


def test_q_learning_improves_over_random() -> None:
    untrained = np.zeros(int(MODEL["n"]) + 1, dtype=np.int64)
    learned, se_l = _evaluate(_q_learning(steps=600, seed=0), seed=1000)
    random, se_r = _evaluate(None, seed=1000)
    first_action, se_f = _evaluate(untrained, seed=1000)
    margin = 4.0 * np.hypot(se_l, se_r)
    assert learned > random + margin, (learned, random, margin)
    assert learned > first_action - 4.0 * np.hypot(se_l, se_f), (learned, first_action)
