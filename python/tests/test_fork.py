"""Fork safety: a forked child (multiprocessing's fork start method) can create and step envs."""

from __future__ import annotations

import multiprocessing as mp
import sys

import numpy as np
import pytest

import mogt
from conftest import MODEL_ID, make_kwargs


def _child(queue, env_id: str, kwargs: dict) -> None:
    import gymnasium as gym

    env = gym.make(env_id, **kwargs)
    env.reset(seed=3)
    obs, *_ = env.step(env.action_space.sample())
    venv = gym.make_vec(env_id, num_envs=8, **kwargs)
    vobs = venv.reset(seed=3)[0].copy()
    venv.step(venv.action_space.sample())
    # The parent's vector env (created before the fork) is stepped too.
    parent_obs, *_ = PARENT_VENV.step(np.zeros(PARENT_VENV.num_envs, dtype=np.int64))
    queue.put((mogt._mogt._rayon_disabled(), obs.tolist(), vobs[0].tolist(), parent_obs.shape))


PARENT_VENV = None


@pytest.mark.skipif(sys.platform == "win32", reason="fork is POSIX-only")
@pytest.mark.parametrize("env_id", [MODEL_ID])
def test_forked_child_creates_and_steps_envs(env_id: str) -> None:
    global PARENT_VENV
    PARENT_VENV = mogt.MogtVectorEnv(64, MODEL_ID)
    PARENT_VENV.reset(seed=0)
    PARENT_VENV.step(np.zeros(64, dtype=np.int64))
    assert not mogt._mogt._rayon_disabled()
    ctx = mp.get_context("fork")
    queue = ctx.Queue()
    proc = ctx.Process(target=_child, args=(queue, env_id, make_kwargs(env_id)))
    proc.start()
    result = queue.get(timeout=120)
    proc.join(timeout=120)
    assert proc.exitcode == 0
    rayon_disabled, obs, vobs, parent_shape = result
    assert rayon_disabled, "the atfork handler must mark the child"
    assert not mogt._mogt._rayon_disabled(), "the parent is not marked"
    import gymnasium as gym

    ref = gym.make(env_id, **make_kwargs(env_id))
    assert len(obs) == ref.observation_space.shape[0]
    assert vobs == ref.reset(seed=3)[0].tolist()
    assert parent_shape == (64, 3)
