"""RLlib PPO on the native vector env (docs/rllib.md): `mogt.ray.register_rllib` plus
`gym_env_vectorize_mode="vector_entry_point"` makes each env runner step one MogtVectorEnv of
64 envs. Needs torch and ray[rllib]: scripts/test-ecosystem.sh installs them."""

from __future__ import annotations

import pytest

pytest.importorskip("torch", reason="torch is not installed: run scripts/test-ecosystem.sh")
ray = pytest.importorskip("ray", reason="Ray is not installed")
pytest.importorskip("ray.rllib", reason="ray[rllib] is not installed")

from ray.rllib.algorithms.ppo import PPOConfig  # noqa: E402

import mogt  # noqa: E402
import mogt.ray  # noqa: E402
from conftest import ALL_IDS, MODEL_ID  # noqa: E402


@pytest.fixture(scope="module")
def local_ray():  # type: ignore[no-untyped-def]
    ray.init(address="local", num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        yield
    finally:
        ray.shutdown()


def ppo_config(num_envs: int, mode: str) -> PPOConfig:
    return (
        PPOConfig()
        .environment(MODEL_ID)
        .env_runners(
            num_env_runners=0,
            num_envs_per_env_runner=num_envs,
            gym_env_vectorize_mode=mode,
        )
        .training(train_batch_size_per_learner=1024, minibatch_size=256, num_epochs=1)
        .debugging(seed=0)
    )


def test_register_rllib_registers_every_id() -> None:
    assert mogt.ray.register_rllib() == ALL_IDS


def test_ppo_trains_two_iterations_on_the_native_vector_env(local_ray) -> None:  # type: ignore[no-untyped-def]
    mogt.ray.register_rllib()
    algo = ppo_config(64, "vector_entry_point").build_algo()
    try:
        env = algo.env_runner.env.unwrapped
        assert isinstance(env, mogt.MogtVectorEnv) and env.num_envs == 64
        results = [algo.train() for _ in range(2)]
        sampled = [r["env_runners"]["num_env_steps_sampled"] for r in results]
        assert all(s >= 1024 for s in sampled), sampled
        assert algo.iteration == 2
    finally:
        algo.stop()
