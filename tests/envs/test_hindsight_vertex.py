"""The vertex bound (slope_env.hindsight.vertex): a search over lattice nodes bounds every
path, so a finer lattice's paths never earn more.

Without a front-load rule the node search is exact: the best path on a lattice split 2 or
3 times per axis earns what the best node path does, to the rounding. Under the hinge with
a mechanism drive, the node search at *any* multipliers in [0, k] bounds the best path of
the finer lattice, the paths of real controllers and the replayed lower value; the chosen
multipliers bound it far tighter than either end of the range.
"""

from __future__ import annotations

import dataclasses

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import slope_env  # noqa: F401
from slope_env.hindsight import vertex
from slope_env.hindsight.bound import bound_trajectories, episodes_of, lattice_for, replay
from slope_env.hindsight.dp import ROUNDING_MARGIN, lower, surfaces
from slope_env.hindsight.lattice import subdivide
from slope_env.hindsight.trajectory import record_trajectories
from slope_env.hindsight.vertex import (
    _Band,
    applies,
    choose_multipliers,
    node_upper,
    on_table_lines,
    vertex_bounds,
)

SEEDS = (1_000_000, 1_000_001)
STEPS = 24
DRIVE = {"cost_limit": None, "front_load_penalty_slope": 1.0,
         "mechanism_drive": {"ballast_friction": 0.15, "efficiency": 0.3}}


def _problem(env_id: str, steps: int = STEPS, seeds=SEEDS, **kwargs):
    env = gym.make(env_id, max_episode_steps=steps, **kwargs)
    setup = env.unwrapped.setup
    trajectories = record_trajectories(env, seeds)
    eps = episodes_of(setup, trajectories)
    cells = lattice_for(setup, cells=True)
    return env, setup, trajectories, eps, cells


def _finer(setup, cells, factors):
    return subdivide(setup.grid, cells, factors, (setup.eccentricity_rate,
                                                  setup.hook_height_rate))


@pytest.mark.parametrize("env_id", ["SlopeTraction-v0", "SlopeTractionHeldOutSoil-v0"])
@pytest.mark.parametrize("factors", [(2, 2), (3, 1)])
def test_without_a_front_load_rule_no_finer_path_beats_the_best_node_path(env_id, factors):
    env, setup, _, eps, cells = _problem(env_id)
    assert vertex_bounds(setup, cells, eps)
    bound = node_upper(setup, cells, eps, surfaces(setup, cells, eps))
    fine = _finer(setup, cells, factors)
    assert applies(setup, fine, eps)
    best_fine = lower(setup, fine, eps, surfaces(setup, fine, eps)).value
    best_nodes = lower(setup, cells, eps, surfaces(setup, cells, eps)).value
    env.close()
    margin = STEPS * ROUNDING_MARGIN
    # the finer lattice holds the coarse nodes: its best is at least theirs, and the theorem
    # says no more
    assert np.all(best_fine >= best_nodes - 1e-12)
    np.testing.assert_allclose(best_fine, best_nodes, rtol=0, atol=1e-9)
    np.testing.assert_allclose(bound, best_nodes + margin, rtol=0, atol=1e-9)


@pytest.mark.parametrize("terminate", [False, True])
def test_under_the_hinge_every_multiplier_bounds_the_finer_lattices_best_path(terminate):
    env, setup, trajectories, eps, cells = _problem(
        "SlopeTractionStable-v1", **DRIVE, terminate_on_infeasible=terminate)
    assert vertex_bounds(setup, cells, eps)
    surf = surfaces(setup, cells, eps)
    fine = _finer(setup, cells, (2, 2))
    best_fine = lower(setup, fine, eps, surfaces(setup, fine, eps)).value
    k = setup.front_load_penalty_slope
    rng = np.random.default_rng(7)
    ends = []
    for lam in (np.zeros((2, STEPS)), np.full((2, STEPS), k),
                rng.uniform(0, k, (2, STEPS)), k * (rng.uniform(size=(2, STEPS)) > 0.5)):
        value = node_upper(setup, cells, eps, surf, lam)
        assert np.all(best_fine <= value), (best_fine, value)
        ends.append(value)
    bounds = bound_trajectories(env, trajectories)
    chosen = np.array([b.upper for b in bounds])
    lows = np.array([b.lower for b in bounds])
    env.close()
    assert np.all(lows <= chosen) and np.all(best_fine <= chosen)
    # the chosen multipliers bound far tighter than either end of the range
    assert np.all(chosen - lows < 0.1 * (np.minimum(ends[0], ends[1]) - lows))


@settings(max_examples=6, deadline=None)
@given(seed=st.integers(0, 2**31 - 1))
def test_no_controller_returns_more_than_the_bound_at_any_multipliers(seed):
    rng = np.random.default_rng(seed)
    env, setup, trajectories, eps, cells = _problem("SlopeTractionStable-v1", steps=16,
                                                    seeds=(1_000_000 + seed % 97,), **DRIVE)
    surf = surfaces(setup, cells, eps)
    lam = setup.front_load_penalty_slope * rng.uniform(size=(1, 16)) ** rng.uniform(0.2, 5)
    value = node_upper(setup, cells, eps, surf, lam)[0]
    e_lo, e_hi = setup.eccentricity_range
    h_lo, h_hi = setup.hook_height_range
    for _ in range(4):  # paths that wander anywhere in the range, off every lattice
        path = np.column_stack([rng.uniform(e_lo, e_hi, 16), rng.uniform(h_lo, h_hi, 16)])
        ret, _, _ = replay(env, trajectories[0].seed, path)
        assert ret <= value
    env.close()


def test_the_smoothed_band_search_gradient_is_its_values_slope():
    env, setup, _, eps, cells = _problem("SlopeTractionStable-v1", steps=12, **DRIVE)
    surf = surfaces(setup, cells, eps)
    env.close()
    low = lower(setup, lattice_for(setup), eps, surfaces(setup, lattice_for(setup), eps))
    centre = np.stack([np.column_stack([
        np.searchsorted(cells.eccentricity, p[:, 0] - 1e-12),
        np.searchsorted(cells.hook_height, p[:, 1] - 1e-9)]) for p in low.path])
    band = _Band(setup, cells, eps, surf, [centre], (4, 14))
    rng = np.random.default_rng(3)
    lam = rng.uniform(0, setup.front_load_penalty_slope, (2, 12))
    tau = 1e-3
    value, grad = band.value_and_gradient(lam, tau)
    for t in (0, 5, 11):
        d = np.zeros_like(lam)
        d[:, t] = 1e-5
        up, _ = band.value_and_gradient(lam + d, tau)
        down, _ = band.value_and_gradient(lam - d, tau)
        np.testing.assert_allclose((up - down) / 2e-5, grad[:, t], rtol=1e-4, atol=1e-8)
    # the smoothed value over-estimates the band's best path; cooled, it approaches it
    cold, _ = band.value_and_gradient(lam, 1e-9)
    assert np.all(value >= cold - 1e-12)


def test_the_chosen_multipliers_lie_in_the_hinges_range():
    env, setup, trajectories, eps, cells = _problem("SlopeTractionStable-v1", steps=12,
                                                    **DRIVE)
    surf = surfaces(setup, cells, eps)
    low = lower(setup, lattice_for(setup), eps, surfaces(setup, lattice_for(setup), eps))
    env.close()
    path = low.path.copy()
    path[0, 6:] = np.nan  # an episode that ended: its last position stands in
    lam = choose_multipliers(setup, cells, eps, surf, path)
    assert lam.shape == (2, 12)
    assert np.all((lam >= 0) & (lam <= setup.front_load_penalty_slope))
    with pytest.raises(ValueError, match="multipliers"):
        node_upper(setup, cells, eps, surf, lam + 2 * setup.front_load_penalty_slope)


@pytest.mark.parametrize("env_id, kwargs", [
    ("SlopeTractionStable-v1", {}),  # a cost limit
    ("SlopeTractionWide-v1", {}),  # the snap's slack
    ("SlopeTractionEnergy-v1", {}),  # detents: the node search is exact already
    ("SlopeTractionStable-v1", {**DRIVE, "hook_height_rate": 0.35}),  # no whole steps
])
def test_the_theorem_is_not_claimed_where_its_premises_fail(env_id, kwargs):
    env, setup, _, eps, cells = _problem(env_id, steps=4, **kwargs)
    env.close()
    assert not applies(setup, cells, eps)


def test_a_start_off_the_nodes_is_not_claimed():
    env, setup, _, eps, cells = _problem("SlopeTraction-v0", steps=4)
    env.close()
    assert applies(setup, cells, eps)
    moved = dataclasses.replace(eps, start=eps.start + np.array([1e-3, 0.0]))
    assert not applies(setup, cells, moved)


def test_an_episode_over_the_gap_is_searched_again_and_never_bounded_higher(monkeypatch):
    env, setup, trajectories, eps, cells = _problem("SlopeTractionStable-v1", steps=12,
                                                    **DRIVE)
    surf = surfaces(setup, cells, eps)
    low = lower(setup, lattice_for(setup), eps, surfaces(setup, lattice_for(setup), eps))
    returns = np.array([replay(env, tr.seed, p)[0] for tr, p in zip(trajectories, low.path,
                                                                     strict=True)])
    env.close()
    first = choose_multipliers(setup, cells, eps, surf, low.path)
    calls = []
    original = vertex._minimise

    def counted(band, lam, k, temperatures, iterations=None):
        calls.append((band.n, iterations))
        return original(band, lam, k, temperatures, iterations)

    monkeypatch.setattr(vertex, "_minimise", counted)
    monkeypatch.setattr(vertex, "EPISODE_GAP", 0.0)  # every episode is over it
    again = choose_multipliers(setup, cells, eps, surf, low.path, returns)
    assert calls[-1] == (2, 2 * vertex.ITERATIONS)  # the last search: both, twice as long
    assert np.all(node_upper(setup, cells, eps, surf, again)
                  <= node_upper(setup, cells, eps, surf, first))


def test_a_lattice_that_misses_a_table_line_is_not_claimed():
    table = np.array([0.0, 5.0, 10.0, 15.0])
    assert on_table_lines(table, np.arange(0.0, 15.01, 2.5))
    assert on_table_lines(table, np.arange(5.0, 10.01, 0.5))  # a span inside the table
    assert not on_table_lines(table, np.arange(0.0, 15.01, 1.5))  # 5 and 10 fall between
    assert not on_table_lines(table, np.arange(0.0, 15.01, 2.5) + 0.25)
