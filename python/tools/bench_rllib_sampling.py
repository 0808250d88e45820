import ray, time, mogt, mogt.ray
from ray.rllib.algorithms.ppo import PPOConfig
ray.init(address="local", num_cpus=2, include_dashboard=False, log_to_driver=False)
mogt.ray.register_rllib()
for mode in ("vector_entry_point", "sync"):
    cfg = (PPOConfig().environment("mogt/TransferModel-v0")
        .env_runners(num_env_runners=0, num_envs_per_env_runner=64, gym_env_vectorize_mode=mode)
        .training(train_batch_size_per_learner=1024, minibatch_size=256, num_epochs=1))
    algo = cfg.build_algo()
    print(mode, type(algo.env_runner.env.unwrapped))
    er = algo.env_runner
    er.sample(num_timesteps=2000)
    t = time.perf_counter(); er.sample(num_timesteps=20000); dt = time.perf_counter() - t
    print(mode, 20000 / dt, "steps/s")
    algo.stop()
