"""Response table: the exact traction model tabulated over (slope, slip, e, H).

Stepping the exact solver costs milliseconds; an RL step has to cost microseconds.
:class:`ResponseTable` samples :meth:`TractionModel.solve` once on a regular 4-D grid
of (slope β [rad], slip ratio i_rd [-], eccentricity e [-], hook height H [cm]) and
interpolates multilinearly between the nodes. It also stores, for every (β, i_rd) node,
the model's optimum over the safety box (``model.optimum_at_slip``), interpolated
bilinearly.

Layout (why it is fast): every quantity sits on the last axis of one flattened
``(n_nodes, n_channels)`` array, so a lookup is one gather of the 16 corner rows of the
query's cell (precomputed corner offsets) and one weighted sum -- a handful of numpy
calls whatever the number of quantities. The optimum channels are stored broadcast
along e and H, so the same gather returns them (their weights along e, H sum to one).

Caching: tables are written to ``$SLOPE_ENV_CACHE`` (default ``~/.cache/slope_env``),
one ``.npz`` per (``model.cache_key`` + a hash of the model's source code, grid, table
format), written atomically
(temporary file + rename). A file that fails to load or does not match its key is
rebuilt with a :class:`TableCacheWarning`.
"""

from __future__ import annotations

import ast
import hashlib
import inspect
import json
import logging
import math
import os
import tempfile
import time
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

__all__ = [
    "MODEL_CHANNELS",
    "OPTIMUM_CHANNELS",
    "CHANNELS",
    "TableGrid",
    "ResponseTable",
    "Interpolator",
    "TableCacheWarning",
    "cache_dir",
    "get_table",
]

log = logging.getLogger("slope_env.envs.table")

#: Bump when the table layout or the build procedure changes (invalidates caches).
TABLE_FORMAT = 2

#: Quantities tabulated from ``model.solve`` (``VehicleState`` field names), in order.
#: ``feasible`` is 1.0 at a feasible node and 0.0 at an infeasible one.
MODEL_CHANNELS: tuple[str, ...] = (
    "tractive_effort",  # T_D [N]
    "front_load",  # W_f [N]
    "rear_load",  # W_r [N]
    "front_sinkage",  # s_f [cm]
    "rear_sinkage",  # s_r [cm]
    "front_skid",  # i_f0 [-]
    "inclination",  # theta_t [rad]
    "feasible",  # [-]
)
#: Optimum over the safety box at the node's (slope, slip): e_opt [-], H_opt [cm], T_D_opt [N].
OPTIMUM_CHANNELS: tuple[str, ...] = ("e_opt", "H_opt", "T_D_opt")
CHANNELS: tuple[str, ...] = MODEL_CHANNELS + OPTIMUM_CHANNELS
CH = {name: k for k, name in enumerate(CHANNELS)}


class TableCacheWarning(UserWarning):
    """A cached table file could not be used and is being rebuilt."""


def cache_dir() -> Path:
    """The table cache directory: ``$SLOPE_ENV_CACHE`` or ``~/.cache/slope_env``."""
    env = os.environ.get("SLOPE_ENV_CACHE")
    return Path(env).expanduser() if env else Path.home() / ".cache" / "slope_env"


#: Default size limit of the cache (``$SLOPE_ENV_CACHE_MAX_MB`` overrides it).
CACHE_MAX_MB = 1024.0


def cache_max_bytes() -> int:
    """The cache's size limit in bytes (``$SLOPE_ENV_CACHE_MAX_MB``, default 1024 MB)."""
    text = os.environ.get("SLOPE_ENV_CACHE_MAX_MB")
    try:
        mb = float(text) if text else CACHE_MAX_MB
    except ValueError:
        raise ValueError(f"SLOPE_ENV_CACHE_MAX_MB={text!r}: must be a number of megabytes"
                         ) from None
    return int(max(mb, 0.0) * 2**20)


def prune_cache(directory: Path | None = None, max_bytes: int | None = None,
                keep: Sequence[Path] = ()) -> list[Path]:
    """Delete the least recently used cache files until the cache fits ``max_bytes``.

    Every model change (parameters, options or the model's source) keys new tables, so
    old ones pile up; a load marks a file used (its mtime). Files in ``keep`` are never
    deleted. Returns the deleted paths. Only ``response-*.npz`` / ``optimum-*.npz`` files
    are considered: a cache is rebuilt on demand, nothing else in the folder is touched.
    """
    directory = Path(directory) if directory is not None else cache_dir()
    max_bytes = cache_max_bytes() if max_bytes is None else int(max_bytes)
    keep_set = {Path(k).resolve() for k in keep}
    files = []
    for pattern in ("response-*.npz", "optimum-*.npz"):
        for path in directory.glob(pattern):
            try:
                st = path.stat()
            except OSError:  # removed meanwhile
                continue
            files.append((st.st_mtime, st.st_size, path))
    total = sum(size for _, size, _ in files)
    deleted = []
    for _, size, path in sorted(files, key=lambda f: f[0]):
        if total <= max_bytes:
            break
        if path.resolve() in keep_set:
            continue
        try:
            path.unlink()
        except OSError:
            continue
        total -= size
        deleted.append(path)
    if deleted:
        log.info("table cache: pruned %d least recently used files from %s", len(deleted),
                 directory)
    return deleted


def _mark_used(path: Path) -> None:
    try:
        os.utime(path)
    except OSError:  # a read-only cache still works
        pass


# ---------------------------------------------------------------------------------------
# Grid
# ---------------------------------------------------------------------------------------
def _aligned_axis(lo: float, hi: float, target: float, must_include: Sequence[float] = ()
                  ) -> tuple[float, float, int]:
    """(lo, hi, n_nodes) of a uniform axis with spacing <= ``target``.

    If possible the spacing is chosen so that every value of ``must_include`` (e.g. the
    safety limits) is a node: then the table is exact there and the optimum stored in the
    table can never be beaten by interpolation inside the safety box.
    """
    if not (math.isfinite(lo) and math.isfinite(hi) and hi > lo):
        raise ValueError(f"table axis needs finite low < high, got ({lo}, {hi})")
    span = hi - lo
    n_min = max(1, math.ceil(span / target - 1e-9))
    inside = [p for p in must_include if lo - 1e-12 <= p <= hi + 1e-12]
    for n in range(n_min, 8 * n_min + 1):
        step = span / n
        if all(abs((p - lo) / step - round((p - lo) / step)) < 1e-6 for p in inside):
            return (float(lo), float(hi), n + 1)
    log.warning("no spacing <= %g puts %s on nodes of [%g, %g]", target, inside, lo, hi)
    return (float(lo), float(hi), n_min + 1)


@dataclass(frozen=True)
class TableGrid:
    """The nodes of a response table: four uniform axes and the safety box.

    Each axis is ``(low, high, n_nodes)``; units: slope rad, slip ratio -, eccentricity
    -, hook height cm. ``safety_*`` is the box over which the stored optimum is taken.
    """

    slope: tuple[float, float, int]
    slip_ratio: tuple[float, float, int]
    eccentricity: tuple[float, float, int]
    hook_height: tuple[float, float, int]
    safety_eccentricity: tuple[float, float] = (-1.0 / 6.0, 1.0 / 6.0)
    safety_hook_height: tuple[float, float] = (0.0, 35.0)

    #: Default node spacings: 1 deg of slope, 0.025 of slip, 1/30 of e, 5 cm of H (the
    #: calibrated model's worst T_D error is then a few N; see docs/envs.md).
    SPACING = {"slope": math.pi / 180.0, "slip_ratio": 0.025,
               "eccentricity": 1.0 / 30.0, "hook_height": 5.0}

    def __post_init__(self) -> None:
        for name in ("slope", "slip_ratio", "eccentricity", "hook_height"):
            lo, hi, n = getattr(self, name)
            if not (math.isfinite(lo) and math.isfinite(hi) and hi > lo and int(n) >= 2):
                raise ValueError(f"TableGrid.{name}={(lo, hi, n)!r}: needs low < high, n >= 2")

    @classmethod
    def covering(cls, slope_range: tuple[float, float], slip_range: tuple[float, float],
                 eccentricity_range: tuple[float, float],
                 hook_height_range: tuple[float, float],
                 safety_eccentricity: tuple[float, float] = (-1.0 / 6.0, 1.0 / 6.0),
                 safety_hook_height: tuple[float, float] = (0.0, 35.0),
                 spacing: dict[str, float] | None = None) -> TableGrid:
        """The default grid for an environment's ranges.

        The slope axis always covers [0, pi/18] and the slip axis [0.05, 0.40] (the
        default ranges, so most configurations share one cached table), extended to
        the requested ranges. The e and H axes are the mechanism's range, with nodes
        on the safety limits.
        """
        sp = dict(cls.SPACING)
        if spacing:
            sp.update(spacing)
        s_lo, s_hi = min(0.0, slope_range[0]), max(math.pi / 18.0, slope_range[1])
        i_lo, i_hi = min(0.05, slip_range[0]), max(0.40, slip_range[1])
        e_lo, e_hi = eccentricity_range
        h_lo, h_hi = hook_height_range
        return cls(
            slope=_aligned_axis(s_lo, s_hi, sp["slope"]),
            slip_ratio=_aligned_axis(i_lo, i_hi, sp["slip_ratio"]),
            eccentricity=_aligned_axis(e_lo, e_hi, sp["eccentricity"], safety_eccentricity),
            hook_height=_aligned_axis(h_lo, h_hi, sp["hook_height"], safety_hook_height),
            safety_eccentricity=tuple(map(float, safety_eccentricity)),
            safety_hook_height=tuple(map(float, safety_hook_height)),
        )

    @property
    def axes(self) -> tuple[tuple[float, float, int], ...]:
        return (self.slope, self.slip_ratio, self.eccentricity, self.hook_height)

    @property
    def shape(self) -> tuple[int, int, int, int]:
        return tuple(int(a[2]) for a in self.axes)  # type: ignore[return-value]

    def nodes(self, axis: int) -> np.ndarray:
        lo, hi, n = self.axes[axis]
        return np.linspace(lo, hi, int(n))

    def spec(self) -> dict[str, Any]:
        """JSON-able description (part of the cache key)."""
        r = lambda v: float(f"{v:.12g}")  # noqa: E731
        return {
            "slope": [r(self.slope[0]), r(self.slope[1]), int(self.slope[2])],
            "slip_ratio": [r(self.slip_ratio[0]), r(self.slip_ratio[1]), int(self.slip_ratio[2])],
            "eccentricity": [r(self.eccentricity[0]), r(self.eccentricity[1]),
                             int(self.eccentricity[2])],
            "hook_height": [r(self.hook_height[0]), r(self.hook_height[1]),
                            int(self.hook_height[2])],
            "safety_eccentricity": [r(v) for v in self.safety_eccentricity],
            "safety_hook_height": [r(v) for v in self.safety_hook_height],
        }


# ---------------------------------------------------------------------------------------
# Interpolation kernel
# ---------------------------------------------------------------------------------------
class Interpolator:
    """Multilinear interpolation on a regular 4-D grid, all channels at once.

    ``flat`` has shape ``(n_tables * n_nodes, n_channels)``: one or several tables on
    the same grid stacked (the randomised-soil pool); ``offset`` selects a table.
    Queries outside the grid are clamped to its boundary.
    """

    def __init__(self, grid: TableGrid, flat: np.ndarray) -> None:
        self.grid = grid
        self.flat = flat
        shape = grid.shape
        self.shape = shape
        self.n_nodes = int(np.prod(shape))
        self.lo = tuple(float(a[0]) for a in grid.axes)
        self.inv = tuple((int(a[2]) - 1) / (a[1] - a[0]) for a in grid.axes)
        self.cells = tuple(int(a[2]) - 1 for a in grid.axes)
        st = (shape[1] * shape[2] * shape[3], shape[2] * shape[3], shape[3], 1)
        self.strides = st
        # Corner (a, b, c, d) in {0,1}^4 has index 8a + 4b + 2c + d and this offset.
        self.offsets = np.array([a * st[0] + b * st[1] + c * st[2] + d * st[3]
                                 for a in (0, 1) for b in (0, 1)
                                 for c in (0, 1) for d in (0, 1)], dtype=np.intp)
        self._offsets4 = np.array([0, st[1], st[0], st[0] + st[1]], dtype=np.intp)
        self._lo_col = np.array(self.lo)[:, None]
        self._inv_col = np.array(self.inv)[:, None]
        self._cells_col = np.array(self.cells, dtype=np.float64)[:, None]
        self._cells_top = self._cells_col * (1.0 - 1e-12)
        self._strides_row = np.array(st, dtype=np.intp)
        self._blocks: np.ndarray | None = None

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        state["_blocks"] = None  # derived; rebuilt on first use
        return state

    # The scalar path is written out for speed (a single env step is ~tens of us).
    def scalar(self, slope: float, slip: float, ecc: float, hook: float,
               offset: int = 0) -> list[float]:
        """All channels at one point, as a list of floats."""
        lo0, lo1, lo2, lo3 = self.lo
        v0, v1, v2, v3 = self.inv
        m0, m1, m2, m3 = self.cells
        u = (slope - lo0) * v0
        if u <= 0.0:
            k0, f0 = 0, 0.0
        elif u >= m0:
            k0, f0 = m0 - 1, 1.0
        else:
            k0 = int(u)
            f0 = u - k0
        u = (slip - lo1) * v1
        if u <= 0.0:
            k1, f1 = 0, 0.0
        elif u >= m1:
            k1, f1 = m1 - 1, 1.0
        else:
            k1 = int(u)
            f1 = u - k1
        u = (ecc - lo2) * v2
        if u <= 0.0:
            k2, f2 = 0, 0.0
        elif u >= m2:
            k2, f2 = m2 - 1, 1.0
        else:
            k2 = int(u)
            f2 = u - k2
        u = (hook - lo3) * v3
        if u <= 0.0:
            k3, f3 = 0, 0.0
        elif u >= m3:
            k3, f3 = m3 - 1, 1.0
        else:
            k3 = int(u)
            f3 = u - k3
        s0, s1, s2, _ = self.strides
        base = offset + k0 * s0 + k1 * s1 + k2 * s2 + k3
        g0, g1, g2, g3 = 1.0 - f0, 1.0 - f1, 1.0 - f2, 1.0 - f3
        a00, a01, a10, a11 = g0 * g1, g0 * f1, f0 * g1, f0 * f1
        b00, b01, b10, b11 = g2 * g3, g2 * f3, f2 * g3, f2 * f3
        w = (a00 * b00, a00 * b01, a00 * b10, a00 * b11,
             a01 * b00, a01 * b01, a01 * b10, a01 * b11,
             a10 * b00, a10 * b01, a10 * b10, a10 * b11,
             a11 * b00, a11 * b01, a11 * b10, a11 * b11)
        return np.dot(w, self.flat[self.offsets + base]).tolist()

    def batch(self, slope: np.ndarray, slip: np.ndarray, ecc: np.ndarray, hook: np.ndarray,
              offset: np.ndarray | int = 0) -> np.ndarray:
        """All channels at N points (1-D float arrays): float64 array ``(n_channels, N)``.

        Works in float32 on a copy of the table whose rows hold the four (e, H) corners
        of a cell side by side, so one gather fetches 4 rows instead of 16 (~3x faster).
        """
        x = np.empty((4, len(slope)))
        x[0], x[1], x[2], x[3] = slope, slip, ecc, hook
        x -= self._lo_col
        return self.batch4(x, offset, scaled=True)

    def batch4(self, points: np.ndarray, offset: np.ndarray | int = 0,
               scaled: bool = False) -> np.ndarray:
        """:meth:`batch` for a ``(4, N)`` array of (slope, slip, e, H) rows.

        ``points`` is not modified unless ``scaled`` (then it must already have had the
        axis origins subtracted and is used as scratch space).
        """
        x = points if scaled else points - self._lo_col
        n = x.shape[1]
        x *= self._inv_col
        np.maximum(x, 0.0, out=x)
        np.minimum(x, self._cells_top, out=x)  # just below the last node: k <= cells - 1
        k = x.astype(np.intp)
        x -= k
        base = self._strides_row @ k
        if not isinstance(offset, int) or offset:
            base += offset
        gf = np.empty((n, 4, 2), dtype=np.float32)
        gf[:, :, 1] = x.T
        np.subtract(1.0, gf[:, :, 1], out=gf[:, :, 0])
        p01 = gf[:, 0, :, None] * gf[:, 1, None, :]
        p23 = gf[:, 2, :, None] * gf[:, 3, None, :]
        w = (p01.reshape(n, 4, 1) * p23.reshape(n, 1, 4)).reshape(n, 1, 16)
        rows = np.take(self.blocks, base[:, None] + self._offsets4, axis=0)
        out = np.matmul(w, rows.reshape(n, 16, -1))
        return np.array(out[:, 0, :].T, dtype=np.float64, order="C")

    @property
    def blocks(self) -> np.ndarray:
        """float32 ``(n_nodes_total, 4 * n_channels)``: channels at the (e, H) corners
        (e_k, H_l), (e_k, H_l+1), (e_k+1, H_l), (e_k+1, H_l+1) of each node."""
        if self._blocks is None:
            self._blocks = np.zeros((self.flat.shape[0], 4 * self.flat.shape[1]),
                                    dtype=np.float32)
            for t in range(self.flat.shape[0] // self.n_nodes):
                self.refresh(t)
        return self._blocks

    def refresh(self, table_index: int = 0) -> None:
        """Rebuild the float32 corner blocks of one stacked table (after it changed)."""
        if self._blocks is None:
            return
        q = self.flat.shape[1]
        sl = slice(table_index * self.n_nodes, (table_index + 1) * self.n_nodes)
        v = self.flat[sl].reshape(self.shape + (q,))
        b = self._blocks[sl].reshape(self.shape + (4, q))
        b[:, :, :-1, :-1, 0] = v[:, :, :-1, :-1]
        b[:, :, :-1, :-1, 1] = v[:, :, :-1, 1:]
        b[:, :, :-1, :-1, 2] = v[:, :, 1:, :-1]
        b[:, :, :-1, :-1, 3] = v[:, :, 1:, 1:]


#: Nudges (d_slope [rad], relative d_slip, d_hook [cm]) tried where the solver reports no
#: steady state; T_D changes by well under 1 N.
NUDGES = ((1e-7, 1e-7, 0.0), (-1e-7, -1e-7, 0.0), (1e-6, 0.0, 1e-4), (0.0, -1e-6, -1e-4),
          (1e-5, 1e-5, 1e-3), (-1e-5, -1e-5, -1e-3), (1e-4, 0.0, 0.0), (0.0, 1e-4, 1e-2))


def robust_solve(model: Any, slope, eccentricity, hook_height, slip_ratio
                 ) -> dict[str, np.ndarray]:
    """``model.solve`` (flag mode) on 1-D arrays, retrying failed points nudged.

    The Newton solver occasionally fails to converge at a point where its neighbours
    (1e-7 away) converge fine. A failed point is re-solved with slope and slip nudged by
    the :data:`NUDGES` before it is believed infeasible; a point whose axle really
    unloads fails at every nudge. Returns the :data:`MODEL_CHANNELS` (NaN where
    infeasible) and ``feasible`` (bool).
    """
    args = [np.atleast_1d(np.asarray(v, dtype=np.float64)).ravel()
            for v in (slope, eccentricity, hook_height, slip_ratio)]
    args = list(np.broadcast_arrays(*args))
    n = args[0].size
    out = {name: np.full(n, np.nan) for name in MODEL_CHANNELS[:-1]}
    feasible = np.zeros(n, dtype=bool)
    todo = np.arange(n)
    for db, di, dh in ((0.0, 0.0, 0.0),) + NUDGES:
        if todo.size == 0:
            break
        b, e, h, i = (a[todo] for a in args)
        st = model.solve(slope=b + db, eccentricity=e, hook_height=np.abs(h + dh),
                         slip_ratio=i * (1.0 + di), on_infeasible="flag")
        ok = np.asarray(st.feasible, dtype=bool).reshape(-1)
        cols = {name: np.asarray(getattr(st, name), dtype=np.float64).reshape(-1)
                for name in out}
        ok &= np.all([np.isfinite(c) for c in cols.values()], axis=0)
        for name, col in cols.items():
            out[name][todo[ok]] = col[ok]
        feasible[todo[ok]] = True
        todo = todo[~ok]
    out["feasible"] = feasible
    return out


def _bilinear(nodes0: np.ndarray, nodes1: np.ndarray, values: np.ndarray,
              x0: np.ndarray, x1: np.ndarray) -> np.ndarray:
    """Bilinear interpolation of ``values[n0, n1, ...]`` (clamped to the grid)."""
    out = []
    idx = []
    for nodes, x in ((nodes0, x0), (nodes1, x1)):
        lo, hi, n = nodes[0], nodes[-1], len(nodes)
        u = np.clip((x - lo) * ((n - 1) / (hi - lo)), 0.0, n - 1)
        k = np.minimum(u.astype(np.intp), n - 2)
        idx.append(k)
        out.append(u - k)
    (k0, k1), (f0, f1) = idx, out
    f0 = f0[..., None]
    f1 = f1[..., None]
    return ((1 - f0) * (1 - f1) * values[k0, k1] + (1 - f0) * f1 * values[k0, k1 + 1]
            + f0 * (1 - f1) * values[k0 + 1, k1] + f0 * f1 * values[k0 + 1, k1 + 1])


# ---------------------------------------------------------------------------------------
# The table
# ---------------------------------------------------------------------------------------
class ResponseTable:
    """Tabulated model response on a :class:`TableGrid`, with the safety-box optimum.

    Parameters
    ----------
    grid : TableGrid
    values : ndarray, shape ``grid.shape + (len(MODEL_CHANNELS),)``
        The model quantities at the nodes (infeasible nodes filled from the nearest
        feasible node, with ``feasible`` = 0).
    optimum : ndarray, shape ``grid.shape[:2] + (3,)``
        (e_opt [-], H_opt [cm], T_D_opt [N]) at each (slope, slip) node.
    model_key : str
        :func:`model_identity` of the model that produced the values (its
        ``cache_key`` and a hash of its source code).

    Use :func:`get_table` (or :meth:`load_or_build`) to get one; the environments
    expose theirs as ``env.unwrapped.table``.
    """

    def __init__(self, grid: TableGrid, values: np.ndarray, optimum: np.ndarray,
                 model_key: str, build_seconds: float = float("nan")) -> None:
        values = np.asarray(values, dtype=np.float64)
        optimum = np.asarray(optimum, dtype=np.float64)
        if values.shape != grid.shape + (len(MODEL_CHANNELS),):
            raise ValueError(f"values shape {values.shape} does not match grid {grid.shape}")
        if optimum.shape != grid.shape[:2] + (len(OPTIMUM_CHANNELS),):
            raise ValueError(f"optimum shape {optimum.shape} does not match grid {grid.shape}")
        if not (np.isfinite(values).all() and np.isfinite(optimum).all()):
            raise ValueError("table values must be finite")
        self.grid = grid
        self.values = values
        self.optimum_values = optimum
        self.model_key = model_key
        self.build_seconds = build_seconds
        self.key = table_key(model_key, grid)
        opt4 = np.broadcast_to(optimum[:, :, None, None, :],
                               grid.shape + (len(OPTIMUM_CHANNELS),))
        self.flat = np.ascontiguousarray(
            np.concatenate([values, opt4], axis=-1).reshape(-1, len(CHANNELS)))
        self.interpolator = Interpolator(grid, self.flat)
        self.slopes, self.slip_ratios, self.eccentricities, self.hook_heights = (
            grid.nodes(k) for k in range(4))

    # -- queries ---------------------------------------------------------------------
    def lookup(self, slope, slip_ratio, eccentricity, hook_height) -> dict[str, np.ndarray]:
        """Interpolated quantities at arbitrary points (arguments broadcast).

        Returns a dict with every name in :data:`CHANNELS` (units as in
        ``VehicleState``: N, cm, rad; ``feasible`` is the interpolated 0/1 flag).
        """
        b = np.broadcast_arrays(*(np.asarray(v, dtype=np.float64)
                                  for v in (slope, slip_ratio, eccentricity, hook_height)))
        shape = b[0].shape
        out = self.interpolator.batch(*(x.ravel() for x in b))
        return {name: out[k].reshape(shape) for k, name in enumerate(CHANNELS)}

    def optimum(self, slope, slip_ratio) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The model's optimum over the safety box at (slope [rad], slip ratio [-]).

        Returns ``(e_opt [-], H_opt [cm], T_D_opt [N])``, arrays of the broadcast shape:
        ``model.optimum_at_slip`` at the table's (slope, slip) nodes, bilinearly
        interpolated (exact at the nodes). Inputs outside the grid are clamped.
        """
        s, i = np.broadcast_arrays(np.asarray(slope, dtype=np.float64),
                                   np.asarray(slip_ratio, dtype=np.float64))
        v = _bilinear(self.slopes, self.slip_ratios, self.optimum_values, s, i)
        return v[..., 0], v[..., 1], v[..., 2]

    def max_error(self, model: Any, n_points: int = 400, seed: int = 0) -> dict[str, float]:
        """Worst absolute interpolation error against ``model.solve`` on random points.

        Points are uniform in the grid's box; infeasible points (per the model, after
        :func:`robust_solve`'s retries) and points in cells touching an infeasible node
        are skipped (counted in ``n_infeasible``). Returns ``{channel: worst
        |table - exact|}`` for the model channels (N, cm, -, rad) plus ``n_points`` and
        ``n_infeasible``.
        """
        rng = np.random.default_rng(seed)
        pts = [rng.uniform(a[0], a[1], n_points) for a in self.grid.axes]
        exact = robust_solve(model, pts[0], pts[2], pts[3], pts[1])
        approx = self.lookup(*pts)
        ok = exact["feasible"] & (approx["feasible"] > 0.999)
        err: dict[str, float] = {}
        for name in MODEL_CHANNELS[:-1]:
            d = np.abs(approx[name][ok] - exact[name][ok])
            err[name] = float(d.max()) if d.size else float("nan")
        err["n_points"] = float(n_points)
        err["n_infeasible"] = float((~ok).sum())
        return err

    def corner_index(self, flat_index: int) -> tuple[int, int, int, int]:
        return tuple(int(v) for v in np.unravel_index(flat_index, self.grid.shape))

    # -- construction ----------------------------------------------------------------
    @classmethod
    def build(cls, model: Any, grid: TableGrid, chunk: int = 20000,
              directory: Path | None = None) -> ResponseTable:
        """Solve ``model`` at every node (seconds to a minute) and find the optima."""
        t0 = time.perf_counter()
        mesh = np.meshgrid(*(grid.nodes(k) for k in range(4)), indexing="ij")
        pts = [m.ravel() for m in mesh]
        n = pts[0].size
        out = np.empty((n, len(MODEL_CHANNELS)))
        for start in range(0, n, chunk):
            sl = slice(start, min(n, start + chunk))
            got = robust_solve(model, pts[0][sl], pts[2][sl], pts[3][sl], pts[1][sl])
            for k, name in enumerate(MODEL_CHANNELS[:-1]):
                out[sl, k] = np.where(got["feasible"], got[name], np.nan)
            out[sl, -1] = got["feasible"]
        values = out.reshape(grid.shape + (len(MODEL_CHANNELS),))
        # A "feasible" node with a non-finite value is treated as infeasible.
        bad = ~np.isfinite(values[..., :-1]).all(axis=-1)
        values[..., -1][bad] = 0.0
        feasible = values[..., -1] > 0.5
        n_bad = int((~feasible).sum())
        if n_bad == feasible.size:
            raise ValueError("the model is infeasible at every node of the table grid")
        if n_bad:
            log.info("table: %d of %d nodes infeasible; filled from nearest feasible node",
                     n_bad, feasible.size)
            from scipy.ndimage import distance_transform_edt

            _, nearest = distance_transform_edt(~feasible, return_indices=True)
            filled = values[tuple(nearest)]
            values[..., :-1] = np.where(feasible[..., None], values[..., :-1],
                                        filled[..., :-1])
        optimum = cls._build_optimum(model, grid, values, directory)
        secs = time.perf_counter() - t0
        log.info("table: built %d nodes in %.1f s", n, secs)
        return cls(grid, values, optimum, model_identity(model), build_seconds=secs)

    @staticmethod
    def _build_optimum(model: Any, grid: TableGrid, values: np.ndarray,
                       directory: Path | None = None) -> np.ndarray:
        e_opt, h_opt, t_opt = (v.copy() for v in _safety_box_optimum(model, grid, directory))
        # The stored optimum must not be beaten by any feasible node inside the safety
        # box: multilinear interpolation inside the box is then bounded by it.
        e_nodes, h_nodes = grid.nodes(2), grid.nodes(3)
        tol_e = 1e-9 + 1e-9 * abs(e_nodes).max()
        in_e = ((e_nodes >= grid.safety_eccentricity[0] - tol_e)
                & (e_nodes <= grid.safety_eccentricity[1] + tol_e))
        in_h = ((h_nodes >= grid.safety_hook_height[0] - 1e-9)
                & (h_nodes <= grid.safety_hook_height[1] + 1e-9))
        td = values[..., 0].copy()
        td[values[..., -1] < 0.5] = -np.inf
        td = td[:, :, in_e][:, :, :, in_h]
        flat = td.reshape(td.shape[0], td.shape[1], -1)
        arg = flat.argmax(axis=-1)
        best = np.take_along_axis(flat, arg[..., None], axis=-1)[..., 0]
        ke, kh = np.unravel_index(arg, td.shape[2:])
        beat = ~np.isfinite(t_opt) | (best > t_opt)
        if np.any(beat & np.isfinite(t_opt) & (best > t_opt + 1e-6 * (1 + np.abs(t_opt)))):
            log.info("table: optimiser beaten by a grid node at %d (slope, slip) nodes",
                     int((beat & (best > t_opt + 1e-6)).sum()))
        e_opt = np.where(beat, e_nodes[in_e][ke], e_opt)
        h_opt = np.where(beat, h_nodes[in_h][kh], h_opt)
        t_opt = np.where(beat, best, t_opt)
        if not np.isfinite(t_opt).all():
            raise ValueError("no feasible (e, H) inside the safety box at some (slope, slip)")
        return np.stack([e_opt, h_opt, t_opt], axis=-1)

    # -- persistence -----------------------------------------------------------------
    def save(self, path: Path) -> None:
        """Write atomically (temporary file in the same directory, then rename)."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        meta = json.dumps({"format": TABLE_FORMAT, "model_key": self.model_key,
                           "grid": self.grid.spec(), "channels": list(CHANNELS),
                           "build_seconds": self.build_seconds})
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name + ".", suffix=".tmp")
        try:
            with os.fdopen(fd, "wb") as f:
                np.savez(f, values=self.values, optimum=self.optimum_values,
                         meta=np.array(meta))
                f.flush()
                os.fsync(f.fileno())
            os.chmod(tmp, 0o644)  # mkstemp makes 0600; the cache is shared
            os.replace(tmp, path)
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise

    @classmethod
    def load(cls, path: Path, model_key: str, grid: TableGrid) -> ResponseTable:
        """Load and verify a saved table (raises on any mismatch)."""
        with np.load(path, allow_pickle=False) as z:
            meta = json.loads(str(z["meta"]))
            values, optimum = z["values"], z["optimum"]
        if meta.get("format") != TABLE_FORMAT:
            raise ValueError(f"table format {meta.get('format')} != {TABLE_FORMAT}")
        if meta.get("model_key") != model_key or meta.get("grid") != grid.spec():
            raise ValueError("cache file does not match the model key / grid")
        return cls(grid, values, optimum, model_key,
                   build_seconds=float(meta.get("build_seconds", float("nan"))))

    @classmethod
    def load_or_build(cls, model: Any, grid: TableGrid, directory: Path | None = None,
                      rebuild: bool = False) -> ResponseTable:
        """The cached table for (model, grid), building and caching it if needed."""
        directory = Path(directory) if directory is not None else cache_dir()
        identity = model_identity(model)
        path = directory / f"response-{table_key(identity, grid)}.npz"
        if path.exists() and not rebuild:
            try:
                table = cls.load(path, identity, grid)
                _mark_used(path)
                return table
            except Exception as err:  # noqa: BLE001 -- any unreadable file is rebuilt
                warnings.warn(f"slope_env: table cache {path} unusable ({err!r}); rebuilding",
                              TableCacheWarning, stacklevel=2)
        log.info("table: building %s (%s nodes)", path.name, int(np.prod(grid.shape)))
        table = cls.build(model, grid, directory=directory)
        try:
            table.save(path)
            prune_cache(directory, keep=[path])
        except OSError as err:
            log.warning("table: could not write cache %s: %s", path, err)
        return table


def table_key(model_key: str, grid: TableGrid) -> str:
    """Hash of (model key, grid, table format): the cache file's name."""
    text = json.dumps({"model": model_key, "grid": grid.spec(), "format": TABLE_FORMAT},
                      sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:20]


_CODE_HASHES: dict[str, str] = {}
_OPTIMA: dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}


def _safety_box_optimum(model: Any, grid: TableGrid, directory: Path | None = None
                        ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``model.optimum_at_slip`` over the safety box at the grid's (slope, slip) nodes.

    The slowest part of a build, and shared by every grid with the same (slope, slip)
    axes and safety box (e.g. the default and the wide variant), so it is memoised in
    the process and, given a ``directory``, cached on disk (``optimum-<key>.npz``).
    """
    spec = grid.spec()
    key_text = json.dumps({"model": model_identity(model), "format": TABLE_FORMAT,
                           **{k: spec[k] for k in ("slope", "slip_ratio", "safety_eccentricity",
                                                   "safety_hook_height")}}, sort_keys=True)
    key = hashlib.sha256(key_text.encode()).hexdigest()[:20]
    if key in _OPTIMA:
        return _OPTIMA[key]
    shape = grid.shape[:2]
    path = Path(directory) / f"optimum-{key}.npz" if directory is not None else None
    try:
        if path is None:
            raise FileNotFoundError
        with np.load(path, allow_pickle=False) as z:
            got = (z["e_opt"], z["h_opt"], z["t_opt"])
        if not all(g.shape == shape and np.isfinite(g).all() for g in got):
            raise ValueError("shape or values")
        _mark_used(path)
        _OPTIMA[key] = got
        return got
    except FileNotFoundError:
        pass
    except Exception as err:  # noqa: BLE001 -- any unreadable file is recomputed
        warnings.warn(f"slope_env: optimum cache {path} unusable ({err!r}); recomputing",
                      TableCacheWarning, stacklevel=2)
    s2, i2 = np.meshgrid(grid.nodes(0), grid.nodes(1), indexing="ij")
    opt = model.optimum_at_slip(s2.ravel(), i2.ravel(),
                                eccentricity_bounds=tuple(grid.safety_eccentricity),
                                hook_height_bounds=tuple(grid.safety_hook_height))
    got = tuple(np.asarray(v, dtype=np.float64).reshape(shape)
                for v in (opt.eccentricity, opt.hook_height, opt.tractive_effort))
    _OPTIMA[key] = got  # type: ignore[assignment]
    if path is None:
        return got  # type: ignore[return-value]
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name + ".", suffix=".tmp")
        with os.fdopen(fd, "wb") as f:
            np.savez(f, e_opt=got[0], h_opt=got[1], t_opt=got[2])
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except OSError as err:
        log.warning("table: could not write optimum cache %s: %s", path, err)
    return got  # type: ignore[return-value]


def _module_closure(path: Path) -> list[Path]:
    """``path`` and the sibling modules it imports (relative imports, transitively)."""
    seen: dict[Path, None] = {}
    todo = [path, path.parent / "__init__.py"]
    while todo:
        f = todo.pop()
        if f in seen or not f.is_file():
            continue
        seen[f] = None
        try:
            tree = ast.parse(f.read_text())
        except (SyntaxError, UnicodeDecodeError):
            continue
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom) and node.level == 1:
                if node.module:
                    todo.append(f.parent / (node.module.split(".")[0] + ".py"))
                else:
                    todo.extend(f.parent / (a.name + ".py") for a in node.names)
    return sorted(seen)


def model_identity(model: Any) -> str:
    """``model.cache_key`` plus a hash of the source code that computes it.

    ``cache_key`` covers every parameter and option; the source hash (of the model's
    module and the sibling modules it imports, e.g. ``slope_env/model/vehicle.py``,
    ``wheels.py``, ``solver.py``, ``optima.py``) makes a changed solver rebuild its
    tables too, while editing unrelated files (reports, calibration scripts) does not.
    """
    try:
        path = Path(inspect.getfile(type(model))).resolve()
    except (TypeError, OSError):
        return str(model.cache_key)
    key = str(path)
    if key not in _CODE_HASHES:
        h = hashlib.sha256()
        for f in _module_closure(path):
            h.update(f.name.encode())
            h.update(f.read_bytes())
        _CODE_HASHES[key] = h.hexdigest()[:12]
    return f"{model.cache_key}+code-{_CODE_HASHES[key]}"


_MEMORY: dict[str, ResponseTable] = {}


def get_table(model: Any, grid: TableGrid, directory: Path | None = None) -> ResponseTable:
    """The table for (model, grid): from this process's memory, the disk cache, or built."""
    key = table_key(model_identity(model), grid)
    table = _MEMORY.get(key)
    if table is None:
        table = ResponseTable.load_or_build(model, grid, directory)
        _MEMORY[key] = table
    return table
