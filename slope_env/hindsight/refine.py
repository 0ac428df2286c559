"""The lower path moved off the lattice, where the best points lie between its nodes.

With a hinge on the front-load deficit the best points of a step lie on the kink W_f = f W,
and with a mechanism drive the best path follows the optimum in small moves: both lie
between the lattice's nodes. :func:`refine_path` improves a path by
dynamic programmes over a band of finer points around the path on both axes, with each
point's own reward (the table's value there: bilinear inside a lattice cell), the rate
limit, each move's price and the episode's cost budget exactly, each round around the
last one's result and finer (:data:`SCHEDULE`). The caller replays the result and keeps
it only if the env returns more.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .lattice import Lattice

#: The rounds of refinement: (points per lattice step, points of the band either side of
#: the path) on each axis: two wide rounds (4 and 2 lattice steps either side), then two
#: narrow ones that place the path to 1/64 of a step (the best points lie on the line
#: W_f = f W, between the points of the wide rounds).
SCHEDULE = ((4, 16), (8, 16), (16, 8), (64, 8))
#: The rounds where a set's widest episodes are searched again (``bound.tighten``): a round
#: 16 lattice steps either side first (at half steps), so the path may shift a move by
#: several actions (docs/bound.md, "Tightening a set").
FINE_SCHEDULE = ((2, 32), (4, 16), (8, 16), (16, 8), (64, 8))

#: The rounds refining the second upper search's node path (``vertex.alive_node_search``,
#: on a lattice finer than the lower side's): narrow ones only, to 1/64 of a step.
NODE_PATH_SCHEDULE = ((16, 8), (64, 8))


def values_at(lattice: Lattice, surf: np.ndarray, e: np.ndarray, h: np.ndarray
               ) -> np.ndarray:
    """The rule channels at points (e, H) of each step (``surf``: (T, n_e, n_H, 4) of one
    episode; ``e``, ``h``: (T, ...)): bilinear in the lattice cell holding each point."""
    idx = []
    for x, nodes in ((e, lattice.eccentricity), (h, lattice.hook_height)):
        i = np.clip(np.searchsorted(nodes, x, side="right") - 1, 0, len(nodes) - 2)
        f = np.clip((x - nodes[i]) / (nodes[i + 1] - nodes[i]), 0.0, 1.0)
        idx.append((i, f))
    (i, fe), (l, fh) = idx
    t = np.arange(surf.shape[0]).reshape((-1,) + (1,) * (e.ndim - 1))
    out = []
    for c in range(surf.shape[-1]):
        v = surf[..., c]
        out.append((1 - fe) * (1 - fh) * v[t, i, l] + fe * (1 - fh) * v[t, i + 1, l]
                   + (1 - fe) * fh * v[t, i, l + 1] + fe * fh * v[t, i + 1, l + 1])
    return np.stack(out, axis=-1)


def _band_dp(setup: Any, lattice: Lattice, rules, slope: np.ndarray, slip: np.ndarray,
             surf: np.ndarray, coef: np.ndarray | None, start: np.ndarray, path: np.ndarray,
             subdivisions: int, band: int, budget: int | None) -> np.ndarray:
    """The best path within the band around ``path`` on both axes at once: ``band``
    points either side, ``subdivisions`` per lattice step, at most ``budget`` cost steps
    (None: no limit)."""
    steps = path.shape[0]
    rates = (setup.eccentricity_rate, setup.hook_height_rate)
    ranges = (setup.eccentricity_range, setup.hook_height_range)
    xs, insides, prices = [], [], []
    for j, nodes in enumerate((lattice.eccentricity, lattice.hook_height)):
        delta = float(np.min(np.diff(nodes))) / subdivisions
        offsets = np.arange(-band, band + 1) * delta
        x = path[:, j, None] + offsets[None, :]
        x[:, band] = path[:, j]
        lo, hi = ranges[j]
        insides.append((x >= lo - 1e-12) & (x <= hi + 1e-12))
        xs.append(np.clip(x, lo, hi))
        plus = np.zeros(steps) if coef is None else coef[:, 2 * j]
        minus = np.zeros(steps) if coef is None else coef[:, 2 * j + 1]
        prices.append((plus, minus, rates[j] * (1 + 1e-12)))
    ke, kh = xs[0].shape[1], xs[1].shape[1]
    nb = 1 if budget is None else budget + 1
    e = np.broadcast_to(xs[0][:, :, None], (steps, ke, kh))
    h = np.broadcast_to(xs[1][:, None, :], (steps, ke, kh))
    vals = values_at(lattice, surf, e, h)
    n = ke * kh
    r, term, ok, cost = rules(vals.reshape(-1, 4), np.repeat(slope, n), np.repeat(slip, n),
                              e.ravel(), h.ravel())
    # (a point whose node values were not computed, NaN, lies beyond the mechanism's reach
    # from the start: dp.surfaces(..., reachable=True))
    usable = (insides[0][:, :, None] & insides[1][:, None, :]
              & ~term.reshape(e.shape) & ok.reshape(e.shape) & ~np.isnan(vals[..., 0]))
    r = np.where(usable, r.reshape(e.shape), -np.inf)
    spend = (cost.reshape(e.shape) > 0) if budget is not None else np.zeros(e.shape, bool)

    def price(j: int, t: int, d: np.ndarray) -> np.ndarray:
        plus, minus, rate = prices[j]
        cost = plus[t] * np.maximum(d, 0.0) + minus[t] * np.maximum(-d, 0.0)
        return np.where(np.abs(d) <= rate, cost, np.inf)

    def with_step(t: int, after: np.ndarray) -> np.ndarray:
        """r_t + ``after`` (ke, kh, nb: per cost spent after step t) at the cost spent
        before step t (−inf beyond the budget)."""
        shifted = np.full(after.shape, -np.inf)
        shifted[..., :-1] = after[..., 1:]
        return r[t][..., None] + np.where(spend[t][..., None], shifted, after)

    if coef is None:
        value, step_to = _free_backward(xs, rates, r.shape, nb, with_step)
    else:
        value, step_to = _pairwise_backward(xs, price, r.shape, nb, with_step)
    first = (value[..., 0] - price(0, 0, xs[0][0] - start[0])[:, None]
             - price(1, 0, xs[1][0] - start[1])[None, :])
    oe, oh = np.unravel_index(int(np.argmax(first)), first.shape)
    if not np.isfinite(first[oe, oh]):
        return path
    out = path.copy()
    b = 0
    for t in range(steps):
        out[t] = xs[0][t, oe], xs[1][t, oh]
        b += int(spend[t, oe, oh])
        if t < steps - 1:
            oe, oh = step_to(t, oe, oh, b)
    return out


def _pairwise_backward(xs: list[np.ndarray], price, shape: tuple[int, int, int], nb: int,
                       with_step):
    """:func:`_band_dp`'s backward pass over every pair of points (priced moves): the
    first step's values (ke, kh, nb) and ``step_to(t, oe, oh, b)``, the best point at
    t + 1 from (oe, oh) at t with b cost steps spent."""
    steps, ke, kh = shape
    arg_h = np.zeros((steps, ke, kh, nb), dtype=np.intp)
    arg_e = np.zeros((steps, ke, kh, nb), dtype=np.intp)
    value = with_step(steps - 1, np.zeros((ke, kh, nb)))
    layers = np.arange(nb)[None, :]
    for t in range(steps - 2, -1, -1):
        # from (oe, oh) at t to (oe', oh') at t + 1: first over oh', then over oe'
        ph = price(1, t + 1, xs[1][t + 1][None, :] - xs[1][t][:, None])  # (oh, oh')
        m = value[:, None, :, :] - ph[None, :, :, None]  # (oe', oh, oh', b)
        ah = np.argmax(m, axis=2)  # (oe', oh, b)
        m = np.take_along_axis(m, ah[:, :, None, :], axis=2)[:, :, 0, :]  # (oe', oh, b)
        pe = price(0, t + 1, xs[0][t + 1][None, :] - xs[0][t][:, None])  # (oe, oe')
        m2 = m[None] - pe[:, :, None, None]  # (oe, oe', oh, b)
        ae = np.argmax(m2, axis=1)  # (oe, oh, b)
        best = np.take_along_axis(m2, ae[:, None, :, :], axis=1)[:, 0]
        arg_e[t] = ae
        arg_h[t] = ah[ae, np.arange(kh)[None, :, None], layers[None]]
        value = with_step(t, best)

    def step_to(t: int, oe: int, oh: int, b: int) -> tuple[int, int]:
        return int(arg_e[t, oe, oh, b]), int(arg_h[t, oe, oh, b])

    return value, step_to


def _free_backward(xs: list[np.ndarray], rates: tuple[float, float],
                   shape: tuple[int, int, int], nb: int, with_step):
    """:func:`_pairwise_backward` where moves are free within the rate: the best next
    value of each point is a maximum over the window of points within one rate on each
    axis (:func:`reach_windows`, :func:`window_max`); ``step_to`` reads the best point
    from the values kept per step (the first in row order, as ``np.argmax`` over the
    pairs finds it)."""
    steps, ke, kh = shape
    (lo_e, hi_e), (lo_h, hi_h) = (reach_windows(xs[j][:-1], xs[j][1:], rates[j]) for j in (0, 1))
    value = with_step(steps - 1, np.zeros((ke, kh, nb)))
    values = np.empty((steps,) + value.shape)
    values[-1] = value
    for t in range(steps - 2, -1, -1):
        m = window_max(value.transpose(1, 0, 2), lo_h[t], hi_h[t])  # (oh, oe', b)
        value = with_step(t, window_max(m.transpose(1, 0, 2), lo_e[t], hi_e[t]))
        values[t] = value

    def step_to(t: int, oe: int, oh: int, b: int) -> tuple[int, int]:
        e0, h0 = lo_e[t, oe], lo_h[t, oh]
        block = values[t + 1, e0:hi_e[t, oe] + 1, h0:hi_h[t, oh] + 1, b]
        j = np.unravel_index(int(np.argmax(block)), block.shape)
        return e0 + int(j[0]), h0 + int(j[1])

    return value, step_to


def reach_windows(x: np.ndarray, x_next: np.ndarray, rate: float
                  ) -> tuple[np.ndarray, np.ndarray]:
    """For each point of ``x`` (..., k; sorted along the last axis), the first and last
    index of ``x_next`` (..., k', sorted) within one ``rate`` of it (|x' − x| <= rate
    (1 + 1e-12), as the band's move price judges it; the floating difference is monotone,
    so those points are consecutive): (lo, hi) of shape (..., k), hi < lo where there is
    none."""
    ok = np.abs(x_next[..., None, :] - x[..., :, None]) <= rate * (1 + 1e-12)
    lo = np.argmax(ok, axis=-1)
    hi = ok.shape[-1] - 1 - np.argmax(ok[..., ::-1], axis=-1)
    return lo, np.where(ok.any(axis=-1), hi, lo - 1)


def window_max(v: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """The maximum of ``v`` over the index windows [lo_s, hi_s] of its first axis, one
    per source s with both ends nondecreasing in s (as :func:`reach_windows` gives them;
    −inf over an empty window): shape (len(lo),) + v.shape[1:]. Where every window holds
    one index p, each is [lo_s, p] ∪ [p, hi_s], so a running maximum down from p and one
    up from p give them all in O(size); else the sources are split in two and each half
    searched so."""
    p, q = int(lo.max()), int(hi.min())
    if p <= q:
        down = np.maximum.accumulate(v[p::-1], axis=0)  # down[d]: max of v[p - d .. p]
        up = np.maximum.accumulate(v[p:], axis=0)  # up[d]: max of v[p .. p + d]
        return np.maximum(down[p - lo], up[hi - p])
    if lo.size == 1:  # an empty window
        return np.full((1,) + v.shape[1:], -np.inf)
    half = lo.size // 2
    return np.concatenate([window_max(v, lo[:half], hi[:half]),
                           window_max(v, lo[half:], hi[half:])])

def refine_path(setup: Any, lattice: Lattice, rules, slope: np.ndarray, slip: np.ndarray,
                surf: np.ndarray, coef: np.ndarray | None, start: np.ndarray, path: np.ndarray,
                budget: int | None = None, schedule: tuple[tuple[int, int], ...] = SCHEDULE
                ) -> np.ndarray | None:
    """``path`` ((T, 2), one episode) improved in the band around it, round by round
    (``schedule``: :data:`SCHEDULE` or :data:`FINE_SCHEDULE`, each around the last), or
    None where it ends before the time limit (it is kept as it is).
    ``rules(values, slope, slip, e, h)`` -> (reward, terminates, usable, cost) at points;
    ``coef``: (T, 4) the moves' price coefficients, None for free moves; ``budget``: the
    cost steps the path may spend (None: no limit)."""
    if np.isnan(path).any():
        return None
    out = path.copy()
    for subdivisions, band in schedule:
        out = _band_dp(setup, lattice, rules, slope, slip, surf, coef, start, out,
                       subdivisions, band, budget)
    return out
