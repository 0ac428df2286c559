"""A killed and resumed run trains the same parameters, bit for bit, as an uninterrupted one."""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch
from agent_helpers import StopAt, max_difference, pendulum_config, policy_parameters

from agents.training.checkpoints import latest_checkpoint
from agents.training.trainer import train


@pytest.mark.parametrize("stop_at", [1500, 2100])
def test_resume_is_bit_exact(tmp_path, pendulum_yaml, stop_at):
    straight = train(pendulum_config(tmp_path / "a", pendulum_yaml, total_timesteps=4096))
    cfg = pendulum_config(tmp_path / "b", pendulum_yaml, total_timesteps=4096)
    resumed = train(cfg, callbacks=[StopAt(stop_at)])
    assert latest_checkpoint(resumed)["timesteps"] < stop_at < 4096  # interrupted mid-run
    assert not (resumed / "model.zip").exists()
    cfg.resume = True
    train(cfg)
    a, b = policy_parameters(straight), policy_parameters(resumed)
    assert max_difference(a, b) == 0.0
    for key in a:
        assert torch.equal(a[key], b[key]), key
    # the held-out evaluations agree too, and so do the normalisation statistics
    evals = [json.loads((r / "evaluations.json").read_text()) for r in (straight, resumed)]
    assert [e["mean_return"] for e in evals[0]] == [e["mean_return"] for e in evals[1]]
    stats = [json.loads((r / "vecnormalize.json").read_text()) for r in (straight, resumed)]
    np.testing.assert_array_equal(stats[0]["obs_rms"]["mean"], stats[1]["obs_rms"]["mean"])
    assert stats[0]["ret_rms"] == stats[1]["ret_rms"]


SLOPE_YAML = """\
SlopeTraction-v0:
  n_envs: 8
  n_timesteps: 2048
  policy: 'MlpPolicy'
  normalize: "dict(norm_obs=True, norm_reward=True)"
  n_steps: 64
  batch_size: 256
  n_epochs: 2
  gamma: 0.2
  learning_rate: lin_1e-3
  policy_kwargs: "dict(log_std_init=-0.5, net_arch=dict(pi=[16], vf=[16]))"
"""


def test_resume_is_bit_exact_on_the_native_vector_env(tmp_path):
    """The project's own training env (20-step episodes from a random mechanism, piecewise
    slip): its internal arrays and RNG streams are carried over mid-episode."""
    hp = tmp_path / "ppo.yml"
    hp.write_text(SLOPE_YAML)
    kw = dict(env_id="SlopeTraction-v0", total_timesteps=2048, eval_freq=1024,
              n_eval_episodes=1, checkpoint_freq=512)
    straight = train(pendulum_config(tmp_path / "a", hp, **kw))
    cfg = pendulum_config(tmp_path / "b", hp, **kw)
    resumed = train(cfg, callbacks=[StopAt(1300)])
    assert latest_checkpoint(resumed)["timesteps"] == 1024
    cfg.resume = True
    train(cfg)
    assert max_difference(policy_parameters(straight), policy_parameters(resumed)) == 0.0
