"""Fork safety: a forked child (multiprocessing's fork start method) can create and step envs,
including vector envs its parent built and stepped on rayon before the fork."""

from __future__ import annotations

import multiprocessing as mp
import queue as queue_mod
import sys

import gymnasium as gym
import pytest

import mogt
from conftest import ALL_IDS, make_kwargs

PARENT_VENV: mogt.MogtVectorEnv | None = None


def _child(queue, env_id: str, kwargs: dict) -> None:
    env = gym.make(env_id, **kwargs)
    env.reset(seed=3)
    obs, *_ = env.step(env.action_space.sample())
    venv = gym.make_vec(env_id, num_envs=2, **kwargs)
    vobs = venv.reset(seed=3)[0].copy()
    venv.step(venv.action_space.sample())
    # The parent's vector env, built and stepped (in parallel, for physics envs) before the fork.
    assert PARENT_VENV is not None
    parent_obs = PARENT_VENV.step(PARENT_VENV.action_space.sample())[0].copy()
    queue.put((mogt._mogt._rayon_disabled(), obs.tolist(), vobs[0].tolist(), parent_obs.shape))


@pytest.mark.skipif(sys.platform == "win32", reason="fork is POSIX-only")
@pytest.mark.parametrize("env_id", ALL_IDS)
def test_forked_child_creates_and_steps_envs(env_id: str) -> None:
    global PARENT_VENV
    kwargs = make_kwargs(env_id)
    PARENT_VENV = mogt.MogtVectorEnv(4, env_id, **kwargs)
    PARENT_VENV.reset(seed=0)
    PARENT_VENV.step(PARENT_VENV.action_space.sample())
    assert not mogt._mogt._rayon_disabled()
    ctx = mp.get_context("fork")
    queue = ctx.Queue()
    proc = ctx.Process(target=_child, args=(queue, env_id, kwargs))
    proc.start()
    try:
        result = queue.get(timeout=120)
    except queue_mod.Empty:
        proc.kill()
        pytest.fail("the forked child hung (rayon used after fork?) or died")
    proc.join(timeout=60)
    assert proc.exitcode == 0
    rayon_disabled, obs, vobs, parent_shape = result
    assert rayon_disabled, "the atfork handler must mark the child"
    assert not mogt._mogt._rayon_disabled(), "the parent is not marked"
    ref = gym.make(env_id, **kwargs)
    assert len(obs) == ref.observation_space.shape[0]
    assert vobs == ref.reset(seed=3)[0].tolist()
    assert parent_shape == (4, *ref.observation_space.shape)
    # The parent's env still steps (in parallel where it did before).
    PARENT_VENV.step(PARENT_VENV.action_space.sample())
    PARENT_VENV = None

