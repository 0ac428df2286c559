"""The benchmark matrix: algorithms × registered tasks × seeds (:class:`Matrix`); by
default the default task, the constrained one and every experiment (:func:`default_tasks`).

The algorithms it can name are the registry's entries with a budget
(:func:`matrix_algorithms`, :class:`agents.config.algorithms.Budget`); each runs on the
tasks its entry names. One trial per (algorithm, task, seed) and one baselines trial per
task (:meth:`Matrix.trials`).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym

from agents.config.algorithms import ALGORITHMS
from agents.environments import MAX_TRAINING_SEED, is_slope_env, register_envs
from agents.training.callbacks import check_budgets
from slope_env import EXPERIMENTS

BASELINE_NAMES = ("greedy_oracle", "paper_rule", "fitted_rule", "untuned", "random")
#: The env-step budgets at which every learner of the default matrix is scored on the suite
#: during training (those within its own budget): algorithms compared at equal sample counts.
BUDGET_STEPS = (10_000, 30_000, 100_000, 300_000, 1_000_000)
#: ``--quick``'s (its budgets are 4 096–16 384 steps)
QUICK_BUDGET_STEPS = (1_000, 3_000, 10_000)


def matrix_algorithms() -> list[str]:
    """The algorithms a matrix can name: the registry's entries with a budget."""
    return [name for name, spec in ALGORITHMS.items() if spec.budget is not None]


#: The default matrix's algorithms (``benchmark.py`` with no ``--algos``): three
#: general-purpose learners, one on-policy (PPO) and two off-policy (SAC, TD3), and
#: PPO-Lagrangian on the constrained task. A2C, whose mean gain was below PPO's on every
#: task and experiment of the first 2026-12-25 matrix (beyond both CIs on the default
#: task, anticipation and generalisation; docs/benchmark.md), runs with ``--algos``: its
#: 15 trials there took 510 s of trial time, what the hour needed.
DEFAULT_ALGORITHMS = ("ppo", "sac", "td3", "ppo_lagrangian")
#: The default matrix's training seeds: the fewest an interval over runs is computed from
#: (agents.evaluation.statistics.MIN_RUNS_FOR_CI), so that the matrix fits an hour on this
#: 2-CPU machine (docs/benchmark.md, benchmarks/bench_matrix.py).
DEFAULT_SEEDS = (0, 1, 2)
#: ``--quick``'s: one learner, enough to exercise every stage in ≤ 3 minutes.
QUICK_ALGORITHMS = ("ppo",)
#: ``--quick``'s tasks: the default task and one experiment of ``slope_env.EXPERIMENTS``
#: (generalisation: its suite's bound is the quickest of the experiments'), so that every
#: stage, the capability profile included, runs on two tasks.
QUICK_TASKS = ("SlopeTraction-v0", EXPERIMENTS["generalisation"])


def registered_tasks() -> list[str]:
    """Every Gymnasium id that ``slope_env`` registers (its entry point is in the package)."""
    register_envs()
    return sorted(k for k, spec in gym.registry.items()
                  if str(spec.entry_point).startswith("slope_env"))


#: An experiment's control: the same task with the capability's help taken away (what the
#: help is worth to a learner is the difference of the two): capability -> (label, id).
EXPERIMENT_CONTROLS = {
    "anticipation": ("anticipation, no map (control)", "SlopeTractionAnticipationNoMap-v3"),
}
#: The controls' ids: ablations of their experiments, not tasks of their own.
CONTROL_TASKS = frozenset(control for _, control in EXPERIMENT_CONTROLS.values())
#: The default matrix's learners on an experiment's control: what the help is worth to a
#: learner is measured on the main one (the six-seed ablation in docs/experiments.md is
#: its test); the other learners' trials there took 626 s, 8 % of the 2026-12-22
#: matrix's trial time (docs/benchmark.md). A control named in ``--tasks`` runs every learner.
CONTROL_ALGORITHMS = ("ppo",)
#: The default matrix's learners on a constrained task (one with a ``cost_limit``): the
#: constrained learner and its unconstrained counterpart. A learner that does not see the
#: cost cannot keep it: on the 2026-12-25 matrix SAC and TD3 (and A2C) broke the limit in
#: every run there (cost about 185 per episode against 2), rows that are infeasible by
#: construction and left out of the aggregates; their 9 trials took 646 s of its trial
#: time (docs/benchmark.md). A constrained task named in ``--tasks`` runs every learner.
CONSTRAINED_ALGORITHMS = ("ppo_lagrangian", "ppo")
#: The default matrix's tasks besides the experiments: the default task, and the newest
#: constrained one (PPO-Lagrangian's). The other registered ids run with ``--tasks``.
DEFAULT_TASKS = ("SlopeTraction-v0", "SlopeTractionStable-v1")


def experiment_tasks() -> list[str]:
    """Each experiment of ``slope_env.EXPERIMENTS``, followed by its control
    (:data:`EXPERIMENT_CONTROLS`) where it has one."""
    out = []
    for capability, env_id in EXPERIMENTS.items():
        out.append(env_id)
        if capability in EXPERIMENT_CONTROLS:
            out.append(EXPERIMENT_CONTROLS[capability][1])
    return out


def default_tasks() -> list[str]:
    """The default matrix's tasks (``benchmark.py`` with no ``--tasks``):
    :data:`DEFAULT_TASKS`, then :func:`experiment_tasks` (so a new experiment joins it;
    docs/benchmark.md has the matrix's measured cost)."""
    return [*DEFAULT_TASKS, *(t for t in experiment_tasks() if t not in DEFAULT_TASKS)]


def task_cost_limit(task: str) -> float | None:
    """The registered ``cost_limit`` of ``task`` (per episode of its registered length, the
    suite's episodes), or None: not a constrained task (or not a registered id)."""
    register_envs()
    try:
        limit = gym.spec(task).kwargs.get("cost_limit")
    except gym.error.Error:
        return None
    return None if limit is None else float(limit)


def is_slope_task(env_id: str) -> bool:
    """Whether the baselines (and so the normalised scores) exist for ``env_id``."""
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
    #: env-step budgets at which each learner is scored on the suite during training
    budgets: list[int] = field(default_factory=lambda: list(BUDGET_STEPS))
    #: tasks only some of the matrix's algorithms run on: task -> those algorithms (the
    #: default matrix's controls: :data:`CONTROL_ALGORITHMS`; its constrained task:
    #: :data:`CONSTRAINED_ALGORITHMS`)
    task_algorithms: dict[str, list[str]] = field(default_factory=dict)

    def __post_init__(self) -> None:
        known = matrix_algorithms()
        unknown = [a for a in self.algorithms if a not in known]
        if unknown:
            raise ValueError(f"unknown algorithm(s) {unknown}; known: {sorted(known)} "
                             "(add a budget to its entry in agents.config.algorithms)")
        if not self.algorithms or not self.tasks or not self.seeds:
            raise ValueError("a matrix needs at least one algorithm, task and seed")
        for task, algos in self.task_algorithms.items():
            if task not in self.tasks or not set(algos) <= set(self.algorithms):
                raise ValueError(f"task_algorithms[{task!r}] = {algos}: the task must be one "
                                 f"of {self.tasks} and the algorithms among {self.algorithms}")
        idle = [a for a in self.algorithms if not any(self.runs_on(a, t) for t in self.tasks)]
        if idle:
            raise ValueError(f"{idle} run on none of the tasks {self.tasks} (they run on "
                             + "; ".join(f"{a}: {', '.join(ALGORITHMS[a].tasks or ())}"
                                         for a in idle) + ")")
        if len(set(self.seeds)) != len(self.seeds):
            raise ValueError(f"seeds repeat: {self.seeds}")
        if self.n_episodes < self.n_blocks or self.n_blocks < 1:
            raise ValueError(f"--episodes {self.n_episodes}: the suite needs at least as many "
                             f"episodes as its blocks ({self.n_blocks})")
        missing = [a for a in self.algorithms if a not in self.timesteps]
        if missing:
            raise ValueError(f"no timesteps for {missing}")
        self.budgets = check_budgets(self.budgets)

    def runs_on(self, algo: str, task: str) -> bool:
        """Whether ``algo`` has trials on ``task``: the registry's entry runs there
        (:meth:`Algorithm.runs_on`) and :attr:`task_algorithms` does not leave it out."""
        return ALGORITHMS[algo].runs_on(task) and algo in self.task_algorithms.get(
            task, self.algorithms)

    def budgets_of(self, algo: str) -> list[int]:
        """The budgets ``algo`` reaches: those within its timesteps."""
        return [b for b in self.budgets if b <= self.timesteps[algo]]

    @classmethod
    def build(cls, algorithms: list[str] | None = None, tasks: list[str] | None = None,
              seeds: list[int] | None = None, timesteps: int | None = None,
              n_episodes: int | None = None, quick: bool = False) -> Matrix:
        """The default matrix (or the quick one: :data:`QUICK_TASKS`), with any of its
        parts replaced.

        Without ``algorithms``, the default ones that run on at least one of the tasks
        (``tasks=["SlopeTraction-v0"]`` leaves PPO-Lagrangian out: it has no task there).
        The arguments are checked with the flags of ``benchmark.py`` named.
        """
        if timesteps is not None and (isinstance(timesteps, bool) or int(timesteps) < 1):
            raise ValueError(f"--timesteps {timesteps}: timesteps must be >= 1")
        if n_episodes is not None and int(n_episodes) < 1:
            raise ValueError(f"--episodes {n_episodes}: episodes must be >= 1")
        if seeds is not None:
            bad = [s for s in seeds if not 0 <= int(s) < MAX_TRAINING_SEED]
            if bad:
                raise ValueError(f"--seeds {' '.join(map(str, bad))}: seeds must be >= 0 and "
                                 f"< {MAX_TRAINING_SEED} (training seeds stay apart from the "
                                 "evaluation seeds)")
        defaults = not tasks
        tasks = list(tasks or (QUICK_TASKS if quick else default_tasks()))
        if algorithms is None:
            default = QUICK_ALGORITHMS if quick else DEFAULT_ALGORITHMS
            algorithms = [a for a in default if any(ALGORITHMS[a].runs_on(t) for t in tasks)]
        algorithms = list(algorithms)
        known = matrix_algorithms()
        unknown = [a for a in algorithms if a not in known]
        if unknown:
            raise ValueError(f"unknown algorithm(s) {unknown}; known: {sorted(known)}")
        budgets = {a: ALGORITHMS[a].budget for a in algorithms}
        budget = {a: int(timesteps) if timesteps is not None else
                  (b.quick_timesteps if quick else b.timesteps) for a, b in budgets.items()}
        envs = {a: b.quick_n_envs if quick else b.n_envs for a, b in budgets.items()}
        if quick:
            return cls(algorithms, tasks, list(seeds or [0, 1]),
                       budget, envs, n_episodes=n_episodes or 20, n_blocks=5, eval_freq=10**9,
                       checkpoint_freq=8_192, n_eval_episodes=4, quick=True,
                       budgets=list(QUICK_BUDGET_STEPS))
        only: dict[str, list[str]] = {}
        if defaults:  # the default matrix's controls and constrained tasks: fewer learners
            for t in tasks:
                keep = (CONTROL_ALGORITHMS if t in CONTROL_TASKS else CONSTRAINED_ALGORITHMS
                        if task_cost_limit(t) is not None else None)
                if keep is not None:
                    only[t] = [a for a in algorithms if a in keep]
        return cls(algorithms, tasks, list(seeds or DEFAULT_SEEDS),
                   budget, envs, n_episodes=n_episodes or 100, eval_freq=100_000,
                   checkpoint_freq=100_000, task_algorithms=only)

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    def trials(self) -> list[dict[str, Any]]:
        """Every trial: one baselines trial per task (first: they are quick), then the learners
        (each algorithm on the tasks it runs on, :meth:`runs_on`)."""
        out: list[dict[str, Any]] = [
            {"key": f"baselines/{task}", "kind": "baselines", "task": task}
            for task in self.tasks
        ]
        out += [{"key": f"{algo}/{task}/seed_{seed}", "kind": "learner", "algo": algo,
                 "task": task, "seed": int(seed)}
                for algo in self.algorithms for task in self.tasks for seed in self.seeds
                if self.runs_on(algo, task)]
        return out
