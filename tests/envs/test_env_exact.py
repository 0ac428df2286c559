"""The table against the exact model, and exact=True stepping."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import slope_env  # noqa: F401

TOLERANCE = 0.005 * 5880.0  # issue 3: T_D within 0.5 % of the vehicle weight (29.4 N)


@pytest.mark.parametrize("env_id", ["SlopeTraction-v0", "SlopeTractionWide-v0"])
def test_worst_interpolation_error_on_random_points(env_id):
    u = gym.make(env_id).unwrapped
    err = u.table.max_error(u.model, n_points=300, seed=2024)
    assert err["n_points"] - err["n_infeasible"] >= 250
    assert err["tractive_effort"] <= TOLERANCE, err


def test_exact_steps_agree_with_the_table():
    table_env = gym.make("SlopeTraction-v0")
    exact_env = gym.make("SlopeTraction-v0", exact=True)
    _, it = table_env.reset(seed=3)
    _, ie = exact_env.reset(seed=3)
    assert ie["slope"] == it["slope"] and ie["slip_ratio"] == it["slip_ratio"]
    rng = np.random.default_rng(0)
    for _ in range(4):
        a = rng.uniform(-1, 1, 2).astype(np.float32)
        _, rt, _, _, it = table_env.step(a)
        _, re, _, _, ie = exact_env.step(a)
        assert ie["slope"] == it["slope"] and ie["eccentricity"] == it["eccentricity"]
        assert abs(ie["tractive_effort"] - it["tractive_effort"]) <= TOLERANCE
        assert ie["tractive_effort"] <= ie["T_D_opt"] + TOLERANCE
        assert re == pytest.approx(ie["tractive_effort"] / 5880.0)
        state = exact_env.unwrapped.model.solve(
            slope=ie["slope"], eccentricity=ie["eccentricity"],
            hook_height=ie["hook_height"], slip_ratio=ie["slip_ratio"])
        assert ie["tractive_effort"] == pytest.approx(float(state.tractive_effort))
        assert ie["rear_sinkage"] == pytest.approx(float(state.rear_sinkage))


def test_exact_vector_env_matches_exact_single_env():
    vec = gym.make_vec("SlopeTraction-v0", num_envs=2, vectorization_mode="vector_entry_point",
                       exact=True)
    ref = gym.make_vec("SlopeTraction-v0", num_envs=2, vectorization_mode="sync", exact=True)
    vec.reset(seed=8)
    ref.reset(seed=8)
    for _ in range(2):
        a = np.array([[1.0, 1.0], [-0.5, 0.3]], np.float32)
        rv, rr = vec.step(a), ref.step(a)
        np.testing.assert_allclose(rv[1], rr[1], rtol=1e-6, atol=1e-9)
        np.testing.assert_allclose(rv[4]["tractive_effort"], rr[4]["tractive_effort"],
                                   rtol=1e-6, atol=1e-6)
