"""The suite's bound, computed once and kept in the table cache.

A bound file (``bound-<key>.npz`` in :func:`slope_env.envs.table.cache.cache_dir`) holds
each episode's seed, lower and upper value, cost and action sequence. Its key covers the
env's entry point, time limit and keywords, the seeds, the model and table it was computed
on and the source of this package, so any change recomputes it; keywords that change only
the observation (``slope_env.envs._setup.SENSOR_KEYWORDS``) are left out, so an experiment
and its control (the terrain map masked) share one file. A file is used only if its
checksum holds *and* its action sequences, replayed in the env, return exactly its lower
values again (a planted or stale file cannot raise a score's top; its upper values are
trusted to the checksum, as the tables are).

Processes that ask for the same bound at once (a sweep's first trials of a task) take
turns on ``bound-<key>.lock`` beside it (``fcntl.flock``): the first computes and stores
it, the others wait and read it.
"""

from __future__ import annotations

import contextlib
import json
import logging
import os
import warnings
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from slope_env.envs._setup import SENSOR_KEYWORDS
from slope_env.envs.table.cache import (
    TableCacheWarning,
    cache_dir,
    key_of,
    mark_used,
    model_identity,
    read_arrays,
    source_hash,
    write_arrays,
)

from .bound import EpisodeBound, hindsight_bound, setup_of
from .trajectory import BoundError, make_episode_env, refuse_while_a_worker_starts

log = logging.getLogger("slope_env.hindsight")

_NAMES = ("seed", "lower", "upper", "lower_cost", "search_value", "actions", "n_actions")


def _description(env: Any, seeds: Sequence[int]) -> dict[str, Any]:
    setup = setup_of(env)
    here = Path(__file__).resolve().parent
    models = ([setup.model] if setup.pool is None
              else [setup.pool.models[k] for k in range(len(setup.pool.models))])
    spec = env.spec
    # gymnasium.make puts the keywords it was given in spec.kwargs, the time limit apart
    task = {k: v for k, v in spec.kwargs.items() if k not in SENSOR_KEYWORDS}
    return {"kind": "hindsight-bound", "entry_point": str(spec.entry_point),
            "max_episode_steps": spec.max_episode_steps,
            "env_kwargs": json.dumps(task, sort_keys=True, default=str),
            "seeds": [int(s) for s in seeds],
            "models": [model_identity(m) for m in models], "grid": setup.grid.spec(),
            "code": source_hash(*sorted(here.glob("*.py")))}


def _to_arrays(bounds: Sequence[EpisodeBound], steps: int) -> dict[str, np.ndarray]:
    actions = np.full((len(bounds), steps, 2), np.nan)
    for k, b in enumerate(bounds):
        actions[k, :len(b.actions)] = b.actions
    return {"seed": np.array([b.seed for b in bounds], dtype=np.int64),
            "lower": np.array([b.lower for b in bounds]),
            "upper": np.array([b.upper for b in bounds]),
            "lower_cost": np.array([b.lower_cost for b in bounds]),
            "search_value": np.array([b.search_value for b in bounds]),
            "actions": actions,
            "n_actions": np.array([len(b.actions) for b in bounds], dtype=np.int64)}


def _from_arrays(a: dict[str, np.ndarray]) -> list[EpisodeBound]:
    return [EpisodeBound(int(a["seed"][k]), float(a["lower"][k]), float(a["upper"][k]),
                         float(a["lower_cost"][k]), float(a["search_value"][k]),
                         a["actions"][k, :int(a["n_actions"][k])])
            for k in range(len(a["seed"]))]


def _replays(env: Any, bounds: Sequence[EpisodeBound]) -> bool:
    """Whether every stored action sequence returns exactly its stored lower value."""
    for b in bounds:
        env.reset(seed=b.seed)
        total = 0.0
        for a in b.actions:
            _, r, terminated, truncated, _ = env.step(a)
            total += float(r)
        if total != b.lower or not (terminated or truncated):
            return False
    return True


@contextlib.contextmanager
def _turn(path: Path) -> Iterator[None]:
    """Hold an exclusive lock on ``path`` (waiting for it), or nothing where the folder
    cannot hold one (read-only, or no ``fcntl``): then processes may compute the same
    bound twice, never a wrong one."""
    try:
        import fcntl

        path.parent.mkdir(parents=True, exist_ok=True)
        # never through a symlink (a planted one would lead the open out of the folder)
        fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_APPEND | os.O_NOFOLLOW, 0o600)
    except (ImportError, OSError):
        yield
        return
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX)
        except OSError:
            pass
        yield
    finally:
        os.close(fd)  # the lock ends with it


def suite_bound(env_id: str, seeds: Sequence[int], env_kwargs: dict[str, Any] | None = None,
                directory: Path | None = None, workers: int | None = None
                ) -> list[EpisodeBound]:
    """:func:`.bound.hindsight_bound` of the episodes of ``seeds``, from the cache when a
    verified file is there (see the module docstring), else computed (in ``workers``
    processes: :func:`.bound.hindsight_bound`) and stored."""
    refuse_while_a_worker_starts()
    env_kwargs = dict(env_kwargs or {})
    env = make_episode_env(env_id, env_kwargs)
    try:
        description = _description(env, seeds)
        folder = cache_dir() if directory is None else Path(directory)
        path = folder / f"bound-{key_of(description)}.npz"
        with _turn(path.with_suffix(".lock")):
            return _read_or_compute(env, env_id, env_kwargs, seeds, description, path,
                                    workers)
    finally:
        env.close()


def _read_or_compute(env: Any, env_id: str, env_kwargs: dict[str, Any], seeds: Sequence[int],
                     description: dict[str, Any], path: Path, workers: int | None
                     ) -> list[EpisodeBound]:
    """The verified bound file at ``path``, else the bound computed and stored there."""
    if path.is_file():
        try:
            arrays, _ = read_arrays(path, {"description": description}, _NAMES)
            bounds = _from_arrays(arrays)
            if _replays(env, bounds):
                mark_used(path)
                return bounds
            raise ValueError("its action sequences do not replay to its lower values")
        except (OSError, ValueError, KeyError) as exc:
            warnings.warn(f"the cached bound {path} is not used ({exc}); recomputing",
                          TableCacheWarning, stacklevel=3)
    horizon = env.spec.max_episode_steps if env.spec is not None else None
    if horizon is None:
        raise BoundError(f"{env_id}: the hindsight bound needs an episode time limit")
    bounds = hindsight_bound(env_id, seeds, env_kwargs, workers=workers)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        write_arrays(path, _to_arrays(bounds, horizon), {"description": description})
    except OSError as exc:  # a read-only cache: the bound is still returned
        log.warning("could not store the bound in %s: %s", path, exc)
    return bounds


__all__ = ["suite_bound"]
