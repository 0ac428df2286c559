"""The training callbacks besides checkpoints: the held-out evaluation
(:class:`HeldOutEvalCallback`, the learning curve's points), the benchmark suite at each
env-step budget (:class:`BudgetEvalCallback`) and the progress bar."""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback, ProgressBarCallback

from agents.config.algorithms import DEFAULT_ALGO
from agents.controllers.baselines import make_baseline
from agents.environments import HELDOUT_SEED_BASE
from agents.evaluation.rollouts import EnvPool
from agents.evaluation.statistics import normalized_score
from agents.evaluation.suite import VectorSuite, suite_seeds
from agents.runs.files import write_budget_evaluations
from agents.runs.loading import TrainedAgent


class HeldOutEvalCallback(BaseCallback):
    """Every ``eval_freq`` steps: deterministic episodes on held-out seeds, scored against the
    oracle and untuned baselines on the same episodes (the learning curve's y-axis)."""

    def __init__(self, env_id: str, env_kwargs: dict, eval_freq: int, n_episodes: int,
                 history: list[dict[str, Any]] | None = None, algo: str = DEFAULT_ALGO,
                 extras: Callable[[], dict[str, Any]] | None = None):
        super().__init__()
        self.eval_freq = eval_freq
        self.algo = algo
        self.extras = extras  # more entries of each evaluation (TrainingHooks.evaluation_entries)
        self.seeds = suite_seeds(n_episodes, HELDOUT_SEED_BASE)
        self.pool = EnvPool(env_id, n_episodes, env_kwargs)
        self.history: list[dict[str, Any]] = list(history or [])
        self.references: dict[str, float] | None = None
        try:
            refs = {}
            for name in ("greedy_oracle", "untuned"):
                agent = make_baseline(name, self.pool.envs[0])
                refs[name] = sum(ep.total_reward for ep in self.pool.run(agent, self.seeds))
            self.references = refs
        except TypeError:  # not a SlopeTraction env: no optimum, plot the raw return
            self.references = None
        self._last_eval = None if not self.history else self.history[-1]["timesteps"]

    def evaluate_now(self) -> dict[str, Any]:
        agent = TrainedAgent(self.model, self.model.get_vec_normalize_env(), algo=self.algo)
        episodes = self.pool.run(agent, self.seeds)
        total = sum(ep.total_reward for ep in episodes)
        entry: dict[str, Any] = {
            "timesteps": int(self.model.num_timesteps),
            "mean_return": total / len(episodes),
            "wall_time_s": time.time(),
        }
        regrets = [ep.info["regret"].mean() for ep in episodes if "regret" in ep.info]
        if regrets:
            entry["mean_regret_N"] = float(np.mean(regrets))
        costs = [float(ep.info["cost"].sum()) for ep in episodes if "cost" in ep.info]
        if costs:  # the constrained task: held-out cost per (registered-length) episode
            entry["mean_cost"] = float(np.mean(costs))
        if self.extras is not None:
            entry.update(self.extras())
        if self.references is not None:
            entry["normalized_score"] = normalized_score(
                total, self.references["greedy_oracle"], self.references["untuned"]
            )
        self.history.append(entry)
        for key in ("normalized_score", "mean_return", "mean_regret_N", "mean_cost"):
            if key in entry:
                self.logger.record(f"eval/{key}", entry[key])
        return entry

    def _on_rollout_start(self) -> None:
        if self._last_eval is None or self.num_timesteps - self._last_eval >= self.eval_freq:
            self._last_eval = self.num_timesteps
            self.evaluate_now()

    def _on_step(self) -> bool:
        return True

    def _on_training_end(self) -> None:
        if not self.history or self.history[-1]["timesteps"] != self.model.num_timesteps:
            self.evaluate_now()


def check_budgets(budgets: Sequence[int]) -> list[int]:
    """Env-step budgets as a sorted list of distinct positive ints; a ``ValueError`` naming
    the entry otherwise."""
    out = []
    for b in budgets:
        if isinstance(b, bool) or not isinstance(b, int | np.integer) or b <= 0:
            raise ValueError(f"budget {b!r}: env-step budgets must be positive integers")
        out.append(int(b))
    return sorted(set(out))


class BudgetEvalCallback(BaseCallback):
    """At each env-step budget, the current policy on the benchmark suite, written to the
    run's ``budget_evaluations.json`` (:func:`agents.runs.files.write_budget_evaluations`).

    A budget b is evaluated at the first step count ≥ b that training reaches: steps come
    in chunks of ``n_envs`` (SB3 calls ``_on_step`` once per vector step), so with 64 envs
    the budget 10 000 is evaluated at 10 048, and that count is recorded as ``timesteps``
    beside ``budget``. Budgets crossed by one chunk share one evaluation. The policy is
    the one acting at that step (an on-policy rollout's parameters; deterministic actions,
    observations normalised with the run's live statistics, which are read, not updated).
    The suite is :class:`~agents.evaluation.suite.VectorSuite`: the env as registered,
    seeds ``1 000 000 + k``, scored against the hindsight bound and the paper's rule.

    ``evaluations``: the entries of a resumed run up to its checkpoint (a resumed run writes
    the same file as an uninterrupted one, but for ``eval_wall_time_s``).
    """

    def __init__(self, run_dir: Path, env_id: str, budgets: Sequence[int], n_episodes: int,
                 algo: str = DEFAULT_ALGO, evaluations: list[dict[str, Any]] | None = None,
                 extras: Callable[[], dict[str, Any]] | None = None):
        super().__init__()
        self.extras = extras  # more entries of each evaluation (TrainingHooks.evaluation_entries)
        self.run_dir = Path(run_dir)
        self.env_id = env_id
        self.algo = algo
        self.budgets = check_budgets(budgets)
        self.n_episodes = int(n_episodes)
        self.evaluations: list[dict[str, Any]] = list(evaluations or [])
        done = {e["budget"] for e in self.evaluations}
        self.pending = [b for b in self.budgets if b not in done]
        self.suite: VectorSuite | None = None  # built at the first budget
        self.setup_time_s = 0.0

    def _on_step(self) -> bool:
        if self.pending and self.num_timesteps >= self.pending[0]:
            self.evaluate_now()
        return True

    def evaluate_now(self) -> list[dict[str, Any]]:
        """Evaluate for every pending budget ≤ the current step count; write the file."""
        steps = int(self.model.num_timesteps)
        reached = [b for b in self.pending if b <= steps]
        if not reached:
            return []
        if self.suite is None:
            start = time.perf_counter()
            self.suite = VectorSuite(self.env_id, self.n_episodes)
            self.setup_time_s = time.perf_counter() - start
        start = time.perf_counter()
        agent = TrainedAgent(self.model, self.model.get_vec_normalize_env(), algo=self.algo)
        scores = self.suite.score(agent)
        seconds = time.perf_counter() - start
        extra = self.extras() if self.extras is not None else {}
        entries = [{"budget": b, "timesteps": steps, **scores, **extra,
                    "eval_wall_time_s": seconds} for b in reached]
        self.evaluations.extend(entries)
        self.pending = [b for b in self.pending if b > steps]
        for key in ("gain_over_paper_rule", "normalized_score", "mean_return"):
            if key in scores:
                self.logger.record(f"budget/{key}", scores[key])
        self.write()
        return entries

    def record(self) -> dict[str, Any]:
        suite = self.suite
        refs = None if suite is None else suite.reference_totals()
        return {"env_id": self.env_id, "algo": self.algo, "budgets": self.budgets,
                "suite": {"n_episodes": self.n_episodes,
                          "seeds": [int(s) for s in suite_seeds(self.n_episodes)[[0, -1]]],
                          "rollout": None if suite is None else type(suite.pool).__name__,
                          "top": None if suite is None else suite.top},
                "references": refs, "setup_wall_time_s": self.setup_time_s,
                "evaluations": self.evaluations}

    def write(self) -> None:
        write_budget_evaluations(self.run_dir, self.record())

    def close(self) -> None:
        if self.suite is not None:
            self.suite.close()


class RunProgressBar(ProgressBarCallback):
    """SB3's progress bar over the *whole* run (a resumed run starts where it stopped),
    with the last held-out score as its postfix."""

    def __init__(self, evaluator: HeldOutEvalCallback | None = None, label: str = "PPO"):
        super().__init__()
        self.evaluator = evaluator
        self.label = label

    def _on_training_start(self) -> None:
        import warnings

        from stable_baselines3.common.callbacks import tqdm  # tqdm.rich, as SB3's bar

        with warnings.catch_warnings():  # SB3 silences tqdm.rich's "experimental" too
            warnings.simplefilter("ignore")
            self.pbar = tqdm(total=self.locals["total_timesteps"],
                             initial=self.model.num_timesteps, unit="step", desc=self.label)

    def _on_rollout_start(self) -> None:
        if self.evaluator is not None and self.evaluator.history:
            last = self.evaluator.history[-1]
            score = last.get("normalized_score", last["mean_return"])
            self.pbar.set_postfix(score=f"{score:.3f}", refresh=False)
