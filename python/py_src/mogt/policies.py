"""Learned policies from Python: train one with burn (``mogt train-policy``) and load a POLICY_DIR
to act in any Gymnasium loop, with Stable-Baselines3's ``predict`` signature.

>>> import gymnasium, mogt
>>> pol = mogt.policies.train("mogt/TransferModel-v0", "q", "runs/pol-q")  # doctest: +SKIP
>>> env = pol.make_env()                                                   # doctest: +SKIP
>>> obs, _ = env.reset(seed=0)                                             # doctest: +SKIP
>>> action, _ = pol.predict(obs)                                           # doctest: +SKIP

The actions are the policy's greedy ones (``mogt compare`` and ``mogt evaluate --policy`` use the
same): the argmax of the Q-table, the Q-network or the actor's logits for a Discrete env, the
Gaussian's mean clipped to the action bounds for a Box env (a PPO policy of ``mogt/Grasp-v0``).
"""

from __future__ import annotations

import json
import os
from typing import Any

import gymnasium
import numpy as np
from numpy.typing import NDArray

from mogt import _mogt
from mogt._json import config_to_json
from mogt.sweep import PathLike

__all__ = ["LearnedPolicy", "load", "train"]


class LearnedPolicy:
    """A POLICY_DIR written by ``mogt train-policy`` or :func:`train`.

    ``seed`` seeds the draws of ``predict(obs, deterministic=False)`` (PPO policies): draw j
    comes from its own stream, so the same seed and calls give the same actions.

    Attributes: ``path``, ``algo`` (``"q"``, ``"dqn"`` or ``"ppo"``), ``env_id``, ``env_config``
    (the env's config fields, what :meth:`make_env` passes to ``gymnasium.make``), ``info`` (the
    whole ``policy.json``), ``obs_dim`` and ``action_width`` (0 for discrete actions).
    """

    def __init__(self, path: PathLike, seed: int = 0) -> None:
        self.path = os.fspath(path)
        self.seed = int(seed)
        self._draws = 0
        self._native = _mogt.LearnedPolicy(self.path)
        self.info: dict[str, Any] = json.loads(self._native.policy_json())
        self.algo: str = self.info["algo"]
        self.env_id: str = self.info["env"]
        config = self.info.get("env_config")
        self.env_config: dict[str, Any] = dict(config) if isinstance(config, dict) else {}
        self.obs_dim: int = self._native.obs_dim
        self.action_width: int = self._native.action_width

    def __repr__(self) -> str:
        return f"LearnedPolicy({self.path!r}, algo={self.algo!r}, env={self.env_id!r})"

    @property
    def discrete(self) -> bool:
        """Whether the policy gives discrete actions (else Box actions of ``action_width``)."""
        return self.action_width == 0

    def make_env(self, **overrides: Any) -> gymnasium.Env[Any, Any]:
        """``gymnasium.make`` of the env the policy was trained on, with its config (fields in
        ``overrides`` replace the trained ones, e.g. ``render_mode="rgb_array"``)."""
        import mogt  # noqa: F401  (registers the ids)

        kwargs = {**self.env_config, **overrides}
        return gymnasium.make(self.env_id, **kwargs)

    def act(self, obs: Any, deterministic: bool = True) -> Any:
        """The greedy action of one observation (``int`` or a float32 array of
        ``action_width``), or of a batch ``[N, obs_dim]`` (an array of N actions / rows);
        ``deterministic=False`` draws them from a PPO policy's distribution instead (Q-learning
        and DQN policies raise :class:`mogt.InvalidConfig`: they act greedily only)."""
        x = np.ascontiguousarray(obs, dtype=np.float32)
        single = x.ndim <= 1
        if x.size % max(self.obs_dim, 1) != 0 or (not single and x.shape[-1] != self.obs_dim):
            raise _mogt.InvalidConfig(
                f"obs: shape {x.shape} is not (obs_dim,) or (N, obs_dim) with obs_dim "
                f"{self.obs_dim}"
            )
        if single and x.size != self.obs_dim:
            raise _mogt.InvalidConfig(
                f"obs: {x.size} values, the policy's env observes {self.obs_dim}"
            )
        flat = x.reshape(-1)
        if not deterministic:
            drawn: NDArray[Any] = self._native.sample(flat, self.seed, self._draws)
            self._draws += 1
            if self.discrete:
                return int(drawn[0]) if single else drawn
            rows = drawn.reshape(-1, self.action_width)
            return rows[0] if single else rows
        actions: NDArray[Any] = self._native.greedy(flat)
        if self.discrete:
            return int(actions[0]) if single else actions
        box = actions.reshape(-1, self.action_width)
        return box[0] if single else box

    def predict(
        self,
        observation: Any,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[Any, None]:
        """Stable-Baselines3's ``predict``: ``(actions, None)``; batched observations give
        batched actions; ``deterministic=False`` samples (PPO policies, see :meth:`act`)."""
        del state, episode_start
        actions = self.act(observation, deterministic)
        if isinstance(actions, int):
            return np.int64(actions), None
        return actions, None

    __call__ = act


def load(path: PathLike, seed: int = 0) -> LearnedPolicy:
    """Loads the POLICY_DIR at ``path`` (``seed``: of its sampled actions). Raises :class:`mogt.MissingFile` without a
    ``policy.json``, :class:`mogt.InvalidModel` for a malformed or corrupt one."""
    return LearnedPolicy(path, seed)


def train(
    env_id: str,
    algo: str,
    out: PathLike,
    *,
    config: dict[str, Any] | None = None,
    steps: int | None = None,
    envs: int | None = None,
    seed: int = 0,
    hyper: dict[str, Any] | None = None,
    threads: int | None = None,
) -> LearnedPolicy:
    """Trains ``algo`` (``"q"``, ``"dqn"`` or ``"ppo"``) on ``env_id`` into ``out``, as ``mogt
    train-policy --env ENV_ID --algo ALGO [--config JSON] [--steps N] [--envs K] [--seed S]
    [--hyper JSON] --out OUT`` (the same Rust function; the GIL is released while it runs) and
    returns the loaded policy. ``steps`` / ``envs`` default to the algorithm's; rerunning with
    the same options resumes from the last checkpoint (every tenth of the run), so an
    interrupted training loses at most that. Raises :class:`mogt.InvalidConfig` for bad
    options (naming the field) or a directory holding another run."""
    _mogt.policies_train(
        env_id,
        algo,
        os.fspath(out),
        None if config is None else config_to_json(config),
        None if steps is None else int(steps),
        None if envs is None else int(envs),
        int(seed),
        None if hyper is None else json.dumps(hyper),
        None if threads is None else int(threads),
    )
    return LearnedPolicy(out)
