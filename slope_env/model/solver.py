"""A batched, bounded Newton iteration with a finite-difference Jacobian.

Solves many small independent systems r(x) = 0 at once (x of shape (N, m)), with the
unknowns kept inside a box and each step limited, so that every point either converges
(and says so) or is reported as not converged. Never returns a silent NaN.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

__all__ = ["batched_newton", "NewtonResult"]


class NewtonResult:
    """x (N, m), residual (N, m), converged (N,), iterations (int)."""

    __slots__ = ("x", "residual", "converged", "iterations")

    def __init__(self, x, residual, converged, iterations):
        self.x, self.residual, self.converged, self.iterations = (
            x, residual, converged, iterations)


def batched_newton(
    fun: Callable[[np.ndarray, np.ndarray], np.ndarray],
    x0: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    max_step: np.ndarray,
    fd_step: np.ndarray,
    tol: float = 1e-11,
    maxiter: int = 50,
    columns: Callable[[np.ndarray, np.ndarray, int, np.ndarray], np.ndarray] | None = None,
) -> NewtonResult:
    """Newton's method on N independent m-dimensional systems.

    Parameters
    ----------
    fun : callable
        ``fun(x, active) -> r``: residuals (n_active, m) at x (n_active, m) for the points
        ``active`` (an index array into the batch).
    x0, lower, upper : ndarray
        Start and box, shape (N, m) (lower/upper broadcast).
    max_step : ndarray
        Largest change per iteration of each unknown, shape (m,).
    fd_step : ndarray
        Forward-difference step of each unknown, shape (m,).
    columns : callable, optional
        ``columns(x, active, k, r) -> dr/dx_k`` to supply a Jacobian column more cheaply
        than a full re-evaluation (block-sparse systems); default: forward differences.
    """
    x = np.array(x0, dtype=float)
    n, m = x.shape
    lower = np.broadcast_to(lower, x.shape)
    upper = np.broadcast_to(upper, x.shape)
    x = np.clip(x, lower, upper)
    residual = np.full((n, m), np.inf)
    converged = np.zeros(n, dtype=bool)
    active = np.arange(n)
    stuck = np.zeros(n, dtype=int)
    jac_all = np.zeros((n, m, m))
    age = np.zeros(n, dtype=int)
    last_norm = np.full(n, np.inf)
    it = 0
    for it in range(1, maxiter + 1):  # noqa: B007
        xa = x[active]
        r = fun(xa, active)
        residual[active] = r
        done = np.all(np.abs(r) < tol, axis=1)
        converged[active[done]] = True
        keep = ~done & np.all(np.isfinite(r), axis=1)
        active, xa, r = active[keep], xa[keep], r[keep]
        if active.size == 0:
            break
        # chord-Newton: a point keeps its Jacobian while its residual falls fast
        norm = np.max(np.abs(r), axis=1)
        fresh = (it == 1) | (age[active] >= 4) | (norm > 0.2 * last_norm[active])
        if np.any(fresh):
            sub, xs, rs = active[fresh], xa[fresh], r[fresh]
            jac = np.empty((sub.size, m, m))
            for k in range(m):
                if columns is not None:
                    jac[:, :, k] = columns(xs, sub, k, rs)
                else:
                    xp = xs.copy()
                    h = fd_step[k] * np.where(xp[:, k] + fd_step[k] > upper[sub, k], -1.0, 1.0)
                    xp[:, k] += h
                    jac[:, :, k] = (fun(xp, sub) - rs) / h[:, None]
            jac_all[sub] = jac
            age[sub] = 0
        age[active] += 1
        last_norm[active] = norm
        jac = jac_all[active]
        try:
            step = np.linalg.solve(jac, -r[..., None])[..., 0]
        except np.linalg.LinAlgError:
            step = np.empty_like(r)
            for row in range(active.size):
                step[row] = np.linalg.lstsq(jac[row], -r[row], rcond=None)[0]
        step = np.where(np.isfinite(step), step, 0.0)
        scale = np.max(np.abs(step) / max_step, axis=1)
        step = step / np.maximum(scale, 1.0)[:, None]
        x_new = np.clip(xa + step, lower[active], upper[active])
        # a point the box keeps from moving (its root lies outside) is given up on
        # (or keeps pinned to a face: its root lies outside the box)
        moved = np.any(np.abs(x_new - xa) > 1e-13 * (1.0 + np.abs(xa)), axis=1)
        span = upper[active] - lower[active]
        pinned = np.any((x_new - lower[active] < 1e-9 * span)
                        | (upper[active] - x_new < 1e-9 * span), axis=1)
        stuck[active] = np.where(moved & ~pinned, 0, stuck[active] + 1)
        x[active] = x_new
        alive = stuck[active] < 4
        active = active[alive]
        if active.size == 0:
            break
    else:
        if active.size:
            r = fun(x[active], active)
            residual[active] = r
            converged[active[np.all(np.abs(r) < tol, axis=1)]] = True
    return NewtonResult(x, residual, converged, it)
