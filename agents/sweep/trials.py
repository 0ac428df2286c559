"""One trial of the benchmark matrix (:func:`run_trial`): train one algorithm on one task
with one seed (:func:`agents.training.trainer.train`), then run the trained agent on the
task's benchmark suite (the env as registered, seeds ``1 000 000 + k``; training seeds stay
below 100 000, as :func:`agents.environments.check_training_seed` enforces). A baselines
trial runs the baselines (oracle, paper_rule, fitted_rule, untuned, random) on the same
suite. Each finished trial writes its per-episode numbers to the ledger
(:mod:`agents.sweep.ledger`); a trial started again reads its record back, and a training
that left checkpoints resumes from the last one.
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from agents.config.algorithms import ALGORITHMS, Algorithm
from agents.controllers.baselines import make_baseline
from agents.environments import DEFAULT_ENV_ID
from agents.evaluation.report import load_models
from agents.evaluation.rollouts import EnvPool
from agents.evaluation.suite import evaluate_on_suite, suite_seeds
from agents.runs.files import (
    EVALUATIONS_FILE,
    MODEL_FILE,
    ModelLoadError,
    latest_path,
    read_budget_evaluations,
)
from agents.sweep.driver import watch_driver
from agents.sweep.ledger import (
    RUNS_DIR,
    append_attempt,
    json_default,
    ledger_path,
    read_ledger,
    write_json,
)
from agents.sweep.matrix import BASELINE_NAMES, Matrix, is_slope_task
from agents.training.train_config import TrainConfig
from agents.training.trainer import RunFinished, train
from slope_env.atomic import atomic_write_text


def _suite_record(res) -> dict[str, Any]:
    return {"returns": res.returns, "mean_regret": res.mean_regret,
            "steady_regret": res.steady_regret, "ramp_steps": res.ramp_steps,
            "costs": res.costs, "lengths": res.lengths,
            "violation_steps": res.violation_steps}


def _hyperparams_file(algo: Algorithm, task: str, timesteps: int, n_envs: int | None,
                      folder: Path) -> Path:
    """The trial's Zoo file: the task's entry of the algorithm's Zoo file (the default
    task's for a task without one) with the benchmark's budget laid over it."""
    source = algo.hyperparams_file
    if not source.is_file():
        raise FileNotFoundError(f"no hyperparameter file {source} for algorithm {algo.name!r}")
    entries = yaml.safe_load(source.read_text()) or {}
    entry = dict(entries.get(task) or entries.get(DEFAULT_ENV_ID) or {})
    if not entry:
        raise ValueError(f"{source} has no entry for {task} (nor {DEFAULT_ENV_ID})")
    entry.update(algo.budget.hyperparams if algo.budget is not None else {})
    entry["n_timesteps"] = int(timesteps)
    if n_envs is not None:
        entry["n_envs"] = int(n_envs)
    path = folder / f"{algo.name}.yml"
    atomic_write_text(path, yaml.safe_dump({task: entry}, sort_keys=False))
    return path


def train_config(matrix: Matrix, trial: dict[str, Any], out: Path, **extra: Any) -> TrainConfig:
    """The :class:`~agents.training.train_config.TrainConfig` of a learner trial."""
    algo = ALGORITHMS[trial["algo"]]
    kwargs: dict[str, Any] = dict(
        algo=algo.name, env_id=trial["task"], seed=int(trial["seed"]),
        total_timesteps=int(matrix.timesteps[algo.name]), n_envs=matrix.n_envs.get(algo.name),
        output_dir=Path(out) / RUNS_DIR, progress_bar=False, tensorboard=False,
        eval_freq=int(matrix.eval_freq), checkpoint_freq=int(matrix.checkpoint_freq),
        n_eval_episodes=int(matrix.n_eval_episodes),
        budgets=matrix.budgets_of(algo.name), budget_episodes=int(matrix.n_episodes),
        hyperparams_file=_hyperparams_file(algo, trial["task"], matrix.timesteps[algo.name],
                                           matrix.n_envs.get(algo.name),
                                           Path(out) / "hyperparams" / trial["task"]),
    )
    kwargs.update(extra)
    return TrainConfig(**kwargs)


def _train(matrix: Matrix, trial: dict[str, Any], out: Path) -> Path:
    """Train, resuming from the run's last checkpoint when an earlier attempt left one."""
    cfg = train_config(matrix, trial, out)
    if latest_path(cfg.run_dir()).is_file():
        try:
            return train(train_config(matrix, trial, out, resume=True))
        except RunFinished:  # killed after the training, before the ledger record
            return cfg.run_dir()
        except Exception:  # noqa: BLE001 - a damaged checkpoint: start the run again
            pass
    return train(train_config(matrix, trial, out, overwrite=True))


def _trained_steps(run_dir: Path, default: int) -> int:
    path = Path(run_dir) / EVALUATIONS_FILE
    try:
        return int(json.loads(path.read_text())[-1]["timesteps"])
    except (OSError, ValueError, KeyError, IndexError, TypeError):
        return int(default)


def _budget_record(run_dir: Path) -> dict[str, Any] | None:
    """The run's evaluations at the equal env-step budgets (``budget_evaluations.json``):
    per budget the step count it was evaluated at, the per-episode returns and costs and
    the suite-total scores; None if the run has none (or a damaged file)."""
    try:
        data = read_budget_evaluations(run_dir)
    except ModelLoadError:
        return None
    if data is None:
        return None
    keep = ("budget", "timesteps", "returns", "costs", "normalized_score",
            "gain_over_paper_rule", "eval_wall_time_s")
    return {"suite": data.get("suite"), "setup_wall_time_s": data.get("setup_wall_time_s"),
            "evaluations": [{k: e[k] for k in keep if k in e} for e in data["evaluations"]]}


def budget_gains(record: dict[str, Any]) -> dict[str, float]:
    """``{"gain_at_<budget>": gain over the paper's rule}`` of a learner trial's record."""
    budgets = record.get("budgets") or {}
    return {f"gain_at_{e['budget']}": float(e["gain_over_paper_rule"])
            for e in budgets.get("evaluations", []) if e.get("gain_over_paper_rule") is not None}


def run_trial(trial: dict[str, Any], matrix: Matrix, out: Path) -> dict[str, Any]:
    """Run one trial (or read it back from the ledger) and return its record."""
    out = Path(out)
    done = read_ledger(out, trial["key"], matrix)
    if done is not None:
        return done
    # one line per start: how often a trial ran
    append_attempt(out, trial["key"], f"{time.time():.3f} pid {os.getpid()}\n")
    start = time.perf_counter()
    task = trial["task"]
    seeds = suite_seeds(matrix.n_episodes)
    record: dict[str, Any] = {"key": trial["key"], **trial, "n_episodes": matrix.n_episodes}
    if trial["kind"] == "baselines":
        if not is_slope_task(task):
            record["agents"] = {}  # no optimum, no baselines: learners show raw return
        else:
            pool = _suite_pool(task, matrix)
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
        run_dir = _train(matrix, trial, out)
        record["train_wall_time_s"] = time.perf_counter() - start
        record["timesteps"] = _trained_steps(run_dir, matrix.timesteps[trial["algo"]])
        record["run_dir"] = str(run_dir)
        record["budgets"] = _budget_record(run_dir)
        t_eval = time.perf_counter()
        models = load_models([Path(run_dir) / MODEL_FILE], task, {})
        agent = next(iter(models.values()))
        pool = _suite_pool(task, matrix)
        record["agents"] = {trial["algo"]: _suite_record(
            evaluate_on_suite(agent, trial["algo"], pool, seeds))}
        pool.close()
        record["eval_wall_time_s"] = time.perf_counter() - t_eval
    record["wall_time_s"] = time.perf_counter() - start
    record["status"] = "done"
    write_json(ledger_path(out, trial["key"]), record)
    return json.loads(json.dumps(record, default=json_default))  # as the ledger reads back


def learner_model(matrix: Matrix, trial: dict[str, Any], out: Path) -> Path:
    """Where a learner trial's trained ``model.zip`` is in the sweep folder ``out``."""
    return train_config(matrix, trial, out).run_dir() / MODEL_FILE


#: How close a replayed episode must come to its record (the replay runs the episode's
#: pool as the trial did, so it is exact where the model loads to the same bits; a policy
#: replayed alone rounds differently and carries the difference on: seen 6e-6 on a return
#: of -0.6 from A2C on `SlopeTractionAnticipation-v2`, up to 3e-2 from SAC and TD3 on
#: anticipation v3, 2026-12-22; a forged number is far off).
REPLAY_RTOL, REPLAY_ATOL = 1e-5, 1e-4


#: Episodes a trial runs side by side on the suite (and its records are replayed so).
SUITE_POOL_SIZE = 25


def _suite_pool(task: str, matrix: Matrix) -> EnvPool:
    return EnvPool(task, min(matrix.n_episodes, SUITE_POOL_SIZE))


def replay_problem(record: dict[str, Any], matrix: Matrix, out: Path,
                   rng: np.random.Generator | None = None) -> str | None:
    """Replay one pool of suite episodes of each agent of a finished trial's ``record`` (the
    pool holding an episode drawn from ``rng``; the random agent: its first pool), run as
    the trial ran them, and say where the record disagrees (None: it checks). A learner is
    loaded from its run folder in ``out`` (as data, as ``evaluate.py`` loads it); a record
    whose model is gone does not check."""
    rng = rng if rng is not None else np.random.default_rng()
    trial = next(t for t in matrix.trials() if t["key"] == record["key"])
    if not record["agents"]:
        return None
    seeds = suite_seeds(matrix.n_episodes)
    pool = _suite_pool(trial["task"], matrix)
    try:
        if trial["kind"] == "learner":
            model = learner_model(matrix, trial, out)
            try:
                agents = load_models([model], trial["task"], {})
            except Exception as exc:  # noqa: BLE001 - missing or damaged: does not check
                return f"its model {model} does not load ({exc})"
            runs = {trial["algo"]: next(iter(agents.values()))}
        else:
            runs = {name: make_baseline(name, pool.envs[0]) for name in record["agents"]}
        for name, agent in runs.items():
            # the episode's whole chunk of the pool, as the trial ran it: an agent's actions
            # may depend on the batch (a float32 policy rounds differently by batch size,
            # and on a slow mechanism that grows to 3e-2 of a return)
            first = 0 if name == "random" else int(rng.integers(matrix.n_episodes))
            first -= first % pool.size
            picked = np.arange(first, min(first + pool.size, matrix.n_episodes))
            got = evaluate_on_suite(agent, name, pool, seeds[picked])
            want = np.asarray(record["agents"][name]["returns"], dtype=np.float64)[picked]
            if not np.allclose(got.returns, want, rtol=REPLAY_RTOL, atol=REPLAY_ATOL):
                k = int(picked[np.argmax(np.abs(got.returns - want))])
                return (f"{name}'s suite episode {k} returns "
                        f"{got.returns[list(picked).index(k)]:.6g} when replayed, "
                        f"{want[list(picked).index(k)]:.6g} in the record")
    finally:
        pool.close()
    return None


def tune_trainable(config: dict[str, Any]) -> dict[str, Any]:
    """The Ray Tune trainable: one trial; its result is a few headline numbers (with the gain
    over the paper's rule at each equal budget, ``gain_at_<steps>``)."""
    watch_driver(config.get("driver"))
    matrix = Matrix(**config["matrix"])
    record = run_trial(config["trial"], matrix, Path(config["out"]))
    returns = [float(np.mean(a["returns"])) for a in record["agents"].values()]
    return {"key": record["key"], "mean_return": float(np.mean(returns)) if returns else 0.0,
            "trial_wall_time_s": float(record["wall_time_s"]), **budget_gains(record)}
