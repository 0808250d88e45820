"""The native vector env: autoreset modes, equality with single envs, masks, errors, pickling."""

from __future__ import annotations

import pickle

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

import mogt
from conftest import ALL_IDS, MODEL_ID, assert_same, make_kwargs

N = 4
STEPS = 40


def _actions(space: gym.Space, steps: int, seed: int) -> list:
    space.seed(seed)
    return [space.sample() for _ in range(steps)]


def _single_rollout(env_id: str, seed: int, actions: list, mode: AutoresetMode) -> list:
    """What env i of a vector env must produce, built from one single env by hand."""
    env = gym.make(env_id, **make_kwargs(env_id)).unwrapped
    obs, info = env.reset(seed=seed)
    out = []
    pending = False
    for a in actions:
        if mode == AutoresetMode.NEXT_STEP and pending:
            obs, info = env.reset()
            out.append((obs, 0.0, False, False, info, None))
            pending = False
            continue
        obs, r, te, tr, info = env.step(a)
        final = None
        if mode == AutoresetMode.SAME_STEP and (te or tr):
            final = (obs, info)
            obs, info = env.reset()
        pending = te or tr
        out.append((obs, r, te, tr, info, final))
    return out


@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
def test_vector_equals_single_envs_seeded_s_plus_i(env_id: str, mode: AutoresetMode) -> None:
    steps = STEPS if env_id == MODEL_ID else 6
    venv = gym.make_vec(env_id, num_envs=N, autoreset_mode=mode, **make_kwargs(env_id))
    assert isinstance(venv, mogt.MogtVectorEnv)
    assert venv.metadata["autoreset_mode"] == mode
    batches = _actions(venv.action_space, steps, seed=3)
    seed = 100
    obs, info = venv.reset(seed=seed)
    singles = [
        _single_rollout(env_id, seed + i, [b[i] for b in batches], mode) for i in range(N)
    ]
    first = [gym.make(env_id, **make_kwargs(env_id)).reset(seed=seed + i)[0] for i in range(N)]
    assert_same(obs, np.stack(first))
    saw_end = False
    for t, b in enumerate(batches):
        obs, rew, term, trunc, info = venv.step(b)
        assert obs.dtype == np.float32 and rew.dtype == np.float64
        assert term.dtype == np.bool_ and trunc.dtype == np.bool_
        for i in range(N):
            s_obs, s_r, s_te, s_tr, s_info, s_final = singles[i][t]
            assert_same(obs[i], s_obs)
            assert rew[i] == s_r and term[i] == s_te and trunc[i] == s_tr
            for key in venv.info_keys:
                assert info["_" + key][i] == (key in s_info), (t, i, key)
                if key in s_info:
                    assert info[key][i] == s_info[key]
            if mode == AutoresetMode.SAME_STEP:
                has_final = "final_obs" in info and info["_final_obs"][i]
                assert has_final == (s_final is not None), (t, i)
                if has_final:
                    saw_end = True
                    assert_same(info["final_obs"][i], s_final[0])
                    for key, value in s_final[1].items():
                        assert info["final_info"]["_" + key][i]
                        assert info["final_info"][key][i] == value
            elif s_te or s_tr:
                saw_end = True
    if env_id == MODEL_ID:
        assert saw_end, "the rollout must cover an episode end and its autoreset"


def test_make_vec_returns_held_arrays_and_copy_option() -> None:
    venv = gym.make_vec(MODEL_ID, num_envs=3)
    obs0, _ = venv.reset(seed=0)
    obs1, rew1, *_ = venv.step(np.zeros(3, dtype=np.int64))
    assert obs1 is obs0  # the same held buffer, updated in place
    copying = mogt.MogtVectorEnv(3, MODEL_ID, copy=True)
    c0, _ = copying.reset(seed=0)
    c1, *_ = copying.step(np.zeros(3, dtype=np.int64))
    assert c1 is not c0
    assert_same(c1, obs1)


def test_reset_seed_list_and_none() -> None:
    venv = mogt.MogtVectorEnv(3, MODEL_ID)
    a, _ = venv.reset(seed=[7, 8, 9])
    a = a.copy()
    venv.step(np.array([0, 1, 2]))
    ra = venv.step(np.array([0, 1, 2]))[0].copy()
    b = venv.reset(seed=7)[0].copy()
    venv.step(np.array([0, 1, 2]))
    rb = venv.step(np.array([0, 1, 2]))[0]
    assert_same(a, b)
    assert_same(ra, rb)
    with pytest.raises(mogt.InvalidConfig):
        venv.reset(seed=[1, 2])
    unseeded = mogt.MogtVectorEnv(3, MODEL_ID)
    unseeded.reset()
    unseeded.step(np.array([0, 1, 2]))


def test_reset_mask_resets_only_masked_envs() -> None:
    venv = mogt.MogtVectorEnv(3, MODEL_ID)
    venv.reset(seed=0)
    for _ in range(2):
        venv.step(np.array([3, 3, 3]))
    before = venv.step(np.array([3, 3, 3]))[0].copy()
    obs, info = venv.reset(seed=50, options={"reset_mask": np.array([False, True, False])})
    fresh = mogt.MogtEnv(MODEL_ID).reset(seed=51)[0]
    assert_same(obs[0], before[0])
    assert_same(obs[2], before[2])
    assert_same(obs[1], fresh)
    assert info["_lifts"].tolist() == [False, True, False]
    for bad in (np.array([True, False]), [True, False, True], np.zeros(3, dtype=bool)):
        with pytest.raises(mogt.InvalidConfig):
            venv.reset(options={"reset_mask": bad})


def test_disabled_autoreset_requires_masked_reset() -> None:
    venv = mogt.MogtVectorEnv(2, MODEL_ID, autoreset_mode=AutoresetMode.DISABLED)
    venv.reset(seed=1)
    done = np.zeros(2, dtype=bool)
    for _ in range(200):
        _, _, te, tr, _ = venv.step(np.array([3, 3]))
        done = te | tr
        if done.any():
            break
    assert done.any()
    with pytest.raises(mogt.NeedsReset, match="sub-environment"):
        venv.step(np.array([3, 3]))
    venv.reset(options={"reset_mask": done.copy()})
    venv.step(np.array([3, 3]))


@pytest.mark.parametrize(
    "actions",
    [
        np.array([0, 1, 4]),  # out of range
        np.array([0, -1, 1]),
        np.array([0, 1]),  # wrong length
        np.zeros((3, 1), dtype=np.int64),  # wrong shape
        np.array([0.0, 1.0, 2.0]),  # wrong dtype
        [0.5, 1, 2],
        "abc",
    ],
    ids=["too_large", "negative", "short", "2d", "float_array", "float_list", "str"],
)
def test_bad_vector_actions_raise_invalid_action_and_move_nothing(actions) -> None:
    venv, ref = mogt.MogtVectorEnv(3, MODEL_ID), mogt.MogtVectorEnv(3, MODEL_ID)
    venv.reset(seed=2)
    ref.reset(seed=2)
    with pytest.raises(mogt.InvalidAction):
        venv.step(actions)
    good = np.array([1, 2, 3])
    assert_same(venv.step(good)[0], ref.step(good)[0])


def test_other_integer_dtypes_and_lists_are_accepted() -> None:
    venv, ref = mogt.MogtVectorEnv(3, MODEL_ID), mogt.MogtVectorEnv(3, MODEL_ID)
    venv.reset(seed=2)
    ref.reset(seed=2)
    assert_same(venv.step(np.array([1, 2, 3], dtype=np.int32))[0], ref.step(np.array([1, 2, 3]))[0])
    assert_same(venv.step([3, 2, 1])[0], ref.step(np.array([3, 2, 1]))[0])
    strided = np.array([0, 9, 1, 9, 2, 9])[::2]
    assert_same(venv.step(strided)[0], ref.step(np.array([0, 1, 2]))[0])


def test_vector_env_pickles() -> None:
    venv = gym.make_vec(MODEL_ID, num_envs=3, autoreset_mode=AutoresetMode.SAME_STEP, max_steps=9)
    copy = pickle.loads(pickle.dumps(venv))
    assert copy.num_envs == 3
    assert copy.metadata["autoreset_mode"] == AutoresetMode.SAME_STEP
    assert_same(copy.reset(seed=4)[0], venv.reset(seed=4)[0])
    acts = np.array([1, 2, 3])
    assert_same(copy.step(acts)[0], venv.step(acts)[0])


def test_render_vector(env_id: str) -> None:
    venv = mogt.MogtVectorEnv(2, env_id, **make_kwargs(env_id))
    if "rgb_array" not in venv.metadata["render_modes"]:
        assert venv.render() is None
        return
    venv = mogt.MogtVectorEnv(2, env_id, render_mode="rgb_array", **make_kwargs(env_id))
    venv.reset(seed=0)
    frames = venv.render()
    assert len(frames) == 2
    assert all(f.dtype == np.uint8 and f.ndim == 3 and f.shape[2] == 3 for f in frames)


def test_all_ids_have_vector_envs() -> None:
    for env_id in ALL_IDS:
        venv = gym.make_vec(env_id, num_envs=2, **make_kwargs(env_id))
        assert venv.num_envs == 2
        assert venv.observation_space.shape == (2, *venv.single_observation_space.shape)


@pytest.mark.parametrize("context", ["fork", "spawn"])
def test_gymnasium_async_vector_env_workers_build_mogt_envs(context: str) -> None:
    """AsyncVectorEnv ships env constructors to worker processes (pickled for spawn)."""
    kwargs = {"vectorization_mode": "async", "vector_kwargs": {"context": context}}
    asyncv = gym.make_vec(MODEL_ID, num_envs=2, **kwargs)
    native = gym.make_vec(MODEL_ID, num_envs=2)
    try:
        assert_same(asyncv.reset(seed=8)[0], native.reset(seed=8)[0])
        acts = np.array([1, 3])
        a, n = asyncv.step(acts), native.step(acts)
        assert_same(a[0], n[0])
        assert_same(a[1], n[1])
    finally:
        asyncv.close()
