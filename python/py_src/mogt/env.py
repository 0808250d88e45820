"""``MogtEnv``: one Rust environment behind the ``gymnasium.Env`` interface."""

from __future__ import annotations

import dataclasses
import json
from typing import Any, Generic, SupportsFloat, TypeVar

import gymnasium
import numpy as np
from gymnasium.envs.registration import EnvSpec
from numpy.typing import NDArray

from mogt import _mogt
from mogt._json import check_seed, config_to_json, options_to_json
from mogt._spaces import ObsUnflattener, to_gym_space

# Re-exported for the vector env and older imports.
__all__ = ["MogtEnv", "config_to_json", "options_to_json"]

Obs = NDArray[np.float32]
"""An observation: every mogt env has a flat float32 Box observation space."""

ActT = TypeVar("ActT")
"""The action type: ``int`` for Discrete action spaces, a float32 array for Box ones."""


def _rebuild(env_id: str, render_mode: str | None, config: dict[str, Any]) -> "MogtEnv[Any]":
    from mogt.registration import env_class

    return env_class(env_id)(env_id=env_id, render_mode=render_mode, **config)


def check_render_mode(env_id: str, render_mode: str | None, supported: list[str]) -> None:
    """Raises ``UnsupportedRenderMode`` (an ``InvalidConfig`` and a ``TypeError``) for a mode
    the env cannot render."""
    if render_mode is not None and render_mode not in supported:
        what = f"supported: {supported}" if supported else "it has no renderer: use render_mode=None"
        raise _mogt.UnsupportedRenderMode(
            f"render_mode {render_mode!r} is not supported by {env_id}; {what}"
        )


class SpecFromConfig:
    """The ``spec`` and ``env_id`` of a mogt env (single or vector): the spec ``gymnasium.make``
    / ``make_vec`` gave, with ``max_episode_steps`` set to the truncation limit of the env's
    config (the Rust env truncates itself, so the registry entry has no ``TimeLimit``: see
    docs/python.md)."""

    _env_id: str
    _spec: EnvSpec | None
    _max_episode_steps: int | None

    @property
    def spec(self) -> EnvSpec | None:
        """The registry spec, ``max_episode_steps`` from the env's config."""
        return self._spec

    @spec.setter
    def spec(self, value: EnvSpec | None) -> None:
        if value is not None and value.max_episode_steps != self._max_episode_steps:
            value = dataclasses.replace(value, max_episode_steps=self._max_episode_steps)
        self._spec = value

    @property
    def env_id(self) -> str:
        """The registered id."""
        return self._env_id


class MogtEnv(SpecFromConfig, gymnasium.Env[Obs, ActT], Generic[ActT]):
    """A mogt environment (any registered id) as a Gymnasium env; the logic runs in Rust.

    Args:
        env_id: the registered id, e.g. ``"mogt/TransferModel-v0"``.
        render_mode: ``None`` or ``"rgb_array"`` (physics-backed envs: a uint8 ``(H, W, 3)`` image).
        **config: fields of the env's Rust config struct (unknown fields raise ``InvalidConfig``).

    ``reset(seed=s)`` seeds the Rust RNG with ``s`` (the same stream as ``VecEnv`` env ``i`` gets
    from ``reset(seed=s - i)``); an env first reset without a seed draws one from ``np_random``.
    Pickling rebuilds the env from its id and config: the copy must be reset before stepping.
    ``gymnasium.make`` builds the per-id subclass of :mod:`mogt.registration`, whose class-level
    ``metadata`` lists that id's render modes.
    """

    # Every render mode any mogt env supports; the per-id subclasses and each instance narrow it.
    metadata: dict[str, Any] = {"render_modes": ["rgb_array"], "render_fps": 4}

    def __init__(self, env_id: str, render_mode: str | None = None, **config: Any) -> None:
        self._env_id = env_id
        self._config = dict(config)
        self._spec: EnvSpec | None = None
        self._env = _mogt.Env(env_id, config_to_json(self._config))
        meta = self._env.metadata()
        self.metadata = {"render_modes": list(meta["render_modes"]), "render_fps": 4}
        check_render_mode(env_id, render_mode, self.metadata["render_modes"])
        self.render_mode = render_mode
        self._max_episode_steps: int | None = meta["max_episode_steps"]
        obs_desc, act_desc = self._env.spaces()
        self.observation_space = to_gym_space(obs_desc)
        self.action_space = to_gym_space(act_desc)
        self._unflatten = ObsUnflattener(obs_desc)
        self._rust_seeded = False

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Obs, dict[str, Any]]:
        """Starts an episode; ``seed`` reseeds both ``np_random`` and the Rust RNG."""
        # Checked first: a rejected seed or option must leave np_random and the env untouched.
        seed = check_seed(seed)
        options_json = options_to_json(options)
        super().reset(seed=seed)
        if seed is None and not self._rust_seeded:
            seed = int(self.np_random.integers(0, 2**63 - 1))
        obs, info = self._env.reset(seed, options_json)
        if seed is not None:
            self._rust_seeded = True
        return self._unflatten.single(obs), info

    def step(self, action: ActT) -> tuple[Obs, SupportsFloat, bool, bool, dict[str, Any]]:
        """One step: ``(obs, reward, terminated, truncated, info)`` with Python bools."""
        obs, reward, terminated, truncated, info = self._env.step(action)
        return self._unflatten.single(obs), reward, terminated, truncated, info

    def render(self) -> NDArray[np.uint8] | None:
        """A uint8 ``(H, W, 3)`` image in ``rgb_array`` mode, else ``None``."""
        if self.render_mode == "rgb_array":
            return self._env.render()
        return None

    def close(self) -> None:
        """Nothing to release (the Rust env is freed with this object); safe to call twice."""


    @property
    def max_episode_steps(self) -> int | None:
        """The step at which the env truncates an episode (from its config; ``None``: never)."""
        return self._max_episode_steps

    @property
    def config(self) -> dict[str, Any]:
        """The full config of the Rust env with every default resolved (see ``raw_config``):
        ``max_steps`` is the limit in force, and for ``TransferModel-v0`` ``model`` is the model
        used (the built-in default included) and ``pile_size`` the pile at reset. Passing it
        back to ``gymnasium.make`` builds the same env."""
        return resolve_config(
            self._env_id, self.raw_config, self._max_episode_steps, self.observation_space
        )

    @property
    def raw_config(self) -> dict[str, Any]:
        """The Rust config struct as it is (0 and ``None`` where the env picks the default)."""
        cfg: dict[str, Any] = json.loads(self._env.config_json())
        return cfg

    @property
    def action_names(self) -> list[str] | None:
        """The name of each discrete action, by index (grasp types such as ``BEPG`` and
        ``CPPG1`` for the transfer envs); ``None`` where actions are unnamed (Box spaces)."""
        names = _mogt.action_names(self._env_id, config_to_json(self._config))
        return None if names is None else list(names)

    def __reduce__(self) -> tuple[Any, ...]:
        return (_rebuild, (self._env_id, self.render_mode, self._config))


MODEL_ID = "mogt/TransferModel-v0"


def resolve_config(
    env_id: str,
    raw: dict[str, Any],
    max_episode_steps: int | None,
    observation_space: gymnasium.Space[Any],
) -> dict[str, Any]:
    """``raw`` with the values the Rust env picks for its "0 / None = default" fields."""
    cfg = dict(raw)
    if cfg.get("max_steps") == 0 and max_episode_steps is not None:
        cfg["max_steps"] = max_episode_steps
    if env_id == MODEL_ID:
        if cfg.get("model") is None:
            path = cfg.get("model_path")
            if path is None:
                cfg["model"] = json.loads(_mogt.default_model_json())
            else:
                with open(path, encoding="utf-8") as f:
                    cfg["model"] = json.load(f)
            cfg["model_path"] = None
        # Plain models: the pile the env starts with (observation bound of "objects left").
        # Pile-aware models carry `source` and need pile_size 0.
        if cfg.get("pile_size") == 0 and "source" not in cfg["model"]:
            high = getattr(observation_space, "high", None)
            if high is not None:
                cfg["pile_size"] = int(high[2])
    return cfg
