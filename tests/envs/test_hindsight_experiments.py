"""The hindsight bound on the experiment keywords: the hinge on the front-load deficit, the
mechanism drive's priced moves, the observation keywords and slow actuators.

Planted problems (a handful of lattice nodes, a few steps) are solved by enumerating every
path; real episodes (shortened to a few dozen steps) are certified by replaying them.
"""

from __future__ import annotations

import itertools
from types import SimpleNamespace

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import slope_env  # noqa: F401
from slope_env.hindsight import BoundError, hindsight_bound
from slope_env.hindsight.bound import bound_trajectories, default_per_rate, lattice_for
from slope_env.hindsight.dp import Episodes, lower, rules_at, upper
from slope_env.hindsight.lattice import Lattice
from slope_env.hindsight.moves import (
    cell_distance,
    edge_window_max,
    move_price,
    node_distance,
    priced_window_max,
)
from slope_env.hindsight.refine import values_at
from slope_env.hindsight.trajectory import record_trajectories

HINGE = {"cost_limit": None, "front_load_penalty_slope": 1.0}
DRIVE = {**HINGE, "mechanism_drive": {}}
SLOW = {"eccentricity_rate": 1.0 / 600.0, "hook_height_rate": 0.35,
        "terrain_knot_spacing": 100}
SHORT = {"max_episode_steps": 30}
SEEDS = (1_000_000, 1_000_003)


# ---- the priced window max against brute force -----------------------------------------
@pytest.mark.parametrize("kind", ["nodes", "cells"])
def test_the_priced_window_max_is_the_brute_force_maximum(kind):
    rng = np.random.default_rng(3)
    n, ne, nh, reach = 2, 7, 5, (2, 3)
    e = np.cumsum(rng.uniform(0.5, 1.5, ne))
    h = np.cumsum(rng.uniform(0.5, 1.5, nh))
    q = rng.normal(size=(n, ne, nh, 2))
    q[0, 3, 2] = -np.inf
    coef = rng.uniform(0.0, 2.0, size=(n, 4))
    make = node_distance if kind == "nodes" else cell_distance
    got = priced_window_max(q, reach, coef, (make(e), make(h)))
    step_e, step_h = np.min(np.diff(e)) * (1 - 1e-9), np.min(np.diff(h)) * (1 - 1e-9)
    for k, i, l in itertools.product(range(n), range(ne), range(nh)):
        best = np.full(2, -np.inf)
        for i2 in range(max(0, i - reach[0]), min(ne, i + reach[0] + 1)):
            for l2 in range(max(0, l - reach[1]), min(nh, l + reach[1] + 1)):
                if kind == "nodes":
                    de, dh = e[i2] - e[i], h[l2] - h[l]
                else:
                    de = np.sign(i2 - i) * max(abs(i2 - i) - 1, 0) * step_e
                    dh = np.sign(l2 - l) * max(abs(l2 - l) - 1, 0) * step_h
                best = np.maximum(best, q[k, i2, l2] - move_price(coef[k], de, dh))
        np.testing.assert_allclose(got[k, i, l], best, rtol=1e-12, atol=1e-12)


def test_the_edge_window_max_is_the_brute_force_maximum():
    """Cells with an edge per axis: from cell c's edge a to cell c + d's edge b (|d| within
    the reach), the exact price between the edges' nodes, each distance shortened by
    twice the slack."""
    rng = np.random.default_rng(5)
    n, ce, ch, reach, nb = 2, 6, 4, (2, 1), 2
    e = np.cumsum(rng.uniform(0.5, 1.5, ce + 1))
    h = np.cumsum(rng.uniform(0.5, 1.5, ch + 1))
    q = rng.normal(size=(n, 2 * ce, 2 * ch, nb))
    q[0, 3, 2] = -np.inf
    coef = rng.uniform(0.0, 2.0, size=(n, 4))
    slack = (0.05, 0.1)
    got = edge_window_max(q, reach, coef, (e, h), slack)

    def shortened(d, s):
        return np.sign(d) * max(abs(d) - 2 * s, 0.0)

    for k, c, a, l, b in itertools.product(range(n), range(ce), (0, 1), range(ch), (0, 1)):
        best = np.full(nb, -np.inf)
        for c2 in range(max(0, c - reach[0]), min(ce, c + reach[0] + 1)):
            for l2 in range(max(0, l - reach[1]), min(ch, l + reach[1] + 1)):
                for a2, b2 in itertools.product((0, 1), (0, 1)):
                    price = move_price(coef[k], shortened(e[c2 + a2] - e[c + a], slack[0]),
                                       shortened(h[l2 + b2] - h[l + b], slack[1]))
                    best = np.maximum(best, q[k, 2 * c2 + a2, 2 * l2 + b2] - price)
        np.testing.assert_allclose(got[k, 2 * c + a, 2 * l + b], best, rtol=0, atol=1e-12)


# ---- a planted problem, every path enumerated ------------------------------------------
def _planted(hinge: float | None, drive: bool, seed: int = 0):
    """A setup with a front-load rule, a lattice of 4 x 3 nodes (one action reaches the
    neighbours) and 3 steps of random bilinear channels."""
    rng = np.random.default_rng(seed)
    e = np.array([0.0, 0.1, 0.2, 0.3])
    h = np.array([0.0, 1.0, 2.0])
    lattice = Lattice(e, h, (1, 1), (1, 1), (np.zeros(4, np.intp), np.zeros(3, np.intp)),
                      (np.zeros(4), np.zeros(3)))
    steps, weight = 3, 10.0
    coefficients = rng.uniform(0.0, 0.05, size=(steps, 4)) if drive else None
    setup = SimpleNamespace(
        weight=weight, front_load_fraction=0.2, front_load_threshold=2.0, cost_limit=None,
        front_load_tolerance=0.0, front_load_penalty_slope=hinge, safety_penalty=0.0,
        infeasible_reward=-1.0, terminate_on_infeasible=False, can_leave_box=False,
        eccentricity_rate=0.1, hook_height_rate=1.0, eccentricity_range=(0.0, 0.3),
        hook_height_range=(0.0, 2.0), mechanism_drive=object() if drive else None,
        move_cost_coefficients=lambda slope: tuple(
            np.broadcast_to(coefficients[:, j], np.shape(slope)) for j in range(4)))
    surf = np.empty((1, steps, 4, 3, 4))
    surf[..., 0] = rng.uniform(0.0, 1.0, size=(1, steps, 4, 3))  # T_D
    surf[..., 1] = rng.uniform(1.0, 3.0, size=(1, steps, 4, 3))  # W_f around thr = 2
    surf[..., 2] = 5.0
    surf[..., 3] = 1.0
    eps = Episodes(slope=np.zeros((1, steps)), slip_ratio=rng.uniform(0, 0.3, (1, steps)),
                   flats=[None], start=np.array([[0.1, 1.0]]))
    return setup, lattice, eps, surf, coefficients


def _path_return(setup, lattice, eps, surf, coefficients, path) -> float:
    """The return of a (continuous) path under the planted rules."""
    path = np.asarray(path, dtype=np.float64)
    vals = values_at(lattice, surf[0], path[:, None, 0], path[:, None, 1])[:, 0]
    r, _, _ = rules_at(setup, vals, eps.slope[0], eps.slip_ratio[0], path[:, 0], path[:, 1])
    prev = np.vstack([eps.start[0], path[:-1]])
    price = sum(move_price(None if coefficients is None else coefficients[t],
                           *(path[t] - prev[t])) for t in range(len(path)))
    return float(r.sum() - price)


@pytest.mark.parametrize("hinge,drive", [(1.0, False), (1.0, True), (3.0, True)])
def test_planted_lower_is_the_best_node_path_and_upper_bounds_every_path(hinge, drive):
    setup, lattice, eps, surf, coef = _planted(hinge, drive)
    low = lower(setup, lattice, eps, surf)
    up = upper(setup, lattice, eps, surf).value
    nodes = list(itertools.product(lattice.eccentricity, lattice.hook_height))

    def reachable(a, b, tol=1e-12):
        return (abs(a[0] - b[0]) <= setup.eccentricity_rate + tol
                and abs(a[1] - b[1]) <= setup.hook_height_rate + tol)

    best = -np.inf
    for path in itertools.product(nodes, repeat=3):
        chain = [tuple(eps.start[0])] + list(path)
        if all(reachable(chain[t], chain[t + 1]) for t in range(3)):
            best = max(best, _path_return(setup, lattice, eps, surf, coef, path))
    assert low.value[0] == pytest.approx(best, abs=1e-12)
    assert _path_return(setup, lattice, eps, surf, coef, low.path[0]) == pytest.approx(
        low.value[0], abs=1e-12)
    # every path on a grid 5 times finer than the lattice (off-node points, the kink
    # W_f = thr between them) stays below the upper value
    fine = list(itertools.product(np.linspace(0.0, 0.3, 16), np.linspace(0.0, 2.0, 11)))
    rng = np.random.default_rng(1)
    worst = -np.inf
    for _ in range(3000):
        chain, at = [], tuple(eps.start[0])
        for _t in range(3):
            options = [p for p in fine if reachable(at, p)]
            at = options[rng.integers(len(options))]
            chain.append(at)
        worst = max(worst, _path_return(setup, lattice, eps, surf, coef, chain))
    assert low.value[0] <= up[0] and worst <= up[0]


def _random_paths(setup, eps, n_paths: int, steps: int, rng):
    """Paths on a grid 5 times finer than the planted lattice, each move within the rates."""
    fine = np.array(list(itertools.product(np.linspace(0.0, 0.3, 16),
                                           np.linspace(0.0, 2.0, 11))))
    for _ in range(n_paths):
        chain, at = [], eps.start[0]
        for _t in range(steps):
            ok = ((np.abs(fine[:, 0] - at[0]) <= setup.eccentricity_rate + 1e-12)
                  & (np.abs(fine[:, 1] - at[1]) <= setup.hook_height_rate + 1e-12))
            options = fine[ok]
            at = options[rng.integers(len(options))]
            chain.append(at)
        yield chain


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), hinge=st.sampled_from([0.0, 1.0, 3.0]))
def test_the_upper_with_edges_bounds_every_path_and_is_no_looser(seed, hinge):
    """With a mechanism drive the upper search's state holds an edge of its cell per axis
    (:func:`slope_env.hindsight.dp.tracks_edges`): still above every path (a grid 5 times
    finer than the lattice, the moves within the rates), never above the search that
    prices moves between cells only."""
    setup, lattice, eps, surf, coef = _planted(hinge, True, seed=seed)
    with_edges = upper(setup, lattice, eps, surf, edges=True).value[0]
    cells_only = upper(setup, lattice, eps, surf, edges=False).value[0]
    assert with_edges <= cells_only + 1e-12
    rng = np.random.default_rng(seed)
    worst = max(_path_return(setup, lattice, eps, surf, coef, chain)
                for chain in _random_paths(setup, eps, 300, 3, rng))
    assert worst <= with_edges
    assert lower(setup, lattice, eps, surf).value[0] <= with_edges


def test_a_cell_chain_no_longer_drifts_for_free():
    """T_D pays at e node t + 1 at step t only, so the best path climbs one node a step
    from e = 0 and pays 0.3 c_e+ for it. Priced between cells, the chain of cells 0, 1, 2
    pays nothing (each move touches the last cell); with edges the cheapest positions in
    that chain are 0.1, 0.2, 0.2 (cell 0's upper edge, cell 1's, cell 2's lower), 0.1 c_e+
    (what is left is the cells' own relaxation: a cell is worth its best corner wherever
    in it the chain's position is)."""
    setup, lattice, eps, surf, coef = _planted(None, True)
    coef[:] = [2.0, 1.0, 0.0, 0.0]
    eps = Episodes(slope=eps.slope, slip_ratio=np.zeros((1, 3)), flats=[None],
                   start=np.array([[0.0, 1.0]]))
    surf[..., 0] = 0.0
    for t in range(3):
        surf[0, t, t + 1, :, 0] = 10.0  # T_D [N] of 10, weight 10: reward 1 there
    surf[..., 1] = 3.0  # W_f above the threshold everywhere
    low = lower(setup, lattice, eps, surf).value[0]
    with_edges = upper(setup, lattice, eps, surf, edges=True).value[0]
    cells_only = upper(setup, lattice, eps, surf, edges=False).value[0]
    assert low == pytest.approx(3.0 - 0.3 * 2.0, abs=1e-9)
    assert cells_only == pytest.approx(3.0, abs=1e-6)
    assert with_edges == pytest.approx(3.0 - 0.1 * 2.0, abs=1e-6)


def test_the_planted_upper_catches_a_path_above_it():
    """The check is not vacuous: a return above the planted upper value (a controller
    paid more than the rules) is one the test would see."""
    setup, lattice, eps, surf, coef = _planted(1.0, True)
    up = upper(setup, lattice, eps, surf).value
    low = lower(setup, lattice, eps, surf)
    cheat = _path_return(setup, lattice, eps, surf, None, low.path[0]) + 0.5
    assert cheat > up[0]


# ---- real episodes ---------------------------------------------------------------------
@pytest.fixture(scope="module", params=["hinge", "drive"])
def experiment(request):
    kwargs = {**(HINGE if request.param == "hinge" else DRIVE), **SHORT}
    return kwargs, hindsight_bound("SlopeTractionStable-v1", SEEDS, kwargs)


def _run(kwargs, seed, policy):
    env = gym.make("SlopeTractionStable-v1", **kwargs)
    obs, _ = env.reset(seed=seed)
    total = 0.0
    for t in range(10_000):
        obs, r, terminated, truncated, _ = env.step(policy(t, obs, env))
        total += float(r)
        if terminated or truncated:
            break
    env.close()
    return total


def test_experiment_replay_returns_the_lower_value_below_the_upper(experiment):
    kwargs, bounds = experiment
    for b in bounds:
        env = gym.make("SlopeTractionStable-v1", **kwargs)
        env.reset(seed=b.seed)
        total = sum(float(env.step(a)[1]) for a in b.actions)
        env.close()
        assert total == b.lower
        assert b.search_value <= b.lower + 1e-7 and b.lower <= b.upper
        assert b.gap <= 0.05 * abs(b.lower)


@pytest.mark.parametrize("policy", [
    lambda t, obs, env: np.zeros(2),
    lambda t, obs, env: np.array([1.0, -1.0]) * (t % 7 < 3),
    lambda t, obs, env: np.random.default_rng(t).uniform(-1, 1, 2)],
    ids=["hold", "sweep", "random"])
def test_no_experiment_controller_beats_the_upper_value(experiment, policy):
    kwargs, bounds = experiment
    for b in bounds:
        assert _run(kwargs, b.seed, policy) <= b.upper


def test_moves_that_cost_nothing_are_caught():
    """An env that refunds the move energy pays more than the search priced: refused (the
    full episode: its best path moves)."""
    env = gym.make("SlopeTractionStable-v1", **DRIVE)
    setup = env.unwrapped.setup

    class Refund(gym.Wrapper):
        def step(self, action):
            obs, r, term, trunc, info = self.env.step(action)
            return obs, r + info["mechanism_energy"] / (
                setup.weight * setup.wheel_distance), term, trunc, info

    wrapped = Refund(env)
    [traj] = record_trajectories(wrapped, SEEDS[:1])
    with pytest.raises(BoundError, match="differs from the search"):
        bound_trajectories(wrapped, [traj])
    env.close()


def test_the_observation_keywords_leave_the_bound_unchanged():
    plain = hindsight_bound("SlopeTractionStable-v1", SEEDS[:1], {**HINGE, **SHORT})
    seen = hindsight_bound("SlopeTractionStable-v1", SEEDS[:1],
                           {**HINGE, **SHORT, "preview_distances": (50.0, 150.0),
                            "slip_sensor": "speeds"})
    assert [(b.lower, b.upper) for b in seen] == [(b.lower, b.upper) for b in plain]


def test_slow_actuators_get_a_coarser_lattice_and_a_valid_bound():
    env = gym.make("SlopeTractionStable-v1", **HINGE, **SLOW, **SHORT)
    setup = env.unwrapped.setup
    assert default_per_rate(setup) == (1, 1)
    nodes = lattice_for(setup)
    for x, rate, reach in ((nodes.eccentricity, setup.eccentricity_rate, nodes.node_reach[0]),
                           (nodes.hook_height, setup.hook_height_rate, nodes.node_reach[1])):
        # a node path moves at the full rate
        assert reach * np.max(np.diff(x)) == pytest.approx(rate, rel=1e-9)
    cells = lattice_for(setup, cells=True)
    step_h = np.min(np.diff(cells.hook_height))
    # the cells a chain crosses per action move it no faster than 3 % above the rate
    assert cells.cell_reach[1] * step_h <= 1.03 * setup.hook_height_rate
    env.close()
    [b] = hindsight_bound("SlopeTractionStable-v1", SEEDS[:1], {**HINGE, **SLOW, **SHORT})
    assert b.lower <= b.upper
    assert _run({**HINGE, **SLOW, **SHORT}, b.seed, lambda t, obs, env: np.ones(2)) <= b.upper

