"""The safety test is robust to float32 and the info optimum is the task's own (issue 10
item 1, env side)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import slope_env  # noqa: F401
from slope_env.envs import SlopeTractionEnv
from slope_env.envs._setup import SNAP_ECCENTRICITY, SNAP_HOOK_HEIGHT


def _setpoint_action(obs, target, rates, dtype=np.float32):
    """What a set-point agent computes: a = (target - obs) / rate, in the obs' float32."""
    t = np.asarray(target, dtype)
    r = np.asarray(rates, dtype)
    return np.clip((t - obs[2:].astype(dtype)) / r, -1, 1).astype(np.float32)


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
@pytest.mark.parametrize("target", [(1 / 6, 35.0), (-1 / 6, 35.0), (1 / 6, 0.0)])
def test_setpoint_on_a_safety_limit_costs_nothing(target, dtype):
    env = gym.make("SlopeTractionWide-v0")
    u = env.unwrapped
    rates = (u.eccentricity_rate, u.hook_height_rate)
    for seed in range(3):
        obs, info = env.reset(seed=seed)
        for _ in range(200):
            obs, r, term, trunc, info = env.step(_setpoint_action(obs, target, rates, dtype))
            assert info["cost"] == 0.0, (seed, info["eccentricity"], info["hook_height"])
            assert r == info["tractive_effort"] / u.weight
            assert info["regret"] >= -1e-9
        assert info["eccentricity"] == pytest.approx(target[0], abs=1e-12)
        assert info["hook_height"] == pytest.approx(target[1], abs=1e-12)


def test_snap_tolerance_is_above_float32_resolution_and_below_a_real_move():
    for bound in (1 / 6, 0.3):
        assert SNAP_ECCENTRICITY > 30 * np.spacing(np.float32(bound))
    for bound in (35.0, 60.0):
        assert SNAP_HOOK_HEIGHT > 10 * np.spacing(np.float32(bound))
    env = SlopeTractionEnv(eccentricity_range=(-0.3, 0.3), hook_height_range=(0.0, 60.0),
                           safety_penalty=0.1)
    env.reset(seed=0, options={"eccentricity": 1 / 6, "hook_height": 35.0})
    step = env.eccentricity_rate
    # a move of 2e-6 (beyond the tolerance) does leave the box and costs
    _, r, _, _, info = env.step(np.array([2e-6 / step, 0.0]))
    assert info["cost"] == 1.0 and info["eccentricity"] > 1 / 6
    _, _, _, _, info = env.step(np.array([-2e-6 / step + 4e-7 / step, 0.0]))
    assert info["cost"] == 0.0 and info["eccentricity"] == 1 / 6  # within 1e-6: snapped


def test_wide_info_optimum_is_the_tasks_own():
    env = gym.make("SlopeTractionWide-v0")
    u = env.unwrapped
    obs, _ = env.reset(seed=0, options={"slope": 0.05, "slip_ratio": 0.2})
    rates = (u.eccentricity_rate, u.hook_height_rate)
    for _ in range(25):  # settle at (0.3, 35 cm), outside the safety box
        obs, r, _, _, info = env.step(_setpoint_action(obs, (0.3, 35.0), rates))
    assert info["eccentricity"] == pytest.approx(0.3) and info["cost"] == 1.0
    penalty_n = 0.1 * u.weight
    # T_D there beats the safety-box optimum, but not by the 588 N the penalty costs
    assert info["tractive_effort"] > info["T_D_opt"]
    assert info["regret"] == pytest.approx(info["T_D_opt"] - info["tractive_effort"]
                                           + penalty_n)
    assert info["regret"] > 0
    assert info["regret"] == pytest.approx(-(r - info["T_D_opt"] / u.weight) * u.weight)


def test_without_a_penalty_the_optimum_is_the_mechanism_boxs():
    free = gym.make("SlopeTractionWide-v0", safety_penalty=0.0)
    _, info = free.reset(seed=0, options={"slope": 0.05, "slip_ratio": 0.2})
    assert info["e_opt"] > 1 / 6 + 0.05  # outside the safety box, where T_D is higher
    boxed = gym.make("SlopeTractionWide-v0", terminate_on_safety_violation=True)
    _, info_b = boxed.reset(seed=0, options={"slope": 0.05, "slip_ratio": 0.2})
    assert info_b["e_opt"] <= 1 / 6 + 1e-12 and info["T_D_opt"] > info_b["T_D_opt"]


def test_vector_setpoint_on_a_safety_limit_costs_nothing():
    vec = gym.make_vec("SlopeTractionWide-v0", num_envs=8,
                       vectorization_mode="vector_entry_point")
    u = vec.unwrapped
    rates = np.array([u.eccentricity_rate, u.hook_height_rate], np.float32)
    target = np.array([1 / 6, 35.0], np.float32)
    obs, _ = vec.reset(seed=0)
    for _ in range(250):  # through the autoreset
        a = np.clip((target - obs[:, 2:]) / rates, -1, 1).astype(np.float32)
        obs, r, term, trunc, info = vec.step(a)
        assert not info["cost"].any()
        assert not term.any()
        assert (info["regret"] >= -1e-3).all()
