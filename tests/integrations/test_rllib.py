"""RLlib's PPO trains on the native vector env for one iteration (a real local Ray).

RLlib imports ``tree`` (dm-tree), ``lz4`` and ``ormsgpack``, which ``ray[tune]`` does not
bring; the ``rllib`` extra (and ``dev``) adds them without ``ray[rllib]``'s
``gymnasium==1.2.2`` pin. The env runner makes ``"slope_env:SlopeTraction-v0"`` with
``gym_env_vectorize_mode=VECTOR_ENTRY_POINT``: the native vector env, Gymnasium's
``NEXT_STEP`` autoreset, which RLlib's ``SingleAgentEnvRunner`` handles.
"""

from __future__ import annotations

import math

import pytest

INSTALL = "pip install -e '.[rllib]'"
for _module, _package in (("tree", "dm-tree"), ("lz4", "lz4"), ("ormsgpack", "ormsgpack")):
    pytest.importorskip(_module, reason=f"RLlib needs {_package}, not installed: {INSTALL}")
ray = pytest.importorskip("ray", reason=f"ray is not installed: {INSTALL}")
pytest.importorskip("ray.rllib", reason=f"ray.rllib does not import: {INSTALL}")

import gymnasium as gym  # noqa: E402
from ray.rllib.algorithms.ppo import PPOConfig  # noqa: E402

NUM_ENVS, EPISODE, BATCH = 4, 50, 400  # each copy runs two whole episodes


@pytest.fixture
def local_ray():
    if ray.is_initialized():
        ray.shutdown()
    ray.init(num_cpus=1, include_dashboard=False, log_to_driver=False,
             configure_logging=False)
    yield
    ray.shutdown()


def test_rllib_ppo_runs_an_iteration_on_the_native_vector_env(local_ray):
    config = (
        PPOConfig()
        .environment("slope_env:SlopeTraction-v0", env_config={"max_episode_steps": EPISODE})
        .env_runners(num_env_runners=0, num_envs_per_env_runner=NUM_ENVS,
                     gym_env_vectorize_mode=gym.VectorizeMode.VECTOR_ENTRY_POINT)
        .training(train_batch_size_per_learner=BATCH, minibatch_size=100, num_epochs=1)
        .debugging(seed=0)
    )
    algo = config.build_algo()
    try:
        env = algo.env_runner.env.unwrapped
        assert type(env).__name__ == "SlopeTractionVectorEnv" and env.num_envs == NUM_ENVS
        assert env.max_episode_steps == EPISODE
        result = algo.train()
    finally:
        algo.stop()
    assert result["training_iteration"] == 1
    runners = result["env_runners"]
    assert runners["num_env_steps_sampled_lifetime"] == BATCH
    assert runners["num_episodes_lifetime"] == BATCH // EPISODE
    # the reward is T_D / W, below 1 in size: a return is finite and under the length
    assert math.isfinite(runners["episode_return_mean"])
    assert abs(runners["episode_return_mean"]) < EPISODE
    assert runners["episode_len_mean"] == EPISODE
    losses = result["learners"]["default_policy"]
    assert math.isfinite(losses["total_loss"]) and math.isfinite(losses["vf_loss"])
