"""JSON encoding of configs, options and models: numpy scalars and arrays count as JSON numbers."""

from __future__ import annotations

import json
from collections.abc import Mapping
from typing import Any

import numpy as np

from mogt import _mogt


def _default(value: object) -> object:
    """``json.dumps`` hook: numpy values as the Python numbers / lists they hold."""
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.floating):
        return float(value)
    if isinstance(value, np.ndarray):
        return value.tolist()
    raise TypeError(f"{type(value).__name__} is not JSON serializable")


def dumps(value: object, what: str, error: type[Exception] = _mogt.InvalidConfig) -> str:
    """``value`` as JSON text; anything JSON cannot hold (NaN included) raises ``error`` naming ``what``."""
    try:
        return json.dumps(value, allow_nan=False, default=_default)
    except (TypeError, ValueError) as e:
        raise error(f"{what} is not JSON-serialisable: {e}") from None


def config_to_json(config: Mapping[str, Any]) -> str | None:
    """The env config as the JSON text the Rust registry parses (``None``: the env's defaults)."""
    if not config:
        return None
    return dumps(dict(config), "the env config")


def options_to_json(options: object) -> str | None:
    """Reset options (a mapping; ``None`` or ``{}``: none) as JSON text."""
    if options is None:
        return None
    if not isinstance(options, Mapping):
        raise _mogt.InvalidConfig(
            f"reset options must be a dict (or None), got {type(options).__name__}"
        )
    if not options:
        return None
    return dumps(dict(options), "reset options")


def check_seed(seed: object, count: int = 1) -> int | None:
    """``seed`` as an int in ``[0, 2**64 - count]`` (``count`` consecutive seeds fit in a u64).

    Raises ``InvalidConfig`` before anything is reseeded, so a bad seed changes no state.
    """
    if seed is None:
        return None
    if isinstance(seed, (bool, np.bool_)) or not isinstance(seed, (int, np.integer)):
        raise _mogt.InvalidConfig(f"seed must be an integer or None, got {type(seed).__name__}")
    value = int(seed)
    top = 2**64 - count
    if not 0 <= value <= top:
        raise _mogt.InvalidConfig(f"seed must be in [0, {top}], got {value}")
    return value
