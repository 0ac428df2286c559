"""The algorithm registry: every algorithm ``train.py --algo``, ``evaluate.py --algo`` and
``benchmark.py --algos`` can name, in one table.

Each :class:`Algorithm` entry names

* its class, ``"module:Class"`` (imported on first use: sb3-contrib's entries need the
  optional ``contrib`` extra, ``pip install .[contrib]``);
* its Zoo-format hyperparameter file, ``agents/config/zoo/<file>``;
* the Zoo keys its entries may hold besides the class's keywords, and their check;
* its training hooks, ``"module:Class"`` of a :class:`agents.training.hooks.TrainingHooks`
  (an env wrapper, callbacks, extra state to checkpoint, entries of ``config.yml``);
* its budget in the benchmark matrix (:class:`Budget`; ``None``: not in the matrix) and the
  tasks it runs on there.

Training, checkpoints, loading and the matrix read these fields; none of them names an
algorithm. Adding one is one entry here (and a file in ``agents/config/zoo/``).
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

from agents.config.expressions import HyperparamsError
from agents.config.lagrangian_settings import check_lagrangian_entry

#: the Zoo-format YAML files, one per algorithm (installed as package data)
HYPERPARAMS_DIR = Path(str(resources.files("agents") / "config" / "zoo"))
DEFAULT_ALGO = "ppo"


@dataclass(frozen=True)
class Budget:
    """An algorithm's budget in the benchmark matrix.

    ``timesteps`` / ``n_envs`` are the default matrix's (``n_envs=None``: the Zoo file's),
    ``quick_timesteps`` / ``quick_n_envs`` those of ``--quick``; ``hyperparams`` are Zoo
    keys laid over the task's entry of the algorithm's file.
    """

    timesteps: int
    quick_timesteps: int
    n_envs: int | None = None
    quick_n_envs: int | None = None
    hyperparams: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class Algorithm:
    """One algorithm: its class, its Zoo file, its hooks, its matrix budget and tasks."""

    name: str
    cls: str  # "module:Class"
    hyperparams_file_name: str = ""  # default "<name>.yml"
    #: Zoo keys an entry may hold besides the class's keywords (kept in
    #: :attr:`agents.config.hyperparams.Hyperparams.extra`), checked by ``check_extra``
    extra_keys: frozenset[str] = frozenset()
    check_extra: Callable[[dict[str, Any]], None] | None = None
    hooks: str = "agents.training.hooks:TrainingHooks"  # "module:Class"
    budget: Budget | None = None
    tasks: tuple[str, ...] | None = None  # the matrix tasks it runs on (None: every task)

    @property
    def hyperparams_file(self) -> Path:
        """``agents/config/zoo/<name>.yml``."""
        return HYPERPARAMS_DIR / (self.hyperparams_file_name or f"{self.name}.yml")

    def load_class(self) -> type:
        """The SB3 / sb3-contrib class."""
        module, _, cls = self.cls.partition(":")
        try:
            return getattr(importlib.import_module(module), cls)
        except ImportError as exc:
            raise HyperparamsError(
                f"algorithm {self.name!r} needs the {module} package: pip install -e '.[contrib]'"
            ) from exc

    def load_hooks(self) -> type:
        """The :class:`~agents.training.hooks.TrainingHooks` class of its training."""
        module, _, cls = self.hooks.partition(":")
        return getattr(importlib.import_module(module), cls)

    def runs_on(self, task: str) -> bool:
        return self.tasks is None or task in self.tasks


_QUICK = {"quick_timesteps": 16_384, "quick_n_envs": 16}  # one 1024-sample minibatch per rollout

#: Algorithm name (``config.yml``'s ``algo``, ``train.py --algo``) -> :class:`Algorithm`.
ALGORITHMS: dict[str, Algorithm] = {a.name: a for a in [
    # PPO: the recipe of zoo/ppo.yml at its own budget (6 × 10⁵ steps, 64 envs; what train.py
    # runs); --quick: 16 384 steps on 16 envs, enough to exercise every stage, not to learn
    Algorithm("ppo", "stable_baselines3:PPO", budget=Budget(600_000, **_QUICK)),
    # the budgets of their Zoo files; docs/agents.md has what each reached on
    # SlopeTraction-v0 and in how much CPU time
    Algorithm("a2c", "stable_baselines3:A2C", budget=Budget(600_000, **_QUICK)),
    # SAC: 10⁵ steps (its Zoo file: 1.5 × 10⁵) so that the default matrix fits an hour on
    # 2 cores; seed 0 measured 0.9917 in 71 s of CPU at 10⁵, 0.9956 in 122 s at 1.5 × 10⁵.
    # Its Zoo file's 2 gradient steps per vector step stay: with 1 (TD3's ratio) the
    # 2026-12-25 matrix's SAC gained −0.455 [−0.661, −0.333] on SlopeTraction-v0 against
    # 0.802 [0.789, 0.814] with 2 (docs/benchmark.md)
    Algorithm("sac", "stable_baselines3:SAC",
              budget=Budget(100_000, quick_timesteps=4_096, quick_n_envs=16)),
    # TD3: SAC's 10⁵ steps (its Zoo file: 1.5 × 10⁵), so that the two off-policy learners
    # end at the same env-step budget; it lost nothing measurable there (docs/benchmark.md)
    Algorithm("td3", "stable_baselines3:TD3",
              budget=Budget(100_000, quick_timesteps=4_096, quick_n_envs=16)),
    Algorithm("ddpg", "stable_baselines3:DDPG"),
    Algorithm("tqc", "sb3_contrib:TQC"),
    Algorithm("trpo", "sb3_contrib:TRPO"),
    Algorithm("ars", "sb3_contrib:ARS"),
    Algorithm("crossq", "sb3_contrib:CrossQ"),
    Algorithm("recurrent_ppo", "sb3_contrib:RecurrentPPO", budget=Budget(300_000, **_QUICK)),
    # PPO trained on the Lagrangian r - λ c (agents/training/lagrangian.py): a plain PPO
    # policy, loaded as PPO; its Zoo file has an entry for the constrained task only
    Algorithm("ppo_lagrangian", "stable_baselines3:PPO",
              extra_keys=frozenset({"lagrangian"}), check_extra=check_lagrangian_entry,
              hooks="agents.training.lagrangian:LagrangianHooks",
              budget=Budget(600_000, **_QUICK),
              tasks=("SlopeTractionStable-v0", "SlopeTractionStable-v1")),
]}


def algorithm(name: str) -> Algorithm:
    """The registry's entry for ``name`` (case-insensitive)."""
    entry = ALGORITHMS.get(str(name).lower())
    if entry is None:
        raise HyperparamsError(
            f"unknown algorithm {name!r}; known: {', '.join(sorted(ALGORITHMS))}"
        )
    return entry


def algorithm_class(name: str) -> type:
    """The SB3 / sb3-contrib class registered as ``name``."""
    return algorithm(name).load_class()


def default_hyperparams_file(algo: str = DEFAULT_ALGO) -> Path:
    """``agents/config/zoo/<algo>.yml``: the algorithm's own Zoo file."""
    entry = ALGORITHMS.get(str(algo).lower())
    return entry.hyperparams_file if entry is not None else HYPERPARAMS_DIR / f"{algo}.yml"
