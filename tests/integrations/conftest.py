"""Fixtures of the research-suite integration tests."""

from __future__ import annotations

from pathlib import Path

import pytest

TINY_PPO_YAML = """\
SlopeTraction-v0:
  n_envs: 4
  n_timesteps: 512
  policy: 'MlpPolicy'
  normalize: true
  n_steps: 64
  batch_size: 128
  n_epochs: 1
  policy_kwargs: "dict(net_arch=[16, 16])"
"""


@pytest.fixture(scope="session")
def tiny_slope_run(tmp_path_factory) -> Path:
    """A completed 512-step PPO run on SlopeTraction-v0 (a run folder; do not modify it)."""
    from agents.training.train_config import TrainConfig
    from agents.training.trainer import train

    root = tmp_path_factory.mktemp("tiny_run")
    hyperparams = root / "ppo.yml"
    hyperparams.write_text(TINY_PPO_YAML)
    config = TrainConfig(env_id="SlopeTraction-v0", output_dir=root / "runs",
                         hyperparams_file=hyperparams, eval_freq=10**9, n_eval_episodes=1,
                         checkpoint_freq=10**9, progress_bar=False, tensorboard=False)
    return train(config)
