"""The training callbacks besides checkpoints: the held-out evaluation
(:class:`HeldOutEvalCallback`, the learning curve's points) and the progress bar."""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback, ProgressBarCallback

from agents.config.algorithms import DEFAULT_ALGO
from agents.controllers.baselines import make_baseline
from agents.environments import HELDOUT_SEED_BASE
from agents.evaluation.rollouts import EnvPool
from agents.evaluation.statistics import normalized_score
from agents.evaluation.suite import suite_seeds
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
