"""Conversion of the Rust spaces (described by the native module as plain dicts) to Gymnasium spaces."""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces


def to_gym_space(desc: dict[str, Any]) -> spaces.Space[Any]:
    """Builds the Gymnasium space described by ``desc`` (the native module's space description)."""
    kind = desc["kind"]
    if kind == "box":
        shape = tuple(int(s) for s in desc["shape"])
        low = np.asarray(desc["low"], dtype=np.float32).reshape(shape)
        high = np.asarray(desc["high"], dtype=np.float32).reshape(shape)
        return spaces.Box(low=low, high=high, shape=shape, dtype=np.float32)
    if kind == "discrete":
        return spaces.Discrete(int(desc["n"]), start=int(desc["start"]))
    if kind == "multi_discrete":
        return spaces.MultiDiscrete(np.asarray(desc["nvec"], dtype=np.int64))
    if kind == "dict":
        return spaces.Dict({name: to_gym_space(sub) for name, sub in desc["entries"]})
    raise ValueError(f"unknown space kind {kind!r}")


def flat_dim(desc: dict[str, Any]) -> int:
    """Length of the flat f32 vector the Rust env writes for an element of this space."""
    kind = desc["kind"]
    if kind == "box":
        return int(np.prod(desc["shape"], dtype=np.int64))
    if kind == "discrete":
        return 1
    if kind == "multi_discrete":
        return len(desc["nvec"])
    if kind == "dict":
        return sum(flat_dim(sub) for _, sub in desc["entries"])
    raise ValueError(f"unknown space kind {kind!r}")


class ObsUnflattener:
    """Turns the flat f32 observations of the Rust env into elements of the Gymnasium space.

    For a Box space (every env of mogt today) this is a reshape of the row, no copy.
    """

    def __init__(self, desc: dict[str, Any]) -> None:
        self.desc = desc
        self.kind = desc["kind"]
        self.shape = tuple(int(s) for s in desc.get("shape", ()))
        self.is_flat_box = self.kind == "box" and len(self.shape) == 1

    def single(self, flat: np.ndarray) -> Any:
        """One observation (``flat`` has shape ``(D,)``)."""
        if self.is_flat_box:
            return flat
        return self._convert(self.desc, flat, batch=False)

    def batch(self, flat: np.ndarray) -> Any:
        """A batch of observations (``flat`` has shape ``(N, D)``)."""
        if self.is_flat_box:
            return flat
        return self._convert(self.desc, flat, batch=True)

    def _convert(self, desc: dict[str, Any], flat: np.ndarray, batch: bool) -> Any:
        kind = desc["kind"]
        lead = flat.shape[:1] if batch else ()
        if kind == "box":
            return flat.reshape(lead + tuple(int(s) for s in desc["shape"]))
        if kind == "discrete":
            return flat[..., 0].astype(np.int64)
        if kind == "multi_discrete":
            return flat.astype(np.int64)
        if kind == "dict":
            out = {}
            offset = 0
            for name, sub in desc["entries"]:
                d = flat_dim(sub)
                out[name] = self._convert(sub, flat[..., offset : offset + d], batch)
                offset += d
            return out
        raise ValueError(f"unknown space kind {kind!r}")
