"""The task's own optimum at the table's (slope, slip) nodes, and its interpolation rows.

``info["e_opt"]``, ``info["H_opt"]``, ``info["T_D_opt"]`` report the optimum of the task
being played, which is the table's own safety-box optimum unless the task says otherwise:

* the mechanism may leave the safety box without ending the episode (the wide task): the
  best of the safety-box optimum and the mechanism-box optimum less the penalty
  (:func:`task_optimum_nodes`);
* a front-load constraint W_f >= f W (the constrained task): the constrained optimum over
  the mechanism box (:class:`FrontLoadOptimiser`), with the unconstrained one beside it;
* a hinge penalty outside the safety box: the best of T_D − the hinge over the table's
  (e, H) nodes (:func:`hinge_optimum_nodes`).

:class:`TaskFlat` appends these values to a table's interpolation rows, so an env reads
them in the same interpolation as every other channel; :func:`task_optimum` evaluates
them between the nodes.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .build import ResponseTable, box_optimum, constrained_box_optimum
from .cache import source_hash
from .interpolation import bilinear

__all__ = ["FrontLoadOptimiser", "TaskFlat", "hinge_optimum_nodes", "hinge_penalty",
           "task_optimum", "task_optimum_nodes"]


@dataclass(frozen=True)
class FrontLoadOptimiser:
    """The table's optimiser for the constrained task: maximise T_D over the box subject
    to W_f >= ``front_load_fraction`` · W by
    :func:`slope_env.model.constrained.constrained_optimum` (the function
    ``constrained_optimum_grid`` applies on a grid; here at the table's flattened (slope,
    slip) nodes). Raises ``ValueError`` naming f where no admissible (e, H) exists."""

    front_load_fraction: float

    @property
    def cache_identity(self) -> str:
        from slope_env.model import constrained

        return (f"slope_env.model.constrained.constrained_optimum[f={self.front_load_fraction!r}]"
                f"@{source_hash(Path(constrained.__file__).resolve())}")

    def __call__(self, model: Any, slope, slip_ratio, eccentricity_bounds=None,
                 hook_height_bounds=None) -> Any:
        from slope_env.model.constrained import constrained_optimum

        opt = constrained_optimum(model, slope, slip_ratio, self.front_load_fraction,
                                  eccentricity_bounds, hook_height_bounds)
        if not np.all(opt.feasible):
            bad = np.flatnonzero(~np.asarray(opt.feasible).ravel())
            b = np.broadcast_to(slope, np.shape(opt.feasible)).ravel()[bad[0]]
            i = np.broadcast_to(slip_ratio, np.shape(opt.feasible)).ravel()[bad[0]]
            raise ValueError(f"front_load_fraction={self.front_load_fraction!r}: no (e, H) in "
                             f"e {eccentricity_bounds}, H {hook_height_bounds} cm has W_f >= "
                             f"f W at {len(bad)} (slope, slip) nodes of the table, e.g. "
                             f"slope {b:.4g} rad, slip {i:.4g}")
        return opt


def task_optimum_nodes(table: ResponseTable, model: Any, mechanism_box, penalty_n: float,
                       directory: Path | None) -> np.ndarray:
    """The optimum of the task's own objective at each (slope, slip) node, shape
    ``grid.shape[:2] + (4,)`` (the :data:`~.grid.OPTIMUM_CHANNELS`):
    J(e, H) = T_D − ``penalty_n`` · [(e, H) outside the safety box] [N] over the
    mechanism's range. The best point outside the box is the mechanism-box optimum when
    that lies outside (J is T_D − penalty there), so J* = max(T_s, T_m − penalty)."""
    safe = table.optimum_values
    wide = box_optimum(table, model, mechanism_box, directory)
    take_wide = (wide[..., 2] - penalty_n) > safe[..., 2]
    chosen = np.where(take_wide[..., None], wide, safe)
    objective = np.where(take_wide, wide[..., 2] - penalty_n, safe[..., 2])
    return np.concatenate([chosen, objective[..., None]], axis=-1)


def hinge_penalty(hinge: tuple[float, float], safety_box, eccentricity, hook_height):
    """The hinge penalty [N]: k_e · (distance of e outside the box's e range) + k_H ·
    (distance of H [cm] outside its H range), ``hinge`` = (k_e [N per unit e], k_H [N/cm])."""
    (elo, ehi), (hlo, hhi) = safety_box
    de = np.maximum(np.maximum(elo - eccentricity, eccentricity - ehi), 0.0)
    dh = np.maximum(np.maximum(hlo - hook_height, hook_height - hhi), 0.0)
    return hinge[0] * de + hinge[1] * dh


def hinge_optimum_nodes(table: ResponseTable, hinge: tuple[float, float], safety_box
                        ) -> np.ndarray:
    """The optimum of J(e, H) = T_D − :func:`hinge_penalty` over the table's (e, H) nodes
    (feasible ones) at each (slope, slip) node: ``grid.shape[:2] + (4,)`` (e_opt, H_opt,
    T_D_opt, objective_opt). Exact for the interpolated table at those nodes: the safety
    limits are table lines, so inside a table cell T_D is bilinear and the hinge linear,
    and J is largest at a corner."""
    from .grid import CH

    g = table.grid
    shape = g.shape
    td = table.flat[:, CH["tractive_effort"]].reshape(shape)
    ok = table.flat[:, CH["feasible"]].reshape(shape) > 0.5
    e, h = np.meshgrid(g.nodes(2), g.nodes(3), indexing="ij")
    j = np.where(ok, td - hinge_penalty(hinge, safety_box, e, h), -np.inf)
    flat = j.reshape(shape[:2] + (-1,))
    best = np.argmax(flat, axis=-1)
    k = np.unravel_index(best, shape[2:])
    i0, i1 = np.indices(shape[:2])
    return np.stack([e[k], h[k], td[i0, i1, k[0], k[1]],
                     np.take_along_axis(flat, best[..., None], axis=-1)[..., 0]], axis=-1)


@dataclass(frozen=True)
class TaskFlat:
    """``flat_of(table, model)``: the interpolation rows of a table for this task (the
    table's own, or with the task's own optimum); a class so that envs pickle."""

    own_optimum: bool
    mechanism_box: tuple[tuple[float, float], tuple[float, float]]
    penalty_n: float
    directory: Path | None
    #: f of W_f >= f W: the optimum is the constrained one over the mechanism box, the
    #: unconstrained one appended (:data:`~.grid.UNCONSTRAINED_CHANNELS`).
    front_load_fraction: float | None = None
    #: (N per unit e, N per cm) of a hinge penalty outside ``safety_box``, or ``None``.
    hinge: tuple[float, float] | None = None
    safety_box: tuple[tuple[float, float], tuple[float, float]] | None = None

    def values(self, table: ResponseTable, model: Any) -> np.ndarray:
        """The task's optimum channels at the table's (slope, slip) nodes: (e_opt, H_opt,
        T_D_opt, objective_opt), with a front-load constraint the constrained optimum
        followed by the unconstrained one's (e, H, T_D)."""
        f = self.front_load_fraction
        if f is not None:
            weight = float(model.vehicle.weight)
            con = constrained_box_optimum(table, model, self.mechanism_box,
                                          FrontLoadOptimiser(f), f * weight, self.directory)
            unc = box_optimum(table, model, self.mechanism_box, self.directory)
            return np.concatenate([con, con[..., 2:3], unc], axis=-1)
        if self.hinge is not None:
            return hinge_optimum_nodes(table, self.hinge, self.safety_box)
        if self.own_optimum:
            return task_optimum_nodes(table, model, self.mechanism_box, self.penalty_n,
                                      self.directory)
        opt = table.optimum_values
        return np.concatenate([opt, opt[..., 2:3]], axis=-1)

    def __call__(self, table: ResponseTable, model: Any) -> np.ndarray:
        if self.front_load_fraction is None and not self.own_optimum and self.hinge is None:
            return table.flat
        return table.flat_with(self.values(table, model))


def task_optimum(table: ResponseTable, node_values: np.ndarray | None, slope, slip_ratio):
    """(e_opt [-], H_opt [cm], T_D_opt [N]) of the task's own objective at (slope [rad],
    slip ratio [-]) (arrays, broadcast), bilinear between the table's (slope, slip) nodes
    like ``table.optimum`` (the safety box's, used when ``node_values`` is ``None``).
    ``node_values``: the task's (e, H, T_D) at the nodes, shape ``grid.shape[:2] + (3,)``."""
    if node_values is None:
        return table.optimum(slope, slip_ratio)
    s, i = np.broadcast_arrays(np.asarray(slope, dtype=np.float64),
                               np.asarray(slip_ratio, dtype=np.float64))
    v = bilinear(table.slopes, table.slip_ratios, node_values, s, i)
    return v[..., 0], v[..., 1], v[..., 2]
