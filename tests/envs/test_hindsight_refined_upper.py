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


def test_a_set_over_the_gap_target_has_its_widest_episodes_searched_finer(monkeypatch):
    """``hindsight_bound`` tightens a set whose summed gap is over ``GAP_TARGET``: the
    widest-gap episodes, widest first, get the upper value of the finer second search
    (each keeps the lower of its two upper values); their lower values and action
    sequences stay; a set within the target is left as it is."""
    from slope_env.hindsight import bound

    env_id, kwargs = "SlopeTractionStable-v1", {"max_episode_steps": 30}
    seeds = [1_000_000 + k for k in range(3)]
    first = hindsight_bound(env_id, seeds, kwargs, workers=1, tightened=False)
    env = gym.make(env_id, **kwargs)
    finer = bound_trajectories(env, record_trajectories(env, seeds),
                               upper_steps=bound.FINE_UPPER_STEPS_PER_RATE)
    env.close()
    best = [min(a.upper, b.upper) for a, b in zip(first, finer, strict=True)]
    assert all(b.gap > 0 for b in first)
    assert any(u < a.upper for u, a in zip(best, first, strict=True))  # finer is tighter

    def bound_at(target):
        monkeypatch.setattr(bound, "GAP_TARGET", target)
        out = hindsight_bound(env_id, seeds, kwargs, workers=1)
        for k, b in enumerate(out):
            assert (b.seed, b.lower) == (seeds[k], first[k].lower)
            np.testing.assert_array_equal(b.actions, first[k].actions)
            assert b.upper in (first[k].upper, best[k])
        return [b.upper for b in out]

    assert bound_at(1.0) == [b.upper for b in first]  # within the target: as it was
    assert bound_at(0.0) == best  # every episode searched again
    # a target just under the set's share: the widest episode first, until it is met
    widest = max(range(len(first)), key=lambda k: first[k].gap)
    lower = abs(sum(b.lower for b in first))
    target = (sum(b.gap for b in first) - 0.2 * first[widest].gap) / lower
    uppers = bound_at(target)
    assert uppers[widest] == best[widest]
    closed = first[widest].upper - best[widest]
    if closed >= bound.MIN_CLOSED_SHARE * first[widest].gap:  # else the first round ends it
        assert sum(uppers) - sum(b.lower for b in first) <= target * lower or uppers == best
    # a round that closes too little of what it searched is the last
    monkeypatch.setattr(bound, "MIN_CLOSED_SHARE", 2.0)
    assert bound_at(target) == [best[k] if k == widest else b.upper
                                for k, b in enumerate(first)]
