"""Randomised soil: a seeded, finite pool of Table-1 soils, each with its own table.

Why a pool: a response table takes seconds to build, so soils drawn afresh every
episode could not be tabulated. Instead the randomised-soil environment draws, per
episode, one member of a fixed pool of ``pool_size`` soils (the pool itself is a
deterministic function of ``pool_seed``, the same for everybody, so results are
comparable). Each member's table is built the first time an episode uses it and cached
on disk like any other table.

Spread (:data:`SOIL_SPREAD`): each listed Table-1 constant is multiplied by a factor
``1 + delta * (2u - 1)``, ``u ~ U(0, 1)``, i.e. uniform within +-delta; the same factor
is applied to the front-wheel and the rear-wheel column (they are the same sand measured
under two wheels). Constants not listed keep their Table-1 value (m_c stays 0).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from .table import CHANNELS, Interpolator, ResponseTable, TableGrid, get_table
from .table.cache import memo

__all__ = ["SOIL_SPREAD", "draw_soil_pool", "SoilPool"]

#: Relative half-width of the uniform spread of each varied constant.
SOIL_SPREAD: dict[str, float] = {
    "k_c": 0.20,  # cohesive modulus of the loading law
    "k_phi": 0.20,  # frictional modulus of the loading law
    "n": 0.05,  # sinkage exponent
    "m_f": 0.05,  # shear friction coefficient, eq (9)
    "a": 0.10,  # shear deformation modulus, eq (9)
    "c_0": 0.20,  # slip-sinkage coefficient
}


def draw_soil_pool(front: Any, rear: Any, pool_size: int, pool_seed: int,
                   spread: Mapping[str, float] | None = None) -> list[tuple[Any, Any]]:
    """``pool_size`` (front, rear) soil pairs drawn around ``front``, ``rear``."""
    spread = dict(SOIL_SPREAD if spread is None else spread)
    for name, delta in spread.items():
        if not hasattr(front, name):
            raise ValueError(f"soil_spread: unknown soil constant {name!r}")
        if not (0.0 <= float(delta) < 1.0):
            raise ValueError(f"soil_spread[{name!r}]={delta!r}: needs 0 <= delta < 1")
    if pool_size < 1:
        raise ValueError(f"soil_pool_size={pool_size!r}: needs >= 1")
    rng = np.random.default_rng(pool_seed)
    names = sorted(spread)
    u = rng.random((pool_size, len(names)))
    pool = []
    for row in u:
        factors = {nm: 1.0 + spread[nm] * (2.0 * x - 1.0) for nm, x in zip(names, row,
                                                                           strict=True)}
        f = dataclasses.replace(front, **{k: getattr(front, k) * v for k, v in factors.items()})
        r = dataclasses.replace(rear, **{k: getattr(rear, k) * v for k, v in factors.items()})
        pool.append((f, r))
    return pool


class SoilPool:
    """The pool's soils, their models and lazily built tables (shared in-process).

    ``flat`` stacks every member's table on one axis, so a vector env can interpolate
    all its copies, each on its own soil, in one call (``offset = k * n_nodes``).
    ``flat_of(table, model)`` gives the rows a member contributes (default: the table's
    own ``flat``; an env passes one with its task's optimum). A member's rows are zero
    until its table is built (``built[k]``): an env calls :meth:`ensure` with the soils of
    the copies it interpolates at every step, so a state put back from elsewhere (a
    checkpoint restored mid-episode) finds its soils' rows in place.
    """

    def __init__(self, soils: list[tuple[Any, Any]], model_factory: Callable[[Any, Any], Any],
                 grid: TableGrid, directory: Any = None,
                 flat_of: Callable[[ResponseTable, Any], np.ndarray] | None = None,
                 same_as: dict[int, int] | None = None) -> None:
        self.soils = soils
        self.directory = directory
        self.grid = grid
        self.models = [model_factory(f, r) for f, r in soils]
        self.tables: list[ResponseTable | None] = [None] * len(soils)
        self.built = np.zeros(len(soils), dtype=bool)
        self.flat_of = flat_of or _own_flat
        self.n_nodes = int(np.prod(grid.shape))
        self.flat = np.zeros((len(soils) * self.n_nodes, len(CHANNELS)))
        self.interpolator = Interpolator(grid, self.flat, same_as=same_as)

    def __len__(self) -> int:
        return len(self.soils)

    def table(self, k: int) -> ResponseTable:
        """Member ``k``'s table (built or loaded on first use)."""
        t = self.tables[k]
        if t is None:
            t = get_table(self.models[k], self.grid, self.directory)
            self.tables[k] = t
            rows = self.flat_of(t, self.models[k])
            self.flat[k * self.n_nodes:(k + 1) * self.n_nodes] = rows
            self.interpolator.refresh(k)
            self.built[k] = True
        return t

    def ensure(self, ks) -> None:
        """Build the tables of the members ``ks`` (an index or an array) not built yet."""
        ks = np.atleast_1d(ks)
        if self.built[ks].all():  # every step: one gather when nothing is missing
            return
        for k in set(int(v) for v in ks):
            self.table(k)


def _own_flat(table: ResponseTable, model: Any) -> np.ndarray:
    return table.flat


def get_pool(key: tuple, make: Callable[[], SoilPool]) -> SoilPool:
    """The pool for ``key`` (shared in the process, through the table cache's memo)."""
    return memo("pool", key, make)
