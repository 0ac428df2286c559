"""The benchmark matrix: algorithms × registered tasks × seeds, run as Ray Tune trials.

One *trial* is one cell of the matrix: train one algorithm on one task with one seed
(:func:`agents.training.train`), then run the trained agent on the task's benchmark suite
(the env as registered, seeds ``1 000 000 + k``; training seeds stay below 100 000, as
:func:`agents.envs.check_training_seed` enforces). One more trial per task runs the
baselines (oracle, paper_rule, untuned, random) on the same suite. Every trial writes its
per-episode numbers to a *ledger* file, ``<output>/trials/<key>.json``, atomically and only
when it has finished; a sweep that is killed and started again reads the finished trials
back from the ledger and runs only the others (a trial whose training had checkpoints
resumes from the last one). :func:`gather` turns the ledger into the leaderboard:
normalised score, gain over the paper's rule, steady-state regret, cost, steps and wall
time per task and algorithm, each with its 95 % CI, and rliable's aggregates.

Adding an algorithm is one entry in :data:`ALGORITHMS` (it needs ``TrainConfig.algo`` and a
Zoo file ``agents/hyperparams/<name>.yml`` for anything but PPO).

This module runs the trials and the sweep; the matrix and the ledger are
:mod:`agents.matrix`, the gathering and the leaderboard :mod:`agents.leaderboard` (their
names stay importable from here).
"""

from __future__ import annotations

import dataclasses
import json
import os
import time
from pathlib import Path
from typing import Any

import numpy as np

from agents.evaluation import EnvPool, evaluate_on_suite, suite_seeds
from agents.leaderboard import gather, leaderboard_markdown, write_results  # noqa: F401
from agents.matrix import (  # noqa: F401
    ALGORITHMS,
    BASELINE_NAMES,
    DEFAULT_ALGORITHMS,
    LEADERBOARD_FILE,
    LEDGER_DIR,
    MATRIX_FILE,
    RESULTS_FILE,
    SWEEPS_FILE,
    Algorithm,
    Matrix,
    _json_default,
    _write_json,
    check_matrix,
    is_slope_task,
    ledger_path,
    pending_trials,
    read_ledger,
    registered_tasks,
)


# ---------------------------------------------------------------------------- one trial
def _suite_record(res) -> dict[str, Any]:
    return {"returns": res.returns, "mean_regret": res.mean_regret,
            "steady_regret": res.steady_regret, "ramp_steps": res.ramp_steps,
            "costs": res.costs, "lengths": res.lengths,
            "violation_steps": res.violation_steps}


def _hyperparams_file(algo: Algorithm, task: str, timesteps: int, n_envs: int | None,
                      folder: Path) -> Path:
    """The trial's Zoo file: the task's entry of ``agents/hyperparams/<algo>.yml`` (the
    default task's for a task without one) with the benchmark's budget laid over it."""
    import yaml

    source = Path(__file__).parent / "hyperparams" / f"{algo.name}.yml"
    if not source.is_file():
        raise FileNotFoundError(f"no hyperparameter file {source} for algorithm {algo.name!r}")
    entries = yaml.safe_load(source.read_text()) or {}
    from agents.envs import DEFAULT_ENV_ID

    entry = dict(entries.get(task) or entries.get(DEFAULT_ENV_ID) or {})
    if not entry:
        raise ValueError(f"{source} has no entry for {task} (nor {DEFAULT_ENV_ID})")
    entry.update(algo.hyperparams)
    entry["n_timesteps"] = int(timesteps)
    if n_envs is not None:
        entry["n_envs"] = int(n_envs)
    path = folder / f"{algo.name}.yml"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(yaml.safe_dump({task: entry}, sort_keys=False))
    return path


def train_config(matrix: Matrix, trial: dict[str, Any], out: Path, **extra: Any):
    """The :class:`agents.training.TrainConfig` of a learner trial. ``algo`` is passed only
    when ``TrainConfig`` has that field (PPO is the only algorithm until it has)."""
    from agents.training import TrainConfig

    algo = ALGORITHMS[trial["algo"]]
    names = {f.name for f in dataclasses.fields(TrainConfig)}
    if "algo" not in names and algo.name != "ppo":
        raise ValueError(f"algorithm {algo.name!r} needs TrainConfig.algo (train.py --algo), "
                         "which this version of agents.training does not have")
    kwargs: dict[str, Any] = dict(
        env_id=trial["task"], seed=int(trial["seed"]),
        total_timesteps=int(matrix.timesteps[algo.name]), n_envs=matrix.n_envs.get(algo.name),
        output_dir=Path(out) / "runs", progress_bar=False, tensorboard=False,
        eval_freq=int(matrix.eval_freq), checkpoint_freq=int(matrix.checkpoint_freq),
        n_eval_episodes=int(matrix.n_eval_episodes),
        hyperparams_file=_hyperparams_file(algo, trial["task"], matrix.timesteps[algo.name],
                                           matrix.n_envs.get(algo.name),
                                           Path(out) / "hyperparams" / trial["task"]),
    )
    if "algo" in names:
        kwargs["algo"] = algo.name
    kwargs.update(extra)
    return TrainConfig(**{k: v for k, v in kwargs.items() if k in names})


def _train(matrix: Matrix, trial: dict[str, Any], out: Path) -> Path:
    """Train, resuming from the run's last checkpoint when an earlier attempt left one."""
    from agents.training import train

    cfg = train_config(matrix, trial, out)
    run_dir = cfg.run_dir() if hasattr(cfg, "run_dir") else None
    if run_dir is not None and (Path(run_dir) / "checkpoints" / "latest.json").is_file():
        try:
            return train(train_config(matrix, trial, out, resume=True))
        except Exception:  # noqa: BLE001 - a damaged checkpoint: start the run again
            pass
    return train(train_config(matrix, trial, out, overwrite=True))


def _model_file(run_dir: Path) -> Path:
    try:
        from agents.loading import MODEL_FILE
    except ImportError:  # pragma: no cover
        MODEL_FILE = "model.zip"  # noqa: N806
    return Path(run_dir) / MODEL_FILE


def _trained_steps(run_dir: Path, default: int) -> int:
    path = Path(run_dir) / "evaluations.json"
    try:
        return int(json.loads(path.read_text())[-1]["timesteps"])
    except (OSError, ValueError, KeyError, IndexError, TypeError):
        return int(default)


def run_trial(trial: dict[str, Any], matrix: Matrix, out: Path) -> dict[str, Any]:
    """Run one trial (or read it back from the ledger) and return its record."""
    out = Path(out)
    done = read_ledger(out, trial["key"])
    if done is not None:
        return done
    attempts = ledger_path(out, trial["key"]).with_suffix(".attempts")
    attempts.parent.mkdir(parents=True, exist_ok=True)
    with attempts.open("a") as fh:  # one line per start: how often a trial ran
        fh.write(f"{time.time():.3f} pid {os.getpid()}\n")
    start = time.perf_counter()
    task = trial["task"]
    seeds = suite_seeds(matrix.n_episodes)
    record: dict[str, Any] = {"key": trial["key"], **trial, "n_episodes": matrix.n_episodes}
    if trial["kind"] == "baselines":
        if not is_slope_task(task):
            record["agents"] = {}  # no optimum, no baselines: learners show raw return
        else:
            from agents.baselines import make_baseline

            pool = EnvPool(task, min(matrix.n_episodes, 25))
            record["agents"] = {
                name: _suite_record(evaluate_on_suite(make_baseline(name, pool.envs[0]),
                                                      name, pool, seeds))
                for name in BASELINE_NAMES
            }
            pool.close()
        record["eval_wall_time_s"] = time.perf_counter() - start
    else:
        import torch

        torch.set_num_threads(1)
        from agents.report import load_models

        run_dir = _train(matrix, trial, out)
        record["train_wall_time_s"] = time.perf_counter() - start
        record["timesteps"] = _trained_steps(run_dir, matrix.timesteps[trial["algo"]])
        record["run_dir"] = str(run_dir)
        t_eval = time.perf_counter()
        models = load_models([_model_file(run_dir)], task, {})
        agent = next(iter(models.values()))
        pool = EnvPool(task, min(matrix.n_episodes, 25))
        record["agents"] = {trial["algo"]: _suite_record(
            evaluate_on_suite(agent, trial["algo"], pool, seeds))}
        pool.close()
        record["eval_wall_time_s"] = time.perf_counter() - t_eval
    record["wall_time_s"] = time.perf_counter() - start
    record["status"] = "done"
    _write_json(ledger_path(out, trial["key"]), record)
    return json.loads(json.dumps(record, default=_json_default))  # as the ledger reads back


def tune_trainable(config: dict[str, Any]) -> dict[str, Any]:
    """The Ray Tune trainable: one trial; its result is a few headline numbers."""
    matrix = Matrix(**config["matrix"])
    record = run_trial(config["trial"], matrix, Path(config["out"]))
    returns = [float(np.mean(a["returns"])) for a in record["agents"].values()]
    return {"key": record["key"], "mean_return": float(np.mean(returns)) if returns else 0.0,
            "trial_wall_time_s": float(record["wall_time_s"])}


# ---------------------------------------------------------------------------- the sweep
def run_sweep(matrix: Matrix, out: Path, address: str | None = None,
              num_cpus: int | None = None, overwrite: bool = False,
              verbose: int = 1) -> dict[str, Any]:
    """Run every unfinished trial of ``matrix`` on Ray Tune; return what ran and how long.

    ``address=None``: an embedded local Ray (``ray.init(address="local",
    num_cpus=num_cpus or os.cpu_count())``); otherwise the running cluster at ``address``.
    """
    if not address:
        _loopback_only()
    import ray
    from ray import tune

    out = Path(out).resolve()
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
    history = json.loads(history_path.read_text()) if history_path.is_file() else []
    sweep["finished"] = False  # until it is: a killed sweep stays on record as unfinished
    _write_json(history_path, [*history, sweep])
    if pending:
        os.environ.setdefault("RAY_AIR_NEW_OUTPUT", "1")
        if address:
            ray.init(address=address, log_to_driver=False)
        else:
            _init_local_ray(ray, num_cpus or os.cpu_count() or 1)
        sweep["ray"] = {"address": address or "embedded",
                        "nodes": sum(1 for n in ray.nodes() if n.get("Alive")),
                        "cpus": float(ray.cluster_resources().get("CPU", 0.0))}
        _write_json(history_path, [*history, sweep])
        try:
            tuner = tune.Tuner(
                tune.with_resources(tune_trainable, {"cpu": 1}),
                param_space={"trial": tune.grid_search(pending), "matrix": matrix.to_dict(),
                             "out": str(out)},
                run_config=tune.RunConfig(
                    name=f"sweep-{time.strftime('%Y%m%d-%H%M%S')}",
                    storage_path=str(out / "tune"), verbose=verbose,
                    callbacks=[_Progress(len(trials), sweep["already_done"])],
                    failure_config=tune.FailureConfig(max_failures=0)),
            )
            grid = tuner.fit()
            sweep["errors"] = [str(r.error) for r in grid if r.error is not None]
        finally:
            ray.shutdown()
    sweep["wall_time_s"] = time.perf_counter() - start
    sweep["finished"] = True
    _write_json(history_path, [*history, sweep])
    return sweep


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
