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
from types import SimpleNamespace

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import slope_env  # noqa: F401
from slope_env.hindsight import bound as bound_module
from slope_env.hindsight import vertex
from slope_env.hindsight.bound import (
    bound_trajectories,
    episodes_of,
    lattice_for,
    replay,
    upper_factors,
)
from slope_env.hindsight.dp import (
    ROUNDING_MARGIN,
    alive_cells,
    lower,
    refined_paths,
    surfaces,
    upper,
)
from slope_env.hindsight.lattice import subdivide
from slope_env.hindsight.refine import NODE_PATH_SCHEDULE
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


# --- the second search over nodes (vertex.alive_node_search) -------------------------------


def _hinge_setup(k: float = 5.0):
    return SimpleNamespace(front_load_penalty_slope=k, weight=5880.0,
                           front_load_threshold=0.2 * 5880.0, infeasible_reward=-1.0)


def _bilinear(nodes: np.ndarray, i: int, j: int, u: np.ndarray, v: np.ndarray) -> np.ndarray:
    return ((1 - u) * (1 - v) * nodes[i, j] + u * (1 - v) * nodes[i + 1, j]
            + (1 - u) * v * nodes[i, j + 1] + u * v * nodes[i + 1, j + 1])


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), shape=st.tuples(st.integers(2, 6), st.integers(2, 6)))
def test_each_cells_own_bound_is_above_the_reward_everywhere_in_it(seed, shape):
    rng = np.random.default_rng(seed)
    setup = _hinge_setup(rng.uniform(0.5, 8.0))
    w, thr = setup.weight, setup.front_load_threshold
    td = rng.uniform(-500, 1500, shape)
    wf = thr + rng.uniform(-300, 300, shape)  # the line crosses some cells
    live = rng.random((shape[0] - 1, shape[1] - 1)) < 0.7
    bounded = vertex.cell_bounded_nodes(setup, np.stack([td, wf]), live, runs=True)
    k = setup.front_load_penalty_slope
    u, v = rng.uniform(size=(2, 200))
    for i, j in zip(*np.nonzero(live), strict=True):
        a = _bilinear(td / w, i, j, u, v)
        s = _bilinear((wf - thr) / w, i, j, u, v)
        # the reward of a running point of the cell is at most the interpolated node values
        # (each node is worth at least every live adjacent cell's own bilinear bound there)
        assert np.all(a + k * np.minimum(s, 0.0) <= _bilinear(bounded, i, j, u, v) + 1e-12)
    # a node of no live cell is worth nothing; the four channels say the same where the
    # vehicle runs everywhere
    touched = np.zeros(shape, dtype=bool)
    for de in (0, 1):
        for dh in (0, 1):
            touched[de:shape[0] - 1 + de, dh:shape[1] - 1 + dh] |= live
    assert np.all(np.isneginf(bounded[~touched])) and np.all(np.isfinite(bounded[touched]))
    planes = np.stack([td, wf, np.full(shape, 1000.0), np.ones(shape)])
    four = vertex.cell_bounded_nodes(setup, planes, live, runs=False)
    np.testing.assert_allclose(four, bounded, rtol=0, atol=1e-15)


def test_a_cell_where_the_vehicle_may_stop_is_worth_the_infeasible_reward():
    setup = _hinge_setup()
    shape = (3, 3)
    td = np.full(shape, -3000.0)  # running here earns far less than stopping
    wf = np.full(shape, 2000.0)
    feasible = np.ones(shape)
    feasible[0, 0] = 0.0  # cell (0, 0) holds a point where the vehicle cannot run
    live = np.ones((2, 2), dtype=bool)
    bounded = vertex.cell_bounded_nodes(
        setup, np.stack([td, wf, np.full(shape, 1000.0), feasible]), live, runs=False)
    # the stopped point's -1 lifts every corner of the cell that may hold it
    assert np.all(bounded[:2, :2] >= setup.infeasible_reward - 1e-12)
    assert np.all(bounded[2, :] < -0.5) and np.all(bounded[:, 2] < -0.5)


def _second_search(env_id: str, steps: int, seeds, factor: int = 8, **kwargs):
    env, setup, trajectories, eps, _ = _problem(env_id, steps=steps, seeds=seeds, **kwargs)
    prune = lattice_for(setup, cells=True, pruning=True)
    surf = surfaces(setup, prune, eps)
    returns = np.array([replay(env, t.seed, p)[0] for t, p in
                        zip(trajectories, lower(setup, prune, eps, surf).path, strict=True)])
    # the first search over the nodes, as bound_trajectories runs it
    first, alive = vertex.node_alive(setup, prune, eps, surf, returns)
    # it prunes more than the cells' relaxation (no chain of its drifts at twice the rate;
    # measured on these episodes: 15 862 and 62 384 cell-steps alive against 21 099 and
    # 71 344), though a node's four cells are alive with it
    relaxed = alive_cells(setup, prune, eps, upper(setup, prune, eps, surf), returns)
    assert alive.sum() < 0.9 * relaxed.sum()
    factors = upper_factors(setup, prune, factor)
    fine = _finer(setup, prune, factors)
    return env, setup, trajectories, eps, prune, surf, (first, alive), factors, fine, returns


# suite episodes where the best path rides the front-load line (v1's pass steps where the
# vehicle may not run)
@pytest.mark.parametrize("env_id, seeds, finer_by", [
    ("SlopeTractionAnticipation-v3", (1_000_087,), (2, 2)),
    ("SlopeTractionAnticipation-v1", (1_000_024,), (2, 1))])
def test_the_node_search_on_the_alive_cells_bounds_every_path_through_them(env_id, seeds,
                                                                          finer_by):
    steps = 200
    env, setup, trajectories, eps, prune, surf, alive, factors, fine, returns = \
        _second_search(env_id, steps, seeds)
    assert vertex.searches_alive(setup, prune, fine, eps)
    first, alive = alive
    value, paths = vertex.alive_node_search(setup, prune, fine, factors, eps, surf, alive)
    bound = np.minimum(first, np.maximum(returns, value))
    # the best node path of a finer lattice (``finer_by`` times on each axis), within the
    # same boxes
    split = (finer_by[0] * factors[0], finer_by[1] * factors[1])
    _, finer_paths = vertex.alive_node_search(setup, prune, _finer(setup, prune, split),
                                              split, eps, surf, alive)
    # and those paths moved off every lattice, onto the front-load line
    lattice = lattice_for(setup)
    refined = refined_paths(setup, lattice, eps, surfaces(setup, lattice, eps), finer_paths,
                            NODE_PATH_SCHEDULE)
    rng = np.random.default_rng(3)
    (e_lo, e_hi), (h_lo, h_hi) = setup.eccentricity_range, setup.hook_height_range
    for k, traj in enumerate(trajectories):
        got = [replay(env, traj.seed, p)[0] for p in (paths[k], finer_paths[k], refined[k])]
        # the node paths are real paths (the lower side may use them)
        assert np.all(np.isfinite(got))
        for _ in range(8):  # targets anywhere: the env moves towards them at the rates
            target = np.column_stack([rng.uniform(e_lo, e_hi, steps),
                                      rng.uniform(h_lo, h_hi, steps)])
            got.append(replay(env, traj.seed, target)[0])
        assert max(got) <= bound[k], (got, bound[k])
    env.close()


@pytest.mark.parametrize("env_id, kwargs", [
    ("SlopeTractionEnergy-v0", {}),  # a mechanism drive
    ("SlopeTractionStable-v1", {}),  # a cost limit
    ("SlopeTractionWide-v1", {}),  # no front-load rule
    ("SlopeTractionAnticipation-v3", {"terminate_on_infeasible": True}),
    # a fast hook (anticipation v0: 7 lattice steps per rate): the cells' search suffices
    ("SlopeTractionAnticipation-v0", {}),
    ("SlopeTractionEstimation-v0", {}),
])
def test_the_node_search_on_the_alive_cells_is_not_claimed_where_it_does_not_hold(env_id,
                                                                                  kwargs):
    _, setup, _, eps, _ = _problem(env_id, **kwargs)
    prune = lattice_for(setup, cells=True, pruning=True)
    assert not vertex.searches_alive(setup, prune,
                                     _finer(setup, prune, upper_factors(setup, prune)), eps)


def test_on_anticipation_the_node_search_is_tighter_than_the_cell_search(monkeypatch):
    env = gym.make("SlopeTractionAnticipation-v3")
    trajectories = record_trajectories(env, [1_000_087])
    nodes = bound_trajectories(env, trajectories)[0]
    monkeypatch.setattr(bound_module, "searches_alive", lambda *args: False)
    cells = bound_trajectories(env, trajectories)[0]
    env.close()
    # the cells let a chain drift (9/8 of the rate); the nodes move at the rate
    assert nodes.upper < cells.upper - 1e-4
    assert nodes.lower >= cells.lower and nodes.upper >= nodes.lower
