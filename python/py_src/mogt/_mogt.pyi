"""Type stubs of the native module ``mogt._mogt`` (pyo3). Use the ``mogt`` package instead."""

from typing import Any

import numpy as np
import numpy.typing as npt

__version__: str

from gymnasium.error import ResetNeeded

class MogtError(Exception):
    """Base class of every error raised by mogt; the message is the Rust error's."""

class InvalidAction(MogtError, ValueError):
    """The action is outside the action space (range, NaN, length, dtype or shape)."""

class NeedsReset(MogtError, ResetNeeded):
    """step() on an ended episode (or before the first reset)."""

class InvalidModel(MogtError, ValueError):
    """The MDP model (dict / JSON) is malformed or inconsistent."""

class InvalidConfig(MogtError, ValueError):
    """An environment or solver configuration is malformed or out of range."""

class UnknownEnv(MogtError, LookupError):
    """No environment is registered under this id."""

class SolverError(MogtError, RuntimeError):
    """A solver failed."""

class UnsupportedRenderMode(InvalidConfig, TypeError):
    """The env has no renderer for this render_mode."""

class MissingFile(MogtError, FileNotFoundError):
    """A file named in a config does not exist."""

class FileError(MogtError, OSError):
    """Reading or writing a file failed for another reason than its absence."""

SpaceDesc = dict[str, Any]

class Env:
    """One Rust environment (the state behind ``mogt.MogtEnv``)."""

    def __init__(self, env_id: str, config_json: str | None = None) -> None: ...
    @property
    def id(self) -> str: ...
    @property
    def needs_reset(self) -> bool: ...
    def spaces(self) -> tuple[SpaceDesc, SpaceDesc]: ...
    def metadata(self) -> dict[str, Any]: ...
    def config_json(self) -> str: ...
    def reset(
        self, seed: int | None = None, options_json: str | None = None
    ) -> tuple[npt.NDArray[np.float32], dict[str, float]]: ...
    def step(
        self, action: Any
    ) -> tuple[npt.NDArray[np.float32], float, bool, bool, dict[str, float]]: ...
    def render(self) -> npt.NDArray[np.uint8]: ...

class VecEnv:
    """N Rust environments stepped together into numpy arrays owned by this object."""

    def __init__(
        self, env_id: str, config_json: str | None, num_envs: int, mode: str = "next_step"
    ) -> None: ...
    @property
    def num_envs(self) -> int: ...
    def spaces(self) -> tuple[SpaceDesc, SpaceDesc]: ...
    def metadata(self) -> dict[str, Any]: ...
    def config_json(self) -> str: ...
    def raw_buffers(
        self,
    ) -> tuple[npt.NDArray[np.uint8], tuple[int, int, int], tuple[int, int, int, list[str]]]: ...
    def reset(
        self,
        seeds: list[int | None] | None = None,
        mask: list[bool] | None = None,
        options_json: str | None = None,
    ) -> None: ...
    def step(self, actions: Any) -> None: ...
    def render(self, index: int) -> npt.NDArray[np.uint8]: ...

def env_ids() -> list[str]: ...
def default_config_json(env_id: str) -> str: ...
def test_config_json(env_id: str) -> str: ...
def mdp_solve(model_json: str, solver: str | None = None) -> str: ...
def mdp_default_solver() -> str: ...
def mdp_evaluate(
    model_json: str, policy_json: str, episodes: int = 0, seed: int = 0, max_steps: int = 100000
) -> str: ...
def default_model_json() -> str: ...
def action_names(env_id: str, config_json: str | None = None) -> list[str] | None: ...
def sweep_config_json(
    grid: str = "paper",
    trials: int | None = None,
    objects: int | None = None,
    seed: int | None = None,
    traces: bool = True,
) -> str: ...
def sweep_run(
    out_dir: str,
    config_json: str,
    shard_index: int = 0,
    shard_count: int = 1,
    threads: int | None = None,
) -> str: ...
def sweep_merge(inputs: list[str], out_dir: str) -> int: ...
def select_run(
    sweep_dir: str,
    out: str,
    config: str | None = None,
    eval_trials: int | None = None,
    threads: int | None = None,
) -> str: ...
def reproduce_config_json(
    scale: str = "quick",
    domain: str = "both",
    seed: int = 0,
    episodes: int | None = None,
    config: str | None = None,
) -> str: ...
def reproduce_run(out_dir: str, config_json: str, threads: int = 0) -> str: ...
def reproduce_prepare(out_dir: str, config_json: str, stage: str, threads: int = 0) -> str: ...
def reproduce_unit(out_dir: str, config_json: str, unit_json: str, threads: int = 0) -> str: ...
class LearnedPolicy:
    """A POLICY_DIR of ``mogt train-policy``: greedy actions of float32 observations."""

    def __init__(self, path: str) -> None: ...
    def policy_json(self) -> str: ...
    @property
    def obs_dim(self) -> int: ...
    @property
    def action_width(self) -> int: ...
    def greedy(self, obs: npt.NDArray[np.float32]) -> npt.NDArray[Any]: ...
    def sample(self, obs: npt.NDArray[np.float32], seed: int, draw: int) -> npt.NDArray[Any]: ...

def policies_train(
    env_id: str,
    algo: str,
    out: str,
    config_json: str | None = None,
    steps: int | None = None,
    envs: int | None = None,
    seed: int = 0,
    hyper_json: str | None = None,
    threads: int | None = None,
) -> str: ...
def bench_rust_vec_step(
    env_id: str,
    config_json: str | None,
    num_envs: int,
    steps: int,
    seed: int = 0,
    actions: npt.ArrayLike | None = None,
) -> float: ...
def _after_fork_in_child() -> None: ...
def _rayon_disabled() -> bool: ...
