"""``MogtVectorEnv``: the Rust ``VecEnv`` behind the ``gymnasium.vector.VectorEnv`` interface.

One ``step`` call converts the action batch once, releases the GIL and steps every env in Rust
(rayon for batches large enough to pay for it), writing into numpy arrays that this object holds
for its whole life. ``step`` and ``reset`` therefore return the *same* arrays each call, updated
in place (no per-step allocation, no per-env Python object); pass ``copy=True`` to get fresh
copies instead.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from typing import Any

import numpy as np
from gymnasium.envs.registration import EnvSpec
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space
from numpy.typing import NDArray

from mogt import _mogt
from mogt._spaces import ObsUnflattener, to_gym_space
from mogt._json import check_seed, config_to_json, options_to_json
from mogt.env import SpecFromConfig, check_render_mode, resolve_config

_MODES = {
    AutoresetMode.NEXT_STEP: "next_step",
    AutoresetMode.SAME_STEP: "same_step",
    AutoresetMode.DISABLED: "disabled",
}


def _parse_mode(mode: AutoresetMode | str) -> AutoresetMode:
    if isinstance(mode, AutoresetMode):
        return mode
    for m in AutoresetMode:
        if mode in (m.value, m.name, _MODES[m]):
            return m
    raise _mogt.InvalidConfig(
        f"unknown autoreset_mode {mode!r}; expected an AutoresetMode or one of "
        f"{[m.value for m in AutoresetMode]}"
    )


def _rebuild(
    num_envs: int, env_id: str, render_mode: str | None, mode: str, copy: bool, config: dict[str, Any]
) -> "MogtVectorEnv":
    return MogtVectorEnv(
        num_envs, env_id, render_mode=render_mode, autoreset_mode=mode, copy=copy, **config
    )


class MogtVectorEnv(SpecFromConfig, VectorEnv[NDArray[np.float32], NDArray[Any], NDArray[Any]]):
    """``num_envs`` copies of a mogt env stepped together in Rust.

    Args:
        num_envs: number of sub-environments (>= 1).
        env_id: the registered id.
        render_mode: ``None`` or ``"rgb_array"`` (``render()`` returns one image per env).
        autoreset_mode: ``AutoresetMode.NEXT_STEP`` (default, as Gymnasium), ``SAME_STEP`` (the
            final observation is in ``info["final_obs"]``) or ``DISABLED``; strings accepted.
        copy: return copies of the held arrays instead of the arrays themselves.
        **config: the Rust env config, shared by every sub-environment.

    ``reset(seed=s)`` seeds env ``i`` with ``s + i`` (as Gymnasium's ``SyncVectorEnv`` and EnvPool),
    so env ``i`` follows exactly the trajectory of ``MogtEnv`` reset with ``seed=s + i``.
    ``options["reset_mask"]`` (bool array of shape ``(num_envs,)``) resets only those envs.
    """

    def __init__(
        self,
        num_envs: int,
        env_id: str,
        render_mode: str | None = None,
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
        copy: bool = False,
        **config: Any,
    ) -> None:
        mode = _parse_mode(autoreset_mode)
        if not isinstance(num_envs, (int, np.integer)) or isinstance(num_envs, bool) or num_envs < 1:
            raise _mogt.InvalidConfig(f"num_envs must be a positive integer, got {num_envs!r}")
        self.num_envs = int(num_envs)
        self._env_id = env_id
        self._config = dict(config)
        self._copy = bool(copy)
        self._vec = _mogt.VecEnv(env_id, config_to_json(self._config), self.num_envs, _MODES[mode])
        meta = self._vec.metadata()
        render_modes = list(meta["render_modes"])
        check_render_mode(env_id, render_mode, render_modes)
        self._max_episode_steps: int | None = meta["max_episode_steps"]
        self._spec: EnvSpec | None = None
        self.render_mode = render_mode
        self.metadata = {"autoreset_mode": mode, "render_modes": render_modes, "render_fps": 4}
        obs_desc, act_desc = self._vec.spaces()
        self.single_observation_space = to_gym_space(obs_desc)
        self.single_action_space = to_gym_space(act_desc)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._unflatten = ObsUnflattener(obs_desc)
        self._same_step = mode == AutoresetMode.SAME_STEP
        self._views()
        self._rust_seeded = False
        self._step = self._vec.step

    # The hot path: one Rust call, then the held arrays.
    def step(
        self, actions: Any
    ) -> tuple[Any, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """Steps every env; returns ``(obs, rewards, terminated, truncated, info)`` arrays."""
        self._step(actions)
        info = self._info.copy()
        if self._same_step and self._final_mask.any():
            self._add_final(info)
        if self._copy:
            return self._copied(info)
        return self._obs, self._rewards, self._terminated, self._truncated, info

    def reset(
        self,
        *,
        seed: int | list[int | None] | None = None,
        options: dict[str, Any] | None = None,
    ) -> tuple[Any, dict[str, Any]]:
        """Resets every env (or those of ``options["reset_mask"]``); env ``i`` gets ``seed + i``."""
        # Everything is checked before np_random is reseeded, so a rejected call changes nothing.
        if options is not None and not isinstance(options, Mapping):
            raise _mogt.InvalidConfig(
                f"reset options must be a dict (or None), got {type(options).__name__}"
            )
        opts = dict(options) if options else {}
        mask = opts.pop("reset_mask", None)
        if mask is not None:
            mask = self._check_mask(mask)
        options_json = options_to_json(opts)
        seeds = self._check_seeds(seed)
        # An int seed (validated above) also seeds np_random; a list seeds only the Rust envs.
        super().reset(seed=int(seed) if isinstance(seed, (int, np.integer)) else None)
        seeds = self._seeds(seeds)
        self._vec.reset(seeds, None if mask is None else mask.tolist(), options_json)
        info = self._info.copy()
        if mask is not None:
            # Rows that were not reset keep their last step's info; report only the reset ones.
            for key in self.info_keys:
                info["_" + key] = info["_" + key] & mask
        if self._copy:
            return self._unflatten.batch(self._obs_flat.copy()), _copy_info(info)
        return self._obs, info

    def render(self) -> tuple[np.ndarray, ...] | None:
        """One uint8 ``(H, W, 3)`` image per env in ``rgb_array`` mode, else ``None``."""
        if self.render_mode == "rgb_array":
            return tuple(self._vec.render(i) for i in range(self.num_envs))
        return None

    def close_extras(self, **kwargs: Any) -> None:
        """Nothing to release: the Rust envs are freed with this object."""

    @property
    def config(self) -> dict[str, Any]:
        """The sub-environments' config with every default resolved (as ``MogtEnv.config``)."""
        return resolve_config(
            self._env_id, config_json_of(self), self._max_episode_steps, self.single_observation_space
        )

    @property
    def action_names(self) -> list[str] | None:
        """The name of each discrete action, by index (``None`` where actions are unnamed)."""
        names = _mogt.action_names(self._env_id, config_to_json(self._config))
        return None if names is None else list(names)

    def __reduce__(self) -> tuple[Any, ...]:
        mode = self.metadata["autoreset_mode"].value
        return (
            _rebuild,
            (self.num_envs, self._env_id, self.render_mode, mode, self._copy, self._config),
        )

    def _views(self) -> None:
        """Slices the views the Python API returns out of the Rust-owned flat buffers (once)."""
        raw, (l64, l32, _), (n, d, k, keys) = self._vec.raw_buffers()
        f64s = raw[:l64].view(np.float64)
        f32s = raw[l64 : l64 + l32].view(np.float32)
        bools = raw[l64 + l32 :].view(np.bool_)
        nd, nk = n * d, n * k
        self._obs_flat = f32s[:nd].reshape(n, d)
        self._obs = self._unflatten.batch(self._obs_flat)
        self._final_obs = f32s[nd:].reshape(n, d)
        self._rewards = f64s[:n]
        info_values = f64s[n : n + nk].reshape(n, k)
        final_values = f64s[n + nk :].reshape(n, k)
        self._terminated = bools[:n]
        self._truncated = bools[n : 2 * n]
        info_present = bools[2 * n : 2 * n + nk].reshape(n, k)
        self._final_mask = bools[2 * n + nk : 3 * n + nk]
        final_present = bools[3 * n + nk :].reshape(n, k)
        self.info_keys = tuple(keys)
        self._info: dict[str, NDArray[Any]] = {}
        self._final_info: dict[str, NDArray[Any]] = {}
        for j, key in enumerate(keys):
            self._info[key] = info_values[:, j]
            self._info["_" + key] = info_present[:, j]
            self._final_info[key] = final_values[:, j]
            self._final_info["_" + key] = final_present[:, j]

    def _check_seeds(self, seed: object) -> list[int | None] | None:
        """The seed of each env (``None``: no seed given); raises ``InvalidConfig`` for a seed
        outside ``[0, 2**64 - num_envs]`` or a list of the wrong length."""
        if seed is None:
            return None
        if isinstance(seed, (int, np.integer)) and not isinstance(seed, (bool, np.bool_)):
            first = check_seed(seed, count=self.num_envs)
            assert first is not None
            return [first + i for i in range(self.num_envs)]
        if isinstance(seed, (str, bytes)) or not hasattr(seed, "__iter__"):
            raise _mogt.InvalidConfig(
                f"seed must be an integer, a list of num_envs seeds or None, got {type(seed).__name__}"
            )
        seeds = [check_seed(s) for s in seed]
        if len(seeds) != self.num_envs:
            raise _mogt.InvalidConfig(
                f"a list of seeds must have num_envs={self.num_envs} entries, got {len(seeds)}"
            )
        return seeds

    def _seeds(self, checked: list[int | None] | None) -> list[int | None] | None:
        """The seeds to pass to Rust: ``checked``, or on a first unseeded reset ones drawn from
        ``np_random``, or ``None`` (continue every env's RNG)."""
        if checked is None:
            if self._rust_seeded:
                return None
            first = int(self.np_random.integers(0, 2**62))
            checked = [first + i for i in range(self.num_envs)]
        self._rust_seeded = self._rust_seeded or all(s is not None for s in checked)
        return checked

    def _check_mask(self, mask: Any) -> np.ndarray:
        if not isinstance(mask, np.ndarray):
            raise _mogt.InvalidConfig(
                f"options['reset_mask'] must be a numpy array, got {type(mask).__name__}"
            )
        if mask.shape != (self.num_envs,) or mask.dtype != np.bool_:
            raise _mogt.InvalidConfig(
                f"options['reset_mask'] must be a bool array of shape ({self.num_envs},), "
                f"got {mask.dtype} {mask.shape}"
            )
        if not mask.any():
            raise _mogt.InvalidConfig("options['reset_mask'] must contain at least one True")
        return np.ascontiguousarray(mask)

    def _add_final(self, info: dict[str, Any]) -> None:
        done = np.flatnonzero(self._final_mask)
        final_obs = np.full(self.num_envs, None, dtype=object)
        for i in done:
            final_obs[i] = self._unflatten.single(self._final_obs[i].copy())
        info["final_obs"] = final_obs
        info["_final_obs"] = self._final_mask.copy()
        info["final_info"] = _copy_info(self._final_info)
        info["_final_info"] = self._final_mask.copy()

    def _copied(self, info: dict[str, Any]) -> tuple[Any, ...]:
        return (
            self._unflatten.batch(self._obs_flat.copy()),
            self._rewards.copy(),
            self._terminated.copy(),
            self._truncated.copy(),
            _copy_info(info),
        )


def _copy_info(info: dict[str, Any]) -> dict[str, Any]:
    return {k: (v.copy() if isinstance(v, np.ndarray) else v) for k, v in info.items()}


def config_json_of(env: MogtVectorEnv) -> dict[str, Any]:
    """The Rust config of the sub-environments as it is (0 / None where defaults apply)."""
    cfg: dict[str, Any] = json.loads(env._vec.config_json())
    return cfg
