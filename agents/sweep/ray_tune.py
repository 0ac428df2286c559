"""The sweep (:func:`run_sweep`): every unfinished trial of a matrix run as a Ray Tune
trial (:func:`agents.sweep.trials.tune_trainable`), on an embedded local Ray bound to the
loopback interface or on a running cluster, recorded in ``sweeps.json``. On the embedded
Ray each task's suite bound is computed first, on every CPU (:func:`suite_bounds`)."""

from __future__ import annotations

import atexit
import os
import socket
import time
from pathlib import Path
from typing import Any

from agents.evaluation.suite import suite_seeds
from agents.sweep.driver import driver_identity
from agents.sweep.ledger import (
    SWEEPS_FILE,
    TUNE_DIR,
    check_matrix,
    check_sweep_folder,
    pending_trials,
    read_sweeps,
    write_json,
)
from agents.sweep.matrix import Matrix, is_slope_task
from agents.sweep.trials import tune_trainable

#: Whether a trial's process runs the next trial too (Ray Tune's ``reuse_actors``): a new
#: process pays the imports (torch, SB3, the envs: about 6 CPU s) once per trial.
REUSE_ACTORS = True


def run_sweep(matrix: Matrix, out: Path, address: str | None = None,
              num_cpus: int | None = None, overwrite: bool = False,
              verbose: int = 1) -> dict[str, Any]:
    """Run every unfinished trial of ``matrix`` on Ray Tune; return what ran and how long.

    ``address=None``: an embedded local Ray (``ray.init(address="local",
    num_cpus=num_cpus or os.cpu_count())``); otherwise the running cluster at ``address``.
    """
    if address:
        check_address(address)
    else:
        _loopback_only()
    import ray
    from ray import tune

    out = Path(out).resolve()
    if not overwrite:
        check_sweep_folder(matrix, out)  # every file read before anything is written
    out.mkdir(parents=True, exist_ok=True)
    check_matrix(matrix, out, overwrite)
    trials = matrix.trials()
    pending = pending_trials(matrix, out)
    start = time.perf_counter()
    sweep: dict[str, Any] = {"started": time.strftime("%Y-%m-%d %H:%M:%S"),
                             "trials": len(trials), "already_done": len(trials) - len(pending),
                             "ran": [t["key"] for t in pending], "errors": []}
    print(f"benchmark: {len(trials)} trials, {sweep['already_done']} already in the ledger, "
          f"{len(pending)} to run", flush=True)
    history_path = out / SWEEPS_FILE
    history = read_sweeps(out)
    sweep["finished"] = False  # until it is: a killed sweep stays on record as unfinished
    write_json(history_path, [*history, sweep])
    if pending:
        if not address:  # on a cluster each node computes (or reads) its own
            sweep["bounds"] = suite_bounds(matrix, pending, num_cpus or os.cpu_count() or 1)
            write_json(history_path, [*history, sweep])
        os.environ.setdefault("RAY_AIR_NEW_OUTPUT", "1")
        if address:
            ray.init(address=address, log_to_driver=False)
        else:
            _init_local_ray(ray, num_cpus or os.cpu_count() or 1)
        atexit.register(ray.shutdown)  # any exit of the driver's that runs Python's exit path
        sweep["ray"] = {"address": address or "embedded",
                        "nodes": sum(1 for n in ray.nodes() if n.get("Alive")),
                        "cpus": float(ray.cluster_resources().get("CPU", 0.0))}
        write_json(history_path, [*history, sweep])
        try:
            tuner = tune.Tuner(
                tune.with_resources(tune_trainable, {"cpu": 1}),
                tune_config=tune.TuneConfig(reuse_actors=REUSE_ACTORS),
                param_space={"trial": tune.grid_search(pending), "matrix": matrix.to_dict(),
                             "out": str(out), "driver": driver_identity()},
                run_config=tune.RunConfig(
                    name=f"sweep-{time.strftime('%Y%m%d-%H%M%S')}",
                    storage_path=str(out / TUNE_DIR), verbose=verbose,
                    callbacks=[_Progress(len(trials), sweep["already_done"])],
                    failure_config=tune.FailureConfig(max_failures=0)),
            )
            grid = tuner.fit()
            sweep["errors"] = [str(r.error) for r in grid if r.error is not None]
        finally:
            ray.shutdown()
    sweep["wall_time_s"] = time.perf_counter() - start
    sweep["finished"] = True
    write_json(history_path, [*history, sweep])
    return sweep


def suite_bounds(matrix: Matrix, pending: list[dict[str, Any]], workers: int
                 ) -> dict[str, float | None]:
    """The hindsight bound of each pending trial's task suite
    (:func:`slope_env.hindsight.suite_bound`), computed in ``workers`` processes before
    any trial starts, or read from the cache: a trial's equal-budget evaluations score
    against it, and inside a trial it would take one CPU while the task's other trials
    wait on its lock. Per task the seconds it took, None where the bound does not cover
    the task (the greedy oracle is its top)."""
    from slope_env.hindsight import BoundError, suite_bound

    seeds = [int(s) for s in suite_seeds(matrix.n_episodes)]
    seconds: dict[str, float | None] = {}
    for task in dict.fromkeys(t["task"] for t in pending):
        if not is_slope_task(task):
            continue
        start = time.perf_counter()
        try:
            suite_bound(task, seeds, workers=workers)
        except BoundError:
            seconds[task] = None
            continue
        seconds[task] = time.perf_counter() - start
        print(f"benchmark: the hindsight bound of {task}'s {len(seeds)} suite episodes "
              f"({seconds[task]:.0f} s)", flush=True)
    return seconds


#: Seconds a connection to ``--address`` may take before the sweep gives up.
CONNECT_TIMEOUT_S = 5.0


def check_address(address: str) -> None:
    """Refuse an ``--address`` nothing answers at, within :data:`CONNECT_TIMEOUT_S` (Ray's
    own connection retries for minutes). ``auto`` is left to Ray (it fails at once when no
    cluster runs here)."""
    if address == "auto":
        return
    target = address.split("://", 1)[-1]
    host, sep, port = target.rpartition(":")
    if not sep or not host or not port.isdigit():
        raise ValueError(f"--address {address!r}: expected HOST:PORT or ray://HOST:PORT")
    try:
        socket.create_connection((host.strip("[]"), int(port)),
                                 timeout=CONNECT_TIMEOUT_S).close()
    except OSError as exc:
        raise ValueError(f"--address {address!r}: no Ray cluster answers there ({exc})") from None


def _loopback_only() -> None:
    """Keep every socket of the embedded Ray on 127.0.0.1. On Linux Ray otherwise names the
    node by the address of the interface that routes outwards; with Ray's "no cluster"
    switch (``RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER=0``, read at import, inherited by the Ray
    processes) it uses the loopback address, as it does on macOS and Windows."""
    os.environ["RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"] = "0"
    import sys

    constants = sys.modules.get("ray._private.ray_constants")
    if constants is not None:  # ray already imported in this process
        constants.ENABLE_RAY_CLUSTER = False


def _init_local_ray(ray, num_cpus: int) -> None:
    """An embedded Ray of ``num_cpus`` CPUs on the loopback interface: never a cluster found
    through ``RAY_ADDRESS`` or left running by ``ray start``, no dashboard, a small object
    store (trials pass only small dicts)."""
    saved = os.environ.pop("RAY_ADDRESS", None)
    try:
        ray.init(address="local", num_cpus=num_cpus, include_dashboard=False,
                 log_to_driver=False, object_store_memory=200 * 1024**2)
    finally:
        if saved is not None:
            os.environ["RAY_ADDRESS"] = saved


def _progress_callback_base():
    from ray.tune import Callback

    return Callback


class _Progress(_progress_callback_base()):
    """One line per finished trial: ``[done/total] key: mean return (s)``."""

    def __init__(self, total: int, done: int):
        self.total, self.done = total, done

    def on_trial_complete(self, iteration, trials, trial, **info):
        self.done += 1
        r = trial.last_result or {}
        print(f"[{self.done}/{self.total}] {r.get('key', trial.trial_id)}: mean return "
              f"{r.get('mean_return', float('nan')):.3f} "
              f"({r.get('trial_wall_time_s', float('nan')):.0f} s)", flush=True)

    def on_trial_error(self, iteration, trials, trial, **info):
        print(f"trial {trial.trial_id} failed: {trial.error_file}", flush=True)
