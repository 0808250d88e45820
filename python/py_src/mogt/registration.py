"""Registration of every Rust environment id with Gymnasium.

Each id gets its own subclass of :class:`mogt.MogtEnv` (``mogt.registration.TransferModelV0``
...) as entry point, because ``gymnasium.make`` reads the entry point's *class-level*
``metadata`` to decide which render modes the env has: one class for all ids would advertise
``rgb_array`` for the model env, which has no renderer.
"""

from __future__ import annotations

import re
import types
from typing import Any

import gymnasium
import numpy as np
from numpy.typing import NDArray

from mogt import _mogt
from mogt.env import MogtEnv

_CLASSES: dict[str, type[MogtEnv[Any]]] = {}


def env_ids() -> list[str]:
    """Every environment id of the Rust registry, e.g. ``"mogt/TransferModel-v0"``."""
    return list(_mogt.env_ids())


def class_name(env_id: str) -> str:
    """The entry-point class name of an id: ``mogt/TransferModel-v0`` -> ``TransferModelV0``."""
    name = env_id.split("/")[-1]
    return re.sub(r"[^0-9A-Za-z]", "", name.replace("-v", "V"))


def _probe(env_id: str) -> tuple[list[str], str]:
    """Render modes and action-space kind of ``env_id`` (from its small test config)."""
    env = _mogt.Env(env_id, _mogt.test_config_json(env_id))
    _, act = env.spaces()
    return list(env.metadata()["render_modes"]), str(act["kind"])


def env_class(env_id: str) -> type[MogtEnv[Any]]:
    """The :class:`MogtEnv` subclass registered for ``env_id`` (made on first use)."""
    cls = _CLASSES.get(env_id)
    if cls is None:
        render_modes, kind = _probe(env_id)
        action: Any = int if kind == "discrete" else NDArray[np.float32]
        name = class_name(env_id)
        doc = f"``{env_id}`` as a Gymnasium env (render modes: {render_modes or 'none'})."
        namespace = {
            "__module__": __name__,
            "__qualname__": name,
            "__doc__": doc,
            "metadata": {"render_modes": render_modes, "render_fps": 4},
        }
        # new_class (not type()) resolves the generic base MogtEnv[int].
        cls = types.new_class(name, (MogtEnv[action],), {}, lambda ns: ns.update(namespace))
        _CLASSES[env_id] = cls
        # A module attribute, so the entry point string and pickle find the class.
        globals()[name] = cls
    return cls


def register_envs() -> None:
    """Registers every id with ``gymnasium.register`` (single and native vector entry points).

    Idempotent: ids already registered (a second import, a reload) are left as they are.
    """
    for env_id in env_ids():
        cls = env_class(env_id)
        if env_id in gymnasium.registry:
            continue
        gymnasium.register(
            id=env_id,
            entry_point=f"{__name__}:{cls.__name__}",
            vector_entry_point="mogt.vector:MogtVectorEnv",
            kwargs={"env_id": env_id},
            # The Rust env truncates itself at its config's `max_steps`; a TimeLimit wrapper
            # would cut a longer configured episode short. `env.spec.max_episode_steps` reports
            # the limit in force (MogtEnv.spec).
            max_episode_steps=None,
            disable_env_checker=False,
        )
