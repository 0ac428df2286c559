"""Shared fixtures: a tiny PPO run on Pendulum-v1 (the machinery is env-agnostic)."""

from __future__ import annotations

from pathlib import Path

import pytest

PENDULUM_YAML = """\
Pendulum-v1:
  n_envs: 4
  n_timesteps: 2048
  policy: 'MlpPolicy'
  normalize: true
  n_steps: 256
  batch_size: 256
  n_epochs: 2
  learning_rate: lin_1e-3
  policy_kwargs: "dict(net_arch=[32, 32])"
"""


@pytest.fixture(scope="session")
def pendulum_yaml(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("hp") / "ppo.yml"
    path.write_text(PENDULUM_YAML)
    return path


def pendulum_config(output: Path, hyperparams: Path, **kw):
    from agents.training import TrainConfig

    defaults = dict(env_id="Pendulum-v1", output_dir=output, hyperparams_file=hyperparams,
                    eval_freq=1024, n_eval_episodes=2, checkpoint_freq=1024,
                    progress_bar=False, tensorboard=False)
    defaults.update(kw)
    return TrainConfig(**defaults)


@pytest.fixture(scope="session")
def pendulum_run(tmp_path_factory, pendulum_yaml) -> Path:
    """A completed 2048-step run; tests must not modify it (copy it first)."""
    from agents.training import train

    out = tmp_path_factory.mktemp("runs")
    return train(pendulum_config(out, pendulum_yaml))
