"""The hindsight bound of an env's episodes: the best return any controller can reach.

An episode's exogenous trajectory (:mod:`.trajectory`) does not depend on the actions, so
the best return over *every* controller — even one that knows the whole route in advance
— is a deterministic optimal-control problem over the mechanism path (e, H), under the
actuator rates, the mechanism's range and the task's cost limit. :func:`hindsight_bound`
solves it from both sides on each episode (:mod:`.dp`):

* ``lower``: the return the env itself gives to the search's action sequence, replayed
  from the episode's seed (the env confirms it; the sequence is returned);
* ``upper``: a relaxation that over-estimates every controller's return.

No controller's return on the episode can exceed ``upper``; ``lower`` is reached by one.
"""

from __future__ import annotations

import dataclasses
import logging
import math
import multiprocessing
import os
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from typing import Any

import numpy as np

from slope_env.envs._core import action_toward

from .dp import (
    ROUNDING_MARGIN,
    Episodes,
    alive_cells,
    budget_of,
    lattice_slack,
    lower,
    refined_paths,
    refines,
    surfaces,
    track_constraint,
    upper,
    upper_on_alive,
)
from .lattice import Lattice, detent_lattice, make_lattice, node_lattice, subdivide
from .refine import FINE_SCHEDULE, NODE_PATH_SCHEDULE, SCHEDULE
from .trajectory import (
    BoundError,
    Trajectory,
    make_episode_env,
    record_trajectories,
    refuse_while_a_worker_starts,
)
from .vertex import (
    alive_node_search,
    choose_multipliers,
    hinged,
    node_alive,
    node_upper,
    searches_alive,
    vertex_bounds,
)

log = logging.getLogger("slope_env.hindsight")

#: Lattice steps per actuator rate on the (e, H) axes: the defaults, measured to give a
#: gap under 1e-3 of the return on the registered ids (docs/bound.md); a front-load
#: constraint's optimum lies on the line W_f = f W, off the lattice, so the lower side's
#: e is refined more (the upper side's first search only prunes, its second sets the
#: precision: :data:`UPPER_STEPS_PER_RATE`).
DEFAULT_PER_RATE = (2, 7)
CONSTRAINED_PER_RATE = (4, 7)
#: The relaxation's first search (cells) where no ``per_rate`` is given: it only prunes
#: the second search, which gives the same value on any first lattice wherever that value
#: is above the replayed return, so its cells are one rate wide in e (half the cells of
#: :data:`DEFAULT_PER_RATE`'s: the same upper values for less CPU, docs/bound.md, "A
#: second round of kernels"). The vertex bound's nodes stay
#: :data:`DEFAULT_PER_RATE`'s: there the lattice is the bound's precision.
PRUNING_PER_RATE = (1, 7)
#: The finest default lattice step on each axis (e [-], H [cm]): with slow actuators a
#: step of rate / per_rate would make the lattice too dense to search (docs/bound.md).
MIN_STEP = (1.0 / 600.0, 1.0 / 3.0)
#: The lower side's finest step where a set's widest episodes are searched again
#: (:func:`tighten`): a quarter of :data:`MIN_STEP` in e, so a slow e actuator gets the
#: front-load rule's 4 nodes per rate there (docs/bound.md, "Tightening a set").
FINE_MIN_STEP = (1.0 / 2400.0, 1.0 / 3.0)


@dataclass(frozen=True)
class EpisodeBound:
    """The bound of one episode. ``lower`` is the env's return of ``actions`` replayed from
    ``seed`` (cost ``lower_cost``); ``upper`` over-estimates every controller's return."""

    seed: int
    lower: float
    upper: float
    lower_cost: float
    search_value: float
    actions: np.ndarray  # (n_steps, 2) in [-1, 1]

    @property
    def gap(self) -> float:
        return self.upper - self.lower


def setup_of(env: Any) -> Any:
    setup = getattr(env.unwrapped, "setup", None)
    if setup is None or not hasattr(setup, "grid"):
        raise BoundError(f"{env.unwrapped!r} is not a SlopeTraction env: the hindsight bound "
                         "needs its response table")
    if setup.exact:
        raise BoundError("the hindsight bound is computed on the response table; exact=True "
                         "solves the model per step instead")
    return setup


def _flat_of(setup: Any, soil: int) -> np.ndarray:
    if setup.pool is None:
        return setup.interpolator.flat
    setup.pool.table(soil)  # builds the member's rows if this process has not yet
    n = setup.pool.n_nodes
    return setup.interpolator.flat[soil * n:(soil + 1) * n]


def episodes_of(setup: Any, trajectories: Sequence[Trajectory]) -> Episodes:
    """The recorded ``trajectories`` as the search reads them."""
    return Episodes(slope=np.stack([t.slope for t in trajectories]),
                    slip_ratio=np.stack([t.slip_ratio for t in trajectories]),
                    flats=[_flat_of(setup, t.soil) for t in trajectories],
                    start=np.array([t.start for t in trajectories]))


def replay(env: Any, seed: int, path: np.ndarray) -> tuple[float, float, np.ndarray]:
    """Step ``env`` from ``seed`` towards each (e, H) of ``path`` until the episode ends
    (NaN rows: the search's episode has ended; raises :class:`BoundError` if the env's
    has not); returns (return, cost, the actions taken)."""
    setup = setup_of(env)
    _, info = env.reset(seed=int(seed))
    e, h = float(info["eccentricity"]), float(info["hook_height"])
    total, cost, actions = 0.0, 0.0, []
    for t in range(path.shape[0]):
        if np.isnan(path[t, 0]):
            raise BoundError(f"seed {seed}: the path ends at step {t} but the episode goes "
                             "on (the env did not terminate where the search did)")
        a = action_toward(setup, e, h, path[t, 0], path[t, 1])
        _, r, terminated, truncated, info = env.step(a)
        actions.append(a)
        total += float(r)
        cost += float(info["cost"])
        e, h = float(info["eccentricity"]), float(info["hook_height"])
        if terminated or truncated:
            break
    return total, cost, np.asarray(actions).reshape(-1, 2)


def default_per_rate(setup: Any, cells: bool = False,
                     min_step: tuple[float, float] = MIN_STEP,
                     pruning: bool = False) -> tuple[int, int]:
    """The task's lattice steps per rate: :data:`DEFAULT_PER_RATE` (the lower side's
    under a front-load rule: :data:`CONSTRAINED_PER_RATE`; ``cells``: the upper side's;
    ``pruning``: the relaxation's first search, :data:`PRUNING_PER_RATE`), fewer where
    that would make the step finer than ``min_step`` (slow actuators; at least one step
    per rate)."""
    base = (PRUNING_PER_RATE if pruning
            else DEFAULT_PER_RATE if setup.front_load_fraction is None or cells
            else CONSTRAINED_PER_RATE)
    rates = (setup.eccentricity_rate, setup.hook_height_rate)
    return tuple(max(1, min(k, math.floor(rate / least + 1e-9)))
                 for k, rate, least in zip(base, rates, min_step, strict=True))


def lattice_for(setup: Any, per_rate: tuple[int, int] | None = None, cells: bool = False,
                min_step: tuple[float, float] = MIN_STEP, pruning: bool = False) -> Lattice:
    """The search lattice of ``setup`` (``per_rate`` None: :func:`default_per_rate` with
    ``min_step`` and ``pruning``);
    ``cells``: the upper side's (:func:`.lattice.make_lattice`), else the lower side's
    (:func:`.lattice.node_lattice`; on a mechanism with detents
    :func:`.lattice.detent_lattice`, whatever ``per_rate`` None or the detents' own)."""
    detents = getattr(setup, "mechanism_detents", None)
    if detents is not None and not cells:
        rates = (setup.eccentricity_rate, setup.hook_height_rate)
        own = tuple(int(round(r / p)) for r, p in zip(rates, detents, strict=True))
        if per_rate is not None and tuple(per_rate) != own:
            raise ValueError(f"per_rate={per_rate!r}: on a mechanism with detents the lower "
                             f"search's nodes are the detents ({own} per rate)")
        return detent_lattice(setup.grid, setup.eccentricity_range, setup.hook_height_range,
                              rates, detents)
    if per_rate is None:
        per_rate = default_per_rate(setup, cells, min_step, pruning)
    args = (setup.grid, setup.eccentricity_range, setup.hook_height_range,
            (setup.eccentricity_rate, setup.hook_height_rate), per_rate, lattice_slack(setup))
    return make_lattice(*args, cells=True) if cells else node_lattice(*args)


#: Lattice steps per actuator rate the upper side's second search reaches on each axis:
#: the cells a path above the replayed return can pass are split until a rate spans at
#: least this many (docs/bound.md).
UPPER_STEPS_PER_RATE = 8
#: The summed gap :func:`hindsight_bound` tightens a set of episodes' bound to, as a share
#: of the magnitude of their summed lower value (the issue's target, docs/bound.md): while
#: the set is over it, its widest-gap episodes get a second upper search at
#: :data:`FINE_UPPER_STEPS_PER_RATE` (about half the gap, 3.4 times the CPU: measured on
#: anticipation v1's widest episodes).
GAP_TARGET = 1e-3
FINE_UPPER_STEPS_PER_RATE = 16
#: A round of :func:`tighten` that closes less than this share of the gaps it searched
#: ends it (the gap is then not the cells' size, as on energy v0's priced moves).
MIN_CLOSED_SHARE = 0.25
#: The most episodes the first round of :func:`tighten` searches again (so that a gap a
#: finer search does not close costs one round of this many, not the whole set); each
#: next round may take twice the last one's most.
EPISODES_PER_ROUND = 8


def upper_factors(setup: Any, cells: Lattice, steps_per_rate: int = UPPER_STEPS_PER_RATE
                  ) -> tuple[int, int]:
    """How many times the upper side's second search splits each axis of ``cells`` so
    that a rate spans at least ``steps_per_rate`` steps."""
    rates = (setup.eccentricity_rate, setup.hook_height_rate)
    steps = (float(np.min(np.diff(cells.eccentricity))), float(np.min(np.diff(cells.hook_height))))
    return tuple(max(1, math.ceil(steps_per_rate * step / rate - 1e-9))
                 for rate, step in zip(rates, steps, strict=True))


#: Memory the search may hold for one chunk of episodes [bytes]: the chunk shrinks (to one
#: episode at least) on a dense lattice.
CHUNK_BYTES = 600 * 2**20


def bound_trajectories(env: Any, trajectories: Sequence[Trajectory],
                       per_rate: tuple[int, int] | None = None, chunk: int = 4,
                       upper_steps: int = UPPER_STEPS_PER_RATE, fine_lower: bool = False
                       ) -> list[EpisodeBound]:
    """:func:`hindsight_bound` on recorded trajectories of ``env``'s episodes, ``chunk``
    at a time (fewer where :data:`CHUNK_BYTES` asks), the upper side's second search at
    ``upper_steps`` lattice steps per rate (:func:`upper_factors`); ``fine_lower``: the
    lower side's nodes no coarser than :data:`FINE_MIN_STEP` and its path refined by
    :data:`.refine.FINE_SCHEDULE` (:func:`tighten`)."""
    setup = setup_of(env)
    lattice = lattice_for(setup, per_rate, min_step=FINE_MIN_STEP if fine_lower else MIN_STEP)
    cells = lattice_for(setup, per_rate, cells=True)
    same = (np.array_equal(cells.eccentricity, lattice.eccentricity)
            and np.array_equal(cells.hook_height, lattice.hook_height))
    # the relaxation's first search, on its own (coarser) cells where no per_rate is given
    prune = cells if per_rate is not None else lattice_for(setup, None, cells=True,
                                                            pruning=True)
    budget = budget_of(setup)
    factors = upper_factors(setup, prune, upper_steps)
    fine = None if factors == (1, 1) else subdivide(
        setup.grid, prune, factors, (setup.eccentricity_rate, setup.hook_height_rate),
        lattice_slack(setup))
    steps = max((t.n_steps for t in trajectories), default=1)
    n_cells = (cells.eccentricity.size - 1) * (cells.hook_height.size - 1)
    per_episode = 8 * steps * (lattice.eccentricity.size * lattice.hook_height.size
                               * (6 + (budget or 0)) + (3 + (budget or 0)) * n_cells
                               + (0 if same else 4 * cells.eccentricity.size
                                  * cells.hook_height.size))
    chunk = max(1, min(chunk, CHUNK_BYTES // per_episode))
    out: list[EpisodeBound] = []
    on_detents = getattr(setup, "mechanism_detents", None) is not None
    # the node values of every chunk in one buffer (a fresh array of this size is faulted
    # into memory page by page, which cost as much as computing it)
    buffer = np.empty((min(chunk, len(trajectories)), steps) + lattice.shape + (4,))
    for start in range(0, len(trajectories), chunk):
        part = trajectories[start:start + chunk]
        eps = episodes_of(setup, part)
        # node values beyond the mechanism's reach are needed by the vertex bound's bands
        # only (and on detents, whose lattice is small, nothing is saved)
        use_vertex = vertex_bounds(setup, cells, eps)
        surf = surfaces(setup, lattice, eps, reachable=not (use_vertex or on_detents),
                        out=buffer[:len(part), :eps.slope.shape[1]])
        exact = np.zeros(len(part), dtype=bool)
        best_nodes = None  # the node search counting the better edge judgement (detents)
        if on_detents and budget is None:
            # every position is a node: the node search counting the better judgement at
            # the feasibility edge bounds every path; where its path passes such a node the
            # lower path is searched again, avoiding them
            best_nodes = lower(setup, lattice, eps, surf, edges="best")
            low = (best_nodes if not best_nodes.on_edge.any()
                   else lower(setup, lattice, eps, surf))
            exact = starts_on_nodes(lattice, eps)
        else:
            low = lower(setup, lattice, eps, surf)
        # paths moved off the lattice: the better replay counts (on detents nothing lies
        # between the nodes)
        moved: list[list[np.ndarray | None]] = []
        around = low.path
        if not on_detents and setup.front_load_fraction is not None and budget is not None:
            around = track_constraint(setup, lattice, eps, surf, low.path)
            moved.append(list(around))
        # where the second search runs over nodes it gives a finer path, refined instead
        node_second = (not use_vertex and fine is not None
                       and searches_alive(setup, prune, fine, eps))
        if not on_detents and refines(setup) and not node_second:
            moved.append(refined_paths(setup, lattice, eps, surf, around,
                                       FINE_SCHEDULE if fine_lower else SCHEDULE))
        best, best_paths = [], []
        for k, traj in enumerate(part):
            ret, cost, actions = replay(env, traj.seed, low.path[k])
            best_path = low.path[k]
            if abs(ret - low.value[k]) > 1e-7 * max(1.0, abs(ret)):
                raise BoundError(f"seed {traj.seed}: the replayed return {ret!r} differs from "
                                 f"the search's {low.value[k]!r}")
            for paths in moved:
                better = (None if paths[k] is None
                          else _better_replay(env, traj.seed, paths[k], ret, budget))
                if better is not None:
                    (ret, cost, actions), best_path = better, paths[k]
            if budget is not None and cost > budget + 1e-9:
                raise BoundError(f"seed {traj.seed}: the lower path's replay costs {cost}, "
                                 f"over the episode limit {budget}")
            best.append((ret, cost, actions))
            best_paths.append(best_path)
        # on detents the node search is the best over every path: its value, with the
        # rounding margin of each step, is the upper value
        searched = low if best_nodes is None else best_nodes
        value = searched.value + ROUNDING_MARGIN * np.array([t.n_steps for t in part])
        if not exact.all():
            if use_vertex:
                surf_cells = surf if same else _on_subset(lattice, cells, surf)
                if surf_cells is None:
                    surf_cells = surfaces(setup, cells, eps)
                lam = (choose_multipliers(setup, cells, eps, surf_cells, np.stack(best_paths),
                                          np.array([b[0] for b in best]))
                       if hinged(setup) else None)
                value = np.where(exact, value, node_upper(setup, cells, eps, surf_cells, lam))
            else:
                relaxed, fine_paths = _relaxed_upper(
                    setup, prune, fine, factors, eps, _on_subset(lattice, prune, surf),
                    np.array([b[0] for b in best]), node_second)
                value = np.where(exact, value, relaxed)
                if fine_paths is not None:
                    _better_of(env, part, best, fine_paths, budget, setup, lattice, eps, surf)
        for k, (traj, (ret, cost, actions)) in enumerate(zip(part, best, strict=True)):
            if ret > value[k]:
                raise BoundError(f"seed {traj.seed}: the replayed return {ret!r} exceeds the "
                                 f"upper value {value[k]!r}: the relaxation is not an upper bound")
            out.append(EpisodeBound(traj.seed, ret, float(value[k]), cost,
                                    float(low.value[k]), actions))
    return out


def _better_of(env: Any, part: Sequence[Trajectory], best: list, paths: np.ndarray,
               budget: int | None, setup: Any, lattice: Lattice, eps: Episodes,
               surf: np.ndarray) -> None:
    """In place, each episode's best replay (``best``: (return, cost, actions)) against
    the replay of the second search's node path (``paths`` (n, T, 2)) refined on
    ``lattice`` (:data:`.refine.NODE_PATH_SCHEDULE`; the refinement's bands hold the path
    itself): the better within the cost limit counts."""
    refined = refined_paths(setup, lattice, eps, surf, paths, NODE_PATH_SCHEDULE)
    for k in np.flatnonzero(~np.isnan(paths).any(axis=(1, 2))):
        better = _better_replay(env, part[k].seed,
                                paths[k] if refined[k] is None else refined[k], best[k][0],
                                budget)
        if better is not None:
            best[k] = better


def _better_replay(env: Any, seed: int, path: np.ndarray, than: float, budget: int | None
                   ) -> tuple[float, float, np.ndarray] | None:
    """:func:`replay` of ``path`` where it returns more than ``than`` within the cost limit;
    None otherwise, or where the env's episode ends differently from the path's."""
    try:
        out = replay(env, seed, path)
    except BoundError:
        return None
    return out if out[0] > than and (budget is None or out[1] <= budget + 1e-9) else None


def _relaxed_upper(setup: Any, cells: Lattice, fine: Lattice | None,
                   factors: tuple[int, int], eps: Episodes, surf_cells: np.ndarray | None,
                   returns: np.ndarray, nodes: bool = False
                   ) -> tuple[np.ndarray, np.ndarray | None]:
    """The upper value by the relaxation over ``cells`` (``surf_cells``: their node values,
    None: computed here) and, with a ``fine`` lattice, its second search over the cells a
    path earning more than the replayed ``returns`` can pass; with ``nodes`` (where
    :func:`.vertex.searches_alive` holds on both lattices) both searches are over nodes
    (:func:`.vertex.node_alive`, :func:`.vertex.alive_node_search`), and the second value
    is the second search's node path (n, T, 2) for the lower side (None otherwise)."""
    if surf_cells is None:
        surf_cells = surfaces(setup, cells, eps)
    if nodes and fine is not None:
        first, alive = node_alive(setup, cells, eps, surf_cells, returns)
        second, paths = alive_node_search(setup, cells, fine, factors, eps, surf_cells, alive)
        return np.minimum(first, np.maximum(returns, second)), paths
    up = upper(setup, cells, eps, surf_cells)
    value = up.value
    if fine is not None:
        alive = alive_cells(setup, cells, eps, up, returns)
        value = np.minimum(value, np.maximum(returns, upper_on_alive(
            setup, cells, fine, factors, eps, surf_cells, up, alive)))
    return value, None


def _on_subset(lattice: Lattice, cells: Lattice, surf: np.ndarray) -> np.ndarray | None:
    """``surf`` (node values on ``lattice``) at the nodes of ``cells`` where those are
    nodes of ``lattice`` too (a coarser lattice on the same lines: the same values, bit for
    bit), else None."""
    index = []
    for fine, coarse in ((lattice.eccentricity, cells.eccentricity),
                         (lattice.hook_height, cells.hook_height)):
        i = np.flatnonzero(np.isin(fine, coarse))
        if len(i) != len(coarse):
            return None
        stride = np.unique(np.diff(i))
        # every k-th node from the first: a view, else a copy
        index.append(slice(i[0], i[-1] + 1, int(stride[0])) if len(stride) == 1 else i)
    if isinstance(index[0], slice) and isinstance(index[1], slice):
        return surf[:, :, index[0], index[1]]
    return surf[:, :, index[0]][:, :, :, index[1]]


def starts_on_nodes(lattice: Lattice, eps: Episodes) -> np.ndarray:
    """(n,) bool: episodes whose start is a node of ``lattice`` (on a mechanism with
    detents, where the node search is exact: every position the mechanism can take is a
    node)."""
    return (np.isin(eps.start[:, 0], lattice.eccentricity)
            & np.isin(eps.start[:, 1], lattice.hook_height))


#: Episodes below which a share of the work is not worth a process of its own (a worker
#: starts in about 3 s: the imports and the table from the cache).
EPISODES_PER_WORKER = 8
#: Overrides the number of processes the bound runs in (``1``: this process only).
WORKERS_VARIABLE = "SLOPE_ENV_BOUND_WORKERS"


def bound_workers(n_episodes: int) -> int:
    """How many processes bound ``n_episodes`` episodes: ``$SLOPE_ENV_BOUND_WORKERS`` where
    set, else the CPUs this process may run on; at most one per
    :data:`EPISODES_PER_WORKER` episodes, at least one."""
    raw = os.environ.get(WORKERS_VARIABLE, "").strip()
    if raw:
        try:
            cpus = int(raw)
        except ValueError:
            cpus = 0
        if cpus < 1:
            raise ValueError(f"${WORKERS_VARIABLE}={raw!r}: expected a whole number >= 1")
    else:
        cpus = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (
            os.cpu_count() or 1)
    return max(1, min(cpus, n_episodes // EPISODES_PER_WORKER))


def _bound_part(env: Any, seeds: list[int], per_rate: tuple[int, int] | None,
                upper_steps: int, fine_lower: bool) -> list[EpisodeBound]:
    """One share of :meth:`_Workers.bound`'s episodes, on ``env``."""
    setup_of(env)
    return bound_trajectories(env, record_trajectories(env, seeds), per_rate,
                              upper_steps=upper_steps, fine_lower=fine_lower)


#: A worker process's env (:func:`_start_worker`): made once, used for every share it takes.
_WORKER_ENV: Any = None


def _start_worker(env_id: str, env_kwargs: dict[str, Any] | None) -> None:
    global _WORKER_ENV
    _WORKER_ENV = make_episode_env(env_id, env_kwargs)


def _worker_part(seeds: list[int], per_rate: tuple[int, int] | None, upper_steps: int,
                 fine_lower: bool) -> list[EpisodeBound]:
    return _bound_part(_WORKER_ENV, seeds, per_rate, upper_steps, fine_lower)


#: The most episodes one share of a pool's work holds (:func:`shares`): the search is
#: vectorised over a share's episodes; smaller shares balance the processes' loads.
SHARE_EPISODES = 4


def shares(seeds: Sequence[int], workers: int) -> list[list[int]]:
    """``seeds`` in consecutive shares for ``workers`` processes to take one at a time: at
    most :data:`SHARE_EPISODES` each, and at least four shares per process where there are
    episodes enough (episodes differ in cost: one share left at the end keeps one process
    busy, so shares are small at the end of a set and of every round)."""
    seeds = [int(s) for s in seeds]
    size = max(1, min(SHARE_EPISODES, math.ceil(len(seeds) / (4 * max(1, workers)))))
    return [seeds[i:i + size] for i in range(0, len(seeds), size)]


class _Workers:
    """Where one :func:`hindsight_bound` call searches its episodes: with one worker this
    process, on an env made once; with more, that many spawned processes, started once for
    the first pass and every round of :func:`tighten` (a process starts in about 3 s: the
    imports and the env's table), each with its own env (:func:`_start_worker`)."""

    def __init__(self, env_id: str, env_kwargs: dict[str, Any] | None, workers: int):
        self.env_id, self.env_kwargs, self.n = env_id, env_kwargs, int(workers)
        self.pool: ProcessPoolExecutor | None = None
        self.env: Any = None

    def __enter__(self) -> _Workers:
        return self

    def __exit__(self, *exc: Any) -> None:
        if self.pool is not None:
            self.pool.shutdown(cancel_futures=True)
            self.pool = None
        if self.env is not None:
            self.env.close()
            self.env = None

    def bound(self, seeds: list[int], per_rate: tuple[int, int] | None, upper_steps: int,
              fine_lower: bool = False) -> list[EpisodeBound]:
        """Each episode's bound, searched on its own (so the result is the same however
        the episodes are shared), in seed order."""
        if self.n <= 1 or len(seeds) <= 1:
            if self.env is None:
                self.env = make_episode_env(self.env_id, self.env_kwargs)
            return _bound_part(self.env, seeds, per_rate, upper_steps, fine_lower)
        if self.pool is None:
            context = multiprocessing.get_context("spawn")  # no state of this process shared
            self.pool = ProcessPoolExecutor(self.n, mp_context=context,
                                            initializer=_start_worker,
                                            initargs=(self.env_id, self.env_kwargs))
        parts = shares(seeds, self.n)
        k = len(parts)
        done = self.pool.map(_worker_part, parts, [per_rate] * k, [upper_steps] * k,
                             [fine_lower] * k)
        return [b for part in done for b in part]


def summed_gap_share(bounds: Sequence[EpisodeBound]) -> float:
    """The summed gap of ``bounds`` as a share of the magnitude of their summed lower
    value (inf where that is 0 and the gap is not)."""
    gap = math.fsum(b.gap for b in bounds)
    lower = abs(math.fsum(b.lower for b in bounds))
    return gap / lower if lower > 0 else (0.0 if gap <= 0 else math.inf)


def tighten(workers: _Workers, per_rate: tuple[int, int] | None,
            bounds: list[EpisodeBound]) -> list[EpisodeBound]:
    """``bounds`` with their widest-gap episodes searched again on both sides, widest
    first: the upper side's second search at :data:`FINE_UPPER_STEPS_PER_RATE`, the lower
    side's nodes no coarser than :data:`FINE_MIN_STEP` and its path refined by
    :data:`.refine.FINE_SCHEDULE`, until the summed gap is within :data:`GAP_TARGET` of
    the summed return or every episode has been searched again. Each round takes the
    widest episodes whose gaps sum to three times the excess (a finer search about halves
    a gap), at most :data:`EPISODES_PER_ROUND` in the first round and twice the last
    round's most in each next one (anticipation v3's suite, every episode of which is
    searched again, takes 4 rounds where rounds of at most 8 took 12); which ones depends
    on the gaps alone, not on ``workers`` (the processes they are shared by). A round that
    closes less than :data:`MIN_CLOSED_SHARE` of the gaps it searched is the last. An
    episode keeps the lower of its two upper values (each is a bound on its own) and the
    higher of its two replayed lower values, with that replay's actions and cost."""
    bounds = list(bounds)
    left = list(range(len(bounds)))
    most = EPISODES_PER_ROUND
    while left and summed_gap_share(bounds) > GAP_TARGET:
        excess = (math.fsum(b.gap for b in bounds)
                  - GAP_TARGET * abs(math.fsum(b.lower for b in bounds)))
        left.sort(key=lambda k: -bounds[k].gap)
        take, covered = [], 0.0
        for k in left:
            if covered >= 3.0 * excess or len(take) == most:
                break
            take.append(k)
            covered += bounds[k].gap
        left = left[len(take):]
        most *= 2
        finer = workers.bound([bounds[k].seed for k in take], per_rate,
                              FINE_UPPER_STEPS_PER_RATE, fine_lower=True)
        for k, b in zip(take, finer, strict=True):
            old = bounds[k]
            kept = b if b.lower > old.lower else old
            bounds[k] = dataclasses.replace(kept, upper=min(old.upper, b.upper))
            if bounds[k].lower > bounds[k].upper:
                raise BoundError(f"seed {old.seed}: a replayed return {bounds[k].lower!r} "
                                 f"exceeds an upper value {bounds[k].upper!r}: a relaxation "
                                 "is not an upper bound")
        closed = covered - math.fsum(bounds[k].gap for k in take)
        log.info("tightening: %d episodes searched again closed %.4g of their gaps' %.4g; "
                 "the set's gap is %.3g of its return", len(take), closed, covered,
                 summed_gap_share(bounds))
        if closed < MIN_CLOSED_SHARE * covered:
            break  # the gap is not what the finer search refines: going on would not close it
    return bounds


def hindsight_bound(env_id: str, seeds: Sequence[int], env_kwargs: dict[str, Any] | None = None,
                    per_rate: tuple[int, int] | None = None, workers: int | None = None,
                    tightened: bool = True) -> list[EpisodeBound]:
    """The hindsight bound of the episode of each seed of ``gymnasium.make(env_id,
    **env_kwargs)`` (see the module docstring), tightened to :data:`GAP_TARGET` of the
    summed return where a finer upper search can (:func:`tighten`: the upper values of a
    set's widest-gap episodes depend on which episodes the set holds; every value is a
    bound; ``tightened=False``: the first pass alone, as where only the lower values are
    wanted). ``workers``: processes to share the episodes (None: :func:`bound_workers`);
    the result is the same however they are shared."""
    refuse_while_a_worker_starts()
    seeds = [int(s) for s in seeds]
    n = bound_workers(len(seeds)) if workers is None else int(workers)
    if n < 1:
        raise ValueError(f"workers={workers!r}: expected a whole number >= 1 (or None)")
    with _Workers(env_id, env_kwargs, n) as workers:
        bounds = workers.bound(seeds, per_rate, UPPER_STEPS_PER_RATE)
        return tighten(workers, per_rate, bounds) if tightened else bounds
