"""The benchmark matrix (algorithms × registered tasks × seeds) and its ledger.

:class:`Matrix` is what a sweep runs; :data:`ALGORITHMS` the algorithms it can name. Every
finished trial has a record in the *ledger*, ``<output>/trials/<key>.json``, written
atomically (:func:`read_ledger`, :func:`pending_trials`, :func:`check_matrix`). The trials
and the Ray Tune sweep are :mod:`agents.benchmark`; the leaderboard gathered from the
ledger is :mod:`agents.leaderboard`.
"""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

BASELINE_NAMES = ("oracle", "paper_rule", "untuned", "random")
LEDGER_DIR = "trials"
MATRIX_FILE = "matrix.json"
RESULTS_FILE = "results.json"
LEADERBOARD_FILE = "leaderboard.md"
SWEEPS_FILE = "sweeps.json"


@dataclass(frozen=True)
class Algorithm:
    """One row family of the matrix: how to train it within the benchmark's budget.

    ``timesteps`` / ``n_envs`` are the budget of the default matrix (``n_envs=None``: the
    Zoo file's), ``quick_timesteps`` / ``quick_n_envs`` those of ``--quick``;
    ``hyperparams`` are Zoo keys laid over the task's entry of
    ``agents/hyperparams/<name>.yml``; ``tasks`` the ids it is meant for (None: every task),
    so that a matrix skips the others (a constrained-RL algorithm on a task without a cost).
    """

    name: str
    timesteps: int
    quick_timesteps: int
    n_envs: int | None = None
    quick_n_envs: int | None = None
    hyperparams: dict[str, Any] = field(default_factory=dict)
    tasks: tuple[str, ...] | None = None

    def runs_on(self, task: str) -> bool:
        return self.tasks is None or task in self.tasks


#: The algorithms a matrix can name. PPO: the recipe of agents/hyperparams/ppo.yml at its
#: own budget (6 × 10⁵ steps, 64 envs; what train.py runs); --quick: 16 384 steps on 16
#: envs (one 1024-sample minibatch per rollout), enough to exercise every stage, not to learn.
ALGORITHMS: dict[str, Algorithm] = {
    a.name: a for a in [
        Algorithm("ppo", timesteps=600_000, quick_timesteps=16_384, quick_n_envs=16),
        # the budgets of their Zoo files (agents/hyperparams/<name>.yml); docs/agents.md
        # has what each reached on SlopeTraction-v0 and in how much CPU time
        Algorithm("a2c", timesteps=600_000, quick_timesteps=16_384, quick_n_envs=16),
        # SAC: 10⁵ steps (its Zoo file: 1.5 × 10⁵) so that the default matrix fits an hour on
        # 2 cores; seed 0 measured 0.9917 in 71 s of CPU at 10⁵, 0.9956 in 122 s at 1.5 × 10⁵
        Algorithm("sac", timesteps=100_000, quick_timesteps=4_096, quick_n_envs=16),
        Algorithm("td3", timesteps=150_000, quick_timesteps=4_096, quick_n_envs=16),
        Algorithm("recurrent_ppo", timesteps=300_000, quick_timesteps=16_384, quick_n_envs=16),
        # PPO-Lagrangian (agents/lagrangian.py) for the constrained task: its Zoo file
        # agents/hyperparams/ppo_lagrangian.yml has an entry for SlopeTractionStable-v0 only
        Algorithm("ppo_lagrangian", timesteps=600_000, quick_timesteps=16_384,
                  quick_n_envs=16, tasks=("SlopeTractionStable-v0",)),
    ]
}

#: The default matrix's algorithms (``benchmark.py`` with no ``--algos``): four
#: general-purpose learners on every task, and PPO-Lagrangian on the constrained one.
DEFAULT_ALGORITHMS = ("ppo", "a2c", "sac", "td3", "ppo_lagrangian")
#: ``--quick``'s: one learner, enough to exercise every stage in ≤ 3 minutes.
QUICK_ALGORITHMS = ("ppo",)


def registered_tasks() -> list[str]:
    """Every Gymnasium id that ``slope_env`` registers (its entry point is in the package)."""
    import gymnasium as gym

    from agents.envs import register_envs

    register_envs()
    return sorted(k for k, spec in gym.registry.items()
                  if str(spec.entry_point).startswith("slope_env"))


def is_slope_task(env_id: str) -> bool:
    """Whether the baselines (and so the normalised scores) exist for ``env_id``."""
    from agents.envs import is_slope_env

    try:
        return is_slope_env(env_id)
    except Exception:  # noqa: BLE001 - an unknown id is reported when its trial runs
        return False


@dataclass
class Matrix:
    """What a sweep runs; saved as ``matrix.json`` so that a restart can check it."""

    algorithms: list[str]
    tasks: list[str]
    seeds: list[int]
    timesteps: dict[str, int]  # per algorithm
    n_envs: dict[str, int | None] = field(default_factory=dict)  # per algorithm; None: Zoo's
    n_episodes: int = 100  # suite episodes per trial
    n_blocks: int = 10  # fixed blocks of suite episodes: the rliable "tasks" of one env
    eval_freq: int = 50_000  # held-out evaluations during training (the learning curve)
    checkpoint_freq: int = 50_000
    n_eval_episodes: int = 16  # held-out episodes per evaluation during training
    quick: bool = False

    def __post_init__(self) -> None:
        unknown = [a for a in self.algorithms if a not in ALGORITHMS]
        if unknown:
            raise ValueError(f"unknown algorithm(s) {unknown}; known: {sorted(ALGORITHMS)} "
                             "(add one to agents.benchmark.ALGORITHMS)")
        if not self.algorithms or not self.tasks or not self.seeds:
            raise ValueError("a matrix needs at least one algorithm, task and seed")
        idle = [a for a in self.algorithms if not any(ALGORITHMS[a].runs_on(t) for t in self.tasks)]
        if idle:
            raise ValueError(f"{idle} run on none of the tasks {self.tasks} (they run on "
                             + "; ".join(f"{a}: {', '.join(ALGORITHMS[a].tasks or ())}"
                                         for a in idle) + ")")
        if len(set(self.seeds)) != len(self.seeds):
            raise ValueError(f"seeds repeat: {self.seeds}")
        if self.n_episodes < self.n_blocks or self.n_blocks < 1:
            raise ValueError(f"n_episodes={self.n_episodes} must be ≥ n_blocks={self.n_blocks}"
                             " ≥ 1")
        missing = [a for a in self.algorithms if a not in self.timesteps]
        if missing:
            raise ValueError(f"no timesteps for {missing}")

    @classmethod
    def build(cls, algorithms: list[str] | None = None, tasks: list[str] | None = None,
              seeds: list[int] | None = None, timesteps: int | None = None,
              n_episodes: int | None = None, quick: bool = False) -> Matrix:
        """The default matrix (or the quick one), with any of its parts replaced."""
        algorithms = list(algorithms or (QUICK_ALGORITHMS if quick else DEFAULT_ALGORITHMS))
        unknown = [a for a in algorithms if a not in ALGORITHMS]
        if unknown:
            raise ValueError(f"unknown algorithm(s) {unknown}; known: {sorted(ALGORITHMS)}")
        budget = {a: int(timesteps) if timesteps is not None else
                  (ALGORITHMS[a].quick_timesteps if quick else ALGORITHMS[a].timesteps)
                  for a in algorithms}
        envs = {a: ALGORITHMS[a].quick_n_envs if quick else ALGORITHMS[a].n_envs
                for a in algorithms}
        if quick:
            return cls(algorithms, list(tasks or registered_tasks()), list(seeds or [0, 1]),
                       budget, envs, n_episodes=n_episodes or 20, n_blocks=5, eval_freq=10**9,
                       checkpoint_freq=8_192, n_eval_episodes=4, quick=True)
        return cls(algorithms, list(tasks or registered_tasks()), list(seeds or range(5)),
                   budget, envs, n_episodes=n_episodes or 100, eval_freq=100_000,
                   checkpoint_freq=100_000)

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    def trials(self) -> list[dict[str, Any]]:
        """Every trial: one baselines trial per task (first: they are quick), then the learners
        (each algorithm on the tasks it runs on, :meth:`Algorithm.runs_on`)."""
        out: list[dict[str, Any]] = [
            {"key": f"baselines/{task}", "kind": "baselines", "task": task}
            for task in self.tasks
        ]
        out += [{"key": f"{algo}/{task}/seed_{seed}", "kind": "learner", "algo": algo,
                 "task": task, "seed": int(seed)}
                for algo in self.algorithms for task in self.tasks for seed in self.seeds
                if ALGORITHMS[algo].runs_on(task)]
        return out


# ---------------------------------------------------------------------------- the ledger
def ledger_path(out: Path, key: str) -> Path:
    return Path(out) / LEDGER_DIR / (key.replace("/", "__") + ".json")


def read_ledger(out: Path, key: str) -> dict[str, Any] | None:
    """The finished trial's record, or None (missing, or not a complete record)."""
    path = ledger_path(out, key)
    try:
        record = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    return record if record.get("key") == key and record.get("status") == "done" else None


def pending_trials(matrix: Matrix, out: Path) -> list[dict[str, Any]]:
    return [t for t in matrix.trials() if read_ledger(out, t["key"]) is None]


def _write_json(path: Path, data: Any) -> None:
    from slope_env.atomic import atomic_write_text

    atomic_write_text(path, json.dumps(data, indent=1, default=_json_default))


def _json_default(obj: Any) -> Any:
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, Path):
        return str(obj)
    raise TypeError(f"not JSON serialisable: {type(obj).__name__}")


def check_matrix(matrix: Matrix, out: Path, overwrite: bool = False) -> None:
    """Record the matrix in ``out``; refuse to resume a sweep of a different matrix."""
    out = Path(out)
    path = out / MATRIX_FILE
    if path.is_file() and not overwrite:
        saved = json.loads(path.read_text())
        if saved != json.loads(json.dumps(matrix.to_dict())):
            raise ValueError(
                f"{out} holds a sweep of another matrix ({path}); pass --overwrite to start "
                "over or --output for a new folder")
    if overwrite:
        import shutil

        for name in (LEDGER_DIR, "runs", "tune"):
            shutil.rmtree(out / name, ignore_errors=True)
        # the sweeps of the matrix replaced are not sweeps of this one
        (out / SWEEPS_FILE).unlink(missing_ok=True)
    _write_json(path, matrix.to_dict())
