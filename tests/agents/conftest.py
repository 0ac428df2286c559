"""Shared fixtures: a tiny PPO run on Pendulum-v1 (the machinery is env-agnostic)."""

from __future__ import annotations

from pathlib import Path

import pytest
from agent_helpers import PENDULUM_YAML, pendulum_config


@pytest.fixture(scope="session")
def pendulum_yaml(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("hp") / "ppo.yml"
    path.write_text(PENDULUM_YAML)
    return path


@pytest.fixture(scope="session")
def pendulum_run(tmp_path_factory, pendulum_yaml) -> Path:
    """A completed 2048-step run; tests must not modify it (copy it first)."""
    from agents.training.trainer import train

    out = tmp_path_factory.mktemp("runs")
    return train(pendulum_config(out, pendulum_yaml))
