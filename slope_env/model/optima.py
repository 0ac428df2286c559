"""Tractive-effort curves and the optima of the paper (§3–§5).

Plain functions of a :class:`~slope_env.model.vehicle.TractionModel` and numpy arrays;
units N, cm, rad.

* :func:`tractive_effort_curve` — T_D(i_rd) at fixed (β, e, H) (Figs. 3, 5, 8).
* :func:`max_tractive_effort` — T_Dmax and the slip where it occurs (Figs. 6, 7, 9, 10).
* :func:`optimum_at_slip` — the (e, H) in a box maximising T_D at a given slope and
  slip (the optimum an RL controller is scored against).
* :func:`optimum_design` — (e_opt, H_opt) maximising T_Dmax over a box (§3, §4).
* :func:`max_slope` — β_max(e, H), the steepest slope with T_Dmax >= 0 (§5).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .vehicle import TractionModel

__all__ = [
    "Optimum",
    "PeakTraction",
    "tractive_effort_curve",
    "max_tractive_effort",
    "optimum_at_slip",
    "optimum_design",
    "max_slope",
    "GOLDEN",
]


GOLDEN = (np.sqrt(5.0) - 1.0) / 2.0

# slip grid for locating the peak of T_D(i) before the golden-section refinement
_SLIP_GRID = np.concatenate([np.linspace(0.02, 0.5, 25), np.linspace(0.55, 0.9, 8)])


class Optimum(NamedTuple):
    """An optimum operating point: eccentricity (-), hook_height (cm), tractive_effort (N)."""

    eccentricity: np.ndarray
    hook_height: np.ndarray
    tractive_effort: np.ndarray


class PeakTraction(NamedTuple):
    """T_Dmax (N) of a T_D(i) curve, the slip i_rd where it occurs, and the state there."""

    tractive_effort: np.ndarray
    slip_ratio: np.ndarray
    rear_thrust: np.ndarray
    front_skid: np.ndarray


def _td(model: TractionModel, slope, e, h, slip):
    st = model.solve(slope, e, h, slip, on_infeasible="flag")
    return np.where(st.feasible, st.tractive_effort, -np.inf), st


def tractive_effort_curve(model: TractionModel, slope, eccentricity, hook_height, slip_ratio):
    """T_D at each slip of ``slip_ratio`` (last axis) for each (β, e, H) (leading axes)."""
    b, e, h = (np.asarray(x, float)[..., None] for x in (slope, eccentricity, hook_height))
    return model.solve(b, e, h, np.asarray(slip_ratio, float), on_infeasible="flag")


def max_tractive_effort(model: TractionModel, slope, eccentricity, hook_height,
                        slip_bounds=(0.01, 0.9), xtol: float = 1e-5) -> PeakTraction:
    """T_Dmax over the rear slip ratio and the slip at which it occurs.

    A grid over ``slip_bounds`` brackets the peak; golden-section search refines it to
    ``xtol`` in slip. Vectorised over (broadcast) β, e, H. Points with no feasible slip
    give T_Dmax = -inf (never NaN).
    """
    b, e, h = np.broadcast_arrays(*(np.asarray(x, float) for x in
                                    (slope, eccentricity, hook_height)))
    shape = b.shape
    b, e, h = b.ravel(), e.ravel(), h.ravel()
    lo_s, hi_s = slip_bounds
    grid = _SLIP_GRID[(_SLIP_GRID > lo_s) & (_SLIP_GRID < hi_s)]
    grid = np.concatenate([[lo_s], grid, [hi_s]])
    td, _ = _td(model, b[:, None], e[:, None], h[:, None], grid[None, :])
    k = np.argmax(td, axis=1)
    lo = grid[np.maximum(k - 1, 0)]
    hi = grid[np.minimum(k + 1, grid.size - 1)]
    s_best, _ = _golden_max(lambda x: _td(model, b, e, h, x)[0], lo, hi, xtol)
    td_best, st = _td(model, b, e, h, s_best)
    # keep the better of the refined point and the best grid point (edge peaks)
    grid_best = td[np.arange(td.shape[0]), k]
    use_grid = grid_best > td_best
    if np.any(use_grid):
        s_best = np.where(use_grid, grid[k], s_best)
        td_best, st = _td(model, b, e, h, s_best)
    return PeakTraction(td_best.reshape(shape), s_best.reshape(shape),
                        st.rear_thrust.reshape(shape), st.front_skid.reshape(shape))


def _box_candidates(bounds_e, bounds_h, n_e: int, n_h: int):
    e = np.linspace(bounds_e[0], bounds_e[1], n_e)
    h = np.linspace(bounds_h[0], bounds_h[1], n_h)
    return np.meshgrid(e, h, indexing="ij")


def optimum_at_slip(model: TractionModel, slope, slip_ratio,
                    eccentricity_bounds=(-1.0 / 6.0, 1.0 / 6.0),
                    hook_height_bounds=(0.0, 35.0), grid=(9, 8), xtol: float = 1e-6) -> Optimum:
    """The (e, H) in the box maximising T_D at a given slope β and slip i_rd.

    A grid over the box locates the best cell; a coordinate-wise golden-section search
    (H, then e, then H again) refines it inside the neighbouring cells. Where the best
    point lies on the box boundary (the usual case: e = upper bound, H = an end of its
    range, since H enters eq (7) only through the moment H T_D) it is returned exactly.
    Vectorised over (broadcast) slope and slip. Infeasible (e, H) are never chosen.
    """
    b, s = np.broadcast_arrays(np.asarray(slope, float), np.asarray(slip_ratio, float))
    shape = b.shape
    b, s = b.ravel(), s.ravel()
    eg, hg = _box_candidates(eccentricity_bounds, hook_height_bounds, *grid)
    eg, hg = eg.ravel(), hg.ravel()
    td, _ = _td(model, b[:, None], eg[None, :], hg[None, :], s[:, None])
    k = np.argmax(td, axis=1)
    e_best, h_best, f_best = eg[k], hg[k], td[np.arange(b.size), k]
    de = (eccentricity_bounds[1] - eccentricity_bounds[0]) / (grid[0] - 1)
    dh = (hook_height_bounds[1] - hook_height_bounds[0]) / (grid[1] - 1)
    for axis in ("h", "e", "h"):
        if axis == "h":
            lo = np.maximum(h_best - dh, hook_height_bounds[0])
            hi = np.minimum(h_best + dh, hook_height_bounds[1])
            def f(x, e_best=e_best):
                return _td(model, b, e_best, x, s)[0]
        else:
            lo = np.maximum(e_best - de, eccentricity_bounds[0])
            hi = np.minimum(e_best + de, eccentricity_bounds[1])
            def f(x, h_best=h_best):
                return _td(model, b, x, h_best, s)[0]
        x, fx = _golden_max(f, lo, hi, xtol * max(1.0, np.max(hi - lo)))
        # the box ends are candidates too (golden section never evaluates them)
        f_lo, f_hi = f(lo), f(hi)
        cand_x = np.stack([x, lo, hi, h_best if axis == "h" else e_best])
        cand_f = np.stack([fx, f_lo, f_hi, f_best])
        j = np.argmax(cand_f, axis=0)
        xb = cand_x[j, np.arange(b.size)]
        f_best = cand_f[j, np.arange(b.size)]
        if axis == "h":
            h_best = xb
        else:
            e_best = xb
    return Optimum(e_best.reshape(shape), h_best.reshape(shape), f_best.reshape(shape))


def _golden_max(f, lo, hi, xtol):
    lo, hi = np.array(lo, float), np.array(hi, float)
    x1 = hi - GOLDEN * (hi - lo)
    x2 = lo + GOLDEN * (hi - lo)
    f1, f2 = f(x1), f(x2)
    while np.max(hi - lo) > xtol:
        left = f1 >= f2
        hi = np.where(left, x2, hi)
        lo = np.where(left, lo, x1)
        keep_x, keep_f = np.where(left, x1, x2), np.where(left, f1, f2)
        xn = np.where(left, hi - GOLDEN * (hi - lo), lo + GOLDEN * (hi - lo))
        fn = f(xn)
        x1, f1 = np.where(left, xn, keep_x), np.where(left, fn, keep_f)
        x2, f2 = np.where(left, keep_x, xn), np.where(left, keep_f, fn)
    better = f1 >= f2
    return np.where(better, x1, x2), np.where(better, f1, f2)


def optimum_design(model: TractionModel, slope,
                   eccentricity_bounds=(-1.0 / 6.0, 1.0 / 6.0),
                   hook_height_bounds=(0.0, 35.0), grid=(7, 6),
                   xtol: float = 1e-4) -> Optimum:
    """(e_opt, H_opt) maximising T_Dmax over a box, at each slope (§3, §4).

    ``Optimum.tractive_effort`` is the largest T_Dmax. A grid over the box finds the best
    cell; golden-section searches along H, then e, then H refine it; the box edges are
    candidates, so a boundary optimum (the paper's e = 1/6, H = 35 cm) is exact.
    """
    b = np.asarray(slope, float)
    shape = b.shape
    b = b.ravel()
    eg, hg = _box_candidates(eccentricity_bounds, hook_height_bounds, *grid)
    eg, hg = eg.ravel(), hg.ravel()
    td = max_tractive_effort(model, b[:, None], eg[None, :], hg[None, :]).tractive_effort
    k = np.argmax(td, axis=1)
    e_best, h_best, f_best = eg[k], hg[k], td[np.arange(b.size), k]
    de = (eccentricity_bounds[1] - eccentricity_bounds[0]) / (grid[0] - 1)
    dh = (hook_height_bounds[1] - hook_height_bounds[0]) / (grid[1] - 1)
    for axis in ("h", "e", "h"):
        if axis == "h":
            lo = np.maximum(h_best - dh, hook_height_bounds[0])
            hi = np.minimum(h_best + dh, hook_height_bounds[1])
            def f(x, e_best=e_best):
                return max_tractive_effort(model, b, e_best, x).tractive_effort
        else:
            lo = np.maximum(e_best - de, eccentricity_bounds[0])
            hi = np.minimum(e_best + de, eccentricity_bounds[1])
            def f(x, h_best=h_best):
                return max_tractive_effort(model, b, x, h_best).tractive_effort
        x, fx = _golden_max(f, lo, hi, xtol * max(1.0, float(np.max(hi - lo))))
        cand_x = np.stack([x, lo, hi, h_best if axis == "h" else e_best])
        cand_f = np.stack([fx, f(lo), f(hi), f_best])
        j = np.argmax(cand_f, axis=0)
        xb = cand_x[j, np.arange(b.size)]
        f_best = cand_f[j, np.arange(b.size)]
        if axis == "h":
            h_best = xb
        else:
            e_best = xb
    return Optimum(e_best.reshape(shape), h_best.reshape(shape), f_best.reshape(shape))


def max_slope(model: TractionModel, eccentricity, hook_height, slope_bounds=(0.0, 0.45),
              xtol: float = 1e-5) -> np.ndarray:
    """β_max(e, H): the steepest slope with T_Dmax >= 0, rad (§5).

    T_Dmax falls with β (P9), so the root of T_Dmax(β) = 0 is bracketed in
    ``slope_bounds`` and found by the Illinois variant of regula falsi. Where T_Dmax < 0
    already at the lower bound the result is the lower bound; where T_Dmax > 0 at the
    upper bound, the upper bound (documented saturation, never NaN).
    """
    e, h = np.broadcast_arrays(np.asarray(eccentricity, float), np.asarray(hook_height, float))
    shape = e.shape
    e, h = e.ravel(), h.ravel()

    def f(beta):
        td = max_tractive_effort(model, beta, e, h, xtol=1e-4).tractive_effort
        return np.where(np.isfinite(td), td, -model.vehicle.weight)

    a = np.full(e.shape, float(slope_bounds[0]))
    c = np.full(e.shape, float(slope_bounds[1]))
    fa, fc = f(a), f(c)
    below, above = fa <= 0, fc >= 0
    side = np.zeros(e.shape, dtype=int)
    for _ in range(60):
        x = np.where(fa != fc, (a * fc - c * fa) / (fc - fa), 0.5 * (a + c))
        x = np.clip(x, np.minimum(a, c), np.maximum(a, c))
        fx = f(x)
        pos = fx > 0
        # Illinois: halve the retained end's value when the same end is kept twice
        fc = np.where(pos & (side == 1), fc / 2, fc)
        fa = np.where(~pos & (side == -1), fa / 2, fa)
        a, fa = np.where(pos, x, a), np.where(pos, fx, fa)
        c, fc = np.where(pos, c, x), np.where(pos, fc, fx)
        side = np.where(pos, 1, -1)
        if np.max(np.abs(c - a)) < xtol:
            break
    root = 0.5 * (a + c)
    root = np.where(below, slope_bounds[0], np.where(above, slope_bounds[1], root))
    return root.reshape(shape)
