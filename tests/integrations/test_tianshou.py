"""Tianshou's Collector drives the native vector env through TianshouVectorEnv.

Driven through the real ``tianshou`` (2.1, beside Gymnasium 1.4 / numpy 2 / torch 2.13).
Passed as it is, the native env fails in ``Collector.collect`` (``AttributeError:
'SlopeTractionVectorEnv' object has no attribute 'is_async'``; Tianshou also calls
``step(action, ready_env_ids)`` and ``reset(env_id=...)``, which a Gymnasium vector env
does not take) -- tested below.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("tianshou", reason="tianshou is not installed: pip install -e '.[suites]'")

from tianshou.algorithm.algorithm_base import Policy  # noqa: E402
from tianshou.data import Batch, Collector  # noqa: E402

import slope_env  # noqa: E402, F401
from agents.controllers.baselines import make_baseline  # noqa: E402
from slope_env.envs.adapters import make_tianshou_env  # noqa: E402


class OraclePolicy(Policy):
    """The oracle baseline as a Tianshou policy."""

    def __init__(self, env: gym.Env):
        super().__init__(action_space=env.action_space)
        self.oracle = make_baseline("greedy_oracle", env)

    def forward(self, batch, state=None, **kwargs):
        return Batch(act=self.oracle.predict(np.asarray(batch.obs))[0], state=state)


def _oracle_returns(seed: int, episodes: int) -> list[float]:
    """Returns of ``episodes`` consecutive oracle episodes of one single env (reset(seed) first)."""
    env = gym.make("SlopeTraction-v0")
    oracle = make_baseline("greedy_oracle", env)
    out = []
    for e in range(episodes):
        obs, _ = env.reset(seed=seed if e == 0 else None)
        total, done = 0.0, False
        while not done:
            action, _ = oracle.predict(obs[None])
            obs, reward, terminated, truncated, _ = env.step(action[0])
            total, done = total + reward, terminated or truncated
        out.append(total)
    return out


def test_the_native_vector_env_as_it_is_fails_in_collect():
    venv = gym.make_vec("SlopeTraction-v0", num_envs=2, vectorization_mode="vector_entry_point")
    collector = Collector(OraclePolicy(gym.make("SlopeTraction-v0")), venv)
    collector.reset(gym_reset_kwargs={"seed": 0})
    with pytest.raises(AttributeError, match="is_async"):
        collector.collect(n_episode=2)


def test_collector_gets_the_episodes_of_n_single_envs():
    env = make_tianshou_env("SlopeTraction-v0", num_envs=4)
    assert len(env) == 4
    collector = Collector(OraclePolicy(gym.make("SlopeTraction-v0")), env)
    collector.reset(gym_reset_kwargs={"seed": 0})  # copy k: seed k
    stats = collector.collect(n_episode=6)
    assert stats.n_collected_episodes == 6 and stats.n_collected_steps == 1200
    # all four end together at step 200; Tianshou keeps copies 2 and 3 for the last two
    expected = [_oracle_returns(k, 1)[0] for k in (0, 1)]
    expected += _oracle_returns(2, 2) + _oracle_returns(3, 2)
    np.testing.assert_allclose(np.sort(stats.returns), np.sort(expected), rtol=0, atol=1e-4)
    batch, _ = collector.buffer.sample(0)
    assert {"regret", "T_D_opt", "termination_code", "env_id"} <= set(batch.info.keys())
    # n_step collection (every copy stepped each time)
    collector.reset(gym_reset_kwargs={"seed": 10})
    stats = collector.collect(n_step=800)
    assert stats.n_collected_episodes == 4
    np.testing.assert_allclose(np.sort(stats.returns),
                               np.sort([_oracle_returns(10 + k, 1)[0] for k in range(4)]),
                               rtol=0, atol=1e-4)
    collector.close()
