"""agents.environments helpers read the env they are given (no ignored argument, no 5880 N)."""

from __future__ import annotations

import math

import gymnasium as gym
import pytest

import slope_env  # noqa: F401
from agents.environments import slope_range, vehicle_weight
from slope_env.model import PAPER_VEHICLE, TractionModel


def test_slope_range_is_the_envs_own():
    env = gym.make("SlopeTraction-v0", slope_range=(0.02, 0.12))
    assert slope_range(env) == pytest.approx((0.02, 0.12))
    assert slope_range(gym.make("SlopeTraction-v0")) == pytest.approx((0.0, math.pi / 18))


def test_vehicle_weight_is_the_models_own():
    import dataclasses

    heavy = TractionModel(vehicle=dataclasses.replace(PAPER_VEHICLE, weight=7000.0))
    assert vehicle_weight(gym.make("SlopeTraction-v0", model=heavy)) == 7000.0
    assert vehicle_weight(gym.make("SlopeTraction-v0")) == 5880.0


def test_an_env_without_them_is_refused_not_guessed():
    env = gym.make("Pendulum-v1")
    with pytest.raises(TypeError, match="slope_range"):
        slope_range(env)
    with pytest.raises(TypeError, match="weight"):
        vehicle_weight(env)
