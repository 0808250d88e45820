"""Registration of every Rust environment id with Gymnasium."""

from __future__ import annotations

import gymnasium

from mogt import _mogt


def env_ids() -> list[str]:
    """Every environment id of the Rust registry, e.g. ``"mogt/TransferModel-v0"``."""
    return list(_mogt.env_ids())


def register_envs() -> None:
    """Registers every id with ``gymnasium.register`` (single and native vector entry points).

    Idempotent: ids already registered (a second import, a reload) are left as they are.
    """
    for env_id in env_ids():
        if env_id in gymnasium.registry:
            continue
        gymnasium.register(
            id=env_id,
            entry_point="mogt.env:MogtEnv",
            vector_entry_point="mogt.vector:MogtVectorEnv",
            kwargs={"env_id": env_id},
            # Episode limits live in the Rust env (it truncates itself), so no TimeLimit wrapper.
            max_episode_steps=None,
            disable_env_checker=False,
        )
