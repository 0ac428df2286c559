"""Actions as position targets (``action_mode="target"``): what an action names, that the
positions a step reaches are the rate mode's, and the helper that steers either way
(``slope_env.envs.action_toward``)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import slope_env  # noqa: F401
from slope_env.envs import action_toward
from slope_env.envs.slope_traction import SlopeTractionEnv
from slope_env.envs.vector import SlopeTractionVectorEnv

SLOW = {"eccentricity_range": (-0.30, 0.30), "hook_height_range": (0.0, 60.0),
        "eccentricity_rate": 1.0 / 600.0, "hook_height_rate": 0.5}


def _position(env) -> np.ndarray:
    u = env.unwrapped
    return np.array([u.eccentricity, u.hook_height])


def test_an_action_names_a_position_the_mechanism_moves_toward_at_its_rates():
    env = SlopeTractionEnv(action_mode="target", **SLOW)
    env.reset(seed=0)
    assert env.action_mode == "target"
    rates = np.array([env.eccentricity_rate, env.hook_height_rate])
    start = _position(env)
    env.step(np.array([1.0, 1.0], dtype=np.float32))  # the range's high ends: one rate up
    np.testing.assert_allclose(_position(env), start + rates, rtol=0, atol=1e-15)
    env.step(np.array([-1.0, -1.0], dtype=np.float32))  # the low ends: one rate down
    np.testing.assert_allclose(_position(env), start, rtol=0, atol=1e-15)
    # a target within one rate is reached exactly
    here = _position(env)
    goal = here + 0.5 * rates
    env.step(action_toward(env, *here, *goal).astype(np.float64))
    np.testing.assert_allclose(_position(env), goal, rtol=0, atol=1e-12)
    # holding still is naming the current position
    env.step(action_toward(env, *goal, *goal))
    np.testing.assert_allclose(_position(env), goal, rtol=0, atol=1e-12)


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), steps=st.integers(1, 30))
def test_both_modes_reach_the_same_positions_when_steered_alike(seed, steps):
    """Steered toward the same random targets by ``action_toward``, the rate and the
    target mode pass through the same positions (to float rounding): the bound's search
    over those positions is the same in both."""
    rng = np.random.default_rng(seed)
    rate, target = (SlopeTractionEnv(action_mode=m, **SLOW) for m in ("rate", "target"))
    for env in (rate, target):
        env.reset(seed=seed)
    for _ in range(steps):
        goal = np.array([rng.uniform(-0.3, 0.3), rng.uniform(0.0, 60.0)])
        for env in (rate, target):
            env.step(action_toward(env, *_position(env), *goal))
        np.testing.assert_allclose(_position(rate), _position(target), rtol=0, atol=1e-12)


def test_the_vector_env_moves_as_the_single_env():
    single = SlopeTractionEnv(action_mode="target", **SLOW)
    vec = SlopeTractionVectorEnv(num_envs=2, action_mode="target", **SLOW)
    single.reset(seed=5)
    vec.reset(seed=[5, 6])
    rng = np.random.default_rng(1)
    for _ in range(20):
        a = rng.uniform(-1.2, 1.2, (2, 2)).astype(np.float32)
        single.step(a[0])
        vec.step(a)
        np.testing.assert_array_equal([vec.eccentricity[0], vec.hook_height[0]], _position(single))


def test_a_bad_action_mode_is_refused_by_name():
    with pytest.raises(ValueError, match="action_mode='velocity'"):
        gym.make("SlopeTraction-v0", action_mode="velocity")


def test_action_toward_in_rate_mode_is_the_move_over_the_rate():
    env = SlopeTractionEnv()
    a = action_toward(env, 0.0, 0.0, 0.5 * env.eccentricity_rate, -3.0 * env.hook_height_rate)
    np.testing.assert_allclose(a, [0.5, -1.0])
    assert env.action_mode == "rate"


def test_the_bound_is_the_rate_modes_and_its_actions_name_positions():
    """The search runs over positions, so the bound does not depend on what an action
    names; only the replayed actions do (targets here), returning the same lower value."""
    from slope_env.hindsight import hindsight_bound

    kw = {**SLOW, "max_episode_steps": 30}
    [rate] = hindsight_bound("SlopeTraction-v0", [1_000_000], kw)
    [target] = hindsight_bound("SlopeTraction-v0", [1_000_000], {**kw, "action_mode": "target"})
    assert target.upper == rate.upper
    np.testing.assert_allclose(target.lower, rate.lower, rtol=1e-12)
    env = gym.make("SlopeTraction-v0", action_mode="target", **kw)
    env.reset(seed=1_000_000)
    total = 0.0
    for a in target.actions:
        total += float(env.step(a)[1])
    assert total == target.lower
    assert not np.allclose(target.actions, rate.actions)  # targets, not moves


@pytest.mark.parametrize("env_id", ["SlopeTractionWide-v1", "SlopeTractionStable-v1"])
def test_every_set_point_baseline_steers_alike_in_both_modes(env_id):
    """A baseline's targets do not depend on what an action names: in either mode it
    passes the same positions (to the float32 observation's rounding) and earns the same."""
    from agents.controllers.baselines import BASELINES, make_baseline

    for name in sorted(set(BASELINES) - {"random"}):
        returns = []
        for mode in ("rate", "target"):
            env = gym.make(env_id, action_mode=mode, max_episode_steps=40)
            agent = make_baseline(name, env)
            obs, _ = env.reset(seed=1_000_003)
            total, done = 0.0, False
            while not done:
                obs, r, terminated, truncated, _ = env.step(agent.predict(obs)[0])
                total += float(r)
                done = terminated or truncated
            returns.append(total)
        np.testing.assert_allclose(returns[1], returns[0], rtol=1e-5, atol=1e-6, err_msg=name)
