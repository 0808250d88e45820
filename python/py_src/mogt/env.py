"""``MogtEnv``: one Rust environment behind the ``gymnasium.Env`` interface."""

from __future__ import annotations

import json
from typing import Any, SupportsFloat

import gymnasium
import numpy as np

from mogt import _mogt
from mogt._spaces import ObsUnflattener, to_gym_space


def config_to_json(config: dict[str, Any]) -> str | None:
    """The env config as the JSON text the Rust registry parses (``None``: the env's defaults)."""
    if not config:
        return None
    try:
        return json.dumps(config, allow_nan=False)
    except (TypeError, ValueError) as e:
        raise _mogt.InvalidConfig(f"the env config is not JSON-serialisable: {e}") from None


def options_to_json(options: dict[str, Any] | None) -> str | None:
    """Reset options as JSON text (``None`` or ``{}``: no options)."""
    if not options:
        return None
    try:
        return json.dumps(options, allow_nan=False)
    except (TypeError, ValueError) as e:
        raise _mogt.InvalidConfig(f"reset options are not JSON-serialisable: {e}") from None


def _rebuild(env_id: str, render_mode: str | None, config: dict[str, Any]) -> "MogtEnv":
    return MogtEnv(env_id=env_id, render_mode=render_mode, **config)


class MogtEnv(gymnasium.Env):
    """A mogt environment (any registered id) as a Gymnasium env; the logic runs in Rust.

    Args:
        env_id: the registered id, e.g. ``"mogt/TransferModel-v0"``.
        render_mode: ``None`` or ``"rgb_array"`` (physics-backed envs: a uint8 ``(H, W, 3)`` image).
        **config: fields of the env's Rust config struct (unknown fields raise ``InvalidConfig``).

    ``reset(seed=s)`` seeds the Rust RNG with ``s`` (the same stream as ``VecEnv`` env ``i`` gets
    from ``reset(seed=s - i)``); an env first reset without a seed draws one from ``np_random``.
    Pickling rebuilds the env from its id and config: the copy must be reset before stepping.
    """

    # Class level: every render mode any mogt env supports (gymnasium.make checks the entry
    # point's class before building it); each instance narrows it to its env's modes.
    metadata: dict[str, Any] = {"render_modes": ["rgb_array"], "render_fps": 4}

    def __init__(self, env_id: str, render_mode: str | None = None, **config: Any) -> None:
        self._env_id = env_id
        self._config = dict(config)
        self._env = _mogt.Env(env_id, config_to_json(self._config))
        meta = self._env.metadata()
        self.metadata = {"render_modes": list(meta["render_modes"]), "render_fps": 4}
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise _mogt.InvalidConfig(
                f"render_mode {render_mode!r} is not supported by {env_id}; "
                f"supported: {self.metadata['render_modes']}"
            )
        self.render_mode = render_mode
        obs_desc, act_desc = self._env.spaces()
        self.observation_space = to_gym_space(obs_desc)
        self.action_space = to_gym_space(act_desc)
        self._unflatten = ObsUnflattener(obs_desc)
        self._rust_seeded = False

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Any, dict[str, Any]]:
        """Starts an episode; ``seed`` reseeds both ``np_random`` and the Rust RNG."""
        super().reset(seed=seed)
        if seed is None and not self._rust_seeded:
            seed = int(self.np_random.integers(0, 2**63 - 1))
        if seed is not None:
            self._rust_seeded = True
        obs, info = self._env.reset(seed, options_to_json(options))
        return self._unflatten.single(obs), info

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
        """One step: ``(obs, reward, terminated, truncated, info)`` with Python bools."""
        obs, reward, terminated, truncated, info = self._env.step(action)
        return self._unflatten.single(obs), reward, terminated, truncated, info

    def render(self) -> np.ndarray | None:  # type: ignore[override]
        """A uint8 ``(H, W, 3)`` image in ``rgb_array`` mode, else ``None``."""
        if self.render_mode == "rgb_array":
            return self._env.render()
        return None

    def close(self) -> None:
        """Nothing to release (the Rust env is freed with this object); safe to call twice."""

    @property
    def env_id(self) -> str:
        """The registered id."""
        return self._env_id

    @property
    def config(self) -> dict[str, Any]:
        """The full config of the Rust env (defaults filled in)."""
        return json.loads(self._env.config_json())

    def __reduce__(self) -> tuple[Any, ...]:
        return (_rebuild, (self._env_id, self.render_mode, self._config))
