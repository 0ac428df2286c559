"""The hindsight search's fast kernels against the brute force they replace.

* :func:`slope_env.hindsight.refine.window_max` (a band's best next value over each point's
  reach window, by running maxima from a point every window holds) equals the maximum over
  every pair, and the refinement built on it finds the same path as the pairwise search it
  replaced (kept for priced moves), on real episodes of a cost-limit task and a hinged one;
* :func:`slope_env.hindsight.dp.best_multiplier` (the closed-form λ of a cell's Lagrangian
  envelope, by LP duality) gives the least envelope over every λ of the range;
* :func:`slope_env.hindsight.moves.axis_window_max` (shifted maxima for short reaches)
  equals scipy's filter it replaces there;
* the relaxation's first search on its pruning lattice (cells one rate wide in e) gives
  the upper values of a first search on the lower side's lattice, and the same lower
  values and actions (its second search covers the same fine cells; the kernels that skip
  the feasibility channels and work a budget layer at a time run on both);
* the node values computed within the mechanism's reach only
  (``surfaces(..., reachable=True)``) are the full computation's wherever computed, cover
  every node within reach at each step, and the upper search refuses to read beyond them.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.ndimage import maximum_filter1d

import slope_env  # noqa: F401
from slope_env.hindsight.bound import (
    PRUNING_PER_RATE,
    bound_trajectories,
    default_per_rate,
    episodes_of,
    lattice_for,
    setup_of,
)
from slope_env.hindsight.dp import (
    best_multiplier,
    budget_of,
    envelope_at,
    lower,
    refinement_rules,
    surfaces,
    upper,
)
from slope_env.hindsight.moves import axis_window_max, valid_window_max
from slope_env.hindsight.refine import SCHEDULE, reach_windows, refine_path, window_max
from slope_env.hindsight.trajectory import make_episode_env, record_trajectories


@settings(max_examples=1000, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), k=st.integers(1, 12), k_next=st.integers(1, 12),
       rate=st.integers(0, 12))
def test_the_window_max_is_the_brute_force_maximum(seed, k, k_next, rate):
    rng = np.random.default_rng(seed)
    x = np.sort(rng.integers(0, 20, k)).astype(float)
    x_next = np.sort(rng.integers(0, 20, k_next)).astype(float)
    v = rng.integers(-3, 3, (k_next, 4, 2)).astype(float)  # ties on purpose
    v[rng.random(v.shape) < 0.2] = -np.inf
    lo, hi = reach_windows(x, x_next, float(rate))
    got = window_max(v, lo, hi)
    ok = np.abs(x_next[None, :] - x[:, None]) <= rate
    want = np.where(ok[:, :, None, None], v[None], -np.inf).max(axis=1)
    assert np.array_equal(got, want)


@pytest.mark.parametrize("env_id", ["SlopeTractionStable-v1", "SlopeTractionEstimation-v0"])
def test_the_free_refinement_finds_the_pairwise_searchs_path(env_id):
    env = make_episode_env(env_id)
    try:
        setup = setup_of(env)
        eps = episodes_of(setup, record_trajectories(env, [1_000_003]))
    finally:
        env.close()
    lattice = lattice_for(setup)
    surf = surfaces(setup, lattice, eps)
    path = lower(setup, lattice, eps, surf).path[0]
    args = (setup, lattice, refinement_rules(setup), eps.slope[0], eps.slip_ratio[0], surf[0])
    steps = eps.slope.shape[1]
    for subdivisions, band in SCHEDULE[:2]:
        schedule = ((subdivisions, band),)
        free = refine_path(*args, None, eps.start[0], path, budget_of(setup), schedule)
        # zero prices take the pairwise search
        paired = refine_path(*args, np.zeros((steps, 4)), eps.start[0], path,
                             budget_of(setup), schedule)
        assert np.array_equal(free, paired)
        assert not np.array_equal(free, path)  # the round moved the path
        path = free


@settings(max_examples=1000, deadline=None)
@given(seed=st.integers(0, 2**32 - 1),
       limits=st.sampled_from([(0.0, np.inf), (-np.inf, 1.0), (0.0, 1.0), (0.0, 5.0)]))
def test_the_closed_form_multiplier_gives_the_least_envelope(seed, limits):
    # the ranges the search bounds over: λ >= 0 (admissible points), λ <= k (violating
    # ones), 0 <= λ <= k (any point)
    lo, hi = limits
    rng = np.random.default_rng(seed)
    a = rng.normal(size=(64, 4))
    slack = rng.normal(size=(64, 4))
    slack[rng.random(slack.shape) < 0.1] = 0.0
    lam = best_multiplier(a, slack)
    got = envelope_at(a, slack, lam, lo, hi)
    # it is the envelope at a multiplier of the range (so a bound wherever they all are)
    at = np.clip(lam, lo, hi)
    at = np.where(np.isfinite(at), at, lo if np.isfinite(lo) else hi)
    assert np.array_equal(got, (a + at[:, None] * slack).max(axis=1))
    # and the least over the range: the envelope at its finite ends and at every pairwise
    # crossing inside it (where the envelope falls without end on an infinite end, as on
    # a cell with no admissible point, only a bound is asked for)
    cands = [np.full(64, x) for x in (lo, hi) if np.isfinite(x)]
    for i in range(4):
        for j in range(i + 1, 4):
            with np.errstate(divide="ignore", invalid="ignore"):
                c = (a[:, j] - a[:, i]) / (slack[:, i] - slack[:, j])
            cands.append(np.where(np.isfinite(c) & (c > lo) & (c < hi), c,
                                  lo if np.isfinite(lo) else hi))
    least = np.min([(a + c[:, None] * slack).max(axis=1) for c in cands], axis=0)
    bounded = ~((hi == np.inf) & (slack < 0).all(axis=1)) & ~(
        (lo == -np.inf) & (slack >= 0).all(axis=1))
    assert np.allclose(got[bounded], least[bounded], rtol=1e-12, atol=1e-12)


@settings(max_examples=300, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), reach=st.integers(0, 14), axis=st.sampled_from([1, 2]),
       shape=st.tuples(st.integers(1, 3), st.integers(1, 14), st.integers(1, 14),
                       st.integers(1, 3)))
def test_the_axis_window_max_is_scipys_filter(seed, reach, axis, shape):
    rng = np.random.default_rng(seed)
    q = rng.integers(-3, 3, shape).astype(float)  # ties on purpose
    q[rng.random(shape) < 0.3] = -np.inf
    want = maximum_filter1d(q, 2 * reach + 1, axis=axis, mode="constant", cval=-np.inf)
    assert np.array_equal(axis_window_max(q, reach, axis), want)


@settings(max_examples=300, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), axis=st.sampled_from([0, 1, -1]),
       shape=st.tuples(st.integers(1, 3), st.integers(1, 40), st.integers(1, 40)),
       data=st.data())
def test_the_valid_window_max_is_the_brute_force_maximum(seed, axis, shape, data):
    rng = np.random.default_rng(seed)
    q = rng.integers(-3, 3, shape).astype(float)  # ties on purpose
    q[rng.random(shape) < 0.3] = -np.inf
    size = shape[axis]
    width = data.draw(st.integers(1, size))
    got = valid_window_max(q, width, axis)
    moved = np.moveaxis(q, axis, 0)
    want = np.stack([moved[i:i + width].max(axis=0) for i in range(size - width + 1)])
    assert np.array_equal(np.moveaxis(got, axis, 0), want)
    with pytest.raises(ValueError, match="width"):
        valid_window_max(q, size + 1, axis)


def test_the_pruning_lattice_gives_the_same_bound():
    env = make_episode_env("SlopeTractionStable-v1")
    try:
        setup = setup_of(env)
        trajectories = record_trajectories(env, [1_000_000, 1_000_003])
        lower_rate = default_per_rate(setup)
        assert default_per_rate(setup, cells=True, pruning=True) == PRUNING_PER_RATE
        assert PRUNING_PER_RATE != lower_rate
        pruned = bound_trajectories(env, trajectories)  # first search on PRUNING_PER_RATE
        full = bound_trajectories(env, trajectories, per_rate=lower_rate)  # on the nodes'
    finally:
        env.close()
    for a, b in zip(pruned, full, strict=True):
        assert a.lower == b.lower and np.array_equal(a.actions, b.actions)
        # the same fine cells: equal but for the rounding of interpolating node values
        # from two different first lattices
        assert abs(a.upper - b.upper) <= 1e-12 * max(1.0, abs(a.upper))
        assert a.lower <= a.upper


def test_the_reachable_node_values_are_the_full_ones_and_cover_the_reach():
    env = make_episode_env("SlopeTractionAnticipation-v3")  # a slow mechanism
    try:
        setup = setup_of(env)
        eps = episodes_of(setup, record_trajectories(env, [1_000_000, 1_000_005]))
    finally:
        env.close()
    lattice = lattice_for(setup)
    full = surfaces(setup, lattice, eps)
    part = surfaces(setup, lattice, eps, reachable=True)
    known = ~np.isnan(part)
    assert np.array_equal(part[known], full[known])
    assert known.mean() < 0.8  # it saves something on a slow mechanism
    # every node within (t + 1) rates of a start is computed at step t
    steps = eps.slope.shape[1]
    t = np.arange(steps)[:, None, None]
    for k in range(2):
        de = np.abs(lattice.eccentricity - eps.start[k, 0])[None, :, None]
        dh = np.abs(lattice.hook_height - eps.start[k, 1])[None, None, :]
        within = ((de <= (t + 1) * setup.eccentricity_rate * (1 + 1e-9))
                  & (dh <= (t + 1) * setup.hook_height_rate * (1 + 1e-9)))
        assert known[k, ..., 0][within].all()
    # a search that would read beyond them says so
    spoiled = part.copy()
    spoiled[:, 5, :, :] = np.nan
    with pytest.raises(RuntimeError, match="not computed"):
        upper(setup, lattice, eps, spoiled)
