"""The response table: build it from a model, query it, store and load it.

:class:`ResponseTable` samples the model's ``solve`` once on a regular 4-D grid of
(slope β [rad], slip ratio i_rd [-], eccentricity e [-], hook height H [cm]) and
interpolates multilinearly between the nodes. It also stores, for every (β, i_rd) node,
the optimum over the safety box found by an *optimiser* passed in (default
:func:`slope_env.model.optima.optimum_at_slip`), interpolated bilinearly; the optimum
channels are stored broadcast along e and H, so the same gather returns them.
"""

from __future__ import annotations

import inspect
import logging
import math
import time
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any, Protocol, runtime_checkable

import numpy as np

from slope_env.model.retry import robust_solve

from .cache import (
    TableCacheWarning,
    cache_dir,
    is_trusted,
    key_of,
    mark_trusted,
    mark_used,
    memo,
    model_identity,
    prune_cache,
    read_arrays,
    source_hash,
    write_arrays,
)
from .grid import CH, CHANNELS, MODEL_CHANNELS, OPTIMUM_CHANNELS, TableGrid
from .interpolation import Interpolator, bilinear

__all__ = ["TABLE_FORMAT", "TractionModelLike", "Optimiser", "ResponseTable", "table_key",
           "get_table", "box_optimum", "constrained_box_optimum", "default_optimiser"]

log = logging.getLogger("slope_env.envs.table")

#: In a table's own ``flat`` the objective optimum is the safety-box T_D optimum.
SAME_AS = {CH["objective_opt"]: CH["T_D_opt"]}

#: Nodes a cache file without a trusted digest is checked at (each a model solve; the
#: response table's nodes, and as many (slope, slip) nodes of its optimum), drawn afresh
#: each time so that a planted file cannot know them.
SPOT_CHECK_NODES = 8
#: How close a recomputed optimum must be (the optimiser's batches may round differently).
SPOT_CHECK_RTOL = 1e-9

#: Bump when the table layout or the build procedure changes (invalidates caches).
#: 3: every file carries its key and a checksum of its arrays (optimum files too).
TABLE_FORMAT = 3


@runtime_checkable
class TractionModelLike(Protocol):
    """What a table needs from a model (``slope_env.model.TractionModel`` has it)."""

    #: A stable hash of every parameter and option (part of the cache key).
    cache_key: str
    #: The vehicle parameters (``weight``, ranges, ...).
    vehicle: Any

    def solve(self, slope: Any, eccentricity: Any, hook_height: Any, slip_ratio: Any,
              on_infeasible: str = "raise") -> Any:
        """Steady states; an object with the :data:`MODEL_CHANNELS` fields as arrays and
        a boolean ``feasible`` (``on_infeasible="flag"``)."""
        ...


#: ``optimiser(model, slope, slip_ratio, eccentricity_bounds=(lo, hi),
#: hook_height_bounds=(lo, hi))`` -> an object with array fields ``eccentricity``,
#: ``hook_height``, ``tractive_effort``: the (e, H) in the box maximising T_D.
Optimiser = Callable[..., Any]


def default_optimiser() -> Optimiser:
    """:func:`slope_env.model.optima.optimum_at_slip` (imported on first use)."""
    from slope_env.model.optima import optimum_at_slip

    return optimum_at_slip


def _optimiser_name(optimiser: Optimiser) -> str:
    """The optimiser's qualified name and a hash of its source (part of the optimum
    cache key: a changed optimiser recomputes its optima)."""
    identity = getattr(optimiser, "cache_identity", None)
    if isinstance(identity, str):  # an optimiser object naming itself (and its parameters)
        return identity
    name = f"{getattr(optimiser, '__module__', '?')}.{getattr(optimiser, '__qualname__', '?')}"
    try:
        return f"{name}@{source_hash(Path(inspect.getfile(optimiser)).resolve())}"
    except (TypeError, OSError):
        return name


def table_key(model_key: str, grid: TableGrid) -> str:
    """Hash of (model key, grid, table format): the cache file's name."""
    return key_of({"model": model_key, "grid": grid.spec(), "format": TABLE_FORMAT})


def _optimiser_nodes(model: Any, grid: TableGrid, box: tuple[tuple[float, float], ...],
                     optimiser: Optimiser, directory: Path | None
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``optimiser`` over ``box`` = ((e_lo, e_hi), (H_lo, H_hi)) at the grid's (slope,
    slip) nodes: the slowest part of a build, shared by every grid with the same (slope,
    slip) axes (e.g. the default and the wide variant), so memoised in the process and,
    given a ``directory``, cached on disk (``optimum-<key>.npz``, verified on load)."""
    spec = grid.spec()
    desc = {"kind": "optimum", "format": TABLE_FORMAT, "model": model_identity(model),
            "slope": spec["slope"], "slip_ratio": spec["slip_ratio"],
            "box": [[float(f"{v:.12g}") for v in b] for b in box],
            "optimiser": _optimiser_name(optimiser)}
    key = key_of(desc)
    shape = grid.shape[:2]
    names = ("e_opt", "h_opt", "t_opt")

    def compute() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        path = Path(directory) / f"optimum-{key}.npz" if directory is not None else None
        if path is not None and path.exists():
            try:
                got, meta = read_arrays(path, {"key": key, **desc}, names)
                if not all(g.shape == shape and np.isfinite(g).all() for g in got.values()):
                    raise ValueError("shape or values")
                if not is_trusted(path, meta["checksum"]):
                    problem = _optimum_spot_check(model, grid, box, optimiser,
                                                  tuple(got[n] for n in names))
                    if problem is not None:
                        raise ValueError(f"a spot check against the model disagrees: {problem}")
                    mark_trusted(path, meta["checksum"])
                mark_used(path)
                return tuple(got[n] for n in names)  # type: ignore[return-value]
            except Exception as err:  # noqa: BLE001 -- any unusable file is recomputed
                warnings.warn(f"slope_env: optimum cache {path} unusable ({err!r}); "
                              "recomputing", TableCacheWarning, stacklevel=4)
        s2, i2 = np.meshgrid(grid.nodes(0), grid.nodes(1), indexing="ij")
        opt = optimiser(model, s2.ravel(), i2.ravel(), eccentricity_bounds=tuple(box[0]),
                        hook_height_bounds=tuple(box[1]))
        out = tuple(np.asarray(v, dtype=np.float64).reshape(shape)
                    for v in (opt.eccentricity, opt.hook_height, opt.tractive_effort))
        if path is not None:
            try:
                mark_trusted(path, write_arrays(path, dict(zip(names, out, strict=True)),
                                                {"key": key, **desc}))
            except OSError as err:
                log.warning("table: could not write optimum cache %s: %s", path, err)
        return out  # type: ignore[return-value]

    return memo("optimum", key, compute)


def _spot_nodes(shape: tuple[int, ...], n: int, candidates: np.ndarray | None = None
                ) -> tuple[np.ndarray, ...]:
    """``n`` distinct flat indices (of ``candidates``, or of an array of ``shape``), drawn
    from fresh OS entropy, as an index tuple of ``shape``."""
    rng = np.random.default_rng()
    pool = candidates if candidates is not None else np.arange(int(np.prod(shape)))
    picked = rng.choice(pool, size=min(n, len(pool)), replace=False)
    return np.unravel_index(picked, shape)


def _optimum_spot_check(model: Any, grid: TableGrid, box, optimiser: Optimiser,
                        stored: tuple[np.ndarray, ...], n: int = SPOT_CHECK_NODES) -> str | None:
    """The optimiser rerun at ``n`` random (slope, slip) nodes against the ``stored``
    (e_opt, H_opt, T_D_opt) arrays; what disagrees, or None."""
    s, i = _spot_nodes(grid.shape[:2], n)
    opt = optimiser(model, grid.nodes(0)[s], grid.nodes(1)[i],
                    eccentricity_bounds=tuple(box[0]), hook_height_bounds=tuple(box[1]))
    for name, got, want in zip(("e_opt", "H_opt", "T_D_opt"),
                               (opt.eccentricity, opt.hook_height, opt.tractive_effort),
                               (v[s, i] for v in stored), strict=True):
        got = np.asarray(got, dtype=np.float64)
        bad = ~np.isclose(got, want, rtol=SPOT_CHECK_RTOL, atol=SPOT_CHECK_RTOL)
        if bad.any():
            k = int(np.argmax(bad))
            return f"{name} at (slope, slip) node ({s[k]}, {i[k]}): stored {want[k]!r}, " \
                   f"computed {got[k]!r}"
    return None


def _not_beaten(grid: TableGrid, values: np.ndarray, box, e_opt, h_opt, t_opt,
                min_front_load: float | None = None) -> np.ndarray:
    """(e_opt, H_opt, T_D_opt) raised to the best feasible *node* inside ``box`` (with
    W_f >= ``min_front_load`` [N] if given), so that multilinear interpolation inside the
    box can never beat the stored optimum at an admissible node."""
    e_nodes, h_nodes = grid.nodes(2), grid.nodes(3)
    tol_e = 1e-9 + 1e-9 * abs(e_nodes).max()
    in_e = (e_nodes >= box[0][0] - tol_e) & (e_nodes <= box[0][1] + tol_e)
    in_h = (h_nodes >= box[1][0] - 1e-9) & (h_nodes <= box[1][1] + 1e-9)
    td = values[..., 0].copy()
    td[values[..., -1] < 0.5] = -np.inf
    if min_front_load is not None:
        td[values[..., CH["front_load"]] < min_front_load] = -np.inf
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
        raise ValueError(f"no feasible (e, H) inside the box {box} at some (slope, slip)")
    return np.stack([e_opt, h_opt, t_opt], axis=-1)


class ResponseTable:
    """Tabulated model response on a :class:`TableGrid`, with the safety-box optimum.

    Parameters
    ----------
    grid : TableGrid
    values : ndarray, shape ``grid.shape + (len(MODEL_CHANNELS),)``
        The model quantities at the nodes (infeasible nodes filled from the nearest
        feasible node, with ``feasible`` = 0).
    optimum : ndarray, shape ``grid.shape[:2] + (3,)``
        (e_opt [-], H_opt [cm], T_D_opt [N]) over the safety box at each (slope, slip)
        node.
    model_key : str
        :func:`~slope_env.envs.table.model_identity` of the model that produced the
        values (its ``cache_key`` and a hash of its source code).

    Use :func:`get_table` to get one; the environments expose theirs as
    ``env.unwrapped.table``.
    """

    def __init__(self, grid: TableGrid, values: np.ndarray, optimum: np.ndarray,
                 model_key: str, build_seconds: float = float("nan")) -> None:
        values = np.asarray(values, dtype=np.float64)
        optimum = np.asarray(optimum, dtype=np.float64)
        if values.shape != grid.shape + (len(MODEL_CHANNELS),):
            raise ValueError(f"values shape {values.shape} does not match grid {grid.shape}")
        if optimum.shape != grid.shape[:2] + (3,):
            raise ValueError(f"optimum shape {optimum.shape} does not match grid {grid.shape}")
        if not (np.isfinite(values).all() and np.isfinite(optimum).all()):
            raise ValueError("table values must be finite")
        self.grid = grid
        self.values = values
        self.optimum_values = optimum
        self.model_key = model_key
        self.build_seconds = build_seconds
        self.key = table_key(model_key, grid)
        self.checksum: str | None = None  # of the cache file it was loaded from
        self.flat = self.flat_with(np.concatenate([optimum, optimum[..., 2:3]], axis=-1))
        self.interpolator = Interpolator(grid, self.flat, same_as=SAME_AS)
        self.slopes, self.slip_ratios, self.eccentricities, self.hook_heights = (
            grid.nodes(k) for k in range(4))

    def flat_with(self, optimum: np.ndarray) -> np.ndarray:
        """The ``(n_nodes, len(CHANNELS))`` interpolation array of this table's values
        with ``optimum`` (shape ``grid.shape[:2] + (4,)``: the :data:`OPTIMUM_CHANNELS`
        at each (slope, slip) node, e.g. a task's own optimum) broadcast along e, H.
        Columns beyond the four (a task's extra per-(slope, slip) channels, e.g.
        :data:`~slope_env.envs.table.grid.UNCONSTRAINED_CHANNELS`) are appended after
        :data:`CHANNELS` in order."""
        optimum = np.asarray(optimum, dtype=np.float64)
        k = optimum.shape[-1]
        if k < len(OPTIMUM_CHANNELS) or optimum.shape[:2] != self.grid.shape[:2]:
            raise ValueError(f"optimum shape {optimum.shape}: needs {self.grid.shape[:2]} + "
                             f"(>= {len(OPTIMUM_CHANNELS)},)")
        opt4 = np.broadcast_to(optimum[:, :, None, None, :], self.grid.shape + (k,))
        return np.ascontiguousarray(
            np.concatenate([self.values, opt4], axis=-1).reshape(-1, len(MODEL_CHANNELS) + k))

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
        the optimiser's result at the table's (slope, slip) nodes, bilinearly
        interpolated (exact at the nodes). Inputs outside the grid are clamped.
        """
        s, i = np.broadcast_arrays(np.asarray(slope, dtype=np.float64),
                                   np.asarray(slip_ratio, dtype=np.float64))
        v = bilinear(self.slopes, self.slip_ratios, self.optimum_values, s, i)
        return v[..., 0], v[..., 1], v[..., 2]

    def max_error(self, model: Any, n_points: int = 400, seed: int = 0) -> dict[str, float]:
        """Worst absolute interpolation error against ``model.solve`` on random points.

        Points are uniform in the grid's box; infeasible points (per the model, after
        :func:`~slope_env.model.retry.robust_solve`'s retries) and points in cells
        touching an infeasible node are skipped (counted in ``n_infeasible``). Returns
        ``{channel: worst |table - exact|}`` for the model channels (N, cm, -, rad) plus
        ``n_points`` and ``n_infeasible``.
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

    def spot_check(self, model: TractionModelLike, optimiser: Optimiser | None = None,
                   n: int = SPOT_CHECK_NODES) -> str | None:
        """Solve ``model`` at ``n`` random feasible nodes and rerun ``optimiser`` at ``n``
        random (slope, slip) nodes; say where the table disagrees (None: it agrees). The
        solves are the build's own (a point's steady state does not depend on its batch),
        so the model channels must agree bit for bit."""
        flat = self.values.reshape(-1, len(MODEL_CHANNELS))
        nodes = _spot_nodes(self.grid.shape, n, np.flatnonzero(flat[:, -1] > 0.5))
        pts = [self.grid.nodes(k)[nodes[k]] for k in range(4)]
        got = robust_solve(model, pts[0], pts[2], pts[3], pts[1])
        stored = self.values[nodes]
        if not np.all(got["feasible"]):
            return "a node stored feasible is infeasible"
        for k, name in enumerate(MODEL_CHANNELS[:-1]):
            bad = np.asarray(got[name]) != stored[:, k]
            if bad.any():
                j = int(np.argmax(bad))
                return (f"{name} at node {tuple(int(v[j]) for v in nodes)}: stored "
                        f"{stored[j, k]!r}, solved {got[name][j]!r}")
        box = (tuple(self.grid.safety_eccentricity), tuple(self.grid.safety_hook_height))
        s, i = _spot_nodes(self.grid.shape[:2], n)
        opt = (optimiser or default_optimiser())(
            model, self.grid.nodes(0)[s], self.grid.nodes(1)[i],
            eccentricity_bounds=box[0], hook_height_bounds=box[1])
        raw = [np.asarray(v, dtype=np.float64)[None] for v in
               (opt.eccentricity, opt.hook_height, opt.tractive_effort)]
        want = _not_beaten(self.grid, self.values[s, i][None], box, *raw)[0]
        have = self.optimum_values[s, i]
        bad = ~np.isclose(have, want, rtol=SPOT_CHECK_RTOL, atol=SPOT_CHECK_RTOL)
        if bad.any():
            j, c = np.unravel_index(int(np.argmax(bad)), bad.shape)
            return (f"{('e_opt', 'H_opt', 'T_D_opt')[c]} at (slope, slip) node ({s[j]}, "
                    f"{i[j]}): stored {have[j, c]!r}, computed {want[j, c]!r}")
        return None

    def corner_index(self, flat_index: int) -> tuple[int, int, int, int]:
        return tuple(int(v) for v in np.unravel_index(flat_index, self.grid.shape))

    # -- construction ----------------------------------------------------------------
    @classmethod
    def build(cls, model: TractionModelLike, grid: TableGrid, chunk: int = 20000,
              directory: Path | None = None, optimiser: Optimiser | None = None
              ) -> ResponseTable:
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
        box = (tuple(grid.safety_eccentricity), tuple(grid.safety_hook_height))
        raw = _optimiser_nodes(model, grid, box, optimiser or default_optimiser(), directory)
        optimum = _not_beaten(grid, values, box, *(v.copy() for v in raw))
        secs = time.perf_counter() - t0
        log.info("table: built %d nodes in %.1f s", n, secs)
        return cls(grid, values, optimum, model_identity(model), build_seconds=secs)

    # -- persistence -----------------------------------------------------------------
    def _meta(self) -> dict[str, Any]:
        return {"format": TABLE_FORMAT, "key": self.key, "model_key": self.model_key,
                "grid": self.grid.spec(), "channels": list(MODEL_CHANNELS)}

    def save(self, path: Path) -> str:
        """Write atomically, with the key, grid spec and a checksum of the arrays (returned)."""
        return write_arrays(Path(path), {"values": self.values, "optimum": self.optimum_values},
                            dict(self._meta(), build_seconds=self.build_seconds))

    @classmethod
    def load(cls, path: Path, model_key: str, grid: TableGrid) -> ResponseTable:
        """Load and verify a saved table (raises on any mismatch)."""
        expect = {"format": TABLE_FORMAT, "key": table_key(model_key, grid),
                  "model_key": model_key, "grid": grid.spec(),
                  "channels": list(MODEL_CHANNELS)}
        arrays, meta = read_arrays(Path(path), expect, ("values", "optimum"))
        secs = meta.get("build_seconds")
        table = cls(grid, arrays["values"], arrays["optimum"], model_key,
                    build_seconds=float(secs) if isinstance(secs, int | float) else math.nan)
        table.checksum = meta["checksum"]
        return table

    @classmethod
    def load_or_build(cls, model: TractionModelLike, grid: TableGrid,
                      directory: Path | None = None, rebuild: bool = False,
                      optimiser: Optimiser | None = None) -> ResponseTable:
        """The cached table for (model, grid), building and caching it if needed."""
        directory = Path(directory) if directory is not None else cache_dir()
        identity = model_identity(model)
        path = directory / f"response-{table_key(identity, grid)}.npz"
        if path.exists() and not rebuild:
            try:
                table = cls.load(path, identity, grid)
                if not is_trusted(path, table.checksum):  # not built or checked here
                    problem = table.spot_check(model, optimiser)
                    if problem is not None:
                        raise ValueError(f"a spot check against the model disagrees: {problem}")
                    mark_trusted(path, table.checksum)
                mark_used(path)
                return table
            except Exception as err:  # noqa: BLE001 -- any unusable file is rebuilt
                warnings.warn(f"slope_env: table cache {path} unusable ({err!r}); rebuilding",
                              TableCacheWarning, stacklevel=2)
        log.info("table: building %s (%s nodes)", path.name, int(np.prod(grid.shape)))
        table = cls.build(model, grid, directory=directory, optimiser=optimiser)
        try:
            mark_trusted(path, table.save(path))
            prune_cache(directory, keep=[path])
        except OSError as err:
            log.warning("table: could not write cache %s: %s", path, err)
        return table


def get_table(model: TractionModelLike, grid: TableGrid, directory: Path | None = None,
              optimiser: Optimiser | None = None) -> ResponseTable:
    """The table for (model, grid): from this process's memo, the disk cache, or built."""
    key = table_key(model_identity(model), grid)
    return memo("table", key,
                      lambda: ResponseTable.load_or_build(model, grid, directory,
                                                          optimiser=optimiser))


def box_optimum(table: ResponseTable, model: TractionModelLike,
                box: tuple[tuple[float, float], tuple[float, float]],
                directory: Path | None = None, optimiser: Optimiser | None = None
                ) -> np.ndarray:
    """(e_opt, H_opt, T_D_opt) over another ``box`` = ((e_lo, e_hi), (H_lo, H_hi)) at the
    table's (slope, slip) nodes, shape ``grid.shape[:2] + (3,)``: the optimiser's result
    raised to the best feasible node inside the box (so interpolated T_D inside the box
    never beats it). For tasks whose objective looks beyond the safety box."""
    directory = Path(directory) if directory is not None else cache_dir()
    raw = _optimiser_nodes(model, table.grid, box, optimiser or default_optimiser(),
                           directory)
    return _not_beaten(table.grid, table.values, box, *(v.copy() for v in raw))


def constrained_box_optimum(table: ResponseTable, model: TractionModelLike,
                            box: tuple[tuple[float, float], tuple[float, float]],
                            optimiser: Optimiser, min_front_load: float,
                            directory: Path | None = None) -> np.ndarray:
    """:func:`box_optimum` under a front-axle-load constraint: ``optimiser`` (e.g. the
    env's front-load optimiser on :func:`slope_env.model.constrained.constrained_optimum`)
    at the table's (slope, slip) nodes, raised to the best feasible node of the box with
    W_f >= ``min_front_load`` [N]; shape ``grid.shape[:2] + (3,)``."""
    directory = Path(directory) if directory is not None else cache_dir()
    raw = _optimiser_nodes(model, table.grid, box, optimiser, directory)
    return _not_beaten(table.grid, table.values, box, *(v.copy() for v in raw),
                       min_front_load=min_front_load)
