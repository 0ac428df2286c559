"""The (e, H) lattice the bound is searched on, and the table's values over it.

At fixed slope and slip the env's multilinear table interpolation is *bilinear* in
(e, H) inside each table cell. The lattice refines the table's (e, H) node lines (every
table line is a lattice line, so every lattice cell lies inside one table cell), with a
spacing that divides the actuator's rate where it can. Two consequences the bound rests on:

* a value at a lattice node is the env's own interpolated value there (the table reduced
  to (e, H) at the step's slope and slip, then interpolated linearly along each axis:
  the same multilinear form, rounded differently by ~1e-16 relative);
* over a lattice cell a bilinear function takes its maximum at one of the four corners,
  so the corners bound every point of the cell.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from slope_env.envs.table.grid import CH, TableGrid

#: The channels the reward and cost rules read (``v[CH[name]]``).
RULE_CHANNELS = ("tractive_effort", "front_load", "rear_load", "feasible")


def _whole(w: float) -> bool:
    return abs(w - round(w)) < 1e-9


def _refinement(table_step: float, rate: float, per_rate: int, cells: bool = False) -> int:
    """Subdivisions m of a table spacing so that the lattice step table_step/m is at most
    rate/per_rate and, where some m up to twice the least does it, divides the rate.

    ``cells`` (the upper side's lattice): where no such m divides the rate, the m up to
    that least one whose cells a sustained move crosses most nearly at the rate: a cell
    chain may move 1 + floor(w) cells per action where the rate is w steps, so the
    relaxation's speed is (1 + floor(w)) / w times the rate, least for w just below a
    whole number."""
    m0 = max(1, math.ceil(table_step * per_rate / rate - 1e-9))
    for m in range(m0, 2 * m0 + 1):
        if _whole(rate * m / table_step):
            return m
    if not cells:
        return m0

    def speed(m: int) -> float:
        w = rate * m / table_step
        return (round(w) if _whole(w) else 1 + math.floor(w + 1e-9)) / w

    return min(range(1, m0 + 1), key=lambda m: (speed(m), -m))


@dataclass(frozen=True)
class Lattice:
    """Node coordinates e [-] and H [cm] and the reach of one action in lattice steps.

    ``node_reach``: a node reaches the nodes within that many steps on each axis (an
    exact reachability: the step is at most the rate). ``cell_reach``: a cell may reach
    the cells within that many on each axis (an over-approximation: some point of one
    cell is within the rate of some point of the other).
    """

    eccentricity: np.ndarray
    hook_height: np.ndarray
    node_reach: tuple[int, int]
    cell_reach: tuple[int, int]
    table_index: tuple[np.ndarray, np.ndarray]  # each node's table cell (lower corner)
    table_fraction: tuple[np.ndarray, np.ndarray]  # its fraction inside that cell

    @property
    def shape(self) -> tuple[int, int]:
        return (len(self.eccentricity), len(self.hook_height))


def make_lattice(grid: TableGrid, eccentricity_range: tuple[float, float],
                 hook_height_range: tuple[float, float], rates: tuple[float, float],
                 per_rate: tuple[int, int], slack: tuple[float, float] = (0.0, 0.0),
                 cells: bool = False) -> Lattice:
    """The lattice over the mechanism's range, ``per_rate[j]`` steps (at least) per rate
    on axis j (e, H). ``slack`` widens the cells' reach (e.g. the env's snap tolerance);
    ``cells``: the upper side's lattice (see :func:`_refinement`)."""
    axes, node_reach, cell_reach, index, frac = [], [], [], [], []
    safety = (grid.safety_eccentricity, grid.safety_hook_height)
    for j, (rng, rate, k, tol) in enumerate(zip((eccentricity_range, hook_height_range),
                                                 rates, per_rate, slack, strict=True)):
        lo_t, hi_t, n_t = grid.axes[2 + j]
        step_t = (hi_t - lo_t) / (n_t - 1)
        m = _refinement(step_t, rate, k, cells)
        step = step_t / m
        first = math.ceil((rng[0] - lo_t) / step - 1e-9)
        last = math.floor((rng[1] - lo_t) / step + 1e-9)
        n = np.arange(first, last + 1)
        nodes = lo_t + n * step
        if abs(nodes[0] - rng[0]) > 1e-9 * step or abs(nodes[-1] - rng[1]) > 1e-9 * step:
            # the cells must cover the whole range, the nodes must include its ends
            raise ValueError(f"the mechanism range {rng} does not start and end on the "
                             f"table's lines (axis {('e', 'H')[j]}: {lo_t}..{hi_t}, "
                             f"{n_t} nodes)")
        nodes[0], nodes[-1] = rng
        # the table's own lines and the safety limits exactly (a node 1 ulp outside the
        # box would be penalised)
        on_table = n % m == 0
        nodes[on_table] = grid.nodes(2 + j)[n[on_table] // m]
        for limit in safety[j]:
            nodes[np.abs(nodes - limit) <= 1e-9 * step] = limit
        cell = np.minimum(n // m, n_t - 2)
        axes.append(nodes)
        index.append(cell.astype(np.intp))
        frac.append((n - cell * m) / m)
        w = rate / step
        node_reach.append(int(math.floor(w + 1e-9)))
        # Where the rate is a whole number w of steps, a point's cell index
        # floor((x - low + slack) / step) moves by at most w per action, a snap onto a
        # lattice line included (slack < step / 2); otherwise by up to w + 1.
        exact = abs(w - round(w)) < 1e-9 and tol < 0.5 * step
        cell_reach.append(int(round(w)) if exact else 1 + int(math.floor((rate + tol) / step
                                                                          + 1e-9)))
    return Lattice(axes[0], axes[1], tuple(node_reach), tuple(cell_reach),
                   tuple(index), tuple(frac))


def node_lattice(grid: TableGrid, eccentricity_range: tuple[float, float],
                 hook_height_range: tuple[float, float], rates: tuple[float, float],
                 per_rate: tuple[int, int], slack: tuple[float, float] = (0.0, 0.0)
                 ) -> Lattice:
    """The lower side's lattice: :func:`make_lattice`'s, except on an axis where its step
    does not divide the rate (a slow actuator: the table's lines admit no such step). There
    the nodes lie every rate/per_rate from the range's low end (and at its high end), off
    the table's lines, so a node path moves at the full rate: a node's value is the table's
    interpolation there all the same (:func:`node_values`)."""
    base = make_lattice(grid, eccentricity_range, hook_height_range, rates, per_rate, slack)
    axes = [base.eccentricity, base.hook_height]
    reach, index, frac = list(base.node_reach), list(base.table_index), list(base.table_fraction)
    for j, (rng, rate, k) in enumerate(zip((eccentricity_range, hook_height_range), rates,
                                           per_rate, strict=True)):
        step = float(np.min(np.diff(axes[j])))
        if _whole(rate / step):
            continue
        step = rate / k
        nodes = rng[0] + step * np.arange(math.floor((rng[1] - rng[0]) / step + 1e-9) + 1)
        if nodes[-1] < rng[1] - 1e-9 * step:
            nodes = np.append(nodes, rng[1])
        nodes[-1] = min(nodes[-1], rng[1])
        table = grid.nodes(2 + j)
        cell = np.clip(np.searchsorted(table, nodes, side="right") - 1, 0, len(table) - 2)
        axes[j], reach[j] = nodes, k
        index[j] = cell.astype(np.intp)
        frac[j] = (nodes - table[cell]) / (table[cell + 1] - table[cell])
    return Lattice(axes[0], axes[1], tuple(reach), tuple(reach), tuple(index), tuple(frac))


def detent_lattice(grid: TableGrid, eccentricity_range: tuple[float, float],
                   hook_height_range: tuple[float, float], rates: tuple[float, float],
                   pitches: tuple[float, float]) -> Lattice:
    """The lattice of a mechanism on detents (``mechanism_detents``): its nodes are the
    detents, computed as the env places the mechanism (range low + k pitch,
    :func:`slope_env.envs._setup.detent_position`), so they are its positions bit for bit,
    and a node reaches the nodes within one rate. Every position the mechanism can take is
    a node: a search over these nodes is exact."""
    axes, reach, index, frac = [], [], [], []
    for j, ((lo, hi), rate, pitch) in enumerate(zip((eccentricity_range, hook_height_range),
                                                    rates, pitches, strict=True)):
        count = int(round((hi - lo) / pitch))
        nodes = np.minimum(lo + np.arange(count + 1) * pitch, hi)
        table = grid.nodes(2 + j)
        cell = np.clip(np.searchsorted(table, nodes, side="right") - 1, 0, len(table) - 2)
        axes.append(nodes)
        reach.append(int(round(rate / pitch)))
        index.append(cell.astype(np.intp))
        frac.append((nodes - table[cell]) / (table[cell + 1] - table[cell]))
    return Lattice(axes[0], axes[1], tuple(reach), tuple(reach), tuple(index), tuple(frac))


def subdivide(grid: TableGrid, lattice: Lattice, factors: tuple[int, int],
              rates: tuple[float, float], slack: tuple[float, float] = (0.0, 0.0)) -> Lattice:
    """The upper side's ``lattice`` with every cell split into ``factors[0]`` x
    ``factors[1]`` cells: its lines are kept exactly (a fine cell lies in one of its cells,
    fine index // factor = its cell's index) and the cell reach is :func:`make_lattice`'s
    for the finer step."""
    axes, node_reach, cell_reach, index, frac = [], [], [], [], []
    for j, (nodes, m, rate, tol) in enumerate(zip((lattice.eccentricity, lattice.hook_height),
                                                  factors, rates, slack, strict=True)):
        part = np.arange(m) / m
        fine = np.append((nodes[:-1, None] + np.diff(nodes)[:, None] * part[None, :]).ravel(),
                         nodes[-1])
        step = float(np.min(np.diff(fine)))
        table = grid.nodes(2 + j)
        cell = np.clip(np.searchsorted(table, fine, side="right") - 1, 0, len(table) - 2)
        axes.append(fine)
        index.append(cell.astype(np.intp))
        frac.append((fine - table[cell]) / (table[cell + 1] - table[cell]))
        w = rate / step
        node_reach.append(int(math.floor(w + 1e-9)))
        exact = _whole(w) and tol < 0.5 * step
        cell_reach.append(int(round(w)) if exact else 1 + int(math.floor((rate + tol) / step
                                                                          + 1e-9)))
    return Lattice(axes[0], axes[1], tuple(node_reach), tuple(cell_reach), tuple(index),
                   tuple(frac))


def subdivide_values(x: np.ndarray, factor: int, axis: int) -> np.ndarray:
    """Values at the nodes of an axis (``axis`` of ``x``, consecutive nodes) interpolated
    linearly to the ``factor`` times finer nodes of its subdivision (:func:`subdivide`)."""
    if factor == 1:
        return x
    x = np.moveaxis(x, axis, 0)
    w = (np.arange(factor) / factor).reshape((1, factor) + (1,) * (x.ndim - 1))
    inner = (x[:-1, None] * (1.0 - w) + x[1:, None] * w).reshape((-1,) + x.shape[1:])
    return np.moveaxis(np.concatenate([inner, x[-1:]]), 0, axis)


def reduce_table(grid: TableGrid, flat: np.ndarray, slope: np.ndarray, slip: np.ndarray,
                 channels: tuple[int, ...]) -> np.ndarray:
    """The table at each (slope, slip) pair, as the env interpolates it (clamped to the
    grid): shape ``(K, n_e_table, n_H_table, len(channels))``."""
    shape = grid.shape
    tab = flat[:, list(channels)].reshape(shape + (len(channels),))
    idx, w = [], []
    for axis, x in ((0, slope), (1, slip)):
        lo, hi, n = grid.axes[axis]
        u = (np.asarray(x, dtype=np.float64) - lo) * ((n - 1) / (hi - lo))
        k = np.clip(np.floor(u), 0, n - 2).astype(np.intp)
        f = np.where(u <= 0.0, 0.0, np.where(u >= n - 1, 1.0, u - k))
        idx.append(k)
        w.append(f)
    (k0, k1), (f0, f1) = idx, w
    g0, g1 = 1.0 - f0, 1.0 - f1
    out = ((g0 * g1)[:, None, None, None] * tab[k0, k1]
           + (g0 * f1)[:, None, None, None] * tab[k0, k1 + 1]
           + (f0 * g1)[:, None, None, None] * tab[k0 + 1, k1]
           + (f0 * f1)[:, None, None, None] * tab[k0 + 1, k1 + 1])
    return out


#: Steps of a block of :func:`node_values` (its temporaries: two such blocks of the result).
NODE_BLOCK = 8


def node_values(lattice: Lattice, reduced: np.ndarray, out: np.ndarray | None = None,
                boxes: np.ndarray | None = None) -> np.ndarray:
    """The reduced tables (``reduce_table``) at every lattice node:
    ``(K, n_e, n_H, channels)`` (written into ``out`` if given): linear along H, then
    along e, :data:`NODE_BLOCK` steps at a time (temporaries of a block's size, memory
    read in order: the fancy index's result is made contiguous first). ``boxes`` (K, 4)
    (e0, e1, h0, h1), nondecreasing boxes of nodes per step: only the nodes of each block's
    last box are computed, the others set to NaN."""
    i, f = lattice.table_index[1], lattice.table_fraction[1][:, None]
    along_h = np.ascontiguousarray(reduced[:, :, i] * (1.0 - f) + reduced[:, :, i + 1] * f)
    cells = lattice.table_index[0]
    w = lattice.table_fraction[0][None, :, None, None]
    if out is None:
        out = np.empty((reduced.shape[0], len(cells)) + along_h.shape[2:])
    steps = reduced.shape[0]
    for k in range(0, steps, NODE_BLOCK):
        e0, e1, h0, h1 = ((0, len(cells), 0, along_h.shape[2]) if boxes is None
                          else boxes[min(k + NODE_BLOCK, steps) - 1])
        if boxes is not None:
            block = out[k:k + NODE_BLOCK]
            block[:, :e0] = np.nan
            block[:, e1:] = np.nan
            block[:, e0:e1, :h0] = np.nan
            block[:, e0:e1, h1:] = np.nan
        part = along_h[k:k + NODE_BLOCK, :, h0:h1]
        o = out[k:k + NODE_BLOCK, e0:e1, h0:h1]
        c, we = cells[e0:e1], w[:, e0:e1]
        np.multiply(part[:, c], 1.0 - we, out=o)
        o += we * part[:, c + 1]
    return out


def rule_channels() -> tuple[int, ...]:
    return tuple(CH[name] for name in RULE_CHANNELS)
