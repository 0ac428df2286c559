"""The benchmark suite: any controller on the seeded episodes of a task
(:func:`evaluate_on_suite`, :class:`SuiteResult`), the steady-state regret after the ramp
(:func:`ramp_steps`, :func:`steady_state_regret`), the block scores of the aggregates, and
the suite's scores alone in one vectorised pass (:class:`VectorSuite`, what training
scores at each env-step budget).

The normalised score is computed from suite totals,
``(ΣR_agent − ΣR_untuned) / (ΣR_oracle − ΣR_untuned)``, so an episode where all agents tie
adds nothing to either side instead of dividing by ~0 (:mod:`agents.evaluation.statistics`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np

from agents.controllers.baselines import make_baseline
from agents.environments import SUITE_SEED_BASE, is_slope_env, make_env
from agents.evaluation.rollouts import Agent, EnvPool, Episode, VectorPool, reset_agent
from agents.evaluation.statistics import bootstrap_ci, gain_over_paper_rule, normalized_score


# ---------------------------------------------------------------------------- the suite
@dataclass
class SuiteResult:
    """Per-episode numbers of one agent on the benchmark suite."""

    agent: str
    seeds: np.ndarray
    returns: np.ndarray  # Σ reward (T_D / W) per episode
    mean_regret: np.ndarray  # mean over steps of T_D_opt − T_D, N
    steady_regret: np.ndarray  # the same after the ramp (:func:`steady_state_regret`), N
    ramp_steps: np.ndarray  # per episode, from its start mechanism (-1: not defined)
    costs: np.ndarray  # Σ info["cost"] per episode (NaN where the env reports no cost)
    lengths: np.ndarray
    violation_steps: np.ndarray  # steps with cost > 0
    terminated: np.ndarray  # bool
    termination_reasons: list[str | None]
    episodes: list[Episode] = field(repr=False, default_factory=list)

    @property
    def total_return(self) -> float:
        return float(self.returns.sum())

    @property
    def has_cost(self) -> bool:
        return bool(np.isfinite(self.costs).any())

    def summary(self, seed: int = 0) -> dict[str, Any]:
        steady = self.steady_regret[np.isfinite(self.steady_regret)]
        ramps = self.ramp_steps[self.ramp_steps >= 0]
        return {
            "mean_return": float(self.returns.mean()),
            "return_ci95": list(bootstrap_ci(self.returns, seed=seed)),
            "mean_regret_N": float(self.mean_regret.mean()),
            "regret_ci95_N": list(bootstrap_ci(self.mean_regret, seed=seed)),
            "steady_state_regret_N": float(steady.mean()) if steady.size else float("nan"),
            "steady_state_regret_ci95_N": list(bootstrap_ci(steady, seed=seed)),
            "ramp_steps": int(ramps.max()) if ramps.size else None,
            "mean_cost": float(self.costs.mean()) if self.has_cost else None,
            "cost_ci95": list(bootstrap_ci(self.costs, seed=seed)) if self.has_cost else None,
            "safety_violation_steps": int(self.violation_steps.sum()),
            "episodes_with_violation": int((self.violation_steps > 0).sum()),
            "terminations": int(self.terminated.sum()),
            "mean_length": float(self.lengths.mean()),
        }


def ramp_steps(env: gym.Env, eccentricity: float, hook_height: float) -> int | None:
    """Steps that *any* target in the mechanism's range needs from ``(e, H)`` at full rate.

    ``max(ceil(max(e_hi − e, e − e_lo) / e_rate), ceil(max(H_hi − H, H − H_lo) / H_rate))``,
    from the env's ``eccentricity_range``, ``hook_height_range`` and rate limits; both move at
    once, so the slower axis sets the count (10 on ``SlopeTraction-v0`` from (0, 0), 18 on the
    wide variant). ``None`` for an env without those attributes.
    """
    base = env.unwrapped
    names = ("eccentricity_range", "hook_height_range", "eccentricity_rate", "hook_height_rate")
    if not all(hasattr(base, n) for n in names):
        return None
    steps = 0
    for (lo, hi), rate, x in ((base.eccentricity_range, base.eccentricity_rate, eccentricity),
                              (base.hook_height_range, base.hook_height_rate, hook_height)):
        if rate <= 0:
            raise ValueError(f"{type(base).__name__}: rate limit {rate} never reaches a target")
        far = max(float(hi) - x, x - float(lo), 0.0)
        steps = max(steps, int(np.ceil(far / float(rate) - 1e-9)))  # 1e-9: (1/6)/(1/60) = 10
    return steps


def steady_state_regret(episode: Episode, n_ramp: int | None) -> float:
    """Mean regret of steps ``n_ramp, n_ramp + 1, …`` (1-based), the steps on which every target
    of the mechanism's range can have been reached; NaN if the episode is no longer than the
    ramp or has no regret."""
    regret = episode.info.get("regret")
    if regret is None or n_ramp is None or regret.size < max(n_ramp, 1):
        return float("nan")
    return float(regret[max(n_ramp - 1, 0):].mean())


def suite_seeds(n_episodes: int, base: int = SUITE_SEED_BASE) -> np.ndarray:
    return base + np.arange(n_episodes)


def evaluate_on_suite(
    agent: Agent, name: str, pool: EnvPool, seeds: Sequence[int], keep_episodes: bool = False
) -> SuiteResult:
    """Run ``agent`` on the seeded episodes of the suite (deterministic actions)."""
    reset_agent(agent, int(seeds[0]))
    episodes = pool.run(agent, seeds)
    zeros = np.zeros(0)
    env = pool.envs[0]
    ramps = [ramp_steps(env, ep.start["eccentricity"], ep.start["hook_height"])
             if {"eccentricity", "hook_height"} <= ep.start.keys() else None for ep in episodes]
    return SuiteResult(
        agent=name,
        seeds=np.asarray(seeds),
        returns=np.array([ep.total_reward for ep in episodes]),
        mean_regret=np.array([ep.info["regret"].mean() if "regret" in ep.info and ep.length
                              else np.nan for ep in episodes]),
        steady_regret=np.array([steady_state_regret(ep, n) for ep, n in zip(episodes, ramps,
                                                                            strict=True)]),
        ramp_steps=np.array([-1 if n is None else n for n in ramps]),
        costs=np.array([float(ep.info["cost"].sum()) if "cost" in ep.info else np.nan
                        for ep in episodes]),
        lengths=np.array([ep.length for ep in episodes]),
        violation_steps=np.array([int((ep.info.get("cost", zeros) > 0).sum()) for ep in episodes]),
        terminated=np.array([ep.terminated for ep in episodes]),
        termination_reasons=[ep.termination_reason for ep in episodes],
        episodes=episodes if keep_episodes else [],
    )


def bound_result(bounds: list[Any]) -> SuiteResult:
    """The hindsight bound's lower side as a :class:`SuiteResult` (its returns are what a
    controller that knows each episode in advance gets; the scores' top)."""
    n = len(bounds)
    nan = np.full(n, np.nan)
    return SuiteResult(agent="hindsight_bound", seeds=np.array([b.seed for b in bounds]),
                       returns=np.array([b.lower for b in bounds]), mean_regret=nan,
                       steady_regret=nan, ramp_steps=np.full(n, -1),
                       costs=np.array([b.lower_cost for b in bounds]),
                       lengths=np.array([len(b.actions) for b in bounds]),
                       violation_steps=nan, terminated=np.zeros(n, dtype=bool),
                       termination_reasons=[None] * n)


def bound_returns(env_id: str, seeds: Sequence[int],
                  env_kwargs: dict[str, Any] | None = None) -> np.ndarray | None:
    """The hindsight bound's replayed lower value of each suite episode
    (``slope_env.hindsight.suite_bound``, cached; docs/bound.md), or None for an env the
    bound does not cover."""
    from slope_env.hindsight import BoundError, suite_bound

    try:
        return np.array([b.lower for b in suite_bound(env_id, [int(s) for s in seeds],
                                                      env_kwargs)])
    except BoundError:
        return None


class VectorSuite:
    """The benchmark suite of a task, scored in one vectorised pass per agent.

    The env as registered on seeds ``SUITE_SEED_BASE + k`` (:func:`suite_seeds`), rolled out
    in the native vector env (:class:`~agents.evaluation.rollouts.VectorPool`; an env
    without one: :class:`~agents.evaluation.rollouts.EnvPool`). :meth:`score` gives an
    agent's per-episode returns and costs and, from suite totals, the benchmark's scores:
    the normalised score ``(ΣR − ΣR_untuned) / (ΣR_top − ΣR_untuned)`` and the gain over the
    paper's rule ``(ΣR − ΣR_paper) / (ΣR_top − ΣR_paper)``, with the hindsight bound's lower
    values as the top (the greedy oracle's returns where the bound does not cover the env)
    and ``paper_rule`` and ``untuned`` rolled out the same way, once. A task that is not a
    SlopeTraction env has no references: its returns only.
    """

    def __init__(self, env_id: str, n_episodes: int, env_kwargs: dict[str, Any] | None = None):
        self.env_id = env_id
        self.seeds = suite_seeds(int(n_episodes))
        self.env_kwargs = dict(env_kwargs or {})
        self.slope = is_slope_env(env_id)
        self.pool: VectorPool | EnvPool = (VectorPool(env_id, len(self.seeds), self.env_kwargs)
                                           if self.slope else EnvPool(env_id, len(self.seeds),
                                                                      self.env_kwargs))
        self.references: dict[str, np.ndarray] | None = None
        self.top: str | None = None
        if self.slope:
            env = make_env(env_id, self.env_kwargs)
            try:
                refs = {name: self.rollout(make_baseline(name, env))[0]
                        for name in ("paper_rule", "untuned")}
                top = bound_returns(env_id, self.seeds, self.env_kwargs)
                self.top = "hindsight_bound"
                if top is None:  # the oracle reads each episode's env: single envs
                    self.top = "greedy_oracle"
                    pool = EnvPool(env_id, min(25, len(self.seeds)), self.env_kwargs)
                    top = np.array([ep.total_reward for ep in pool.run(
                        make_baseline("greedy_oracle", pool.envs[0]), self.seeds)])
                    pool.close()
            finally:
                env.close()
            self.references = {"top": top, **refs}

    def close(self) -> None:
        self.pool.close()

    def rollout(self, agent: Agent) -> tuple[np.ndarray, np.ndarray]:
        """Per-episode returns and costs (NaN where the env reports no cost)."""
        reset_agent(agent, int(self.seeds[0]))
        if isinstance(self.pool, VectorPool):
            return self.pool.run(agent, self.seeds)
        episodes = self.pool.run(agent, self.seeds)
        return (np.array([ep.total_reward for ep in episodes]),
                np.array([float(ep.info["cost"].sum()) if "cost" in ep.info else np.nan
                          for ep in episodes]))

    def reference_totals(self) -> dict[str, float] | None:
        """Suite totals of the references (``top``, ``paper_rule``, ``untuned``)."""
        if self.references is None:
            return None
        return {k: float(v.sum()) for k, v in self.references.items()}

    def score(self, agent: Agent) -> dict[str, Any]:
        """``returns``, ``costs`` (lists per episode), ``mean_return`` and, with references,
        ``normalized_score`` and ``gain_over_paper_rule``."""
        returns, costs = self.rollout(agent)
        out: dict[str, Any] = {"mean_return": float(returns.mean())}
        if self.references is not None:
            total = float(returns.sum())
            refs = self.reference_totals()
            out["normalized_score"] = normalized_score(total, refs["top"], refs["untuned"])
            out["gain_over_paper_rule"] = gain_over_paper_rule(total, refs["top"],
                                                               refs["paper_rule"])
        out["returns"] = returns.tolist()
        out["costs"] = [None if not np.isfinite(c) else float(c) for c in costs]
        return out


def block_scores(
    result: SuiteResult, oracle: SuiteResult, untuned: SuiteResult, n_blocks: int
) -> np.ndarray:
    """Normalised score of each of ``n_blocks`` fixed blocks of suite episodes (the 'tasks')."""
    blocks = np.array_split(np.arange(result.returns.size), n_blocks)
    return np.array([
        normalized_score(result.returns[b].sum(), oracle.returns[b].sum(),
                         untuned.returns[b].sum())
        for b in blocks
    ])
