"""Training any registered algorithm with a locked run folder, atomic artefacts and an exact
resume: :func:`train`.

The run folder's files are :mod:`agents.runs.files`. Every file is written through
:func:`slope_env.atomic.atomic_write` (a kill leaves the old or the new complete file).
Checkpoints (:mod:`agents.training.checkpoints`) are taken at the start of a rollout, and
hold, as data, everything the next rollout depends on: parameters and optimiser state (the
zip), the normalisation statistics and per-copy discounted returns, the last observations
and episode starts, the envs' internal state (arrays and RNG states) and the torch / numpy /
Python RNG states. ``resume=True`` restores all of it, so an interrupted and resumed run
trains the same parameters, bit for bit, as an uninterrupted one (tested; docs/agents.md).

What an algorithm adds (an env wrapper, callbacks, extra checkpoint state, ``config.yml``
entries) comes from its registry entry's :class:`~agents.training.hooks.TrainingHooks`;
nothing here names an algorithm.
"""

from __future__ import annotations

import dataclasses
import json
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import yaml
from stable_baselines3.common.callbacks import BaseCallback, CallbackList
from stable_baselines3.common.utils import set_random_seed
from stable_baselines3.common.vec_env import VecEnv

from agents.config.algorithms import algorithm, algorithm_class, default_hyperparams_file
from agents.config.expressions import HyperparamsError
from agents.config.hyperparams import (
    Hyperparams,
    algorithm_kwargs,
    load_hyperparams,
    parse_hyperparams,
)
from agents.config.strict_yaml import load_yaml
from agents.environments import (
    check_env_kwargs,
    check_training_seed,
    make_training_env,
    one_line,
    training_env_kwargs,
)
from agents.evaluation.plots import plot_learning_curves
from agents.runs.files import (
    CHECKPOINT_DIR,
    CONFIG_FILE,
    EVALUATIONS_FILE,
    LATEST_FILE,
    LEARNING_CURVE_FILE,
    LOCK_FILE,
    MODEL_FILE,
    STATS_FILE,
    TENSORBOARD_DIR,
    ModelLoadError,
    check_no_symlinks,
    clear_run,
    extra_state_path_for,
    has_run,
    read_budget_evaluations,
    state_path_for,
    stats_path_for,
)
from agents.runs.loading import check_model_file, load_model
from agents.runs.lock import RunLock
from agents.runs.normalization import NormalizationStats, load_normalization, save_normalization
from agents.runs.run_config import RunConfig, read_run_config
from agents.training.callbacks import HeldOutEvalCallback, RunProgressBar, check_budgets
from agents.training.checkpoints import (
    ResumableCheckpointCallback,
    latest_checkpoint,
    read_extra_state,
    read_train_state,
    restore_train_state,
)
from agents.training.hooks import TrainingHooks
from agents.training.train_config import TrainConfig, check_config
from slope_env.atomic import atomic_write, atomic_write_text


class RunExistsError(RuntimeError):
    """The run folder already holds a run and neither ``resume`` nor ``overwrite`` was asked."""


class RunFinished(Exception):
    """``resume`` of a run that has already reached its timestep budget: nothing to do."""


# ---------------------------------------------------------------------------- the plan
@dataclass
class ResumePoint:
    """A validated checkpoint to resume from (everything read, nothing written yet)."""

    config: RunConfig
    timesteps: int
    model_path: Path | None  # None: no checkpoint yet (the run starts from its config.yml)
    evaluations: list[dict[str, Any]]
    stats: NormalizationStats | None
    state: dict[str, Any]
    extra_state: dict[str, Any] | None = None  # the hooks' (TrainingHooks.state_name) JSON
    #: budget_evaluations.json's entries up to the checkpoint (the later ones are redone)
    budget_evaluations: list[dict[str, Any]] | None = None


@dataclass(frozen=True)
class Plan:
    """What :func:`train` runs, read and validated before anything is written.

    ``config`` is the :class:`TrainConfig` as run: its ``env_kwargs`` resolved (the env
    id's training distribution when the caller gave none), and on a resume the run's own
    seed and env keywords.
    """

    config: TrainConfig
    hyperparams: Hyperparams
    hooks: TrainingHooks
    point: ResumePoint | None = None


def make_hooks(cfg: TrainConfig, hp: Hyperparams) -> TrainingHooks:
    """The training hooks the registry names for ``cfg.algo``."""
    return algorithm(cfg.algo).load_hooks()(cfg.env_id, dict(cfg.env_kwargs or {}), hp)


def _resume_point(cfg: TrainConfig, run_dir: Path) -> ResumePoint:
    """Read and check every file a resume needs; raise before anything is written."""
    config_path = run_dir / CONFIG_FILE
    if not config_path.is_file():
        raise ModelLoadError(f"nothing to resume in {run_dir}: no {CONFIG_FILE} "
                             "(start without --resume)")
    config = read_run_config(config_path, n_timesteps=cfg.total_timesteps)
    if "cache_dir" in config.env_kwargs:
        raise ModelLoadError(
            f"{config_path}: env_kwargs.cache_dir is not taken from a run folder (it would "
            "point the table cache at another folder); delete it to resume, and pass "
            "--env-kwargs cache_dir=... to use a cache of your own")
    if config.algo != cfg.algo or config.env_id != cfg.env_id:
        raise ModelLoadError(f"{config_path} records {config.algo} on {config.env_id}, not "
                             f"{cfg.algo} on {cfg.env_id}")
    try:  # keywords that do not make the env fail now, not in the middle of a run
        check_env_kwargs(config.env_id, config.env_kwargs, flag=f"{config_path}: env_kwargs")
    except ValueError as exc:
        raise ModelLoadError(str(exc)) from exc
    state = latest_checkpoint(run_dir)
    if state is None:
        if (run_dir / MODEL_FILE).exists():
            raise ModelLoadError(f"nothing to resume in {run_dir}: it has {MODEL_FILE} but no "
                                 f"{CHECKPOINT_DIR}/{LATEST_FILE} (--overwrite starts over)")
        # stopped (killed, disk full) before its first checkpoint: nothing trained was saved,
        # so the run starts again from its config.yml
        return ResumePoint(config=config, timesteps=0, model_path=None, evaluations=[],
                           stats=None, state={})
    model_path = check_model_file(state["model_path"])
    stats = None
    if config.normalize:
        stats_path = stats_path_for(model_path)
        stats = load_normalization(stats_path)
        if stats.timesteps is not None and stats.timesteps != state["timesteps"]:
            raise ModelLoadError(f"{stats_path} is damaged or foreign: it belongs to step "
                                 f"{stats.timesteps}, its checkpoint to {state['timesteps']}")
    train_state = read_train_state(state_path_for(model_path))
    name = algorithm(config.algo).load_hooks().state_name
    extra = None if name is None else read_extra_state(extra_state_path_for(model_path, name))
    budget_record = read_budget_evaluations(run_dir)
    budget = None if budget_record is None else [
        e for e in budget_record["evaluations"] if e["timesteps"] <= int(state["timesteps"])]
    return ResumePoint(config=config, timesteps=int(state["timesteps"]), model_path=model_path,
                       evaluations=state["evaluations"], stats=stats, state=train_state,
                       extra_state=extra, budget_evaluations=budget)


def _is_finished(point: ResumePoint, run_dir: Path) -> bool:
    if point.model_path is None:
        return False
    done = point.timesteps >= point.config.hyperparams.n_timesteps
    return done and (run_dir / MODEL_FILE).is_file()


def plan(cfg: TrainConfig, run_dir: Path, locked: bool = False) -> Plan:
    """Decide between fresh start, resume and refusal, reading only; return the
    :class:`Plan`, all validated."""
    # a link in a received folder would make a write, truncation or prune land elsewhere
    check_no_symlinks(run_dir, base=cfg.output_dir)
    check_budgets(cfg.budgets or [])
    if isinstance(cfg.budget_episodes, bool) or not isinstance(cfg.budget_episodes, int) or (
            cfg.budget_episodes < 1):
        raise ValueError(f"budget_episodes={cfg.budget_episodes!r}: needs an int >= 1")
    if not locked:  # (a probe of our own lock would see it as taken)
        RunLock.check_free(run_dir)
    if cfg.resume:
        point = _resume_point(cfg, run_dir)
        if _is_finished(point, run_dir):
            raise RunFinished(
                f"{run_dir} is finished ({point.timesteps} of "
                f"{point.config.hyperparams.n_timesteps} steps); nothing to resume "
                "(pass a larger --timesteps to train on)"
            )
        # resume with the env keywords and seed the run started with (the table cache
        # folder is the caller's, never the run folder's)
        env_kwargs = dict(point.config.env_kwargs)
        if cfg.env_kwargs and "cache_dir" in cfg.env_kwargs:
            env_kwargs["cache_dir"] = cfg.env_kwargs["cache_dir"]
        config = dataclasses.replace(cfg, env_kwargs=env_kwargs, seed=point.config.seed)
        hooks = make_hooks(config, point.config.hyperparams)
        if point.model_path is None:  # no checkpoint: a fresh start with the recorded config
            return Plan(config, point.config.hyperparams, hooks)
        if point.extra_state is not None:
            try:  # checked now, before anything is written
                hooks.load_state_dict(point.extra_state)
            except ValueError as exc:
                path = extra_state_path_for(point.model_path, str(hooks.state_name))
                raise ModelLoadError(f"{path}: {exc}") from exc
        return Plan(config, point.config.hyperparams, hooks, point)
    if has_run(run_dir) and not cfg.overwrite:
        raise RunExistsError(
            f"{run_dir} already holds a run; pass --resume to continue it, --overwrite to "
            "start over, or another --seed/--output"
        )
    hp = _effective_hyperparams(cfg)
    check_training_seed(cfg.seed, hp.n_envs)
    env_kwargs = cfg.env_kwargs if cfg.env_kwargs is not None else training_env_kwargs(cfg.env_id)
    config = dataclasses.replace(cfg, env_kwargs=env_kwargs)
    return Plan(config, hp, make_hooks(config, hp))


# ---------------------------------------------------------------------------- config.yml
def _effective_hyperparams(cfg: TrainConfig) -> Hyperparams:
    hp = load_hyperparams(cfg.env_id, cfg.hyperparams_file, algo=cfg.algo)
    raw = dict(hp.raw)
    if cfg.n_envs is not None:
        raw["n_envs"] = int(cfg.n_envs)
    if cfg.total_timesteps is not None:
        raw["n_timesteps"] = int(cfg.total_timesteps)
    return parse_hyperparams(cfg.env_id, raw, algo=cfg.algo)


def _config_record(run: Plan) -> dict[str, Any]:
    import gymnasium
    import stable_baselines3
    import torch

    cfg, hp = run.config, run.hyperparams
    raw = {k: (float(v) if k == "n_timesteps" else v) for k, v in hp.raw.items()}
    # the table cache folder is this machine's: not part of the run (a resume refuses it)
    env_kwargs = {k: v for k, v in (cfg.env_kwargs or {}).items() if k != "cache_dir"}
    cfg = dataclasses.replace(cfg, env_kwargs=env_kwargs)
    return {
        "algo": cfg.algo,
        "env_id": cfg.env_id,
        "seed": cfg.seed,
        "n_envs": hp.n_envs,
        "n_timesteps": hp.n_timesteps,
        "normalize": hp.normalize,
        "env_kwargs": env_kwargs,
        "hyperparams_file": str(cfg.hyperparams_file or default_hyperparams_file(cfg.algo)),
        "hyperparams": {cfg.env_id: raw},  # Zoo format: reusable as a hyperparameter file
        "train_config": {k: (str(v) if isinstance(v, Path) else v)
                         for k, v in asdict(cfg).items()},
        "versions": {"stable_baselines3": str(stable_baselines3.__version__),
                     "gymnasium": str(gymnasium.__version__), "torch": str(torch.__version__)},
        **run.hooks.record(),
    }


def build_model(cfg: TrainConfig, hp: Hyperparams, venv: VecEnv, run_dir: Path) -> Any:
    tb = str(run_dir / TENSORBOARD_DIR) if cfg.tensorboard else None
    try:
        return algorithm_class(cfg.algo)(hp.policy, venv, seed=cfg.seed, tensorboard_log=tb,
                                         device=cfg.device, verbose=0,
                                         **algorithm_kwargs(hp, venv.action_space))
    except Exception as exc:  # a keyword value SB3 or torch refuses when building the model
        source = cfg.hyperparams_file or default_hyperparams_file(cfg.algo)
        raise HyperparamsError(f"{source}: the {cfg.env_id} entry does not build a "
                               f"{cfg.algo} model: {one_line(exc)}") from exc


# ---------------------------------------------------------------------------- train
def train(cfg: TrainConfig, callbacks: list[BaseCallback] | None = None) -> Path:
    """Train (or resume) one run; return its folder. ``callbacks`` are added to SB3's list.

    Raises :class:`~agents.runs.lock.RunLockedError` if another process writes the folder,
    :class:`RunExistsError` for an existing run without ``resume``/``overwrite``,
    :class:`RunFinished` for ``resume`` of a finished run, and
    :class:`~agents.runs.files.ModelLoadError` for a damaged checkpoint - all before any file
    is written.
    """
    check_config(cfg)
    run_dir = cfg.run_dir()
    plan(cfg, run_dir)  # refusals before the lock file is even created
    created = [d for d in (run_dir, *run_dir.parents) if not d.exists()]
    try:
        with RunLock(run_dir):
            run = plan(cfg, run_dir, locked=True)  # again: the folder may have changed
            return _train_locked(run, run_dir, callbacks)
    except BaseException:
        _remove_unused(created, run_dir)
        raise


def _remove_unused(created: list[Path], run_dir: Path) -> None:
    """After a failure, remove the folders this call created if nothing but the lock file
    was written in them (a refusal leaves no partial folder behind)."""
    if not created or run_dir not in created:
        return
    entries = {p.name for p in run_dir.iterdir()} if run_dir.is_dir() else set()
    if entries - {LOCK_FILE}:
        return  # something was saved: keep it (a later --resume continues from it)
    (run_dir / LOCK_FILE).unlink(missing_ok=True)
    for folder in created:  # innermost first
        try:
            folder.rmdir()
        except OSError:
            break


def _train_locked(run: Plan, run_dir: Path, callbacks: list[BaseCallback] | None) -> Path:
    import torch

    cfg, hp, hooks, point = run.config, run.hyperparams, run.hooks, run.point
    check_training_seed(cfg.seed, hp.n_envs)
    torch.set_num_threads(max(1, int(cfg.torch_threads)))
    set_random_seed(cfg.seed)
    venv = make_training_env(cfg.env_id, hp.n_envs, cfg.seed, cfg.env_kwargs,
                             normalize=hp.normalize, normalize_kwargs=hp.normalize_kwargs,
                             info_keys=hooks.info_keys, wrap=hooks.wrap_env)
    evaluator = None
    budgets = None
    try:
        # everything is built, loaded and restored before the first write
        if point is not None:
            model = load_model(point.model_path, point.config, env=venv, device=cfg.device)
            model.tensorboard_log = str(run_dir / TENSORBOARD_DIR) if cfg.tensorboard else None
            if point.stats is not None:
                point.stats.apply_to(model.get_vec_normalize_env())
            history, last_saved = point.evaluations, point.timesteps
        else:
            model = build_model(cfg, hp, venv, run_dir)
            history, last_saved = [], None

        label = cfg.algo.upper()
        evaluator = HeldOutEvalCallback(cfg.env_id, {}, cfg.eval_freq, cfg.n_eval_episodes,
                                        history, algo=cfg.algo,
                                        extras=hooks.evaluation_entries)
        checkpointer = ResumableCheckpointCallback(run_dir, cfg.checkpoint_freq,
                                                   cfg.keep_checkpoints, evaluator, last_saved,
                                                   hooks=hooks)
        cbs: list[BaseCallback] = [evaluator, checkpointer, *hooks.callbacks(venv)]
        budgets = hooks.budget_callback(run_dir, cfg.algo, cfg.budgets or [],
                                        cfg.budget_episodes,
                                        None if point is None else point.budget_evaluations)
        if budgets is not None:
            cbs.append(budgets)
        if cfg.progress_bar:
            cbs.append(RunProgressBar(evaluator, label))
        cbs.extend(callbacks or [])
        if point is not None:
            # last, after everything that seeds or draws: the RNGs as they were at the
            # checkpoint
            _restore(model, point)
        _write_record(run, run_dir)

        remaining = max(0, hp.n_timesteps - model.num_timesteps)
        if remaining > 0:
            model.learn(total_timesteps=remaining, callback=CallbackList(cbs),
                        reset_num_timesteps=point is None, tb_log_name=label)
        if model.num_timesteps < hp.n_timesteps:
            # stopped early by a callback, like an interrupt: the last checkpoint (at a
            # rollout boundary) stays the resume point; a mid-rollout save would count
            # untrained steps
            return run_dir
        save_final(model, evaluator, run_dir, cfg.env_id, label)
        checkpointer.save(model)
        _record_trained(run_dir, int(model.num_timesteps))
    finally:
        venv.close()
        if evaluator is not None:
            evaluator.pool.close()
        if budgets is not None:
            budgets.close()
    return run_dir


def _restore(model: Any, point: ResumePoint) -> None:
    """:func:`restore_train_state`, a state that does not fit the model or env refused as a
    :class:`ModelLoadError` naming the checkpoint's state file."""
    try:
        restore_train_state(model, point.state)
    except ModelLoadError as exc:
        raise ModelLoadError(f"{state_path_for(point.model_path)}: {exc}") from exc
    except Exception as exc:  # an entry of another shape, type or size than this run's
        raise ModelLoadError(f"{state_path_for(point.model_path)} does not fit this run: "
                             f"{one_line(exc)}; cannot resume") from exc


def _record_trained(run_dir: Path, steps: int) -> None:
    """``config.yml`` records the steps trained beside the steps asked for (``n_timesteps``):
    an algorithm trains in whole rollouts (PPO: n_steps x n_envs), so 100 000 asked can be
    102 400 trained."""
    path = run_dir / CONFIG_FILE
    record = load_yaml(path.read_text(), str(path))
    record["trained_timesteps"] = steps
    atomic_write_text(path, yaml.safe_dump(record, sort_keys=False))


def _write_record(run: Plan, run_dir: Path) -> None:
    """``config.yml``: written for a fresh run; on a resume with another ``--timesteps``,
    the budget it now runs to (everything was validated; nothing has been written before)."""
    cfg, hp, point = run.config, run.hyperparams, run.point
    if point is None:
        clear_run(run_dir)  # --overwrite (the lock is held: nobody else writes here)
        atomic_write_text(run_dir / CONFIG_FILE,
                          yaml.safe_dump(_config_record(run), sort_keys=False))
    elif point.config.raw.get("n_timesteps") != hp.n_timesteps:
        record = dict(point.config.raw)
        record.pop("trained_timesteps", None)  # written again when the run finishes
        record["n_timesteps"] = hp.n_timesteps
        record["hyperparams"][cfg.env_id]["n_timesteps"] = float(hp.n_timesteps)
        atomic_write_text(run_dir / CONFIG_FILE, yaml.safe_dump(record, sort_keys=False))


def save_final(model: Any, evaluator: HeldOutEvalCallback, run_dir: Path, env_id: str,
               label: str) -> None:
    """The final artefacts: statistics, ``model.zip``, ``evaluations.json``, the curve."""
    if not evaluator.history or evaluator.history[-1]["timesteps"] != model.num_timesteps:
        evaluator.model = model
        evaluator.evaluate_now()
    normalizer = model.get_vec_normalize_env()
    if normalizer is not None:  # the statistics first: a model.zip is never without them
        save_normalization(normalizer, run_dir / STATS_FILE, model.num_timesteps)
    atomic_write(run_dir / MODEL_FILE, model.save)
    atomic_write_text(run_dir / EVALUATIONS_FILE, json.dumps(evaluator.history, indent=1))
    atomic_write(run_dir / LEARNING_CURVE_FILE, lambda tmp: plot_learning_curves(
        {run_dir.name: evaluator.history}, Path(tmp), title=f"{label} on {env_id}"))
