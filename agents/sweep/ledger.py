"""A sweep's folder: the *ledger* of finished trials, ``<output>/trials/<key>.json``, each
written atomically once its trial has finished (:func:`read_ledger`, :func:`pending_trials`),
and the folder's other files (:func:`check_matrix` records the matrix it holds)::

    matrix.json        the matrix the folder's sweeps run
    trials/            one record per finished trial (and ``<key>.attempts``: one line a start)
    runs/              the learners' run folders
    tune/              Ray Tune's own records
    sweeps.json        each sweep started here: when, what ran, how long
    results.json       the leaderboard's numbers (agents.sweep.leaderboard)
    leaderboard.md     the leaderboard
"""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path
from typing import Any

import numpy as np

from agents.runs.files import check_no_symlinks, symlink_error
from agents.runs.lock import RunLock
from agents.sweep.matrix import BASELINE_NAMES, Matrix
from slope_env.atomic import atomic_write_text

LEDGER_DIR = "trials"
RUNS_DIR = "runs"
TUNE_DIR = "tune"
MATRIX_FILE = "matrix.json"
RESULTS_FILE = "results.json"
LEADERBOARD_FILE = "leaderboard.md"
SWEEPS_FILE = "sweeps.json"


def sweep_lock(out: Path) -> RunLock:
    """The sweep folder's lock (``<output>/.lock``), held by one ``benchmark.py`` while it
    runs trials or writes the leaderboard: a second one on the same folder is refused."""
    return RunLock(out, advice="wait for it to finish or pass another --output")


def ledger_path(out: Path, key: str) -> Path:
    return Path(out) / LEDGER_DIR / (key.replace("/", "__") + ".json")


#: The per-episode arrays of an agent's suite record (``trials._suite_record``).
EPISODE_FIELDS = ("returns", "mean_regret", "steady_regret", "ramp_steps", "costs", "lengths",
                  "violation_steps")


def read_ledger(out: Path, key: str, matrix: Matrix | None = None) -> dict[str, Any] | None:
    """The finished trial's record, or None (missing, or not a complete record: see
    :func:`record_problem`; with ``matrix``, also not a record of that matrix's trial)."""
    path = ledger_path(out, key)
    try:
        record = json.loads(path.read_text())
    except (OSError, ValueError, RecursionError):
        return None
    if not isinstance(record, dict):
        return None
    if not isinstance(record, dict) or record.get("key") != key:
        return None
    return record if record_problem(record, matrix) is None else None


def record_problem(record: dict[str, Any], matrix: Matrix | None = None) -> str | None:
    """What makes ``record`` not the result of a finished trial (None: nothing): not
    ``"status": "done"``, agents other than the trial's, per-episode arrays of another
    length than its suite, a non-finite return. With ``matrix``: a trial, suite size or
    agent set other than the matrix's. (Whether the numbers are the agents' is
    :func:`agents.sweep.trials.replay_problem`'s check.)"""
    if record.get("status") != "done":
        return "not finished"
    trial = None
    if matrix is not None:
        trial = next((t for t in matrix.trials() if t["key"] == record.get("key")), None)
        if trial is None:
            return "not a trial of this matrix"
        if any(record.get(k) != v for k, v in trial.items()):
            return "its trial's fields differ from the matrix's"
        if record.get("n_episodes") != matrix.n_episodes:
            return f"{record.get('n_episodes')!r} suite episodes, not {matrix.n_episodes}"
    n = record.get("n_episodes")
    agents = record.get("agents")
    if isinstance(n, bool) or not isinstance(n, int) or n < 1 or not isinstance(agents, dict):
        return "no suite results"
    if trial is not None and trial["kind"] == "learner" and set(agents) != {trial["algo"]}:
        return f"agents {sorted(agents)}, not [{trial['algo']!r}]"
    if trial is not None and trial["kind"] == "baselines" and agents and set(agents) != set(
            BASELINE_NAMES):
        return f"agents {sorted(agents)}, not the baselines"
    for name, run in agents.items():
        if not isinstance(run, dict):
            return f"{name}: no suite results"
        for field in EPISODE_FIELDS:
            values = run.get(field)
            if not isinstance(values, list) or len(values) != n:
                return f"{name}: {field} is not a list of {n} episodes"
        try:
            returns = np.asarray(run["returns"], dtype=np.float64)
        except (TypeError, ValueError):
            return f"{name}: returns are not numbers"
        if not np.isfinite(returns).all():
            return f"{name}: a return is not finite"
    return None


def read_sweeps(out: Path) -> list[dict[str, Any]]:
    """``sweeps.json``: the list of sweeps started in ``out`` ([] if none). Raises
    ``ValueError`` naming the file if it is not a JSON list of objects."""
    path = Path(out) / SWEEPS_FILE
    if not path.is_file():
        return []
    try:
        sweeps = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, ValueError, RecursionError) as exc:
        raise ValueError(f"{path} is damaged ({' '.join(str(exc).split())}); it only records "
                         "when each sweep ran: remove it to go on") from exc
    if not isinstance(sweeps, list) or not all(isinstance(s, dict) for s in sweeps):
        raise ValueError(f"{path} is damaged: expected a JSON list of sweep records; it only "
                         "records when each sweep ran: remove it to go on")
    return sweeps


def check_sweep_folder(matrix: Matrix, out: Path) -> None:
    """Read every file of a sweep folder this project reads, writing nothing: a damaged one
    is a one-line ``ValueError`` naming it (a record that is JSON but not a trial's object,
    ``matrix.json`` or ``sweeps.json`` of the wrong shape). A ledger record cut short (not
    JSON) is an unfinished trial, run again."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise ValueError(f"--output {out}: is a file, not a folder")
    if not out.is_dir():
        return
    check_no_symlinks(out, skip=(TUNE_DIR,))
    path = out / MATRIX_FILE
    if path.is_file():
        try:
            saved = json.loads(path.read_text())
        except (OSError, UnicodeDecodeError, ValueError, RecursionError) as exc:
            raise ValueError(f"{path} is damaged ({' '.join(str(exc).split())}); pass "
                             "--overwrite to start the sweep over") from exc
        if not isinstance(saved, dict):
            raise ValueError(f"{path} is damaged: not a JSON object; pass --overwrite to start "
                             "the sweep over")
    for trial in matrix.trials():
        record_path = ledger_path(out, trial["key"])
        try:
            record = json.loads(record_path.read_text())
        except (OSError, UnicodeDecodeError, ValueError, RecursionError):
            continue  # missing or cut short: the trial runs (again)
        if not isinstance(record, dict) or record.get("key") != trial["key"]:
            kind = type(record).__name__ if not isinstance(record, dict) else "another trial's"
            raise ValueError(f"{record_path} is not this trial's ledger record ({kind} JSON, "
                             f"expected an object with \"key\": \"{trial['key']}\"); remove it "
                             "to run the trial again")
    read_sweeps(out)


def pending_trials(matrix: Matrix, out: Path) -> list[dict[str, Any]]:
    return [t for t in matrix.trials() if read_ledger(out, t["key"], matrix) is None]


def append_attempt(out: Path, key: str, line: str) -> None:
    """Append ``line`` to ``trials/<key>.attempts`` (one line per start), never through a
    symbolic link."""
    path = ledger_path(out, key).with_suffix(".attempts")
    path.parent.mkdir(parents=True, exist_ok=True)
    try:
        fd = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT | os.O_NOFOLLOW, 0o644)
    except OSError:
        if path.is_symlink():
            raise symlink_error(path) from None
        raise
    with os.fdopen(fd, "a") as fh:
        fh.write(line)


def write_json(path: Path, data: Any) -> None:
    """``data`` as JSON (numpy arrays and scalars as lists and numbers), atomically."""
    atomic_write_text(path, json.dumps(data, indent=1, default=json_default))


def json_default(obj: Any) -> Any:
    """JSON of the values :func:`json.dumps` does not know: numpy arrays, scalars, paths."""
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, Path):
        return str(obj)
    raise TypeError(f"not JSON serialisable: {type(obj).__name__}")


def check_matrix(matrix: Matrix, out: Path, overwrite: bool = False) -> None:
    """Record the matrix in ``out``; refuse to resume a sweep of a different matrix, and a
    folder with a symbolic link inside (Ray Tune's own ``tune/`` is not walked)."""
    out = Path(out)
    check_no_symlinks(out, skip=(TUNE_DIR,))
    path = out / MATRIX_FILE
    if path.is_file() and not overwrite:
        try:
            saved = json.loads(path.read_text())
        except (OSError, UnicodeDecodeError, ValueError, RecursionError) as exc:
            raise ValueError(f"{path} is damaged ({' '.join(str(exc).split())}); pass "
                             "--overwrite to start the sweep over") from exc
        if saved != json.loads(json.dumps(matrix.to_dict())):
            raise ValueError(
                f"{out} holds a sweep of another matrix ({path}); pass --overwrite to start "
                "over or --output for a new folder")
    if overwrite:
        for name in (LEDGER_DIR, RUNS_DIR, TUNE_DIR):
            shutil.rmtree(out / name, ignore_errors=True)
        # the sweeps of the matrix replaced are not sweeps of this one
        (out / SWEEPS_FILE).unlink(missing_ok=True)
    write_json(path, matrix.to_dict())
