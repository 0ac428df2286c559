"""Score your own controller: any object with SB3's ``predict``, or a plain function.

The benchmark (:func:`agents.run_benchmark`, ``evaluate.py``) scores anything that has
``predict(observation, state=None, episode_start=None, deterministic=True) -> (actions,
state)`` on a batch of observations, as stable-baselines3 models do. A controller written
as a plain function of the observations is wrapped by :class:`FunctionAgent`::

    import numpy as np
    from agents.evaluation.report import Benchmark, run_benchmark
    from agents.controllers.custom import FunctionAgent
    from agents.evaluation.report import markdown_table

    def hold_paper_design(obs):            # obs: (n, 4) float32, one row per episode
        e, h = obs[:, 2], obs[:, 3]        # the mechanism's own positions
        return np.stack([(1 / 6 - e) / (1 / 60), (35.0 - h) / 3.5], axis=1)

    out = run_benchmark(Benchmark("SlopeTraction-v0", n_episodes=100),
                        {"mine": FunctionAgent(hold_paper_design)})
    print(markdown_table(out["report"]))

Actions are clipped to the action space's [-1, 1], as the env itself would do.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

__all__ = ["FunctionAgent"]


class FunctionAgent:
    """Wrap ``policy(observations) -> actions`` (batched, numpy) as a benchmark agent.

    Parameters
    ----------
    policy : callable
        Maps observations of shape ``(n, obs_dim)`` to actions of shape ``(n, act_dim)``.
        It is called with float32 observations, exactly as the env returns them.
    name : str
        The label the agent gets in tables and figures.
    """

    def __init__(self, policy: Callable[[np.ndarray], Any], name: str = "custom") -> None:
        if not callable(policy):
            raise TypeError(f"FunctionAgent needs a callable policy, got {type(policy).__name__}")
        self.policy = policy
        self.name = name
        self.algo = name

    def predict(self, observation: np.ndarray, state: Any = None, episode_start: Any = None,
                deterministic: bool = True) -> tuple[np.ndarray, None]:
        obs = np.asarray(observation, dtype=np.float32)
        single = obs.ndim == 1
        batch = np.atleast_2d(obs)
        actions = np.asarray(self.policy(batch), dtype=np.float64)
        if actions.ndim == 1 and batch.shape[0] == 1:
            actions = actions[None, :]
        if actions.shape[0] != batch.shape[0] or not np.all(np.isfinite(actions)):
            raise ValueError(f"{self.name}: the policy returned actions of shape "
                             f"{actions.shape} (finite values needed, one row per observation "
                             f"of the batch {batch.shape})")
        actions = np.clip(actions, -1.0, 1.0).astype(np.float32)
        return (actions[0] if single else actions), None
