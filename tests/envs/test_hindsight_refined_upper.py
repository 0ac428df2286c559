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

import dataclasses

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
    "priced moves, edges tracked": ("SlopeTractionStable-v1", {**HINGE, "mechanism_drive": {}}),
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
    edges = case.endswith("edges tracked")  # the upper search's option (dp.tracks_edges)
    coarse = upper(setup, cells, eps, surf, edges=edges)
    full = upper(setup, fine, eps, surfaces(setup, fine, eps), edges=edges).value
    lows = np.array([b.lower for b in bound_trajectories(env, trajectories)])
    env.close()
    assert np.all(full <= coarse.value + 1e-12) and np.all(lows <= full)
    for threshold in (lows, 0.5 * (lows + coarse.value), lows - 0.01):
        alive = alive_cells(setup, cells, eps, coarse, threshold)
        assert alive.mean() < 0.2  # it prunes
        pruned = upper_on_alive(setup, cells, fine, factors, eps, surf, coarse, alive,
                                edges=edges)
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
    widest-gap episodes, widest first, are searched again on both sides; each keeps the
    lower of its upper values and the higher of its replayed lower values, with that
    replay's actions; a set within the target is left as it is."""
    from slope_env.hindsight import bound

    env_id, kwargs = "SlopeTractionStable-v1", {"max_episode_steps": 30}
    seeds = [1_000_000 + k for k in range(3)]
    first = hindsight_bound(env_id, seeds, kwargs, workers=1, tightened=False)
    env = gym.make(env_id, **kwargs)
    trajectories = record_trajectories(env, seeds)
    finer = bound_trajectories(env, trajectories, fine_lower=True,
                               upper_steps=bound.FINE_UPPER_STEPS_PER_RATE)
    env.close()
    best = [min(a.upper, b.upper) for a, b in zip(first, finer, strict=True)]
    kept = [b if b.lower > a.lower else a for a, b in zip(first, finer, strict=True)]
    assert all(b.gap > 0 for b in first)
    assert any(u < a.upper for u, a in zip(best, first, strict=True))  # finer is tighter

    def bound_at(target):
        monkeypatch.setattr(bound, "GAP_TARGET", target)
        out = hindsight_bound(env_id, seeds, kwargs, workers=1)
        for k, b in enumerate(out):
            assert b.seed == seeds[k]
            assert b.lower in (first[k].lower, kept[k].lower)
            assert b.upper in (first[k].upper, best[k])
            np.testing.assert_array_equal(
                b.actions, (kept[k] if b.lower == kept[k].lower else first[k]).actions)
        return out

    def share(out):
        return sum(b.gap for b in out) / abs(sum(b.lower for b in out))

    same = [(b.lower, b.upper) for b in first]
    assert [(b.lower, b.upper) for b in bound_at(1.0)] == same  # within the target
    # a target of 0: every episode searched again
    assert [(b.lower, b.upper) for b in bound_at(0.0)] == [
        (a.lower, u) for a, u in zip(kept, best, strict=True)]
    # a target just under the set's share: searched from the widest episode on until it
    # is met, or as far as the rounds go
    widest = max(range(len(first)), key=lambda k: first[k].gap)
    target = (sum(b.gap for b in first) - 0.2 * first[widest].gap) / abs(
        sum(b.lower for b in first))
    out = bound_at(target)
    assert (out[widest].lower, out[widest].upper) == (kept[widest].lower, best[widest])
    assert share(out) <= target or [(b.lower, b.upper) for b in out] == [
        (a.lower, u) for a, u in zip(kept, best, strict=True)]
    # a round that closes too little of what it searched is the last: the widest alone
    monkeypatch.setattr(bound, "MIN_CLOSED_SHARE", 2.0)
    out = bound_at(target)
    assert [(b.lower, b.upper) for b in out] == [
        (kept[k].lower, best[k]) if k == widest else same[k] for k in range(len(first))]
    assert share(out) <= share(first)


def test_the_tightening_searches_a_slow_actuators_lower_side_on_finer_nodes():
    """With e at 1/600 per action (anticipation v3) the first pass has one node per e
    rate; the tightening's node search has four, and its second search 16 steps per rate.
    On an episode that rides the front-load line (seed 1 000 005, first 160 steps) both
    passes bound it (each lower value under both upper values), the tightening's gap is
    under half the first pass's (measured: 2.07e-4 → 0.88e-4, where before the second
    search over nodes the first pass left 1.81e-3), and its lower value is the env's own
    return of its actions."""
    from slope_env.hindsight import bound

    seed = 1_000_005
    env = gym.make("SlopeTractionAnticipation-v3", max_episode_steps=160)
    setup = env.unwrapped.setup
    assert bound.default_per_rate(setup) == (1, 1)
    assert bound.default_per_rate(setup, min_step=bound.FINE_MIN_STEP) == (4, 1)
    trajectories = record_trajectories(env, [seed])
    (first,) = bound_trajectories(env, trajectories)
    (fine,) = bound_trajectories(env, trajectories, fine_lower=True,
                                 upper_steps=bound.FINE_UPPER_STEPS_PER_RATE)
    assert fine.gap < 0.5 * first.gap
    assert max(first.lower, fine.lower) <= min(first.upper, fine.upper)
    env.reset(seed=seed)
    total = cost = 0.0
    for a in fine.actions:
        _, r, terminated, truncated, info = env.step(a)
        total += float(r)
        cost += float(info["cost"])
    assert terminated or truncated
    assert total == fine.lower and cost == fine.lower_cost
    env.close()


def test_each_round_may_take_twice_the_last_ones_episodes():
    """``tighten``'s first round takes at most ``EPISODES_PER_ROUND`` episodes, each next
    one at most twice the last one's most (a set whose every episode needs the finer
    search takes few rounds), widest first, each episode once; it stops at the target."""
    from slope_env.hindsight import bound

    rng = np.random.default_rng(3)
    gaps = rng.uniform(0.5, 1.5, 40)
    first = [bound.EpisodeBound(seed=k, lower=10.0, upper=10.0 + g, lower_cost=0.0,
                                search_value=10.0, actions=np.zeros((1, 2)))
             for k, g in enumerate(gaps)]

    class Halving:  # every episode searched again has its gap halved
        def __init__(self):
            self.rounds = []

        def bound(self, seeds, per_rate, upper_steps, fine_lower=False):
            self.rounds.append(list(seeds))
            assert upper_steps == bound.FINE_UPPER_STEPS_PER_RATE and fine_lower
            return [dataclasses.replace(first[s], upper=10.0 + gaps[s] / 2) for s in seeds]

    workers = Halving()
    out = bound.tighten(workers, None, first)
    sizes = [len(r) for r in workers.rounds]
    assert sizes == [bound.EPISODES_PER_ROUND * 2 ** k for k in range(len(sizes) - 1)] + [
        sizes[-1]] and sizes[-1] <= bound.EPISODES_PER_ROUND * 2 ** (len(sizes) - 1)
    searched = [s for r in workers.rounds for s in r]
    assert len(searched) == len(set(searched)) == len(first)  # a target of 1e-3: all of them
    order = sorted(range(len(first)), key=lambda k: -gaps[k])
    assert workers.rounds[0] == order[:bound.EPISODES_PER_ROUND]
    assert [b.upper for b in out] == [10.0 + g / 2 for g in gaps]


def test_the_episodes_are_shared_in_small_consecutive_shares():
    from slope_env.hindsight.bound import SHARE_EPISODES, shares

    for n, workers in ((100, 2), (8, 2), (16, 2), (3, 4), (1, 1), (57, 3)):
        seeds = list(range(1_000_000, 1_000_000 + n))
        parts = shares(seeds, workers)
        assert [s for p in parts for s in p] == seeds
        assert all(0 < len(p) <= SHARE_EPISODES for p in parts)
        assert len(parts) >= min(n, 4 * workers) or len(parts[0]) == SHARE_EPISODES
    assert [len(p) for p in shares(list(range(8)), 2)] == [1] * 8
