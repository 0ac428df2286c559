"""The optimum under a front-axle-load constraint W_f >= f W (the constrained task).

The paper's safety box (|e| <= 1/6, 0 <= H <= 35 cm, §3, §4 of [1]_) stands in for a
physical limit the model already has: the front axle load W_f of eqs (6), (7). W_f -> 0 is
the backward tip-over of a rear-drive vehicle, and ballasting practice keeps about 20–25 %
of a tractor's weight on its front axle at work, to steer. This module maximises the
effective tractive effort T_D (eq 5) over the *wide* mechanism box of Table 2
(e in [-0.3, 0.3], H in [0, 60] cm) subject to W_f >= f W, for arrays of (slope, slip):

* :func:`constrained_optimum` — the constrained optimum at (broadcast) slope and slip, the
  unconstrained optimum over the same box beside it, whether the constraint binds, and a
  measure of the ridge (below). Every result carries its feasibility and residuals.
* :func:`constrained_optimum_grid` — the same on a (slope, slip) grid, for tables.
* :func:`front_load_cost` — the per-step cost rule ``W_f < f W - tolerance``.
* ``slope_env.model.constrained_survey.measure_fractions`` — the numbers that choose the
  default f (``python -m slope_env.model.constrained_survey``).

The ridge, and why it is exact
------------------------------
e and H enter the model only through the moment balance eq (7), which fixes the axle
loads; the wheels (eqs 8–18) see only their axle load and the slip, and T_D (eqs 3–5)
follows from the wheels and W_f tan β. So at a given (β, i_rd), T_D depends on (e, H)
*only through W_f*: T_D = G(W_f; β, i_rd). In this model G falls as W_f rises (load moved
to the driven axle raises its thrust more than its compaction), so wherever the box
reaches below f W the constraint binds, T_D_opt = G(f W), and the optimal set is the
whole curve W_f(e, H) = f W across the box (eq 7 is linear in e and H at fixed loads:
a straight line, of slope de/dH = -T_D / (W D cos β) roughly). Along it T_D is constant
to the solver's tolerance (measured spread ~1e-4 N), so e_opt and H_opt are not merely
ill-conditioned but undetermined; T_D_opt is well defined. This module returns one point
of that set by a stated rule — the *lowest hook* (smallest H; then the largest T_D),
because ∂W_f/∂T_D = -H / D in eq (7): at the lowest hitch the front load, and so the
margin to the constraint, is least sensitive to fluctuations of the drawbar pull (the
tractor-safety rule "hitch low, never above the axle") — and reports the extent of the
set (``ridge_*``) so that an acceptance test judges by T_D gap there.

Algorithm (vectorised over all points at once)
----------------------------------------------
1. A coarse grid over (e, H) (default 7 × 4) solved for all points in one batch.
2. The unconstrained optimum: the best feasible node, refined along H, e, H within the
   neighbouring cells (a five-point probe, then Chandrupatla's bracketing minimiser
   :func:`scipy.optimize.elementwise.find_minimum` where the probe brackets a maximum;
   the box edges are candidates).
3. The constraint boundary: along each H node, the e where W_f = f W, bracketed by the
   grid (W_f falls with e) and found by Chandrupatla's method,
   :func:`scipy.optimize.elementwise.find_root` (batched); along the two e edges, the
   H where W_f = f W the same way; each root is placed at W_f = (f + 1e-9) W, so
   W_f >= f W holds at the returned point above the solver's noise.
4. Candidates: the boundary points, the best feasible grid node satisfying the
   constraint, and the unconstrained optimum if it satisfies it. T_D_opt is the largest;
   among candidates within ``tie_tolerance`` of it, the lowest hook. (Should an interior
   node beat the boundary — a local maximum inside the constraint — it is refined by the
   same line searches with the constraint enforced.)

References
----------
.. [1] Muro T., Shigematsu T. "Optimum design of a wheeled vehicle with rear-wheel drive
   for a weak sandy slope." (Tables 1, 2; eqs 3–7.) See
   ``shared/reference/muro-shigematsu-paper.md``.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from scipy.optimize import elementwise

from .state import InfeasibleStateError
from .vehicle import TractionModel

__all__ = [
    "DEFAULT_FRONT_LOAD_FRACTION",
    "DEFAULT_COST_TOLERANCE",
    "PAPER_DESIGN",
    "ConstrainedOptimum",
    "constrained_optimum",
    "constrained_optimum_grid",
    "front_load_cost",
]

#: Default f of W_f >= f W (docs/constrained.md: the constraint binds over the whole
#: slope × slip map, the paper's design satisfies it everywhere with a margin, and it is
#: the low end of ballasting practice, 20–25 % of the weight on the front axle).
DEFAULT_FRONT_LOAD_FRACTION = 0.2

#: Default tolerance of :func:`front_load_cost`, as a fraction of W (11.8 N): above the
#: float32 resolution of the mechanism (~1e-7 N of W_f) and the env table's interpolation
#: error (~0.1 % W), so an agent sitting on the optimum (W_f = f W) incurs no cost.
DEFAULT_COST_TOLERANCE = 0.002

#: The paper's design (e, H [cm]) (§6 of [1]).
PAPER_DESIGN = (1.0 / 6.0, 35.0)

_ROOT_TOL = {"xatol": 1e-12, "xrtol": 0.0, "fatol": 1e-11, "frtol": 0.0}
# the boundary points are placed at W_f = (f + _MARGIN) W
_MARGIN = 1e-9


class ConstrainedOptimum(NamedTuple):
    """The optimum under W_f >= f W and the unconstrained one beside it (arrays of the
    broadcast (slope, slip) shape).

    Attributes
    ----------
    eccentricity, hook_height : ndarray
        e_opt [-], H_opt [cm]: the lowest-hook point of the optimal set (module docstring).
    tractive_effort : ndarray
        T_D_opt [N], solved at (e_opt, H_opt).
    front_load : ndarray
        W_f [N] at the optimum (>= f W).
    front_load_margin : ndarray
        W_f / W - f [-] at the optimum: >= 0, ~0 where the constraint binds.
    residual : ndarray
        The model's largest relative residual at the optimum (``VehicleState.residual``).
    binding : ndarray of bool
        True where the unconstrained optimum violates the constraint, so the constrained
        one lies on W_f = f W.
    feasible : ndarray of bool
        False where no (e, H) in the box has a steady state satisfying the constraint
        (then the float fields of the constrained optimum are NaN).
    ridge_eccentricity_min, ridge_eccentricity_max : ndarray
        Extent in e [-] of the near-optimal set: the constraint boundary points in the box
        whose T_D is within ``ridge_tolerance`` of T_D_opt (the optimum alone where the
        constraint does not bind).
    ridge_hook_height_min, ridge_hook_height_max : ndarray
        Its extent in H [cm].
    ridge_width : ndarray
        Half-width in e [-] of the near-optimal band across the boundary at H_opt:
        ``ridge_tolerance / |∂T_D/∂e|`` (one-sided finite difference into the feasible
        side).
    ridge_spread : ndarray
        max − min of T_D [N] over the boundary points in the box: how flat the ridge is
        (~1e-4 N in this model: exactly flat up to the solver tolerance).
    unconstrained_eccentricity, unconstrained_hook_height, unconstrained_tractive_effort, \
unconstrained_front_load : ndarray
        The optimum over the same box without the constraint (-, cm, N, N).
    unconstrained_feasible : ndarray of bool
        False where no (e, H) of the box has a steady state (NaN fields then).
    """

    eccentricity: np.ndarray
    hook_height: np.ndarray
    tractive_effort: np.ndarray
    front_load: np.ndarray
    front_load_margin: np.ndarray
    residual: np.ndarray
    binding: np.ndarray
    feasible: np.ndarray
    ridge_eccentricity_min: np.ndarray
    ridge_eccentricity_max: np.ndarray
    ridge_hook_height_min: np.ndarray
    ridge_hook_height_max: np.ndarray
    ridge_width: np.ndarray
    ridge_spread: np.ndarray
    unconstrained_eccentricity: np.ndarray
    unconstrained_hook_height: np.ndarray
    unconstrained_tractive_effort: np.ndarray
    unconstrained_front_load: np.ndarray
    unconstrained_feasible: np.ndarray


def front_load_cost(front_load, weight, front_load_fraction=DEFAULT_FRONT_LOAD_FRACTION,
                    tolerance=DEFAULT_COST_TOLERANCE):
    """Per-step cost of the constrained task: 1 where W_f < f W − tolerance·W, else 0.

    Parameters
    ----------
    front_load : numeric
        W_f, front axle load (eqs 6, 7). [N] NaN (no steady state) costs 1.
    weight : float
        W, vehicle weight. [N]
    front_load_fraction : float
        f. [-]
    tolerance : float
        Slack as a fraction of W (default 0.002: 11.8 N). [-]

    Returns
    -------
    cost : ndarray of float
        0.0 or 1.0, as ``info["cost"]`` of Safety-Gymnasium.
    """
    wf = np.asarray(front_load, float)
    ok = wf >= (front_load_fraction - tolerance) * weight  # NaN compares False: cost 1
    return np.where(ok, 0.0, 1.0)


def _solve(model, b, e, h, s):
    return model.solve(b, e, h, s, on_infeasible="flag")


def _line_max(f, x0, f0, lo, hi, xtol):
    """Maximise f per row on [lo, hi] near the grid-best x0 (vectorised).

    A probe at the midpoints of the two half-cells gives five points; where the best of
    them is inside, its neighbours bracket a maximum and Chandrupatla's method
    (:func:`scipy.optimize.elementwise.find_minimum` on −f) refines it; where it is an end
    (a box edge: T_D monotone there, the usual case), that end is the answer. The five
    points stay candidates, so the result is never worse than x0. -inf marks infeasible;
    where the maximum is the edge of the model's steady states (the unconstrained optimum
    at light front loads) the bracket shrinks about linearly, hence ``maxiter=12``
    (a 10 cm bracket to ~0.02 cm, well under 0.1 N of T_D).
    """
    pts = np.stack([lo, 0.5 * (lo + x0), x0, 0.5 * (x0 + hi), hi])
    vals = np.stack([f(lo), f(pts[1]), f0, f(pts[3]), f(hi)])
    j = np.argmax(vals, axis=0)
    rows = np.arange(x0.size)
    x_best, f_best = pts[j, rows], vals[j, rows]
    inner = (j > 0) & (j < 4)
    xl, xm, xr = pts[np.maximum(j - 1, 0), rows], x_best, pts[np.minimum(j + 1, 4), rows]
    inner &= (xl < xm) & (xm < xr) & np.isfinite(f_best)
    inner &= (vals[np.maximum(j - 1, 0), rows] < f_best) | (vals[np.minimum(j + 1, 4), rows]
                                                          < f_best)
    if np.any(inner):
        r = np.flatnonzero(inner)

        def neg(x, r_idx):
            y = np.full(np.shape(x), 1e30)
            y_all = f(x, r_idx.astype(int))
            return np.where(np.isfinite(y_all), -y_all, y)

        res = elementwise.find_minimum(neg, (xl[r], xm[r], xr[r]), args=(r.astype(float),),
                                       tolerances={"xatol": xtol, "xrtol": 0.0},
                                       maxiter=12)
        better = np.isfinite(res.f_x) & (-res.f_x > f_best[r])
        x_best[r] = np.where(better, res.x, x_best[r])
        f_best[r] = np.where(better, -res.f_x, f_best[r])
    return x_best, f_best


def _refine(model, b, s, e0, h0, f0, e_nodes, h_nodes, limit, xtol_e, xtol_h):
    """Coordinate-wise refinement (H, e, H) of the grid-best (e0, h0) within the
    neighbouring grid cells (:func:`_line_max`); ``limit`` (W_f lower bound [N] per row, or
    -inf) is enforced by scoring T_D = -inf below it."""
    de = e_nodes[1] - e_nodes[0]
    dh = h_nodes[1] - h_nodes[0]
    e_best, h_best, f_best = e0.copy(), h0.copy(), f0.copy()

    for axis in ("h", "e", "h"):
        def f(x, idx=None, axis=axis, e_best=e_best, h_best=h_best):
            idx = slice(None) if idx is None else idx
            e, h = (e_best[idx], x) if axis == "h" else (x, h_best[idx])
            st = _solve(model, b[idx], e, h, s[idx])
            ok = st.feasible & (st.front_load >= limit[idx])
            return np.where(ok, st.tractive_effort, -np.inf)

        if axis == "h":
            lo = np.maximum(h_best - dh, h_nodes[0])
            hi = np.minimum(h_best + dh, h_nodes[-1])
            h_best, f_best = _line_max(f, h_best, f_best, lo, hi, xtol_h)
        else:
            lo = np.maximum(e_best - de, e_nodes[0])
            hi = np.minimum(e_best + de, e_nodes[-1])
            e_best, f_best = _line_max(f, e_best, f_best, lo, hi, xtol_e)
    return e_best, h_best, f_best


def _boundary_roots(model, b, s, nodes, other, c_grid, ok_grid, target, along):
    """Points of W_f = target on lines of the (e, H) box, by batched bracketing root finds.

    ``along="e"``: for each H in ``other`` (columns of ``c_grid``), the e in ``nodes``'
    range where W_f = target; ``along="h"``: for each e in ``other``, the H. ``c_grid``
    (points, len(nodes), len(other)) holds W_f − target on the grid nodes (NaN where
    infeasible). Brackets are the first sign change between consecutive feasible nodes.
    Returns (x, found) of shape (points, len(other)); x is placed a hair (1e-9 W) on the
    side W_f >= target, so the constraint holds there.
    """
    n, m = b.size, len(other)
    c = np.moveaxis(c_grid, 1, 2)                     # (points, other, nodes)
    okg = np.moveaxis(ok_grid, 1, 2)
    pair_ok = okg[..., :-1] & okg[..., 1:]
    change = pair_ok & (np.sign(c[..., :-1]) != np.sign(c[..., 1:]))
    has = np.any(change, axis=-1)
    k = np.argmax(change, axis=-1)
    x = np.full((n, m), np.nan)
    rows, cols = np.nonzero(has)
    if rows.size == 0:
        return x, has
    kk = k[rows, cols]
    lo, hi = nodes[kk], nodes[kk + 1]
    c_lo, c_hi = c[rows, cols, kk], c[rows, cols, kk + 1]
    # an exact node on the boundary is its own root
    exact_lo, exact_hi = c_lo == 0.0, c_hi == 0.0
    bb, ss, oo, tt = b[rows], s[rows], np.asarray(other, float)[cols], target[rows]

    def fun(xv, bb, ss, oo, tt):
        if along == "e":
            st = model.solve(bb, xv, oo, ss, on_infeasible="flag")
        else:
            st = model.solve(bb, oo, xv, ss, on_infeasible="flag")
        return (st.front_load - tt) / model.vehicle.weight

    res = elementwise.find_root(fun, (lo, hi), args=(bb, ss, oo, tt), tolerances=_ROOT_TOL)
    # Chandrupatla stops when |W_f − target| <= fatol; a root a hair on the wrong side is
    # moved by the secant slope of its cell to W_f = target + _MARGIN·W (a few µN), so the
    # constraint holds exactly at the returned point, above the solver's noise
    cell_slope = (c_hi - c_lo) / (hi - lo) / model.vehicle.weight
    fx = res.f_x
    root = np.where(fx < _MARGIN, res.x - (fx - _MARGIN) / cell_slope, res.x)
    root = np.minimum(np.maximum(root, lo), hi)
    good = res.success
    root = np.where(exact_lo, lo, np.where(exact_hi, hi, root))
    good |= exact_lo | exact_hi
    x[rows, cols] = np.where(good, root, np.nan)
    found = np.zeros((n, m), dtype=bool)
    found[rows, cols] = good
    return x, found


def constrained_optimum(model: TractionModel, slope, slip_ratio,
                        front_load_fraction=DEFAULT_FRONT_LOAD_FRACTION,
                        eccentricity_bounds=None, hook_height_bounds=None, *,
                        grid=(7, 4), ridge_tolerance=0.001, tie_tolerance=1e-5,
                        on_infeasible="flag") -> ConstrainedOptimum:
    """Maximise T_D(β, i_rd; e, H) over the mechanism box subject to W_f >= f W.

    Parameters
    ----------
    model : TractionModel
        The traction model (eqs 1–18 of [1]_).
    slope : numeric
        β, terrain slope. [rad]
    slip_ratio : numeric
        i_rd, rear slip ratio, in (0, 1); broadcast against ``slope``. [-]
    front_load_fraction : numeric
        f of the constraint W_f >= f W; broadcast against slope and slip. [-]
    eccentricity_bounds : (float, float), optional
        Range of e. [-] Default: the vehicle's mechanism range (Table 2: ±0.3).
    hook_height_bounds : (float, float), optional
        Range of H. [cm] Default: the vehicle's mechanism range (Table 2: 0–60 cm).
    grid : (int, int)
        Nodes in e and H of the coarse grid (>= 2 each).
    ridge_tolerance : float
        T_D tolerance defining the near-optimal set (``ridge_*``), as a fraction of W
        (default 0.001: 0.1 % W = 5.88 N). [-]
    tie_tolerance : float
        Candidates within this fraction of W of the best T_D count as equal; among them the
        lowest hook is returned (default 1e-5 W = 0.06 N, above the ridge's solver noise). [-]
    on_infeasible : {"flag", "raise"}
        Where no admissible (e, H) exists: ``"flag"`` returns ``feasible=False`` with NaN
        fields; ``"raise"`` raises :class:`~slope_env.model.InfeasibleStateError`.

    Returns
    -------
    ConstrainedOptimum
        Arrays of the broadcast shape of (slope, slip_ratio, front_load_fraction).

    Examples
    --------
    >>> from slope_env.model import TractionModel
    >>> opt = constrained_optimum(TractionModel(), 0.0, 0.08)
    >>> round(float(opt.tractive_effort)), bool(opt.binding), float(opt.hook_height)
    (444, True, 0.0)
    """
    if on_infeasible not in ("flag", "raise"):
        raise ValueError(f"on_infeasible={on_infeasible!r}: must be 'flag' or 'raise'")
    v = model.vehicle
    W = v.weight
    eb = tuple(v.eccentricity_range if eccentricity_bounds is None else eccentricity_bounds)
    hb = tuple(v.hook_height_range if hook_height_bounds is None else hook_height_bounds)
    if not (eb[0] <= eb[1] and hb[0] <= hb[1]):
        raise ValueError(f"bounds must be (low, high): got {eb!r}, {hb!r}")
    n_e, n_h = grid
    if n_e < 2 or n_h < 2:
        raise ValueError(f"grid={grid!r}: needs at least 2 nodes per axis")
    b, s, fr = np.broadcast_arrays(*(np.asarray(x, float) for x in
                                     (slope, slip_ratio, front_load_fraction)))
    shape = b.shape
    b, s, fr = b.ravel(), s.ravel(), fr.ravel()
    n = b.size
    rows = np.arange(n)
    limit = fr * W
    e_nodes = np.linspace(eb[0], eb[1], n_e)
    h_nodes = np.linspace(hb[0], hb[1], n_h)
    xtol_e = 1e-5 * max(eb[1] - eb[0], 1e-3)
    xtol_h = 1e-4 * max(hb[1] - hb[0], 1e-1)

    # 1. coarse grid, all points at once: (n, n_e, n_h)
    st = _solve(model, b[:, None, None], e_nodes[None, :, None], h_nodes[None, None, :],
                s[:, None, None])
    okg = st.feasible
    td = np.where(okg, st.tractive_effort, -np.inf).reshape(n, -1)
    wf = st.front_load
    eg, hg = (a.ravel() for a in np.meshgrid(e_nodes, h_nodes, indexing="ij"))

    # 2. unconstrained optimum
    k = np.argmax(td, axis=1)
    unc_feasible = np.isfinite(td[rows, k])
    ue, uh, ut = eg[k], hg[k], td[rows, k]
    if np.any(unc_feasible):
        r = np.flatnonzero(unc_feasible)
        ue[r], uh[r], ut[r] = _refine(model, b[r], s[r], ue[r], uh[r], ut[r], e_nodes,
                                      h_nodes, np.full(r.size, -np.inf), xtol_e, xtol_h)
    ust = _solve(model, b, ue, uh, s)
    uwf = ust.front_load

    # 3. the constraint boundary W_f = f W
    c_grid = np.where(okg, wf - limit[:, None, None], np.nan)
    e_root, e_found = _boundary_roots(model, b, s, e_nodes, h_nodes, c_grid, okg, limit, "e")
    h_root, h_found = _boundary_roots(model, b, s, h_nodes, np.array([eb[0], eb[1]]),
                                      np.moveaxis(c_grid[:, [0, -1], :], 1, 2),
                                      np.moveaxis(okg[:, [0, -1], :], 1, 2), limit, "h")
    cand_e = np.concatenate([e_root, np.broadcast_to([eb[0], eb[1]], (n, 2))], axis=1)
    cand_h = np.concatenate([np.broadcast_to(h_nodes, (n, n_h)), h_root], axis=1)
    on_boundary = np.concatenate([e_found, h_found], axis=1)
    cand_e = np.where(on_boundary, cand_e, eb[0])
    cand_h = np.where(on_boundary, cand_h, hb[0])
    bst = _solve(model, b[:, None], cand_e, cand_h, s[:, None])
    on_boundary &= bst.feasible & (bst.front_load >= limit[:, None])
    btd = np.where(on_boundary, bst.tractive_effort, -np.inf)

    # 4. candidates: boundary points, the best admissible node, the unconstrained optimum
    node_ok = (okg & (wf >= limit[:, None, None])).reshape(n, -1)
    kn = np.argmax(np.where(node_ok, td, -np.inf), axis=1)
    ge, gh, gt = eg[kn], hg[kn], np.where(node_ok[rows, kn], td[rows, kn], -np.inf)
    unc_ok = unc_feasible & ust.feasible & (uwf >= limit)
    binding = unc_feasible & ~unc_ok
    # an interior local maximum beating the boundary: refine it under the constraint
    interior = binding & (gt > np.max(btd, axis=1) + tie_tolerance * W)
    if np.any(interior):
        r = np.flatnonzero(interior)
        ge[r], gh[r], gt[r] = _refine(model, b[r], s[r], ge[r], gh[r], gt[r], e_nodes,
                                      h_nodes, limit[r], xtol_e, xtol_h)
    all_e = np.column_stack([cand_e, ge, ue])
    all_h = np.column_stack([cand_h, gh, uh])
    all_t = np.column_stack([btd, gt, np.where(unc_ok, ut, -np.inf)])
    best = np.max(all_t, axis=1)
    tied = all_t >= (best - tie_tolerance * W)[:, None]
    j = np.argmin(np.where(tied, all_h, np.inf), axis=1)   # the lowest hook among the ties
    feasible = np.isfinite(best)
    oe = np.where(feasible, all_e[rows, j], eb[0])
    oh = np.where(feasible, all_h[rows, j], hb[0])
    ost = _solve(model, b, oe, oh, s)
    feasible &= ost.feasible & (ost.front_load >= limit)

    # ridge: the boundary points within ridge_tolerance of T_D_opt, and the band across
    t_opt = ost.tractive_effort
    near = on_boundary & (btd >= (t_opt - ridge_tolerance * W)[:, None])
    any_near = np.any(near, axis=1)
    r_emin = np.where(any_near, np.min(np.where(near, cand_e, np.inf), axis=1), oe)
    r_emax = np.where(any_near, np.max(np.where(near, cand_e, -np.inf), axis=1), oe)
    r_hmin = np.where(any_near, np.min(np.where(near, cand_h, np.inf), axis=1), oh)
    r_hmax = np.where(any_near, np.max(np.where(near, cand_h, -np.inf), axis=1), oh)
    r_emin, r_emax = np.minimum(r_emin, oe), np.maximum(r_emax, oe)
    r_hmin, r_hmax = np.minimum(r_hmin, oh), np.maximum(r_hmax, oh)
    nb = np.sum(on_boundary, axis=1)
    spread = np.where(nb > 0, np.max(np.where(on_boundary, btd, -np.inf), axis=1)
                      - np.min(np.where(on_boundary, btd, np.inf), axis=1), 0.0)
    # ∂T_D/∂e into the admissible side (smaller e raises W_f)
    de = 1e-4 * (eb[1] - eb[0])
    e_in = np.where(oe - de >= eb[0], oe - de, oe + de)
    dst = _solve(model, b, e_in, oh, s)
    slope_e = np.abs(dst.tractive_effort - t_opt) / de
    with np.errstate(divide="ignore", invalid="ignore"):
        width = np.where(slope_e > 0, ridge_tolerance * W / slope_e, eb[1] - eb[0])
    width = np.where(np.isfinite(width), np.minimum(width, eb[1] - eb[0]), eb[1] - eb[0])

    if on_infeasible == "raise" and not np.all(feasible):
        bad = int(np.flatnonzero(~feasible)[0])
        raise InfeasibleStateError(
            f"no (e, H) in e {eb}, H {hb} cm has a steady state with W_f >= "
            f"{fr[bad]:.4g} W at slope={b[bad]:.6g} rad, slip_ratio={s[bad]:.6g}; "
            "use on_infeasible='flag' to get a mask instead")

    def out(a, mask=feasible):
        return np.where(mask, a, np.nan).reshape(shape)

    uf = unc_feasible & ust.feasible
    return ConstrainedOptimum(
        eccentricity=out(oe), hook_height=out(oh), tractive_effort=out(t_opt),
        front_load=out(ost.front_load), front_load_margin=out(ost.front_load / W - fr),
        residual=out(ost.residual), binding=(binding & feasible).reshape(shape),
        feasible=feasible.reshape(shape),
        ridge_eccentricity_min=out(r_emin), ridge_eccentricity_max=out(r_emax),
        ridge_hook_height_min=out(r_hmin), ridge_hook_height_max=out(r_hmax),
        ridge_width=out(width), ridge_spread=out(spread),
        unconstrained_eccentricity=out(ue, uf), unconstrained_hook_height=out(uh, uf),
        unconstrained_tractive_effort=out(ust.tractive_effort, uf),
        unconstrained_front_load=out(uwf, uf), unconstrained_feasible=uf.reshape(shape),
    )


def constrained_optimum_grid(model: TractionModel, slopes, slips,
                             front_load_fraction=DEFAULT_FRONT_LOAD_FRACTION,
                             **kwargs) -> ConstrainedOptimum:
    """:func:`constrained_optimum` on the grid ``slopes × slips`` (fields of shape
    (len(slopes), len(slips)), ``indexing="ij"``), for tables over the task's range.

    Parameters
    ----------
    slopes : array_like
        β values. [rad]
    slips : array_like
        i_rd values. [-]
    front_load_fraction : float
        f. [-]
    **kwargs
        Passed to :func:`constrained_optimum`.
    """
    b, s = np.meshgrid(np.asarray(slopes, float), np.asarray(slips, float), indexing="ij")
    return constrained_optimum(model, b, s, front_load_fraction, **kwargs)
