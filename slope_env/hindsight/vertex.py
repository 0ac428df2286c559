"""Upper values by a search over lattice *nodes*: the vertex theorem.

On a lattice whose lines include the table's (so that at a step's slope and slip the
env's interpolation is bilinear in (e, H) inside each lattice cell), whose step is the
same along each axis and divides the actuator's rate, and which has the range's ends and
the episode's start among its nodes, take any controller's path x_1..x_T and the closed
cells C_t it passes. Suppose the reward of step t at every point of C_t is at most a
function G_t^C that is bilinear on C_t. Then the path earns at most the best, over paths
kept in the same cells, of sum_t G_t^{C_t}(x_t) minus the moves' prices. With the
e-coordinates fixed this is a linear programme in the H-coordinates (a linear function
of each H_t, the price convex and piecewise linear in each move), whose constraints — a
box per step, |H_t − H_{t−1}| at most the rate — form a network's matrix with whole
right-hand sides in lattice steps: it has an optimal vertex with every H_t on a lattice
line. Fixing those and doing the same for e puts every e_t on a line too, at no loss: some
*node* path earns at least as much. So the best node path, each node worth the most
G_t^C of its adjacent cells (within the box the mechanism can reach by that step), bounds
every controller's return, and no cell relaxation is needed (:func:`node_upper`).

Where the reward is the table's bilinear value itself (no front-load rule: T_D / W), G is
the reward: the node search is exact, its value the lower side's up to the rounding
margin. Under the front-load hinge the reward of a running point is
a − k max(0, −s) = min over 0 <= λ <= k of a + λ s (a = (gain factor) T_D / W,
s = (W_f − thr) / W, both bilinear), so for *any* multipliers λ_t in [0, k], one per step,
G = a + λ_t s bounds it: the node search at every such λ is an upper value, and the
multipliers are chosen to make it small (:func:`choose_multipliers`: a smoothed search on
a band of nodes around the lower path, minimised by L-BFGS-B; docs/bound.md, "The vertex
bound"). A point where the vehicle may not run earns ``infeasible_reward``: a cell that
may hold one adds it (bilinear: the cell's function raised by what ``infeasible_reward``
exceeds its smallest corner by), or, where the episode then ends, a node next to it may
end the search there.

The theorem asks for a bilinear G per *cell*, not per step: a cell the line crosses may
take its own multiplier, the one that makes its largest corner least
(:func:`cell_bounded_nodes`), with no search for it. On the slow-actuator tasks the
relaxation's two searches run so (:func:`node_alive` prunes, :func:`alive_node_search`
bounds on a finer lattice; docs/bound.md, "The second search over nodes").
"""

from __future__ import annotations

import functools
from typing import Any

import numpy as np
from scipy.optimize import minimize

from .dp import (
    ALIVE_TOLERANCE,
    FEASIBLE_TOLERANCE,
    LOAD_TOLERANCE,
    ROUNDING_MARGIN,
    Episodes,
    alive_box,
    best_multiplier,
    budget_of,
    lattice_slack,
    running_rules,
    runs_everywhere,
)
from .lattice import Lattice
from .moves import (
    move_coefficients,
    move_price,
    node_distance,
    priced_window_max,
    valid_window_max,
)

#: The smoothed search's temperatures [reward units], in turn (each from the last's
#: multipliers), on the band around the lower path and on the band widened to cover the
#: whole lattice's best path too (:func:`choose_multipliers`), and L-BFGS-B's iterations
#: at each.
TEMPERATURES = (3e-4,)
WIDER_TEMPERATURES = (1e-4, 1e-5)
ITERATIONS = 60
#: The band's half-width on each axis: this many actions' reach, at least BAND_MIN nodes.
BAND_REACHES = 1
BAND_MIN = 3


def _uniform(nodes: np.ndarray, rate: float) -> bool:
    d = np.diff(nodes)
    step = float(d.min())
    w = rate / step
    return bool(np.all(np.abs(d - step) <= 1e-9 * step)) and abs(w - round(w)) < 1e-9


def on_table_lines(table: np.ndarray, nodes: np.ndarray) -> bool:
    """Whether every table line within the nodes' span is a node (so that each lattice cell
    lies in one table cell, where the interpolation is bilinear)."""
    step = float(np.min(np.diff(nodes)))
    inside = table[(table >= nodes[0] - 1e-9 * step) & (table <= nodes[-1] + 1e-9 * step)]
    nearest = np.abs(nodes[np.clip(np.searchsorted(nodes, inside), 0, len(nodes) - 1)] - inside)
    below = np.abs(nodes[np.clip(np.searchsorted(nodes, inside) - 1, 0, len(nodes) - 1)] - inside)
    return bool(np.all(np.minimum(nearest, below) <= 1e-9 * step))


def applies(setup: Any, lattice: Lattice, episodes: Episodes) -> bool:
    """Whether :func:`node_upper` bounds ``episodes`` on ``lattice``: a uniform lattice
    whose step divides the rate on both axes and whose lines include the table's, every
    start a node, the mechanism placed
    exactly where it is sent (no snap slack, no detents), no episode cost limit, and a
    reward that is bilinear in each cell up to the front-load hinge (no front-load rule,
    or the hinge without an indicator penalty)."""
    if budget_of(setup) is not None or lattice_slack(setup) != (0.0, 0.0):
        return False
    if getattr(setup, "mechanism_detents", None) is not None:
        return False
    if setup.front_load_fraction is not None and (
            getattr(setup, "front_load_penalty_slope", None) is None or setup.safety_penalty):
        return False
    if setup.front_load_fraction is None and setup.can_leave_box:
        return False
    if not (_uniform(lattice.eccentricity, setup.eccentricity_rate)
            and _uniform(lattice.hook_height, setup.hook_height_rate)):
        return False
    if not all(on_table_lines(setup.grid.nodes(2 + j), nodes)
               for j, nodes in enumerate((lattice.eccentricity, lattice.hook_height))):
        return False
    return bool(np.all(np.isin(episodes.start[:, 0], lattice.eccentricity))
                and np.all(np.isin(episodes.start[:, 1], lattice.hook_height)))


def vertex_bounds(setup: Any, lattice: Lattice, episodes: Episodes) -> bool:
    """Whether the upper value of ``episodes`` is :func:`node_upper`'s (where it
    :func:`applies`): without a front-load rule (it is exact there), and under the hinge
    with a mechanism drive, whose moves' prices the cell relaxation cannot see
    (docs/bound.md, "The vertex bound"); the other hinged tasks keep the relaxation,
    within the gap target there at less CPU."""
    if not applies(setup, lattice, episodes):
        return False
    return not hinged(setup) or getattr(setup, "mechanism_drive", None) is not None


def hinged(setup: Any) -> bool:
    """Whether the reward carries the front-load hinge (so the bound has multipliers)."""
    return setup.front_load_fraction is not None


def _corners(x: np.ndarray, f) -> np.ndarray:
    """``f`` over each cell's four corners of node values ``x`` (.., n_e, n_H)."""
    return f.reduce([x[..., :-1, :-1], x[..., 1:, :-1], x[..., :-1, 1:], x[..., 1:, 1:]])


def _adjacent(cells: np.ndarray) -> np.ndarray:
    """Node values (.., n_e, n_H): the largest of ``cells`` (.., n_e − 1, n_H − 1) over each
    node's adjacent cells (−inf where there is none)."""
    ne, nh = cells.shape[-2] + 1, cells.shape[-1] + 1
    out = np.full(cells.shape[:-2] + (ne, nh), -np.inf)
    for de in (0, 1):
        for dh in (0, 1):
            view = out[..., de:ne - 1 + de, dh:nh - 1 + dh]
            np.maximum(view, cells, out=view)
    return out


def near_line(s: np.ndarray) -> np.ndarray:
    """Nodes next to a cell the front-load line crosses (its corners' s of both signs),
    from s at the nodes (.., n_e, n_H)."""
    crossed = (_corners(s, np.minimum) < 0.0) & (_corners(s, np.maximum) > 0.0)
    return _adjacent(np.where(crossed, 0.0, -np.inf)) == 0.0


def hinge_terms(setup: Any, vals: np.ndarray, slip: np.ndarray
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(a, s, next to the line) at nodes of the rule channels ``vals`` (.., n_e, n_H, 4),
    ``slip`` broadcast against the nodes' leading axes: a = (gain factor) T_D / W,
    s = (W_f − thr) / W."""
    gain = 1.0 - slip if setup.mechanism_drive is not None else np.ones_like(slip)
    w = float(setup.weight)
    a = gain[..., None, None] * vals[..., 0] / w
    s = (vals[..., 1] - setup.front_load_threshold) / w
    return a, s, near_line(s)


def running_value(setup: Any, vals: np.ndarray, slope: np.ndarray, slip: np.ndarray,
                  e: np.ndarray, h: np.ndarray, lam: np.ndarray | None) -> np.ndarray:
    """At nodes (``vals`` (n, n_e, n_H, 4) the rule channels, ``e`` x ``h``), the bound on
    the reward of a running point of the node's cells: the rules' reward were the vehicle
    to run there (no front-load rule); under the hinge, in a cell on one side of the line
    the reward itself (a, or a + k s: bilinear there), in a cell the line crosses a + λ s
    with the step's multiplier ``lam`` (n,) (so a node next to one is worth that)."""
    if hinged(setup):
        k = float(setup.front_load_penalty_slope)
        a, s, near = hinge_terms(setup, vals, slip)
        return np.where(near, a + lam[:, None, None] * s, a + k * np.minimum(s, 0.0))
    return running_rules(setup, vals, e, h, slope, slip)[0]


def step_values(setup: Any, vals: np.ndarray, run: np.ndarray
                ) -> tuple[np.ndarray, np.ndarray | None]:
    """A step's node values: (the most a point of the node's cells earns where the episode
    goes on, the most where it ends there or None), from the rule channels ``vals`` and
    the running bound ``run`` (:func:`running_value`) at the nodes."""
    ft, lt = FEASIBLE_TOLERANCE, LOAD_TOLERANCE
    fe, wf, wr = vals[..., 3], vals[..., 1], vals[..., 2]
    mx, mn = np.maximum, np.minimum
    # bilinear channels: a cell's extremes are at its corners
    may_run = ((_corners(fe, mx) > 0.5 - ft) & (_corners(wf, mx) > -lt)
               & (_corners(wr, mx) > -lt))
    may_stop = ((_corners(fe, mn) <= 0.5 + ft) | (_corners(wf, mn) <= lt)
                | (_corners(wr, mn) <= lt))
    ir = float(setup.infeasible_reward)
    if setup.terminate_on_infeasible:
        # a stopped point earns ir and ends the episode: a node next to a cell that may
        # hold one may end the search there
        cont = run + _adjacent(np.where(may_run, 0.0, -np.inf))
        return cont, _adjacent(np.where(may_stop, ir, -np.inf))
    # a stopped point earns ir and the episode goes on: a cell that may hold one is worth
    # its bilinear function raised by what ir exceeds its smallest corner by, or ir alone
    # where nothing in it runs
    lift = np.where(may_stop, np.maximum(0.0, ir - _corners(run, mn)), 0.0)
    cont = run + _adjacent(np.where(may_run, lift, -np.inf))
    return np.maximum(cont, _adjacent(np.where(may_run, -np.inf, ir))), None


def _first_window(lattice: Lattice, start: np.ndarray, reach: tuple[int, int]
                  ) -> list[tuple[int, int]]:
    out = []
    for nodes, x0, r in ((lattice.eccentricity, start[0], reach[0]),
                         (lattice.hook_height, start[1], reach[1])):
        i = int(np.flatnonzero(nodes == x0)[0])
        out.append((max(0, i - r), min(len(nodes), i + r + 1)))
    return out


def node_upper(setup: Any, lattice: Lattice, episodes: Episodes, surf: np.ndarray,
               lam: np.ndarray | None = None, path: bool = False):
    """The upper value of each episode (n,) by the node search (the module docstring):
    ``surf`` the rule channels at the nodes (:func:`.dp.surfaces`), ``lam`` (n, T) the
    multipliers under the front-load hinge (any values in [0, k]). Every step's value
    carries :data:`.dp.ROUNDING_MARGIN`. ``path``: also the search's best node path
    (n, T, 2) of node indices (after a step where it ends the episode, that step's node)."""
    n, steps = episodes.slope.shape
    ne, nh = lattice.shape
    reach = lattice.node_reach
    if hinged(setup):
        k = float(setup.front_load_penalty_slope)
        if lam is None or lam.shape != (n, steps) or not np.all((lam >= 0) & (lam <= k)):
            raise ValueError(f"the multipliers must be an ({n}, {steps}) array in [0, {k}]")
    firsts = [_first_window(lattice, episodes.start[k_], reach) for k_ in range(n)]
    first_box = [(min(f[j][0] for f in firsts), max(f[j][1] for f in firsts)) for j in (0, 1)]
    coef = move_coefficients(setup, episodes.slope)
    window, after, q = None, None, None
    kept = []
    for t in range(steps - 1, -1, -1):
        (e0, e1), (h0, h1) = box = [(max(0, lo - t * r), min(size, hi + t * r))
                                    for (lo, hi), r, size in zip(first_box, reach, (ne, nh),
                                                                 strict=True)]
        vals = surf[:, t, e0:e1, h0:h1]
        run = running_value(setup, vals, episodes.slope[:, t], episodes.slip_ratio[:, t],
                            lattice.eccentricity[e0:e1], lattice.hook_height[h0:h1],
                            None if lam is None else lam[:, t])
        cont, stop = step_values(setup, vals, run)
        cont = cont + ROUNDING_MARGIN
        if window is not None:
            cont = cont + window[:, e0 - after[0][0]:e1 - after[0][0],
                                 h0 - after[1][0]:h1 - after[1][0]]
        q = cont if stop is None else np.maximum(cont, stop + ROUNDING_MARGIN)
        if path:
            kept.append((box, q, None if stop is None else stop + ROUNDING_MARGIN >= cont))
        window, after = priced_window_max(
            q, reach, None if coef is None else coef[:, t],
            (node_distance(lattice.eccentricity[e0:e1]),
             node_distance(lattice.hook_height[h0:h1]))), box
    (e0, e1), (h0, h1) = after
    value = np.empty(n)
    starts = []
    for k_ in range(n):
        x0 = episodes.start[k_]
        i = int(np.flatnonzero(lattice.eccentricity == x0[0])[0])
        j = int(np.flatnonzero(lattice.hook_height == x0[1])[0])
        starts.append((i, j))
        # the window is the best next value net of the move, seen from each node: the first
        # move is the move from the start node
        value[k_] = window[k_, i - e0, j - h0]
    if not path:
        return value
    return value, _best_path(kept[::-1], starts, lattice, coef)


def _best_path(kept: list, starts: list, lattice: Lattice, coef: np.ndarray | None
               ) -> np.ndarray:
    """The node path the search's values say, from each start (as :func:`.dp.lower`)."""
    n, steps = len(starts), len(kept)
    out = np.empty((n, steps, 2), dtype=np.intp)
    re, rh = lattice.node_reach
    e_nodes, h_nodes = lattice.eccentricity, lattice.hook_height
    for k in range(n):
        i, j = starts[k]
        for t, (((e0, e1), (h0, h1)), q, ends) in enumerate(kept):
            a0, a1 = max(e0, i - re), min(e1, i + re + 1)
            b0, b1 = max(h0, j - rh), min(h1, j + rh + 1)
            block = q[k, a0 - e0:a1 - e0, b0 - h0:b1 - h0]
            if coef is not None:
                block = block - move_price(coef[k, t], e_nodes[a0:a1, None] - e_nodes[i],
                                           h_nodes[None, b0:b1] - h_nodes[j])
            x, y = np.unravel_index(int(np.argmax(block)), block.shape)
            i, j = a0 + x, b0 + y
            out[k, t] = i, j
            if ends is not None and ends[k, i - e0, j - h0]:
                out[k, t + 1:] = i, j  # after a step that ends the episode: its node held
                break
    return out


# --- the multipliers ------------------------------------------------------------------


#: −inf in the smoothed search: finite, so that a window's max always is, and far below
#: any return (exp of its difference from a real value is 0).
_NONE = -1e30


class _Band:
    """A smoothed node search (soft-max over paths at a temperature) on a band of nodes
    around a path: its value over-estimates the hard search on the band, and its gradient
    in the multipliers is the expected s_t of the path distribution."""

    def __init__(self, setup: Any, lattice: Lattice, episodes: Episodes, surf: np.ndarray,
                 centres: list[np.ndarray], half: tuple[int, int]):
        """``centres``: node-index paths (n, T, 2) the band covers, ``half`` nodes either
        side of each on each axis (the band is a box per step, as wide at every step)."""
        n, steps = episodes.slope.shape
        self.n, self.steps = n, steps
        self.reach = lattice.node_reach
        sizes = lattice.shape
        lo = np.minimum.reduce([c for c in centres]) - np.array(half)
        hi = np.maximum.reduce([c for c in centres]) + np.array(half)
        self.width = tuple(int(min(np.max(hi[..., j] - lo[..., j]) + 1, sizes[j]))
                           for j in (0, 1))
        self.origin = [np.clip(lo[..., j], 0, sizes[j] - self.width[j]) for j in (0, 1)]
        ie = self.origin[0][..., None] + np.arange(self.width[0])  # (n, T, Be)
        ih = self.origin[1][..., None] + np.arange(self.width[1])
        kk = np.arange(n)[:, None, None, None]
        tt = np.arange(steps)[None, :, None, None]
        band = surf[kk, tt, ie[..., :, None], ih[..., None, :]]  # (n, T, Be, Bh, 4)
        k = float(setup.front_load_penalty_slope)
        a, s, near = hinge_terms(setup, band, episodes.slip_ratio)
        # the multipliers act on the nodes next to the line only (:func:`running_value`)
        self.base = np.where(near, a, a + k * np.minimum(s, 0.0))
        self.s = np.where(near, s, 0.0)
        self.steps_of = (float(np.min(np.diff(lattice.eccentricity))),
                         float(np.min(np.diff(lattice.hook_height))))
        self.coef = move_coefficients(setup, episodes.slope)
        start_local = []
        for j, nodes in ((0, lattice.eccentricity), (1, lattice.hook_height)):
            idx = np.array([int(np.flatnonzero(nodes == x)[0]) for x in episodes.start[:, j]])
            start_local.append(idx)
        self.start = start_local

        # each step's passes, precomputed: (flat source index, −price or −inf) per axis
        oe, oh = self.origin
        zero = np.zeros(n, dtype=np.intp)
        self.back = [None] + [self._plans(t, oe[:, t] - oe[:, t - 1], oh[:, t] - oh[:, t - 1],
                                          False) for t in range(1, steps)]
        self.ahead = [self._plans(0, zero, zero, True)] + [
            self._plans(t, oe[:, t - 1] - oe[:, t], oh[:, t - 1] - oh[:, t], True)
            for t in range(1, steps)]

    def _prices(self, t: int, axis: int) -> np.ndarray:
        r, h = self.reach[axis], self.steps_of[axis]
        d = np.arange(-r, r + 1)
        if self.coef is None:
            return np.zeros((self.n, 2 * r + 1))
        up, down = self.coef[:, t, 2 * axis], self.coef[:, t, 2 * axis + 1]
        return np.where(d > 0, up[:, None] * d * h, down[:, None] * (-d) * h)

    def _plans(self, t: int, shift_e: np.ndarray, shift_h: np.ndarray, forward: bool):
        """The H pass then the e pass of one step (the moves into step t, priced at its
        slope): per axis the flat index of each window's sources and −price (or
        :data:`_NONE` off the source band). Backward, from step t's band into step t − 1's
        (``shift`` t's origin less t − 1's); ``forward``, from t − 1's into t's (``shift``
        t − 1's origin less t's; offsets reversed)."""
        n, (we, wh) = self.n, self.width
        plans = []
        for j, shift in ((1, shift_h), (0, shift_e)):
            r = self.reach[j]
            d = np.arange(-r, r + 1)
            src = (np.arange(self.width[j])[None, :, None] + (-d if forward else d)[None, None, :]
                   - shift[:, None, None])  # (n, W, D)
            pen = np.where((src >= 0) & (src < self.width[j]), -self._prices(t, j)[:, None, :],
                           _NONE)
            src = np.clip(src, 0, self.width[j] - 1)
            k = np.arange(n)[:, None, None, None] * (we * wh)
            if j == 1:  # out[k, a, w] over d of x[k, a, src[k, w, d]]
                flat = k + np.arange(we)[None, :, None, None] * wh + src[:, None]
                plans.append((flat, pen[:, None], 3))
            else:  # out[k, w, b] over d of x[k, src[k, w, d], b]
                flat = k + src[..., None] * wh + np.arange(wh)[None, None, None, :]
                plans.append((flat, pen[..., None], 2))
        return plans

    @staticmethod
    def _apply(x: np.ndarray, plans, tau: float) -> np.ndarray:
        """tau log sum exp over each pass's window of (x at the sources − price) / tau
        (:data:`_NONE` stands for −inf: every window's max is finite, and a window of
        nothing but it stays at it)."""
        for flat, pen, axis in plans:
            parts = np.take(x, flat)
            parts += pen
            m = parts.max(axis=axis, keepdims=True)
            parts -= m
            parts *= 1.0 / tau
            np.exp(parts, out=parts)
            x = (m + tau * np.log(parts.sum(axis=axis, keepdims=True))).squeeze(axis)
        return x

    def value_and_gradient(self, lam: np.ndarray, tau: float) -> tuple[np.ndarray, np.ndarray]:
        n, steps = self.n, self.steps
        v = self.base + lam[..., None, None] * self.s  # (n, T, Be, Bh)
        after = np.empty_like(v)  # soft value of the steps after t, at each node of t
        after[:, -1] = 0.0
        for t in range(steps - 1, 0, -1):
            after[:, t - 1] = self._apply(v[:, t] + after[:, t], self.back[t], tau)
        oe, oh = self.origin
        f = np.full((n,) + self.width, _NONE)
        for k in range(n):
            i, j = self.start[0][k] - oe[k, 0], self.start[1][k] - oh[k, 0]
            if 0 <= i < self.width[0] and 0 <= j < self.width[1]:
                f[k, i, j] = 0.0
        # the first move: from the start, a node of step 0's band (centred on a path from it)
        f = self._apply(f, self.ahead[0], tau) + v[:, 0]
        total = f + after[:, 0]
        m = total.max(axis=(1, 2))
        value = m + tau * np.log(np.exp((total - m[:, None, None]) / tau).sum(axis=(1, 2)))
        grad = np.empty((n, steps))
        for t in range(steps):
            if t > 0:
                f = self._apply(f, self.ahead[t], tau) + v[:, t]
            p = np.exp((f + after[:, t] - value[:, None, None]) / tau)
            grad[:, t] = (p * self.s[:, t]).sum(axis=(1, 2))
        return value, grad


def choose_multipliers(setup: Any, lattice: Lattice, episodes: Episodes, surf: np.ndarray,
                       path: np.ndarray, returns: np.ndarray | None = None) -> np.ndarray:
    """Multipliers (n, T) in [0, k] that make :func:`node_upper` small: the smoothed
    search on a band of nodes around ``path`` (n, T, 2) (the lower side's path; NaN rows,
    after its episode ended, read as its last position) minimised by L-BFGS-B at each of
    :data:`TEMPERATURES` in turn, starting where the path's own W_f says (k below the
    line, 0 above it); then at :data:`WIDER_TEMPERATURES` on that band, or, where the
    whole lattice's best path at those multipliers earns more than the band's, on the band
    widened to cover that path too. Whichever multipliers bound lower count. With the
    replayed ``returns`` (n,), an episode whose bound is still over :data:`EPISODE_GAP` of
    its return is searched once more, on a band twice as wide for twice the iterations."""
    n, steps = episodes.slope.shape
    k = float(setup.front_load_penalty_slope)
    path = path.copy()
    for t in range(1, steps):  # after the path's episode ends: its last position
        gone = np.isnan(path[:, t, 0])
        path[gone, t] = path[gone, t - 1]
    centre = np.stack([np.clip(np.rint((path[..., j] - nodes[0]) / (nodes[1] - nodes[0])),
                               0, len(nodes) - 1).astype(np.intp)
                       for j, nodes in ((0, lattice.eccentricity), (1, lattice.hook_height))],
                      axis=-1)
    half = tuple(int(max(BAND_REACHES * r, BAND_MIN)) for r in lattice.node_reach)
    band = _Band(setup, lattice, episodes, surf, [centre], half)
    kk, tt = np.arange(n)[:, None], np.arange(steps)[None, :]
    s_path = band.s[kk, tt, centre[..., 0] - band.origin[0], centre[..., 1] - band.origin[1]]
    lam = np.where(s_path < 0, k, np.where(s_path > 0, 0.0, 0.5 * k)).astype(np.float64)
    lam = _minimise(band, lam, k, TEMPERATURES)
    # the whole lattice's best path at these multipliers may leave the band: where it
    # earns more than the band's best, the band is widened to cover it too; on either band
    # the multipliers are then sought again, colder, from these
    value, rival = node_upper(setup, lattice, episodes, surf, lam, path=True)
    on_band, _ = band.value_and_gradient(lam, TEMPERATURES[-1] * 1e-6)
    wide = value - on_band > RIVAL_MARGIN
    for idx in (np.flatnonzero(wide), np.flatnonzero(~wide)):
        if idx.size == 0:
            continue
        sub = _subset(episodes, idx)
        paths = [centre[idx], rival[idx]] if wide[idx[0]] else [centre[idx]]
        colder = _minimise(_Band(setup, lattice, sub, surf[idx], paths, half), lam[idx], k,
                           WIDER_TEMPERATURES)
        bounded = node_upper(setup, lattice, sub, surf[idx], colder)
        better = bounded < value[idx]
        lam[idx[better]] = colder[better]
        value[idx[better]] = bounded[better]
    if returns is None:
        return lam
    idx = np.flatnonzero(value - returns > EPISODE_GAP * np.maximum(np.abs(returns), 1e-9))
    if idx.size:
        sub = _subset(episodes, idx)
        _, rival = node_upper(setup, lattice, sub, surf[idx], lam[idx], path=True)
        wider = _Band(setup, lattice, sub, surf[idx], [centre[idx], rival],
                      tuple(2 * b for b in half))
        colder = _minimise(wider, lam[idx], k, WIDER_TEMPERATURES, 2 * ITERATIONS)
        better = node_upper(setup, lattice, sub, surf[idx], colder) < value[idx]
        lam[idx[better]] = colder[better]
    return lam


#: A bound's gap, as a share of the episode's return, above which :func:`choose_multipliers`
#: searches the episode once more (the issue's target per episode).
EPISODE_GAP = 1e-3


#: How much more than the band's best path the whole lattice's may earn [reward units]
#: before :func:`choose_multipliers` widens the band to cover it.
RIVAL_MARGIN = 1e-4


def _subset(episodes: Episodes, idx: np.ndarray) -> Episodes:
    return Episodes(slope=episodes.slope[idx], slip_ratio=episodes.slip_ratio[idx],
                    flats=[episodes.flats[i] for i in idx], start=episodes.start[idx])


def _minimise(band: _Band, lam: np.ndarray, k: float, temperatures: tuple[float, ...],
              iterations: int | None = None) -> np.ndarray:
    """L-BFGS-B on the band's smoothed value from ``lam``, at each temperature in turn
    (``iterations`` each, default :data:`ITERATIONS`)."""
    n, steps = lam.shape
    iterations = ITERATIONS if iterations is None else iterations
    for tau in temperatures:
        def f(x: np.ndarray, tau: float = tau) -> tuple[float, np.ndarray]:
            value, grad = band.value_and_gradient(x.reshape(n, steps), tau)
            return float(value.sum()), grad.ravel()
        res = minimize(f, lam.ravel(), jac=True, method="L-BFGS-B",
                       bounds=[(0.0, k)] * lam.size,
                       options={"maxiter": iterations, "maxcor": 30})
        lam = np.clip(res.x.reshape(n, steps), 0.0, k)
    return lam


# --- the second search over nodes ------------------------------------------------------


def searches_alive(setup: Any, cells: Lattice, fine: Lattice, episodes: Episodes) -> bool:
    """Whether the relaxation's second search runs over the nodes of ``fine`` (the first
    search's ``cells`` split, :func:`alive_node_search`): where both actuators are slow
    against the first lattice (one step per rate on each axis, so that a chain of its cells
    may move twice the rate on both, and the cells' second search 9/8 of it: the
    anticipation tasks v1–v3, whose relaxation was over the gap target), and where the
    theorem holds on ``fine`` (:func:`applies`) under the front-load hinge, without a
    mechanism drive (whose moves' prices it does not count) and with a step the vehicle
    cannot run not ending the episode. Elsewhere the cells' second search meets the target
    at less CPU (docs/bound.md, "The second search over nodes")."""
    return (tuple(cells.node_reach) == (1, 1) and applies(setup, cells, episodes)
            and applies(setup, fine, episodes)
            and hinged(setup) and getattr(setup, "mechanism_drive", None) is None
            and not setup.terminate_on_infeasible)


def cell_bounded_nodes(setup: Any, planes: np.ndarray, live: np.ndarray, runs: bool
                       ) -> np.ndarray:
    """A step's node values for the vertex theorem with a bilinear bound G^C of its own in
    every cell C (``planes`` (>= 2, n_e, n_H) the rule channels at the nodes, T_D and W_f
    first, ``live`` (n_e − 1, n_H − 1) the cells a path may pass; ``runs``: the vehicle
    runs at every point, :func:`.dp.runs_everywhere`, else all four channels): the most
    G^C of the node's live cells, −inf at a node of none. In a cell on one side of the
    front-load line G^C is the reward of a running point itself (a, or a + k s: bilinear
    there); in a cell the line crosses, a + λ_C s with the cell's own λ_C in [0, k], the
    one that makes its largest corner least (:func:`.dp.best_multiplier`); a cell that may
    hold a point where the vehicle cannot run (earning ``infeasible_reward``, the episode
    going on) is raised by what that exceeds its smallest corner by, or is worth it alone
    where nothing in it runs (as :func:`step_values`)."""
    k = float(setup.front_load_penalty_slope)
    w = float(setup.weight)
    a = planes[0] / w
    s = (planes[1] - setup.front_load_threshold) / w
    run = a + k * np.minimum(s, 0.0)
    cuts = ((slice(None, -1), slice(None, -1)), (slice(1, None), slice(None, -1)),
            (slice(None, -1), slice(1, None)), (slice(1, None), slice(1, None)))
    # the cells the line crosses (corners of both signs), over two rows then two columns
    neg, pos = s < 0.0, s > 0.0
    neg, pos = neg[:-1] | neg[1:], pos[:-1] | pos[1:]
    crossed = live & (neg[:, :-1] | neg[:, 1:]) & (pos[:, :-1] | pos[:, 1:])
    where = np.nonzero(crossed)
    corners = None
    if where[0].size:
        a_x = np.stack([a[c][where] for c in cuts], axis=1)
        s_x = np.stack([s[c][where] for c in cuts], axis=1)
        lam = np.clip(best_multiplier(a_x, s_x), 0.0, k)  # ±inf (no crossing) to an end
        corners = a_x + lam[:, None] * s_x  # (crossed cells, 4)
    if runs:
        # a node of a live cell the line does not cross is worth its own running reward;
        # a crossed cell's corners, its own bound
        out = np.where(_touches(live & ~crossed), run, -np.inf)
        if corners is not None:
            for q, (de, dh) in enumerate(((0, 0), (1, 0), (0, 1), (1, 1))):
                np.maximum.at(out, (where[0] + de, where[1] + dh), corners[:, q])
        return out
    g = [run[c] for c in cuts]
    if corners is not None:
        g = [x.copy() for x in g]
        for q in range(4):
            g[q][where] = corners[:, q]
    ft, lt = FEASIBLE_TOLERANCE, LOAD_TOLERANCE
    mx, mn = np.maximum.reduce, np.minimum.reduce
    fe, wf, wr = ([x[c] for c in cuts] for x in (planes[3], planes[1], planes[2]))
    may_run = live & (mx(fe) > 0.5 - ft) & (mx(wf) > -lt) & (mx(wr) > -lt)
    may_stop = (mn(fe) <= 0.5 + ft) | (mn(wf) <= lt) | (mn(wr) <= lt)
    ir = float(setup.infeasible_reward)
    lift = np.where(may_stop, np.maximum(0.0, ir - np.minimum.reduce(g)), 0.0)
    g = [np.where(may_run, x + lift, np.where(live, ir, -np.inf)) for x in g]
    out = np.full(run.shape, -np.inf)
    for c, x in zip(cuts, g, strict=True):
        np.maximum(out[c], x, out=out[c])
    return out


def _touches(cells: np.ndarray) -> np.ndarray:
    """Nodes (n_e, n_H) that are a corner of a cell of ``cells`` (n_e − 1, n_H − 1)."""
    rows = np.zeros((cells.shape[0] + 1, cells.shape[1]), dtype=bool)
    rows[:-1] |= cells
    rows[1:] |= cells
    out = np.zeros((rows.shape[0], rows.shape[1] + 1), dtype=bool)
    out[:, :-1] |= rows
    out[:, 1:] |= rows
    return out


def node_alive(setup: Any, cells: Lattice, episodes: Episodes, surf: np.ndarray,
               threshold: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The first search of :func:`alive_node_search`, by the vertex theorem on the nodes of
    ``cells`` themselves (each node worth the most G^C of its cells within the reach,
    :func:`cell_bounded_nodes`): its value (n,), an upper value, and the cells a path
    earning more than ``threshold`` (n,) can pass (n, T, cells_e, cells_H). A node is alive
    at step t where the most a node path can earn before it (a forward pass) and from it
    on (the backward search) sum to at least the threshold; a cell where one of its corners
    is. The theorem moves any controller's path to a node path through corners of the
    cells it passed, earning at least as much: where that is more than the threshold, each
    of its nodes is alive, so each of the cells is."""
    n, steps = episodes.slope.shape
    ne, nh = lattice_shape = cells.shape
    reach = cells.node_reach
    value = np.full(n, -np.inf)
    alive = np.zeros((n, steps, ne - 1, nh - 1), dtype=bool)
    every = np.ones((ne - 1, nh - 1), dtype=bool)
    for k in range(n):
        first = _first_window(cells, episodes.start[k], reach)
        boxes = [[(max(0, lo - t * r), min(size, hi + t * r))
                  for (lo, hi), r, size in zip(first, reach, lattice_shape, strict=True)]
                 for t in range(steps)]
        own, back = [None] * steps, [None] * steps
        q, after = None, None
        for t in range(steps - 1, -1, -1):
            (e0, e1), (h0, h1) = box = boxes[t]
            vals = surf[k, t, e0:e1, h0:h1]
            if np.isnan(vals).any():
                raise RuntimeError(f"episode {k}, step {t}: a node value within the reach was "
                                   "not computed (beyond dp.reach_nodes' boxes)")
            runs = runs_everywhere(vals)
            x = cell_bounded_nodes(setup, np.moveaxis(vals[..., :2] if runs else vals, -1, 0),
                                   every[e0:e1 - 1, h0:h1 - 1], runs)
            x += ROUNDING_MARGIN
            own[t] = x.copy()
            if q is not None:
                x += _window_into(q, after, box, reach)
            q, after, back[t] = x, box, x
        (e0, e1), (h0, h1) = boxes[0]
        # before the first action: the nodes one rate from the start
        ahead = np.full((e1 - e0, h1 - h0), -np.inf)
        (a0, a1), (b0, b1) = first
        ahead[a0 - e0:a1 - e0, b0 - h0:b1 - h0] = 0.0
        value[k] = np.max(ahead + back[0])
        bar = threshold[k] - ALIVE_TOLERANCE
        for t in range(steps):
            (e0, e1), (h0, h1) = boxes[t]
            nodes = ahead + back[t] >= bar
            alive[k, t, e0:e1 - 1, h0:h1 - 1] = (nodes[:-1, :-1] | nodes[1:, :-1]
                                                 | nodes[:-1, 1:] | nodes[1:, 1:])
            if t + 1 < steps:
                ahead = _window_into(ahead + own[t], boxes[t], boxes[t + 1], reach)
    return value, alive


def alive_node_search(setup: Any, cells: Lattice, fine: Lattice, factors: tuple[int, int],
                      episodes: Episodes, surf: np.ndarray, alive: np.ndarray
                      ) -> tuple[np.ndarray, np.ndarray]:
    """The relaxation's second search by the vertex theorem, on the nodes of ``fine``
    (``cells`` subdivided by ``factors``, where :func:`searches_alive` holds) inside the
    ``alive`` cells of ``cells`` (:func:`node_alive`, or the cells' relaxation's
    :func:`.dp.alive_cells`: a path earning more than the replayed return passes only
    those): each node worth the most G^C of its live fine
    cells (:func:`cell_bounded_nodes`), moves of at most the rate (whole nodes), so the
    value (n,) bounds every path that passes only alive cells (−inf where none can): the
    theorem's node path keeps each point in its own (live) cell. No cell chain drifts, so
    no speed is added to the mechanism's. ``surf``: node values on ``cells`` (interpolated
    to the fine nodes, bilinear in each cell).

    The second value (n, T, 2) is the search's best node path, (e, H) per step (NaN where
    there is none): it rides the front-load line (its nodes next to it are worth the line's
    best), so refined off the lattice it is a lower path (``bound`` replays it)."""
    n, steps = episodes.slope.shape
    me, mh = factors
    reach = fine.node_reach
    value = np.full(n, -np.inf)
    paths = np.full((n, steps, 2), np.nan)
    for k in range(n):
        q, after, kept = None, None, []
        for t in range(steps - 1, -1, -1):
            live = alive[k, t]
            around = alive_box(live)
            if around is None:
                break
            i0, i1, l0, l1 = around
            box = ((i0 * me, i1 * me + 1), (l0 * mh, l1 * mh + 1))  # fine nodes [a, b)
            vals = surf[k, t, i0:i1 + 1, l0:l1 + 1]
            if np.isnan(vals).any():
                raise RuntimeError(f"episode {k}, step {t}: a node value of an alive cell was "
                                   "not computed (beyond dp.reach_nodes' boxes)")
            runs = runs_everywhere(vals)
            if runs:  # T_D and W_f are all that is read
                vals = vals[..., :2]
            fine_live = np.repeat(np.repeat(live[i0:i1, l0:l1], me, axis=0), mh, axis=1)
            x = cell_bounded_nodes(setup, _fine_planes(vals, factors), fine_live, runs)
            x += ROUNDING_MARGIN
            if q is not None:
                x += _window_into(q, after, box, reach)
            q, after = x, box
            kept.append((box, x))
        else:
            i = int(np.flatnonzero(fine.eccentricity == episodes.start[k, 0])[0])
            j = int(np.flatnonzero(fine.hook_height == episodes.start[k, 1])[0])
            for t, (b, q_t) in enumerate(kept[::-1]):
                block, (a0, b0) = _near(q_t, b, (i, j), reach)
                x_, y_ = np.unravel_index(int(np.argmax(block)), block.shape)
                if t == 0:
                    value[k] = block[x_, y_]
                i, j = a0 + x_, b0 + y_
                paths[k, t] = fine.eccentricity[i], fine.hook_height[j]
            if not np.isfinite(value[k]):
                paths[k] = np.nan
    return value, paths


def _fine_planes(vals: np.ndarray, factors: tuple[int, int]) -> np.ndarray:
    """Node values ``vals`` (n_e, n_H, K) of a box of cells interpolated to the nodes of
    its cells split ``factors`` times (bilinear in each cell, as
    :func:`.lattice.subdivide_values`), channels first: (K, n_e', n_H')."""
    return (_split_weights(vals.shape[0], factors[0]) @ np.moveaxis(vals, -1, 0)
            @ _split_weights(vals.shape[1], factors[1]).T)


@functools.lru_cache(maxsize=256)
def _split_weights(nodes: int, factor: int) -> np.ndarray:
    """(nodes − 1) factor + 1 rows of weights on ``nodes`` nodes: linear interpolation to
    the nodes of every interval split ``factor`` times."""
    w = np.zeros(((nodes - 1) * factor + 1, nodes))
    part = np.arange(factor) / factor
    for c in range(nodes - 1):
        w[c * factor:(c + 1) * factor, c] = 1.0 - part
        w[c * factor:(c + 1) * factor, c + 1] = part
    w[-1, -1] = 1.0
    w.flags.writeable = False
    return w


def _near(q: np.ndarray, box: tuple, node: tuple[int, int], reach: tuple[int, int]
          ) -> tuple[np.ndarray, tuple[int, int]]:
    """The values of ``q`` (over the nodes of ``box``) within one rate of ``node`` (node
    indices) and the first index of that block (a single −inf where there are none)."""
    (e0, e1), (h0, h1) = box
    a0, a1 = max(e0, node[0] - reach[0]), min(e1, node[0] + reach[0] + 1)
    b0, b1 = max(h0, node[1] - reach[1]), min(h1, node[1] + reach[1] + 1)
    if a0 >= a1 or b0 >= b1:
        return np.full((1, 1), -np.inf), (e0, h0)
    return q[a0 - e0:a1 - e0, b0 - h0:b1 - h0], (a0, b0)


def _window_into(q: np.ndarray, box: tuple, to: tuple, reach: tuple[int, int]) -> np.ndarray:
    """The best of ``q`` (over the nodes of ``box``, −inf beyond it) within one rate of
    each node of the box ``to``: the next step's best from each node of this one (the
    windows of a region one rate wider than ``to`` on each side, wholly inside it)."""
    (e0, e1), (h0, h1) = to
    r0, r1 = e0 - reach[0], e1 + reach[0]
    s0, s1 = h0 - reach[1], h1 + reach[1]
    region = np.full((r1 - r0, s1 - s0), -np.inf)
    (f0, f1), (g0, g1) = box
    a0, a1, b0, b1 = max(r0, f0), min(r1, f1), max(s0, g0), min(s1, g1)
    if a0 < a1 and b0 < b1:
        region[a0 - r0:a1 - r0, b0 - s0:b1 - s0] = q[a0 - f0:a1 - f0, b0 - g0:b1 - g0]
    return valid_window_max(valid_window_max(region, 2 * reach[1] + 1, 1), 2 * reach[0] + 1, 0)

