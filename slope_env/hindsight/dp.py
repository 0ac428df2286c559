"""Dynamic programming over the (e, H) lattice: a lower and an upper value per episode.

The state of the search is the mechanism's lattice position and, on a task with an
episode cost limit, the cost spent so far. One action moves each coordinate by at most
its rate; the episode ends at its time limit or where the vehicle cannot run. With a
mechanism drive each move is priced (:mod:`.moves`) at the slope of the step it is made in.

* **Lower**: over lattice *nodes*, exactly reachable from one another, with each node's
  own reward and cost (under a cost limit, a W_f margin of :data:`CONSTRAINT_MARGIN` N
  keeps rounding from turning a feasible node into a violating one) and each move's exact
  price. Backtracking gives the node path; the path is a real controller's, and
  :mod:`.bound` replays it in the env.
* **Upper**: over lattice *cells*, each reaching every cell that some point of it can
  reach, each worth the most any point of it can earn: the maximum over its corners of
  T_D (bilinear inside a table cell), minus the smallest penalty of its points. On a
  front-load task, with a = (gain factor) T_D and s = W_f − f W (both bilinear in a
  cell): an admissible point (s ≥ 0, cost 0) is worth at most the Lagrangian bound
  min_{λ≥0} max_corners (a + λ s), a violating one (cost 1) at most min_{λ≤k} of the same
  (k the hinge ``front_load_penalty_slope``, 0 without one: there a + k s is the reward
  exactly), and, without a cost limit, any point at most min_{0≤λ≤k}. A move between two
  cells costs at least the price of the shortest move between their points; optionally
  (``edges=True``, :func:`tracks_edges`), with a mechanism drive, the state also holds an
  edge of the cell per axis and a move costs the exact price between edges
  (:func:`.moves.edge_window_max`: the cheapest path through a chain of cells has its
  positions on the cells' edges). Every
  controller's (e, H) path passes through a chain of cells this search allows, earning
  no more than the cells' values and paying no less than their moves' prices: the result
  bounds every controller's return from above.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from slope_env.envs._core import outcome
from slope_env.envs.table.grid import CH

from .lattice import Lattice, node_values, reduce_table, rule_channels, subdivide_values
from .moves import (
    cell_distance,
    edge_window_max,
    move_coefficients,
    move_price,
    node_distance,
    priced_window_max,
)
from .refine import SCHEDULE, refine_path

#: W_f margin [N] of the lower search: a node within it of the constraint counts as
#: violating (its replay must be admissible whatever the rounding).
CONSTRAINT_MARGIN = 1e-6
#: Added to every step's upper value [reward units]: covers the difference between this
#: module's float64 rounding and the env's (~1e-16 relative).
ROUNDING_MARGIN = 1e-10

_TD, _WF, _WR, _FEAS = (CH[k] for k in ("tractive_effort", "front_load", "rear_load",
                                        "feasible"))


class _Channels(dict):
    """``v[CH[name]]`` for the rules: the given channels, zeros for the others."""

    def __init__(self, rows: dict[int, np.ndarray], n: int):
        super().__init__(rows)
        self._zeros = np.zeros(n)

    def __missing__(self, key: int) -> np.ndarray:
        return self._zeros


@dataclass
class Episodes:
    """A chunk of episodes of one env: per-step states and the table each runs on."""

    slope: np.ndarray  # (n, T)
    slip_ratio: np.ndarray  # (n, T)
    flats: list[np.ndarray]  # per episode: the (n_nodes, n_channels) table rows
    start: np.ndarray  # (n, 2): (e0, H0)


def rules_at(setup: Any, values: np.ndarray, slope: np.ndarray, slip: np.ndarray,
           e: np.ndarray, h: np.ndarray, wf_shift: float = 0.0):
    """Reward, termination and cost of the task's rules at points: ``values`` (N, 4)
    holds the :data:`~.lattice.RULE_CHANNELS`."""
    n = values.shape[0]
    rows = {_TD: values[:, 0], _WF: values[:, 1] + wf_shift, _WR: values[:, 2],
            _FEAS: values[:, 3]}
    reward, terminated, info = outcome(setup, _Channels(rows, n), slope, slip, e, h)
    return (np.asarray(reward, dtype=np.float64), np.asarray(terminated, dtype=bool),
            np.broadcast_to(np.asarray(info["cost"], dtype=np.float64), (n,)))


def surfaces(setup: Any, lattice: Lattice, episodes: Episodes, reachable: bool = False,
             out: np.ndarray | None = None) -> np.ndarray:
    """The rule channels at every node of every step: ``(n, T, n_e, n_H, 4)`` (written into
    ``out`` if given: a buffer reused from chunk to chunk is not faulted into memory
    again); ``reachable``: only at the nodes of :func:`reach_nodes`' boxes (the searches
    read no others; the rest are NaN, so that a read beyond them cannot pass unseen: the
    upper search refuses one), where the env places the mechanism exactly (no snap
    slack)."""
    n, steps = episodes.slope.shape
    if out is None:
        out = np.empty((n, steps) + lattice.shape + (4,))
    elif out.shape != (n, steps) + lattice.shape + (4,):
        raise ValueError(f"out has shape {out.shape}, not {(n, steps) + lattice.shape + (4,)}")
    boxes = None
    if reachable and lattice_slack(setup) == (0.0, 0.0):
        boxes = reach_nodes(setup, lattice, episodes)  # node_values sets the rest NaN
    for k in range(n):
        reduced = reduce_table(setup.grid, episodes.flats[k], episodes.slope[k],
                               episodes.slip_ratio[k], rule_channels())
        node_values(lattice, reduced, out=out[k], boxes=boxes)
    return out


#: :func:`reach_nodes` widens each step's reach by this many rates and nodes on each side
#: (the upper search reads a cell beyond the reachable box, and a cell is at most a rate
#: wide on any lattice of at least one step per rate).
REACH_MARGIN_RATES = 2
REACH_MARGIN_NODES = 2


def reach_nodes(setup: Any, lattice: Lattice, episodes: Episodes) -> np.ndarray:
    """(T, 4): per step t, the nodes [e0, e1) x [h0, h1) of ``lattice`` within (t + 1) rates
    of some episode's start, widened by :data:`REACH_MARGIN_RATES` rates and
    :data:`REACH_MARGIN_NODES` nodes each side: every node a search reads at step t
    (the mechanism is within (t + 1) rates of its start after step t's action)."""
    steps = episodes.slope.shape[1]
    reach = np.arange(1, steps + 1) + REACH_MARGIN_RATES
    out = np.empty((steps, 4), dtype=np.intp)
    for j, (nodes, rate) in enumerate(((lattice.eccentricity, setup.eccentricity_rate),
                                       (lattice.hook_height, setup.hook_height_rate))):
        lo = episodes.start[:, j].min() - reach * rate * (1 + 1e-9)
        hi = episodes.start[:, j].max() + reach * rate * (1 + 1e-9)
        first = np.searchsorted(nodes, lo, side="left") - REACH_MARGIN_NODES
        end = np.searchsorted(nodes, hi, side="right") + REACH_MARGIN_NODES
        out[:, 2 * j] = np.clip(first, 0, len(nodes))
        out[:, 2 * j + 1] = np.clip(end, 0, len(nodes))
    return out


def _shifted(cont: np.ndarray) -> np.ndarray:
    """cont[..., b + 1] (−inf beyond the budget)."""
    out = np.empty_like(cont)
    out[..., :-1] = cont[..., 1:]
    out[..., -1] = -np.inf
    return out


def _plus_layers(x: np.ndarray, layers: np.ndarray) -> np.ndarray:
    """``x[..., None] + layers`` (budget layers on the last axis), a layer at a time: a
    last axis of a few layers is many times slower to broadcast over than its planes
    are to add."""
    out = np.empty(np.broadcast_shapes(x.shape + (1,), layers.shape))
    for b in range(out.shape[-1]):
        np.add(x, layers[..., b], out=out[..., b])
    return out


def _layer_max(x: np.ndarray) -> np.ndarray:
    """``x.max(axis=-1)`` over the budget layers, a layer at a time (as
    :func:`_plus_layers`)."""
    out = x[..., 0].copy()
    for b in range(1, x.shape[-1]):
        np.maximum(out, x[..., b], out=out)
    return out


def _with_budget(cont: np.ndarray, spend: np.ndarray) -> np.ndarray:
    """cont[..., b + spend] (−inf beyond the budget); ``spend`` 0/1 of shape cont[..., 0]:
    ``cont`` itself where nothing is spent, else a copy with each spending point's layers
    moved down by one."""
    if not spend.any():
        return cont
    if spend.all():
        return _shifted(cont)
    out = cont.copy()
    where = spend > 0
    for b in range(cont.shape[-1] - 1):
        np.copyto(out[..., b], cont[..., b + 1], where=where)
    out[..., -1][where] = -np.inf
    return out


#: Within these of the rules' thresholds (``feasible`` 0.5, W_f and W_r 0 N) a value may
#: round to either side in the env.
FEASIBLE_TOLERANCE = 1e-9
LOAD_TOLERANCE = 1e-6


def ambiguous(vals: np.ndarray) -> np.ndarray:
    """Points (rows of the rule channels) whose feasibility the env might judge either way."""
    return ((np.abs(vals[:, 3] - 0.5) <= FEASIBLE_TOLERANCE)
            | (np.abs(vals[:, 1]) <= LOAD_TOLERANCE) | (np.abs(vals[:, 2]) <= LOAD_TOLERANCE))


def budget_of(setup: Any) -> int | None:
    """Cost steps an episode may spend (``cost_limit`` per episode), or None (no limit)."""
    limit = getattr(setup, "cost_limit", None)
    if limit is None:
        return None
    return int(np.floor(limit + 1e-9))


@dataclass
class LowerResult:
    value: np.ndarray  # (n,) the search's own value of each episode
    path: np.ndarray  # (n, T, 2) node coordinates (e, H) per step (NaN after termination)
    # (n,) whether the path passes a node whose feasibility is on the env's rounding edge
    # (only with ``edges="best"``; "avoid" never goes there)
    on_edge: np.ndarray | None = None


def judged_running(vals: np.ndarray) -> np.ndarray:
    """A copy of ``vals`` (rows of the rule channels) as the rules would read them were
    the env to judge the vehicle running there: ``feasible`` 1, both wheel loads
    positive (their sizes, at least 1 N)."""
    run = vals.copy()
    run[:, 3] = 1.0
    run[:, 1:3] = np.maximum(np.abs(run[:, 1:3]), 1.0)
    return run


def _edge_outcomes(setup: Any, vals: np.ndarray, slope, slip, e, h):
    """At points on the feasibility edge (:func:`ambiguous`): the rules' (reward,
    termination) were the env to judge the vehicle running there, and were it to judge it
    stopped."""
    run, stop = judged_running(vals), vals.copy()
    stop[:, 3] = 0.0
    return (rules_at(setup, run, slope, slip, e, h)[:2],
            rules_at(setup, stop, slope, slip, e, h)[:2])


def _first_nodes(setup: Any, lattice: Lattice, start: np.ndarray, k: int
                 ) -> list[tuple[int, int]]:
    """The nodes [first, end) on each axis (e, H) within one action of episode ``k``'s
    ``start``."""
    out = []
    for nodes, x0, rate in ((lattice.eccentricity, start[0], setup.eccentricity_rate),
                            (lattice.hook_height, start[1], setup.hook_height_rate)):
        i = np.flatnonzero(np.abs(nodes - x0) <= rate * (1 + 1e-12))
        if len(i) == 0:
            raise ValueError(f"episode {k}: no lattice node within one action of "
                             f"{tuple(map(float, start))}")
        out.append((int(i[0]), int(i[-1]) + 1))
    return out


def lower(setup: Any, lattice: Lattice, episodes: Episodes, surf: np.ndarray,
          edges: str = "avoid") -> LowerResult:
    """The best node path of each episode and its value (see the module docstring).

    ``edges``: at a node whose feasibility the env might judge either way
    (:func:`ambiguous`), ``"avoid"`` never goes there (the path is a real controller's);
    ``"best"`` (without a cost limit) counts the better of both judgements, so the value
    bounds every node path, and ``on_edge`` says where the path passes such a node."""
    if edges not in ("avoid", "best"):
        raise ValueError(f"edges={edges!r}: 'avoid' or 'best'")
    if edges == "best" and budget_of(setup) is not None:
        raise ValueError("edges='best' needs a task without a cost limit")
    n, steps = episodes.slope.shape
    ne, nh = lattice.shape
    budget = budget_of(setup)
    nb = 1 if budget is None else budget + 1
    ir = float(setup.infeasible_reward)
    # the search covers the nodes some episode's path can reach by each step's action
    # (the first action's nodes widened by the reach per later action); the forward pass
    # reads nothing else
    firsts = [_first_nodes(setup, lattice, episodes.start[k], k) for k in range(n)]
    reach = lattice.node_reach
    first_box = [(min(f[j][0] for f in firsts), max(f[j][1] for f in firsts)) for j in (0, 1)]
    # per step: the box's first node (e, H), and its values, spends, ends and edge nodes
    kept: list[tuple] = [None] * steps
    coef = move_coefficients(setup, episodes.slope)
    # the cost rule's W_f margin matters only under a cost limit; a hinge on W_f is priced
    # at the node's own W_f (the replay's)
    shift = -CONSTRAINT_MARGIN if budget is not None else 0.0
    hinged = getattr(setup, "front_load_penalty_slope", None) is not None
    window, after = None, None
    for t in range(steps - 1, -1, -1):
        (e0, e1), (h0, h1) = box = [(max(0, lo - t * r), min(size, hi + t * r))
                                    for (lo, hi), r, size in zip(first_box, reach, (ne, nh),
                                                                 strict=True)]
        shape = (n, e1 - e0, h1 - h0)
        E, Hh = np.meshgrid(lattice.eccentricity[e0:e1], lattice.hook_height[h0:h1],
                            indexing="ij")
        vals = surf[:, t, e0:e1, h0:h1].reshape(-1, 4)
        slope = np.repeat(episodes.slope[:, t], E.size)
        slip = np.repeat(episodes.slip_ratio[:, t], E.size)
        e_all, h_all = np.tile(E.ravel(), n), np.tile(Hh.ravel(), n)
        if window is None:
            cont = np.zeros(shape + (nb,))
        else:  # this step's box lies inside the next step's
            cont = window[:, e0 - after[0][0]:e1 - after[0][0], h0 - after[1][0]:h1 - after[1][0]]
        r, term, cost = rules_at(setup, vals, slope, slip, e_all, h_all, wf_shift=shift)
        if shift and hinged:
            r, term, _ = rules_at(setup, vals, slope, slip, e_all, h_all)
        r, term = r.reshape(shape), term.reshape(shape)
        spend = (cost.reshape(shape) > 0).astype(np.int8) if budget is not None else \
            np.zeros(shape, dtype=np.int8)
        future = _with_budget(cont, spend) if budget is not None else cont
        q = _plus_layers(r, future)
        if term.any():
            q = np.where(term[..., None], ir, q)
            if budget is not None:  # a terminal step spends its cost too: none left beyond
                q[..., -1] = np.where(term & (spend > 0), -np.inf, q[..., -1])
        # a node on the knife edge of the vehicle's feasibility may round either way in the
        # env: the lower path never goes there (or, "best", counts the better judgement)
        amb = ambiguous(vals)
        if edges == "avoid" or not amb.any():
            q[amb.reshape(shape)] = -np.inf
        else:
            where = np.flatnonzero(amb)
            qf = q.reshape(-1, nb)
            fut = future.reshape(-1, nb)[where]
            best = np.full(fut.shape, -np.inf)
            for r_x, term_x in _edge_outcomes(setup, vals[where], slope[where], slip[where],
                                              e_all[where], h_all[where]):
                best = np.maximum(best, np.where(term_x[:, None], ir, r_x[:, None] + fut))
            qf[where] = best
        kept[t] = (e0, h0, q, spend, term,
                   amb.reshape(shape) if edges == "best" and amb.any() else None)
        window, after = priced_window_max(
            q, reach, None if coef is None else coef[:, t],
            (node_distance(lattice.eccentricity[e0:e1]),
             node_distance(lattice.hook_height[h0:h1]))), box
    # forward: the path the values say (net of each move's price)
    path = np.full((n, steps, 2), np.nan)
    value = np.empty(n)
    on_edge = np.zeros(n, dtype=bool)
    re, rh = lattice.node_reach
    for k in range(n):
        (e_lo, e_hi), (h_lo, h_hi) = firsts[k]
        b = 0
        total = None
        at = tuple(episodes.start[k])
        for t in range(steps):
            # the nodes within one action of the last lie in this step's box
            e0, h0, q, spend, term, edge = kept[t]
            block = q[k, e_lo - e0:e_hi - e0, h_lo - h0:h_hi - h0, b]
            if coef is not None:
                block = block - move_price(coef[k, t],
                                           lattice.eccentricity[e_lo:e_hi, None] - at[0],
                                           lattice.hook_height[None, h_lo:h_hi] - at[1])
            j = np.unravel_index(int(np.argmax(block)), block.shape)
            i, l = e_lo + j[0], h_lo + j[1]
            if total is None:
                total = float(block[j])
            path[k, t] = at = lattice.eccentricity[i], lattice.hook_height[l]
            on_edge[k] |= edge is not None and bool(edge[k, i - e0, l - h0])
            if on_edge[k] or term[k, i - e0, l - h0]:
                break
            b += int(spend[k, i - e0, l - h0]) if budget is not None else 0
            e_lo, e_hi = max(0, i - re), min(ne, i + re + 1)
            h_lo, h_hi = max(0, l - rh), min(nh, l + rh + 1)
        value[k] = total
    return LowerResult(value, path, on_edge if edges == "best" else None)


#: The corner pairs of a cell (e low/H low, e high/H low, e low/H high, e high/H high).
_PAIRS = (np.array([0, 0, 0, 1, 1, 2]), np.array([1, 2, 3, 2, 3, 3]))


def best_multiplier(a: np.ndarray, slack: np.ndarray) -> np.ndarray:
    """The λ minimising max_i (a_i + λ slack_i) over each cell's four corners (``a``,
    ``slack`` of shape (m, 4)): that maximum is convex and piecewise linear in λ, and by
    LP duality its least value is the highest crossing of a line rising (slack >= 0) with
    one falling (slack < 0), reached at that crossing's λ (of crossings equally high, the
    largest λ: a flat line's crossings with the falling ones are all as high as the flat
    line, and only the last of them is on the minimum). −inf where no slack is negative
    (the maximum rises with λ), +inf where none is >= 0."""
    i, j = _PAIRS
    si, sj, ai, aj = slack[:, i], slack[:, j], a[:, i], a[:, j]
    opposite = (si >= 0.0) != (sj >= 0.0)
    rising = si >= 0.0  # the crossing's height on the pair's rising line: exact on a flat one
    with np.errstate(divide="ignore", invalid="ignore"):
        lam = (aj - ai) / (si - sj)
        crossing = np.where(opposite, np.where(rising, ai, aj)
                            + lam * np.where(rising, si, sj), -np.inf)
    highest = crossing == crossing.max(axis=1, keepdims=True)
    lam = np.where(highest & opposite, lam, -np.inf).max(axis=1)
    return np.where(opposite.any(axis=1), lam,
                    np.where((slack >= 0.0).all(axis=1), -np.inf, np.inf))


def envelope_at(a: np.ndarray, slack: np.ndarray, lam: np.ndarray, lam_lo: float,
                lam_hi: float) -> np.ndarray:
    """max_i (a_i + λ slack_i) over each cell's corners at ``lam`` clipped to [lam_lo,
    lam_hi] (an infinite result to the range's finite end): an upper bound on the reward
    wherever every λ of the range bounds it (with :func:`best_multiplier`'s λ on the same
    slack, the least such bound)."""
    lam = np.clip(lam, lam_lo, lam_hi)
    lam = np.where(np.isfinite(lam), lam, lam_lo if np.isfinite(lam_lo) else lam_hi)
    return (a + lam[:, None] * slack).max(axis=-1)


def _gain_factor(setup: Any, slip: np.ndarray) -> np.ndarray:
    """The factor of T_D in the reward at each episode's slip: (1 − i) with a mechanism
    drive (drawbar work per wheel travel), else 1 (as :func:`slope_env.envs._core.outcome`)."""
    if getattr(setup, "mechanism_drive", None) is None:
        return np.ones_like(slip)
    return 1.0 - slip


def _corner_max(c: list) -> np.ndarray:
    """The largest of a cell's four corner values (``c``: four arrays), pairwise (a
    reduce over the list would stack it first)."""
    return np.maximum(np.maximum(c[0], c[1]), np.maximum(c[2], c[3]))


def _corner_min(c: list) -> np.ndarray:
    """The smallest of a cell's four corner values, as :func:`_corner_max`."""
    return np.minimum(np.minimum(c[0], c[1]), np.minimum(c[2], c[3]))


def _front_load_values(setup: Any, a_c: list, wf_c: list, wf_max: np.ndarray,
                       wf_min: np.ndarray, may_run: np.ndarray
                       ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Each cell's largest reward on a front-load task, at the points where the vehicle
    runs: (admissible points W_f >= thr, at cost 0; violating points, at cost 1; any point),
    −inf where the cell has none. ``a_c``: at the four corners, a = (gain factor) T_D
    minus W times the moves' linear term [N]; with s = W_f − thr (both bilinear in the
    cell) the reward W r = a − k max(0, −s) − safety_penalty W cost (k the hinge, 0
    without one) is at most max_corners (a + λ s) for λ >= 0 at an admissible point,
    λ <= k at a violating point and 0 <= λ <= k at any point."""
    thr = setup.front_load_threshold
    k = float(getattr(setup, "front_load_penalty_slope", None) or 0.0)
    w = float(setup.weight)
    mg = CONSTRAINT_MARGIN
    free_ok = may_run & (wf_max + mg >= thr)
    may_violate = may_run & (wf_min < thr)
    straddle = np.nonzero(may_run & (wf_min < thr) & (wf_max + mg >= thr))
    a = np.stack([c[straddle] for c in a_c], axis=-1)
    sl = np.stack([c[straddle] for c in wf_c], axis=-1) - thr
    # one λ per cell, the least envelope's on s (each bound below holds at every λ of its
    # range; the W_f margins move its best λ by a negligible amount)
    lam = best_multiplier(a, sl)
    # admissible points (W_f >= thr up to the env's rounding, so >= thr − mg): λ >= 0
    free = _corner_max(a_c)
    # violating points (W_f < thr + mg): a + k s = a + k (s − mg) + k mg, λ <= k
    viol = (_corner_max([ac + k * (wf - thr) for ac, wf in zip(a_c, wf_c, strict=True)])
            if k > 0.0 else free.copy())
    free[straddle] = np.minimum(free[straddle], envelope_at(a, sl + mg, lam, 0.0, np.inf))
    r_free = np.where(free_ok, free / w, -np.inf)
    viol[straddle] = np.minimum(viol[straddle],
                                envelope_at(a, sl - mg, lam, -np.inf, k) + k * mg)
    r_viol = np.where(may_violate, viol / w - float(setup.safety_penalty), -np.inf)
    r_any = np.maximum(r_free, r_viol)
    if k > 0.0:  # any point: 0 <= λ <= k
        every = np.full(free.shape, np.inf)
        every[straddle] = envelope_at(a, sl, lam, 0.0, k)
        r_any = np.minimum(r_any, every / w)
    return r_free, r_viol, r_any


def _reach_clips(setup: Any, lattice: Lattice, start: np.ndarray):
    """Per episode and axis, the node indices the mechanism can reach by action t + 1
    from its start: ``(lo, hi)`` arrays of shape (n, T_max) on each axis, or None on an
    axis where the start is not a node (then whole cells count)."""
    out = []
    for j, (nodes, rate) in enumerate(((lattice.eccentricity, setup.eccentricity_rate),
                                       (lattice.hook_height, setup.hook_height_rate))):
        step = nodes[1] - nodes[0]
        pos = (start[:, j] - nodes[0]) / step
        on_node = np.abs(pos - np.round(pos)) < 1e-9
        w = rate / step
        if not on_node.all() or abs(w - round(w)) > 1e-9:
            out.append(None)
            continue
        out.append((np.round(pos).astype(np.int64), int(round(w)), len(nodes)))
    return out


def _reach_box(clip, t: int, n_cells: int) -> tuple[int, int]:
    """The cells [first, end) of one axis that some episode's mechanism can reach by
    action t + 1 (``clip``: one axis of :func:`_reach_clips`; None: all of them)."""
    if clip is None:
        return 0, n_cells
    p, w, size = clip
    first = min(max(int((p - (t + 1) * w).min()), 0), size - 1)
    last = min(max(int((p + (t + 1) * w).max()), 0), size - 1)
    return max(0, first - 1), min(n_cells, last + 1)


def _clips_from(clip, origin: tuple[int, int]):
    """:func:`_reach_clips`' result with node indices counted from ``origin`` (e, H)."""
    return [None if c is None else (c[0] - first, c[1], c[2])
            for c, first in zip(clip, origin, strict=True)]


def _edge_pair(x: np.ndarray, axis: int, clip, t: int):
    """The lower and upper node of every cell along ``axis`` (1 or 2) of ``x`` (n, n_e,
    n_H, channels), clipped to the part reachable by action t + 1 (``clip``: as
    :func:`_reach_clips`, None: the whole axis), and whether that part is non-empty
    ((n, cells) bool). Only the cells at the reachable box's edges are clipped: the cell
    just below its low edge to that edge's line, the cell its high edge cuts to that line."""
    n, size = x.shape[0], x.shape[axis]
    before = (slice(None),) * (axis - 1)
    lo, hi = x[(slice(None),) + before + (slice(0, size - 1),)], x[(slice(None),) + before
                                                                      + (slice(1, size),)]
    if clip is None:
        return lo, hi, np.ones((n, size - 1), dtype=bool)
    p, w, _ = clip
    # (np.clip's own cost is many times these few elements')
    r_lo = np.minimum(np.maximum(p - (t + 1) * w, 0), size - 1)
    r_hi = np.minimum(np.maximum(p + (t + 1) * w, 0), size - 1)
    c = np.arange(size - 1)[None, :]
    ok = (c + 1 >= r_lo[:, None]) & (c <= r_hi[:, None])
    k = np.flatnonzero(r_lo >= 1)
    if k.size:
        lo = lo.copy()
        lo[(k,) + before + (r_lo[k] - 1,)] = x[(k,) + before + (r_lo[k],)]
    k = np.flatnonzero(r_hi <= size - 2)
    if k.size:
        hi = hi.copy()
        hi[(k,) + before + (r_hi[k],)] = x[(k,) + before + (r_hi[k],)]
    return lo, hi, ok


def _reachable_corners(s: np.ndarray, clip, t: int):
    """The four corners of every cell's part that is reachable by action t + 1 from the
    start (a box growing one rate per action; its edges are lattice lines) and whether
    that part is non-empty. ``s``: (n, n_e, n_H, channels) node values; returns one list
    of the four corners (e low/H low, e high/H low, e low/H high, e high/H high) per
    channel and the (n, n_e - 1, n_H - 1) mask."""
    e_lo, e_hi, ok_e = _edge_pair(s, 1, clip[0], t)
    ll, lh, ok_h = _edge_pair(e_lo, 2, clip[1], t)
    hl, hh, _ = _edge_pair(e_hi, 2, clip[1], t)
    inside = ok_e[:, :, None] & ok_h[:, None, :]
    corners = [[ll[..., c], hl[..., c], lh[..., c], hh[..., c]] for c in range(s.shape[-1])]
    return corners, inside


@dataclass
class UpperResult:
    """The upper search on a lattice's cells: each episode's value and, per step, over the
    box of cells reachable by that step's action (outside it the values are −inf, as the
    search would find them), what :func:`alive_cells` reads."""

    value: np.ndarray  # (n,)
    # per step t: the box's cells ((e0, e1), (h0, h1)), [e0, e1) x [h0, h1)
    boxes: list
    # per step t, (n, e1 - e0, h1 - h0, budget): the most steps t.. can earn from the cell,
    # per cost spent before t
    to_go: list
    # per step t, (n, e1 - e0, h1 - h0, 2): the most step t itself can earn in the cell at
    # no cost and at one cost step, where the episode goes on after it (−inf: no such point)
    step: list
    margin: np.ndarray  # (n, T): the step's margin (rounding, a snap's slack strip)


def running_rules(setup: Any, vals: np.ndarray, e: np.ndarray, h: np.ndarray,
                  slope: np.ndarray, slip: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Each node's reward and cost (n, n_e, n_H) were the vehicle to run there
    (:func:`judged_running`): ``vals`` (n, n_e, n_H, 4) the rule channels at the nodes
    ``e`` x ``h``, ``slope`` and ``slip`` (n,) each episode's at the step."""
    n, ne, nh = vals.shape[:3]
    E, Hh = np.meshgrid(e, h, indexing="ij")
    r, _, c = rules_at(setup, judged_running(vals.reshape(-1, 4)), np.repeat(slope, ne * nh),
                       np.repeat(slip, ne * nh), np.tile(E.ravel(), n), np.tile(Hh.ravel(), n))
    return r.reshape(n, ne, nh), c.reshape(n, ne, nh)


def _with_run_rewards(setup: Any, s: np.ndarray, e: np.ndarray, h: np.ndarray,
                      slope: np.ndarray, slip: np.ndarray) -> np.ndarray:
    """``s`` (n, n_e, n_H, 4) node values at the nodes ``e`` x ``h``, with (without a
    front-load rule) each node's own reward and cost were the vehicle to run there
    (:func:`running_rules`) appended as channels 4 and 5: over a cell, T_D minus a penalty
    (an indicator or a hinge of the distance outside the box) is largest at a corner."""
    if setup.front_load_fraction is not None:
        return s
    r_nodes, c_nodes = running_rules(setup, s, e, h, slope, slip)
    return np.concatenate([s, r_nodes[..., None], c_nodes[..., None]], axis=-1)


#: How far above the feasibility tolerances every node value must be for
#: :func:`runs_everywhere` (covers the rounding of an interpolation between nodes).
RUN_MARGIN = 1e-9


def runs_everywhere(s: np.ndarray) -> bool:
    """Whether the vehicle runs, beyond the tolerances :func:`_cell_step` judges with, at
    every node of ``s`` (.., 4 or more channels: T_D, W_f, W_r, feasible) and so at every
    point of their cells and of any subdivision of them (a point's values are convex
    combinations of its cell's corners')."""
    return bool((s[..., 3] > 0.5 + FEASIBLE_TOLERANCE + RUN_MARGIN).all()
                and (s[..., 1] > LOAD_TOLERANCE + RUN_MARGIN).all()
                and (s[..., 2] > LOAD_TOLERANCE + RUN_MARGIN).all())


def _cost_step(q: np.ndarray, costly: np.ndarray, src: np.ndarray,
               forward: bool = False) -> None:
    """In place, a cost step between budget layers (the last axis): backward
    ``q[..., b] = max(q[..., b], costly + src[..., b + 1])``, ``forward`` ``q[..., b + 1]
    = max(q[..., b + 1], costly + src[..., b])``, a layer at a time (as
    :func:`_plus_layers`)."""
    for b in range(q.shape[-1] - 1):
        to, of = (b + 1, b) if forward else (b, b + 1)
        np.maximum(q[..., to], costly + src[..., of], out=q[..., to])


def _cell_step(setup: Any, corners: list, inside: np.ndarray, cont: np.ndarray,
               margin: np.ndarray, gain: np.ndarray, runs: bool = False
               ) -> tuple[np.ndarray, np.ndarray]:
    """One step of the upper search over cells: ``corners`` (per channel, the four corners'
    values, :func:`_reachable_corners`), ``inside`` the cells with a point the mechanism can
    be at, ``cont`` (n, cells..., budget) the most the steps after can earn from each cell
    per cost spent, ``margin`` (n, 1, 1) and ``gain`` (n, 1, 1) the factor of T_D in the
    reward; ``runs``: the vehicle runs at every point (:func:`runs_everywhere`; the W_r and
    feasibility channels are then not read and may be None). Returns the most this step
    and after can earn (as ``cont``) and the most this step alone can earn where the
    episode goes on, at no cost and at one cost step (n, cells..., 2)."""
    budget = budget_of(setup)
    shape = inside.shape
    ir = float(setup.infeasible_reward)
    neg = -np.inf
    td_c, wf_c, wr_c, fe_c = corners[:4]
    mx, mn = _corner_max, _corner_min
    wf_max, wf_min = mx(wf_c), mn(wf_c)
    if runs:  # every point runs: the same masks as below, without reading them
        may_run, may_stop = inside, None
    else:
        wr_max, wr_min, fe_max, fe_min = mx(wr_c), mn(wr_c), mx(fe_c), mn(fe_c)
        ft, lt = FEASIBLE_TOLERANCE, LOAD_TOLERANCE
        may_run = (fe_max > 0.5 - ft) & (wf_max > -lt) & (wr_max > -lt) & inside
        may_stop = ((fe_min <= 0.5 + ft) | (wf_min <= lt) | (wr_min <= lt)) & inside
    if setup.front_load_fraction is None:
        r_run = np.where(may_run, mx(corners[4]) + margin, neg)
        if budget is None:
            q = _plus_layers(r_run, cont)
            free, costly = r_run, np.full(shape, neg)
        else:
            spend_run = (mn(corners[5]).reshape(shape) > 0).astype(np.int8)
            q = _plus_layers(r_run, _with_budget(cont, spend_run))
            free, costly = np.where(spend_run > 0, neg, r_run), np.where(spend_run > 0, r_run,
                                                                         neg)
    else:
        a_c = td_c if getattr(setup, "mechanism_drive", None) is None else [
            gain * td for td in td_c]
        r_free, r_viol, r_run = _front_load_values(setup, a_c, wf_c, wf_max, wf_min, may_run)
        r_run = r_run + margin
        if budget is None:
            q = _plus_layers(r_run, cont)
            free, costly = r_run, np.full(shape, neg)
        else:
            free, costly = r_free + margin, r_viol + margin
            # a cost step reads the next layer (−inf beyond the budget: the last stays)
            q = _plus_layers(free, cont)
            _cost_step(q, costly, cont)
    # a point where the vehicle cannot run: infeasible_reward at one cost step, then the
    # episode ends (or, where the task says so, goes on)
    if may_stop is None or not may_stop.any():
        return q, np.stack([free, costly], axis=-1)
    if not setup.terminate_on_infeasible:
        after = cont if budget is None else _shifted(cont)
    else:
        after = np.zeros(cont.shape)
        if budget is not None:
            after = _shifted(after)
    stop = np.where(may_stop, ir + ROUNDING_MARGIN, neg)
    np.maximum(q, _plus_layers(stop, after), out=q)
    if not setup.terminate_on_infeasible:
        if budget is None:
            free = np.maximum(free, stop)
        else:
            costly = np.maximum(costly, stop)
    return q, np.stack([free, costly], axis=-1)


def _first_window(setup: Any, e: np.ndarray, h: np.ndarray, start: np.ndarray,
                  coef: np.ndarray | None) -> np.ndarray:
    """Over the cells of the nodes ``e`` x ``h``: minus the price of the shortest first move
    from ``start`` into the cell where some point of it lies within one action of the start
    (a point of cell c lies in [x_c − slack, x_{c+1} − slack)), −inf elsewhere."""
    s_e, s_h = lattice_slack(setup)
    slack_e = setup.eccentricity_rate * (1 + 1e-9) + s_e
    slack_h = setup.hook_height_rate * (1 + 1e-9) + s_h
    e0, h0 = start
    de = np.maximum(0.0, np.maximum(e[:-1] - e0, e0 - e[1:]))
    dh = np.maximum(0.0, np.maximum(h[:-1] - h0, h0 - h[1:]))
    ok = (de <= slack_e)[:, None] & (dh <= slack_h)[None, :]
    price = np.zeros(ok.shape)
    if coef is not None:
        e_up, e_down = np.maximum(0.0, e[:-1] - s_e - e0), np.maximum(0.0, e0 - e[1:])
        h_up, h_down = np.maximum(0.0, h[:-1] - s_h - h0), np.maximum(0.0, h0 - h[1:])
        c = coef * (1.0 - 1e-9)
        price = ((c[0] * e_up + c[1] * e_down)[:, None] + (c[2] * h_up + c[3] * h_down)[None, :])
    return np.where(ok, -price, -np.inf)


def _margins(setup: Any, lattice: Lattice, s: np.ndarray) -> np.ndarray:
    """(n, 1, 1): the rounding margin, plus what a snap's slack strip beyond a cell can add:
    slack times the steepest T_D / W along each axis at this step (``s``: the step's node
    values; T_D is linear along a lattice segment at fixed e or H, so that is its largest
    slope there and on any finer segment)."""
    out = np.full((s.shape[0], 1, 1), ROUNDING_MARGIN)
    slack = lattice_slack(setup)
    steps = (lattice.eccentricity[1] - lattice.eccentricity[0],
             lattice.hook_height[1] - lattice.hook_height[0])
    for j, axis in ((0, 1), (1, 2)):
        if slack[j] > 0:
            g = np.abs(np.diff(s[..., 0], axis=axis)).max(axis=(1, 2)) / steps[j]
            out += (slack[j] * g / float(setup.weight))[:, None, None]
    return out


#: Whether the upper search on a drive task tracks an edge of its cell per axis by default
#: (:func:`tracks_edges`). Off for now: on ``SlopeTractionEnergy-v0``'s suite it cut the
#: gap from 6.5e-2 to 1.27e-2 of the return, still over the target, for 1562 CPU s against
#: 181 (docs/bound.md, "Edges tracked"); ``upper(..., edges=True)`` and
#: ``upper_on_alive(..., edges=True)`` use it.
UPPER_EDGES = False


def tracks_edges(setup: Any) -> bool:
    """Whether the upper search's state holds an edge of its cell on each axis
    (:func:`.moves.edge_window_max`) by default: with :data:`UPPER_EDGES` on, where moves
    are priced (a mechanism drive), the mechanism can rest anywhere (no detents) and the
    env places it exactly (no snap slack), so that a chain of cells cannot drift one cell
    a step for free (docs/bound.md, "The mechanism drive")."""
    return (UPPER_EDGES and getattr(setup, "mechanism_drive", None) is not None
            and getattr(setup, "mechanism_detents", None) is None
            and lattice_slack(setup) == (0.0, 0.0))


def _doubled(x: np.ndarray, first: int = 1) -> np.ndarray:
    """(.., cells_e, cells_H, ...) to (.., 2 cells_e, 2 cells_H, ...), the cell axes at
    ``first`` and after: each cell's value at both of its edges on each axis (the edge
    state's layout, cell c edge a at 2c + a)."""
    return np.repeat(np.repeat(x, 2, axis=first), 2, axis=first + 1)


def _uses_edges(setup: Any, edges: bool | None, coef: np.ndarray | None) -> bool:
    """``edges`` (None: :func:`tracks_edges`), where moves are priced at all."""
    return (tracks_edges(setup) if edges is None else edges) and coef is not None


def _on_edges(corners: list, inside: np.ndarray) -> tuple[list, np.ndarray]:
    """:func:`_reachable_corners`' result laid over the edge state (:func:`_doubled`)."""
    return [[_doubled(c) for c in channel] for channel in corners], _doubled(inside)


def _next_window(q: np.ndarray, lattice: Lattice, box: tuple, coef: np.ndarray | None,
                 dists: tuple, slack: tuple[float, float], edges: bool) -> np.ndarray:
    """The best next value net of the move from each state of ``q`` (the cells [e0, e1) x
    [h0, h1) of ``lattice``, ``box``; with ``edges`` their edges too)."""
    if not edges:
        return priced_window_max(q, lattice.cell_reach, coef, dists)
    (e0, e1), (h0, h1) = box
    return edge_window_max(q, lattice.cell_reach, coef,
                           (lattice.eccentricity[e0:e1 + 1], lattice.hook_height[h0:h1 + 1]),
                           slack)


def upper(setup: Any, lattice: Lattice, episodes: Episodes, surf: np.ndarray,
          edges: bool | None = None) -> UpperResult:
    """The upper value of each episode (see the module docstring). Where ``edges``
    (default :func:`tracks_edges`), the search's state is a cell and an edge of it on each
    axis; ``to_go`` keeps each cell's best over its edges (an upper value there still)."""
    n, steps = episodes.slope.shape
    ne, nh = lattice.shape
    nb = 1 if budget_of(setup) is None else budget_of(setup) + 1
    coef = move_coefficients(setup, episodes.slope)
    cell_dists = (cell_distance(lattice.eccentricity), cell_distance(lattice.hook_height))
    edges = _uses_edges(setup, edges, coef)
    k2 = 2 if edges else 1  # states per cell along each axis
    slack = lattice_slack(setup)
    clip = _reach_clips(setup, lattice, episodes.start)
    # outside the cells reachable by each step's action nothing is searched (the values
    # are −inf there, as the search would find them): each step keeps its box
    boxes: list = [None] * steps
    to_go: list = [None] * steps
    step: list = [None] * steps
    margin = np.empty((n, steps))
    window, after, q = None, None, None
    for t in range(steps - 1, -1, -1):
        (e0, e1), (h0, h1) = box = _reach_box(clip[0], t, ne - 1), _reach_box(clip[1], t, nh - 1)
        s = surf[:, t, e0:e1 + 1, h0:h1 + 1]
        if np.isnan(s[..., 0]).any():
            raise RuntimeError(f"step {t}: the upper search reads node values that were not "
                               "computed (beyond surfaces(..., reachable=True)'s boxes)")
        s = _with_run_rewards(setup, s, lattice.eccentricity[e0:e1 + 1],
                              lattice.hook_height[h0:h1 + 1], episodes.slope[:, t],
                              episodes.slip_ratio[:, t])
        corners, inside = _reachable_corners(s, _clips_from(clip, (e0, h0)), t)
        if edges:
            corners, inside = _on_edges(corners, inside)
        mg = _margins(setup, lattice, surf[:, t])
        gain = _gain_factor(setup, episodes.slip_ratio[:, t])[:, None, None]
        runs = runs_everywhere(s)
        if window is None:
            cont = np.zeros((n, k2 * (e1 - e0), k2 * (h1 - h0), nb))
        else:  # this step's box lies inside the next step's
            a0, b0 = k2 * (e0 - after[0][0]), k2 * (h0 - after[1][0])
            cont = window[:, a0:a0 + k2 * (e1 - e0), b0:b0 + k2 * (h1 - h0)]
        q, here = _cell_step(setup, corners, inside, cont, mg, gain, runs)
        boxes[t] = box
        if edges:
            to_go[t] = q.reshape(n, e1 - e0, 2, h1 - h0, 2, nb).max(axis=(2, 4))
            step[t] = here[:, ::2, ::2]
        else:
            to_go[t], step[t] = q, here
        margin[:, t] = mg[:, 0, 0]
        window = _next_window(q, lattice, box, None if coef is None else coef[:, t],
                              cell_dists, slack, edges)
        after = box
    # the first move, from the start into a cell (its price to the cell's nearest point)
    (e0, e1), (h0, h1) = _reach_box(clip[0], 0, ne - 1), _reach_box(clip[1], 0, nh - 1)
    first = q[..., 0]
    value = np.empty(n)
    for k in range(n):
        fw = _first_window(setup, lattice.eccentricity, lattice.hook_height, episodes.start[k],
                           None if coef is None else coef[k, 0])[e0:e1, h0:h1]
        value[k] = np.max((_doubled(fw, 0) if edges else fw) + first[k])
    return UpperResult(value, boxes, to_go, step, margin)


#: A cell counts as passable where the most a path through it can earn is at least the
#: threshold less this [reward units] (the sums' rounding is ~1e-14).
ALIVE_TOLERANCE = 1e-9


def alive_cells(setup: Any, lattice: Lattice, episodes: Episodes, result: UpperResult,
                threshold: np.ndarray) -> np.ndarray:
    """(n, T, cells_e, cells_H): the cells a path earning more than ``threshold`` (n,) can
    pass through at each step. A forward pass over the cells gives the most any path can
    earn before reaching a cell having spent b cost steps, ``result.to_go`` the most after
    it; a path through a cell earns no more than the largest sum over b."""
    n, steps = episodes.slope.shape
    coef = move_coefficients(setup, episodes.slope)
    # moving from cell c to c + d forward is moving from c + d to c backward: the window
    # max's up and down prices swap
    back = None if coef is None else coef[..., [1, 0, 3, 2]]
    dists = (cell_distance(lattice.eccentricity), cell_distance(lattice.hook_height))
    nb = result.to_go[0].shape[-1]
    # outside the cells reachable by each step's action ``result`` holds −inf: the pass
    # covers the reachable ones only (each step's box)
    (e0, e1), (h0, h1) = result.boxes[0]
    before = np.full((n, e1 - e0, h1 - h0, nb), -np.inf)
    before[..., 0] = np.stack([_first_window(setup, lattice.eccentricity, lattice.hook_height,
                                             episodes.start[k],
                                             None if coef is None else coef[k, 0])
                               for k in range(n)])[:, e0:e1, h0:h1]
    ne, nh = lattice.shape
    out = np.zeros((n, steps, ne - 1, nh - 1), dtype=bool)
    bar = (np.asarray(threshold, dtype=np.float64) - ALIVE_TOLERANCE)[:, None, None]
    for t in range(steps):
        (e0, e1), (h0, h1) = result.boxes[t]
        out[:, t, e0:e1, h0:h1] = _layer_max(before + result.to_go[t]) >= bar
        if t + 1 < steps:
            here = result.step[t]
            after = _plus_layers(here[..., 0], before)
            if nb > 1:  # a cost step moves the budget spent up by one
                _cost_step(after, here[..., 1], before, forward=True)
            (f0, f1), (g0, g1) = result.boxes[t + 1]
            region = np.full((n, f1 - f0, g1 - g0, nb), -np.inf)
            region[:, e0 - f0:e1 - f0, h0 - g0:h1 - g0] = after
            before = priced_window_max(region, lattice.cell_reach,
                                       None if back is None else back[:, t + 1], dists)
    return out


def alive_box(live: np.ndarray) -> tuple[int, int, int, int] | None:
    """The smallest box of cells [i0, i1) x [l0, l1) holding every cell of ``live``
    (cells_e, cells_H), None where none is: the box a second search covers at a step."""
    rows, cols = np.flatnonzero(live.any(axis=1)), np.flatnonzero(live.any(axis=0))
    if rows.size == 0:
        return None
    return int(rows[0]), int(rows[-1]) + 1, int(cols[0]), int(cols[-1]) + 1


def upper_on_alive(setup: Any, cells: Lattice, fine: Lattice, factors: tuple[int, int],
                   episodes: Episodes, surf: np.ndarray, result: UpperResult,
                   alive: np.ndarray, edges: bool | None = None) -> np.ndarray:
    """The upper search on ``fine`` (``cells`` subdivided by ``factors``,
    :func:`.lattice.subdivide`) over the fine cells inside the ``alive`` cells of
    ``cells`` only (``surf``: node values on ``cells``, interpolated to the fine nodes:
    bilinear inside each cell): the most a path that passes only alive cells can earn
    (n,), −inf where none can. Each step searches the box around that step's alive cells;
    ``edges`` as in :func:`upper`."""
    n, steps = episodes.slope.shape
    me, mh = factors
    nb = 1 if budget_of(setup) is None else budget_of(setup) + 1
    coef = move_coefficients(setup, episodes.slope)
    edges = _uses_edges(setup, edges, coef)
    k2 = 2 if edges else 1
    slack = lattice_slack(setup)
    dists = (cell_distance(fine.eccentricity), cell_distance(fine.hook_height))
    fine_cells = (len(fine.eccentricity) - 1, len(fine.hook_height) - 1)
    re, rh = fine.cell_reach
    out = np.full(n, -np.inf)
    for k in range(n):
        clips = _reach_clips(setup, fine, episodes.start[k:k + 1])
        q_next, box_next = None, None
        for t in range(steps - 1, -1, -1):
            live = alive[k, t]
            around = alive_box(live)
            if around is None:
                break
            i0, i1, l0, l1 = around
            box = (i0 * me, i1 * me, l0 * mh, l1 * mh)  # fine cells [a0, a1) x [b0, b1)
            s = surf[k:k + 1, t, i0:i1 + 1, l0:l1 + 1]
            # where the vehicle runs at every node of the box (so at every fine point), a
            # front-load task's search reads T_D and W_f only
            runs = runs_everywhere(s)
            if runs and setup.front_load_fraction is not None:
                s = s[..., :2]
            s = subdivide_values(subdivide_values(s, me, 1), mh, 2)
            e = fine.eccentricity[box[0]:box[1] + 1]
            h = fine.hook_height[box[2]:box[3] + 1]
            s = _with_run_rewards(setup, s, e, h, episodes.slope[k:k + 1, t],
                                  episodes.slip_ratio[k:k + 1, t])
            # the box reachable from the start, its node indices counted from the box's first
            box_clip = [None if c is None else (c[0] - first, c[1], c[2])
                        for c, first in zip(clips, (box[0], box[2]), strict=True)]
            corners, inside = _reachable_corners(s, box_clip, t)
            inside = inside & np.repeat(np.repeat(live[i0:i1, l0:l1], me, axis=0), mh,
                                        axis=1)[None]
            if edges:
                corners, inside = _on_edges(corners, inside)
            corners = corners + [None] * (4 - len(corners))  # the channels not read
            size = (k2 * (box[1] - box[0]), k2 * (box[3] - box[2]))
            if q_next is None:
                cont = np.zeros((1,) + size + (nb,))
            else:
                # the next step's values on the box widened by one action, then its window
                r0, r1 = max(0, box[0] - re), min(fine_cells[0], box[1] + re)
                s0, s1 = max(0, box[2] - rh), min(fine_cells[1], box[3] + rh)
                region = np.full((1, k2 * (r1 - r0), k2 * (s1 - s0), nb), -np.inf)
                a0, a1 = max(r0, box_next[0]), min(r1, box_next[1])
                b0, b1 = max(s0, box_next[2]), min(s1, box_next[3])
                if a0 < a1 and b0 < b1:
                    region[0, k2 * (a0 - r0):k2 * (a1 - r0), k2 * (b0 - s0):k2 * (b1 - s0)] = \
                        q_next[k2 * (a0 - box_next[0]):k2 * (a1 - box_next[0]),
                               k2 * (b0 - box_next[2]):k2 * (b1 - box_next[2])]
                window = _next_window(region, fine, ((r0, r1), (s0, s1)),
                                      None if coef is None else coef[k:k + 1, t + 1], dists,
                                      slack, edges)
                cont = window[:, k2 * (box[0] - r0):k2 * (box[1] - r0),
                              k2 * (box[2] - s0):k2 * (box[3] - s0)]
            gain = _gain_factor(setup, episodes.slip_ratio[k:k + 1, t])[:, None, None]
            q, _ = _cell_step(setup, corners, inside, cont,
                              np.full((1, 1, 1), result.margin[k, t]), gain, runs)
            q_next, box_next = q[0], box
        else:
            fw = _first_window(setup, e, h, episodes.start[k],
                               None if coef is None else coef[k, 0])
            out[k] = np.max((_doubled(fw, 0) if edges else fw) + q_next[..., 0])
    return out


def refines(setup: Any) -> bool:
    """Whether the lower path is refined off the lattice (:mod:`.refine`): where the best
    points lie between nodes (on the front-load line W_f = f W, or, with a mechanism drive,
    following the optimum in small moves)."""
    return (setup.front_load_fraction is not None
            or getattr(setup, "mechanism_drive", None) is not None)


def refined_paths(setup: Any, lattice: Lattice, episodes: Episodes, surf: np.ndarray,
                  path: np.ndarray, schedule: tuple[tuple[int, int], ...] = SCHEDULE
                  ) -> list[np.ndarray | None]:
    """:func:`.refine.refine_path` of each episode's ``path`` (None: left as it is), its
    rounds ``schedule``, at :func:`refinement_rules`."""
    budget = budget_of(setup)
    rules = refinement_rules(setup)
    coef = move_coefficients(setup, episodes.slope)
    return [refine_path(setup, lattice, rules, episodes.slope[k], episodes.slip_ratio[k],
                        surf[k], None if coef is None else coef[k], episodes.start[k], path[k],
                        budget, schedule)
            for k in range(path.shape[0])]



def refinement_rules(setup: Any):
    """The rules :func:`.refine.refine_path` reads at points: ``rules(values, slope, slip,
    e, h)`` -> (reward, terminates, usable (feasibility not on the env's rounding edge),
    cost counted as by :func:`lower`: a W_f within :data:`CONSTRAINT_MARGIN` of the
    constraint violates it)."""
    shift = -CONSTRAINT_MARGIN if budget_of(setup) is not None else 0.0

    def rules(vals, slope, slip, e, h):
        r, term, _ = rules_at(setup, vals, slope, slip, e, h)
        cost = rules_at(setup, vals, slope, slip, e, h, wf_shift=shift)[2] if shift else 0.0
        return r, term, ~ambiguous(vals), np.broadcast_to(cost, r.shape)

    return rules

def lattice_slack(setup: Any) -> tuple[float, float]:
    """How far beyond one rate step the env may place the mechanism (its snap onto a
    safety limit where the mechanism can leave the box)."""
    from slope_env.envs._setup import SNAP_ECCENTRICITY, SNAP_HOOK_HEIGHT

    if setup.can_leave_box:
        return (SNAP_ECCENTRICITY, SNAP_HOOK_HEIGHT)
    return (0.0, 0.0)


def track_constraint(setup: Any, lattice: Lattice, episodes: Episodes, surf: np.ndarray,
                     path: np.ndarray) -> np.ndarray:
    """A front-load-constrained task's node path moved onto the constraint: at each
    cost-free step, e is raised from its node towards the point of the lattice segment
    above it where W_f = f W + :data:`CONSTRAINT_MARGIN` (W_f and T_D are linear along
    the segment at the node's H), where T_D is higher there, as far as the rate allows
    (a backward pass keeps every later step reachable). Returns the new path (the
    caller keeps it only if its replay returns more)."""
    threshold = setup.front_load_threshold + CONSTRAINT_MARGIN
    e_nodes, h_nodes = lattice.eccentricity, lattice.hook_height
    ne = len(e_nodes)
    rate = setup.eccentricity_rate
    out = path.copy()
    for k in range(path.shape[0]):
        steps = int(np.sum(~np.isnan(path[k, :, 0])))
        if steps == 0:
            continue
        i = np.clip(np.searchsorted(e_nodes, path[k, :steps, 0] - 1e-12), 0, ne - 1)
        l = np.searchsorted(h_nodes, path[k, :steps, 1] - 1e-9)
        t = np.arange(steps)
        up = np.minimum(i + 1, ne - 1)
        wf0, wf1 = surf[k, t, i, l, 1], surf[k, t, up, l, 1]
        td0, td1 = surf[k, t, i, l, 0], surf[k, t, up, l, 0]
        free = wf0 >= threshold  # the node's own step is admissible
        with np.errstate(divide="ignore", invalid="ignore"):
            frac = np.clip((wf0 - threshold) / (wf0 - wf1), 0.0, 1.0)
        frac = np.where(free & (wf1 < threshold) & (up > i), frac,
                        np.where(free & (wf1 >= threshold) & (up > i), 1.0, 0.0))
        gain = (td1 - td0) * frac > 0.0
        target = np.where(gain, e_nodes[i] + frac * (e_nodes[up] - e_nodes[i]), e_nodes[i])
        target = np.maximum(target, e_nodes[i])
        if steps < path.shape[1]:  # the path ends the episode there: keep its last node
            target[-1] = e_nodes[i[-1]]
        # backward: the highest e at t from which every later target stays reachable
        env = target.copy()
        for s in range(steps - 2, -1, -1):
            env[s] = min(env[s], env[s + 1] + rate)
        e_prev = episodes.start[k, 0]
        for s in range(steps):
            e_s = min(env[s], e_prev + rate)
            out[k, s, 0] = max(e_s, e_nodes[i[s]])
            e_prev = out[k, s, 0]
    return out
