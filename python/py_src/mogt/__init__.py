"""mogt: Gymnasium environments for multi-object grasping and transferring (MOGT), backed by Rust.

``import mogt`` registers every environment id of the Rust registry with Gymnasium, so
``gymnasium.make("mogt/TransferModel-v0")`` and ``gymnasium.make_vec("mogt/TransferModel-v0",
num_envs=64)`` work (the latter returns the native :class:`mogt.vector.MogtVectorEnv`).
``mogt.mdp`` solves and evaluates MOGT models, ``mogt.sweep`` and ``mogt.select`` run the grasp
stages, ``mogt.reproduce`` the paper's experiment end to end, ``mogt.policies`` trains and loads
learned policies (burn), and ``mogt.ray``
(``pip install mogt[ray]``, imported on demand) runs sweeps and reproductions on a Ray cluster.
"""

from __future__ import annotations

import os

from mogt import _mogt
from mogt._mogt import (
    FileError,
    InvalidAction,
    InvalidConfig,
    InvalidModel,
    MissingFile,
    MogtError,
    NeedsReset,
    SolverError,
    UnknownEnv,
    UnsupportedRenderMode,
    __version__,
)

# rayon's worker threads do not survive fork(): a forked child steps its vector envs serially.
if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_mogt._after_fork_in_child)

from mogt import mdp, policies, reproduce, select, sweep  # noqa: E402
from mogt.env import MogtEnv  # noqa: E402
from mogt.registration import env_ids, register_envs  # noqa: E402
from mogt.vector import MogtVectorEnv  # noqa: E402

register_envs()

__all__ = [
    "FileError",
    "InvalidAction",
    "InvalidConfig",
    "InvalidModel",
    "MissingFile",
    "MogtEnv",
    "MogtError",
    "MogtVectorEnv",
    "NeedsReset",
    "SolverError",
    "UnknownEnv",
    "UnsupportedRenderMode",
    "__version__",
    "env_ids",
    "mdp",
    "policies",
    "register_envs",
    "reproduce",
    "select",
    "sweep",
]
