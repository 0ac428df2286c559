"""The price of the mechanism's moves in the search (a task with a ``mechanism_drive``).

The env charges each step's move (from the mechanism of the step before to the step's own)
E = c_e+ max(Δe, 0) + c_e− max(−Δe, 0) + c_H+ max(ΔH, 0) + c_H− max(−ΔH, 0) in reward units
(:meth:`~slope_env.envs._setup.Setup.move_cost_coefficients`), the coefficients taken at
that step's slope. The price is a sum of one term per axis, so the best value of a next
position net of the move, max over (d_e, d_H) of V[i + d_e, l + d_H] − C_e(d_e) − C_H(d_H),
is two passes over one axis each, one per offset of the reach window, vectorised over the
positions (:func:`priced_window_max`).

* Between lattice *nodes* (the lower side) a move costs exactly the env's price of the
  nodes' coordinate differences.
* Between lattice *cells* (the upper side) a move costs at least the price of the shortest
  move between any point of one and any point of the other: 0 along an axis where the
  cells are the same or touch, (|d| − 1) lattice steps where they are d apart.
* Between cells *and their edges* (the upper side's option on a drive,
  :func:`edge_window_max`, :func:`.dp.tracks_edges`): the state is a cell and, on each
  axis, one of its two edge lines, and a move costs the exact price between the edges'
  coordinates. A cell chain can then no longer drift one cell a step for free. Why it
  still bounds every path: for a fixed chain of cells, the cheapest path through them is
  a linear programme (positions in boxes, a price linear in each move's positive and
  negative parts) whose constraint matrix is a network's, so it has an optimal vertex,
  where every position is one of the boxes' bounds — on an axis whose cells share one
  node set, an edge of its own cell. A snap's slack moves the bounds by up to ``slack``
  off the nodes, so each distance is shortened by twice that.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from scipy.ndimage import maximum_filter1d

#: A distance along one axis for each window offset d: ``distance(d)`` has one entry per
#: position i with i + d on the axis (``|x[i + d] − x[i]|`` for nodes), or a scalar.
Distance = Callable[[int], Any]


def move_coefficients(setup: Any, slope: np.ndarray) -> np.ndarray | None:
    """(c_e+, c_e−, c_H+, c_H−) at each slope (shape ``slope.shape + (4,)``, reward units
    per unit of e and per cm of H), or None where moves are free (no drive)."""
    if getattr(setup, "mechanism_drive", None) is None:
        return None
    return np.stack(setup.move_cost_coefficients(np.asarray(slope, dtype=np.float64)),
                    axis=-1)


def node_distance(x: np.ndarray) -> Distance:
    """Exact distances between the nodes ``x`` of one axis, offset d apart."""
    def distance(d: int) -> np.ndarray:
        return x[abs(d):] - x[:len(x) - abs(d)] if d else np.zeros(len(x))
    return distance


def cell_distance(x: np.ndarray) -> Distance:
    """The shortest distance between points of two cells of the axis with nodes ``x``,
    offset d apart: (|d| − 1) times the smallest step (rounded down), 0 for |d| <= 1."""
    step = float(np.min(np.diff(x))) * (1.0 - 1e-9)
    return lambda d: max(abs(d) - 1, 0) * step


def _axis_pass(q: np.ndarray, axis: int, reach: int, plus: np.ndarray, minus: np.ndarray,
               distance: Distance) -> np.ndarray:
    """out[.., i, ..] = max over |d| <= reach of q[.., i + d, ..] − price(d) along
    ``axis`` (1 or 2), where price(d) = plus · distance(d) for d > 0, minus · distance(d)
    for d < 0 (``plus``, ``minus``: one coefficient per row of axis 0)."""
    size = q.shape[axis]
    out = np.full_like(q, -np.inf)
    for d in range(-reach, reach + 1):
        if abs(d) >= size:
            continue
        src = [slice(None)] * q.ndim
        dst = [slice(None)] * q.ndim
        src[axis] = slice(max(d, 0), size + min(d, 0))
        dst[axis] = slice(max(-d, 0), size - max(d, 0))
        part = q[tuple(src)]
        if d:
            dist = np.asarray(distance(d), dtype=np.float64)
            if dist.ndim:
                shape = [1] * q.ndim
                shape[axis] = dist.shape[0]
                dist = dist.reshape(shape)
            coef = (plus if d > 0 else minus).reshape((q.shape[0],) + (1,) * (q.ndim - 1))
            part = part - coef * dist
        view = out[tuple(dst)]
        np.maximum(view, part, out=view)
    return out


#: Up to this reach along the e axis (axis 1: its slices are whole contiguous planes), the
#: window maximum is taken by 2 r shifted maxima in place; beyond it, and along H beyond
#: :data:`SHIFT_REACH_H` (strided rows), by scipy's filter, whose cost does not grow with
#: r. ``python benchmarks/bench_kernels.py`` measures both on the searches' arrays (about
#: 10^4–10^5 values): the shifts are 6–9 times as fast at r = 1 in e, 2.5–4 times at r = 4
#: to 8, and along H at r = 1 2.6 times; along H at r = 7 they were slower.
SHIFT_REACH_E = 10
SHIFT_REACH_H = 2


def axis_window_max(q: np.ndarray, reach: int, axis: int) -> np.ndarray:
    """out[.., i, ..] = max over |d| <= reach of q[.., i + d, ..] along ``axis``, the
    positions beyond the ends left out (scipy's ``maximum_filter1d`` with a −inf border,
    the same values)."""
    if reach > (SHIFT_REACH_E if axis == 1 else SHIFT_REACH_H):
        return maximum_filter1d(q, 2 * reach + 1, axis=axis, mode="constant", cval=-np.inf)
    out = q.copy()
    size = q.shape[axis]
    before = (slice(None),) * axis
    for d in range(1, min(reach, size - 1) + 1):
        up, down = before + (slice(d, None),), before + (slice(None, size - d),)
        np.maximum(out[down], q[up], out=out[down])
        np.maximum(out[up], q[down], out=out[up])
    return out


def priced_window_max(q: np.ndarray, reach: tuple[int, int], coefficients: np.ndarray | None,
                      distances: tuple[Distance, Distance]) -> np.ndarray:
    """The best of ``q`` (axes 1, 2: e, H; axis 0 the episodes) over each position's
    (2 r_e + 1) x (2 r_H + 1) window, net of the move's price (−inf outside);
    ``coefficients``: (n, 4) as :func:`move_coefficients`, None for free moves."""
    if coefficients is None:
        return axis_window_max(axis_window_max(q, reach[0], 1), reach[1], 2)
    c = coefficients
    m = _axis_pass(q, 2, reach[1], c[:, 2], c[:, 3], distances[1])
    return _axis_pass(m, 1, reach[0], c[:, 0], c[:, 1], distances[0])


def _edge_axis_pass(q: np.ndarray, axis: int, reach: int, plus: np.ndarray,
                    minus: np.ndarray, x: np.ndarray, slack: float) -> np.ndarray:
    """out[.., c, a, ..] = max over |d| <= reach and b of q[.., c + d, b, ..] − price of the
    move x[c + d + b] − x[c + a] (shortened by 2 slack) along the cell axis ``axis`` of
    ``q`` (n, cells_e, 2, cells_H, 2, budget), its edge axis right after it."""
    cells = q.shape[axis]
    out = np.full_like(q, -np.inf)
    pre = (slice(None),) * axis
    rows = (q.shape[0],) + (1,) * (q.ndim - 1)
    p, m = plus.reshape(rows), minus.reshape(rows)
    shape = [1] * q.ndim
    shape[axis] = -1
    for d in range(-reach, reach + 1):
        if abs(d) >= cells:
            continue
        dst = np.arange(max(-d, 0), cells - max(d, 0))
        for a in (0, 1):
            for b in (0, 1):
                dist = x[dst + d + b] - x[dst + a]
                dist = np.sign(dist) * np.maximum(np.abs(dist) - 2.0 * slack, 0.0)
                up, down = np.maximum(dist, 0.0).reshape(shape), np.maximum(-dist, 0.0).reshape(
                    shape)
                part = q[pre + (slice(dst[0] + d, dst[-1] + d + 1), b)] - (p * up + m * down)[
                    pre + (slice(None), 0)]
                view = out[pre + (slice(dst[0], dst[-1] + 1), a)]
                np.maximum(view, part, out=view)
    return out


def edge_window_max(q: np.ndarray, reach: tuple[int, int], coefficients: np.ndarray,
                    nodes: tuple[np.ndarray, np.ndarray],
                    slack: tuple[float, float] = (0.0, 0.0)) -> np.ndarray:
    """As :func:`priced_window_max` over cells with an edge per axis: ``q`` (n, 2 cells_e,
    2 cells_H, budget), cell c's edge a (0: its lower node, 1: its upper) at index 2c + a;
    ``nodes`` the axes' node coordinates (one more than the cells), ``reach`` in cells."""
    n, two_e, two_h = q.shape[:3]
    q6 = q.reshape((n, two_e // 2, 2, two_h // 2, 2) + q.shape[3:])
    c = coefficients
    m = _edge_axis_pass(q6, 3, reach[1], c[:, 2], c[:, 3], nodes[1], slack[1])
    m = _edge_axis_pass(m, 1, reach[0], c[:, 0], c[:, 1], nodes[0], slack[0])
    return m.reshape(q.shape)


def move_price(coefficients: np.ndarray | None, d_eccentricity: Any, d_hook_height: Any
               ) -> Any:
    """The env's price of the moves (Δe, ΔH) at one step (``coefficients``: (4,)), 0 for
    free moves."""
    if coefficients is None:
        return 0.0
    ep, em, hp, hm = coefficients
    de = np.asarray(d_eccentricity, dtype=np.float64)
    dh = np.asarray(d_hook_height, dtype=np.float64)
    return (ep * np.maximum(de, 0.0) + em * np.maximum(-de, 0.0)
            + hp * np.maximum(dh, 0.0) + hm * np.maximum(-dh, 0.0))



def valid_window_max(x: np.ndarray, width: int, axis: int) -> np.ndarray:
    """out[.., i, ..] = max of x[.., i:i + width, ..] along ``axis`` for every window that
    lies wholly inside (size − width + 1 of them), by doubling: after j passes each value
    is the maximum of 2^j consecutive ones, and two overlapping such spans make any width
    (about log2(width) + 1 passes over the array, where shifting costs width − 1)."""
    if width < 1 or width > x.shape[axis]:
        raise ValueError(f"width {width} outside 1..{x.shape[axis]} (the axis's size)")
    head = (slice(None),) * (axis % x.ndim)
    span = 1
    while 2 * span <= width:
        x = np.maximum(x[head + (slice(None, -span),)], x[head + (slice(span, None),)])
        span *= 2
    rest = width - span
    if rest:
        x = np.maximum(x[head + (slice(None, -rest),)], x[head + (slice(rest, None),)])
    return x
