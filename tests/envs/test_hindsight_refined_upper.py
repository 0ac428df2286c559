"""The upper side's second search: a finer lattice, searched only over the cells that a
path earning more than the replayed return can pass.

The pruning loses nothing: on short episodes of every kind of task (a hinge, a cost limit,
episodes that end where the vehicle cannot run, the snap's slack, priced moves, a rate that
is no whole number of steps) the pruned search equals the full search on the same finer
lattice wherever either is above the threshold. And the bound it gives is tight: on the
first suite episodes of the anticipation experiment the gap is within the suite's target
of 1e-3 of the return.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import slope_env  # noqa: F401
from slope_env.hindsight import hindsight_bound
from slope_env.hindsight.bound import (
    bound_trajectories,
    episodes_of,
    lattice_for,
    upper_factors,
)
from slope_env.hindsight.dp import (
    alive_cells,
    lattice_slack,
    surfaces,
    upper,
    upper_on_alive,
)
from slope_env.hindsight.lattice import subdivide
from slope_env.hindsight.trajectory import record_trajectories

HINGE = {"cost_limit": None, "front_load_penalty_slope": 1.0}
SLOW = {"eccentricity_rate": 1.0 / 600.0, "hook_height_rate": 0.35,
        "terrain_knot_spacing": 100}
SEEDS = (1_000_000, 1_000_001)

CASES = {
    "hinge, slow ballast": ("SlopeTractionAnticipation-v0", {}),
    "cost limit": ("SlopeTractionStable-v1", {}),
    "ends where it cannot run": ("SlopeTractionStable-v0", {}),
    "snap slack": ("SlopeTractionWide-v1", {}),
    "priced moves": ("SlopeTractionStable-v1", {**HINGE, "mechanism_drive": {}}),
    "rate not whole steps": ("SlopeTractionStable-v1", {**HINGE, **SLOW}),
}


@pytest.mark.parametrize("case", list(CASES))
def test_pruning_loses_no_path_above_the_threshold(case):
    env_id, kwargs = CASES[case]
    env = gym.make(env_id, max_episode_steps=30, **kwargs)
    setup = env.unwrapped.setup
    trajectories = record_trajectories(env, SEEDS)
    cells = lattice_for(setup, cells=True)
    factors = (2, 2)
    fine = subdivide(setup.grid, cells, factors,
                     (setup.eccentricity_rate, setup.hook_height_rate), lattice_slack(setup))
    eps = episodes_of(setup, trajectories)
    surf = surfaces(setup, cells, eps)
    coarse = upper(setup, cells, eps, surf)
    full = upper(setup, fine, eps, surfaces(setup, fine, eps)).value
    lows = np.array([b.lower for b in bound_trajectories(env, trajectories)])
    env.close()
    assert np.all(full <= coarse.value + 1e-12) and np.all(lows <= full)
    for threshold in (lows, 0.5 * (lows + coarse.value), lows - 0.01):
        alive = alive_cells(setup, cells, eps, coarse, threshold)
        assert alive.mean() < 0.2  # it prunes
        pruned = upper_on_alive(setup, cells, fine, factors, eps, surf, coarse, alive)
        np.testing.assert_allclose(np.maximum(pruned, threshold), np.maximum(full, threshold),
                                   rtol=0.0, atol=1e-12)


def test_the_second_search_splits_the_slow_axis_most():
    env = gym.make("SlopeTractionAnticipation-v0")
    setup = env.unwrapped.setup
    env.close()
    # one lattice step per e rate (1/600), seven per H rate: split to eight and fourteen
    assert upper_factors(setup, lattice_for(setup, cells=True)) == (8, 2)


@pytest.mark.parametrize("env_id", ["SlopeTractionAnticipation-v0",
                                    "SlopeTractionAnticipation-v1"])
def test_the_anticipation_gap_is_within_a_thousandth_of_the_return(env_id):
    bounds = hindsight_bound(env_id, [1_000_000 + k for k in range(4)])
    lower = sum(b.lower for b in bounds)
    gap = sum(b.upper for b in bounds) - lower
    assert all(b.lower <= b.upper for b in bounds)
    assert gap <= 1e-3 * abs(lower)
