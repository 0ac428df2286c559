"""Every file of a run folder: its name, its path, and :class:`ModelLoadError` for one that is
missing, damaged or foreign.

A run lives in ``<output_dir>/<algo>/<env_id>/seed_<seed>/`` (:func:`run_folder`)::

    .lock                   held (fcntl.flock) while a train() writes here: pid, host, start
    config.yml              what was run (algo, env id, seed, n_timesteps asked for and, once
                            finished, trained_timesteps; Zoo hyperparameters)
    model.zip               the final model            (written when training completes)
    vecnormalize.json       its normalisation statistics, plain numbers
    evaluations.json        held-out evaluation history (normalised score vs timesteps)
    budget_evaluations.json the current policy on the benchmark suite at each env-step budget
                            (:func:`write_budget_evaluations`; written at each budget)
    learning_curve.png      that history, plotted
    checkpoints/            ckpt_<N>.zip, ckpt_<N>_vecnormalize.json, ckpt_<N>_state.npz,
                            ckpt_<N>_<hook>.json (an algorithm's extra state, e.g.
                            ppo_lagrangian's λ and its PID state),
                            latest.json (written last: it names the complete checkpoint)
    tb/                     TensorBoard logs (``tensorboard --logdir runs``)
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from pathlib import Path
from typing import Any

from slope_env.atomic import atomic_write_text

MODEL_FILE = "model.zip"
STATS_FILE = "vecnormalize.json"
CONFIG_FILE = "config.yml"
EVALUATIONS_FILE = "evaluations.json"
BUDGET_EVALUATIONS_FILE = "budget_evaluations.json"
BUDGET_FORMAT = "slope_env.budget_evaluations/1"
LEARNING_CURVE_FILE = "learning_curve.png"
LOCK_FILE = ".lock"
CHECKPOINT_DIR = "checkpoints"
LATEST_FILE = "latest.json"
TENSORBOARD_DIR = "tb"


class ModelLoadError(RuntimeError):
    """A model, checkpoint or run file is missing, damaged, foreign, unsafe or does not fit."""


def symlink_error(path: Path) -> ModelLoadError:
    """The one-line refusal of a symbolic link inside a folder the project writes."""
    return ModelLoadError(f"{path} is a symbolic link: a run or sweep folder must hold only "
                          "regular files and folders (remove the link, or copy its target "
                          "in its place)")


def check_no_symlinks(folder: Path, base: Path | None = None,
                      skip: tuple[str, ...] = ()) -> None:
    """Refuse a symbolic link anywhere inside ``folder`` (every entry, ``lstat``'d, never
    followed), and in the components of ``folder`` below ``base`` (the folder the caller
    named, which itself may be a link: that is the caller's choice).

    A received run or sweep folder is data: a link in it (``.lock``, ``checkpoints/``,
    ``trials/<key>.attempts``) would make a write, a truncation or a prune land in another
    folder. ``skip`` names top-level entries whose insides are not walked (another tool's
    records, such as Ray Tune's); the entries themselves are still checked.
    """
    folder = Path(folder)
    if base is not None:
        current = Path(base)
        for part in folder.relative_to(base).parts:
            current = current / part
            if current.is_symlink():
                raise symlink_error(current)
    if not folder.is_dir():
        return
    for root, dirs, files in os.walk(folder):  # never follows links (followlinks=False)
        for name in dirs + files:
            if (Path(root) / name).is_symlink():
                raise symlink_error(Path(root) / name)
        if Path(root) == folder:
            dirs[:] = [d for d in dirs if d not in skip]


def check_output_folder(folder: Path, flag: str = "--output") -> None:
    """Refuse, before anything is written, an output ``folder`` that is a file, lies below a
    file, or cannot be written (read-only, no permission): a one-line ``ValueError`` naming
    ``flag``. The check creates and removes one empty probe file in the nearest existing
    folder (``os.access`` alone says yes to root on a read-only mount)."""
    folder = Path(folder)
    existing = folder
    while not existing.exists() and existing != existing.parent:
        existing = existing.parent
    if not existing.is_dir():
        where = "" if existing == folder else f" {existing}"
        raise ValueError(f"{flag} {folder}:{where} is a file, not a folder")
    try:
        fd, probe = tempfile.mkstemp(prefix=".write-probe-", dir=existing)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise ValueError(f"{flag} {folder}: cannot write in {existing}: "
                         f"{exc.strerror or exc}") from exc


def run_folder(output_dir: Path, algo: str, env_id: str, seed: int) -> Path:
    """``<output_dir>/<algo>/<env_id>/seed_<seed>``."""
    return Path(output_dir) / algo / env_id / f"seed_{seed}"


def checkpoint_path(run_dir: Path, timesteps: int) -> Path:
    """``checkpoints/ckpt_<N>.zip``."""
    return Path(run_dir) / CHECKPOINT_DIR / f"ckpt_{timesteps}.zip"


def latest_path(run_dir: Path) -> Path:
    """``checkpoints/latest.json``: the state saved with the newest complete checkpoint."""
    return Path(run_dir) / CHECKPOINT_DIR / LATEST_FILE


def stats_path_for(model_path: Path) -> Path:
    """``vecnormalize.json`` by ``model.zip``; ``ckpt_N_vecnormalize.json`` by ``ckpt_N.zip``."""
    model_path = Path(model_path)
    if model_path.name == MODEL_FILE:
        return model_path.with_name(STATS_FILE)
    return model_path.with_name(model_path.stem + "_vecnormalize.json")


def state_path_for(model_path: Path) -> Path:
    """``ckpt_N_state.npz`` beside ``ckpt_N.zip``."""
    return Path(model_path).with_name(Path(model_path).stem + "_state.npz")


def extra_state_path_for(model_path: Path, name: str) -> Path:
    """``ckpt_N_<name>.json`` beside ``ckpt_N.zip``: an algorithm's extra checkpoint state."""
    return Path(model_path).with_name(f"{Path(model_path).stem}_{name}.json")


def has_run(run_dir: Path) -> bool:
    return any((run_dir / name).exists() for name in (MODEL_FILE, CHECKPOINT_DIR, CONFIG_FILE))


def clear_run(run_dir: Path) -> None:
    """Remove a run's files (``--overwrite``; the caller holds the lock)."""
    for name in (CHECKPOINT_DIR, TENSORBOARD_DIR):
        shutil.rmtree(run_dir / name, ignore_errors=True)
    for name in (MODEL_FILE, STATS_FILE, EVALUATIONS_FILE, BUDGET_EVALUATIONS_FILE,
                 LEARNING_CURVE_FILE, CONFIG_FILE):
        (run_dir / name).unlink(missing_ok=True)


def load_history(run_dir: Path) -> list[dict[str, Any]]:
    """The held-out evaluation history of a run (``evaluations.json``; [] if none)."""
    path = Path(run_dir) / EVALUATIONS_FILE
    return json.loads(path.read_text()) if path.is_file() else []


def write_budget_evaluations(run_dir: Path, record: dict[str, Any]) -> Path:
    """Write ``budget_evaluations.json`` atomically: ``record`` is ``{"env_id", "suite",
    "references", "evaluations": [...]}`` (:class:`agents.training.callbacks.BudgetEvalCallback`)
    with the file's format tag added."""
    data = {"format": BUDGET_FORMAT, **record}
    return atomic_write_text(Path(run_dir) / BUDGET_EVALUATIONS_FILE,
                             json.dumps(data, indent=1, allow_nan=True))


def read_budget_evaluations(run_dir: Path) -> dict[str, Any] | None:
    """The run's ``budget_evaluations.json`` (None if it has none); a damaged or foreign one
    is a :class:`ModelLoadError`."""
    path = Path(run_dir) / BUDGET_EVALUATIONS_FILE
    if not path.is_file():
        return None
    try:
        data = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        raise ModelLoadError(f"{path} is damaged ({exc})") from exc
    evaluations = data.get("evaluations") if isinstance(data, dict) else None
    if (not isinstance(data, dict) or data.get("format") != BUDGET_FORMAT
            or not isinstance(evaluations, list)
            or not all(isinstance(e, dict) and _is_count(e.get("budget"))
                       and _is_count(e.get("timesteps")) and e["timesteps"] >= e["budget"]
                       for e in evaluations)):
        raise ModelLoadError(f"{path} is damaged or foreign: expected {{'format': "
                             f"{BUDGET_FORMAT!r}, 'evaluations': [{{'budget': N, "
                             "'timesteps': M ≥ N, ...}, ...]}")
    return data


def _is_count(value: Any) -> bool:
    return isinstance(value, int) and not isinstance(value, bool) and value > 0
