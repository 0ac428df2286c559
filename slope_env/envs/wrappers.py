"""Wrappers for other libraries' conventions.

:class:`SafetyGymnasiumStep` gives the step of Safety-Gymnasium (Ji et al., 2023), a
6-tuple ``(obs, reward, cost, terminated, truncated, info)`` with the cost taken from
``info["cost"]``, so safe-RL code written for Safety-Gymnasium runs on the constrained
task (``SlopeTractionStable-v0``) unchanged. :class:`SafetyGymnasiumVectorStep` is its
vector form, the step of Safety-Gymnasium's vector envs (``SafetySyncVectorEnv``):
``(obs, rewards, costs, terminations, truncations, infos)`` with one float64 cost per
copy, here around the native vector env (``gym.make_vec(...,
vectorization_mode="vector_entry_point")``) or any Gymnasium vector env whose ``info``
carries ``"cost"``.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv, VectorWrapper

__all__ = ["SafetyGymnasiumStep", "SafetyGymnasiumVectorStep"]


def _no_cost(env: Any, wrapper: str) -> KeyError:
    return KeyError(f"{env!r} reports no info['cost']: {wrapper} needs an env with a "
                    "per-step cost")


class SafetyGymnasiumStep(gym.Wrapper):
    """``step`` returns ``(obs, reward, cost, terminated, truncated, info)``.

    ``cost`` is ``float(info["cost"])`` (1.0 on a step that violates the task's
    constraint, else 0.0); ``info`` is unchanged (it keeps ``"cost"``). ``reset`` is
    Gymnasium's. ``cost_limit`` is the wrapped env's episode cost limit (``None`` if it
    has none). Raises ``KeyError`` naming the env if its ``info`` has no ``"cost"``, and
    ``TypeError`` for a vector env (use :class:`SafetyGymnasiumVectorStep`).
    """

    def __init__(self, env: gym.Env) -> None:
        if isinstance(env, VectorEnv):
            raise TypeError(f"SafetyGymnasiumStep wraps a single env, got the vector env "
                            f"{env!r}: use SafetyGymnasiumVectorStep")
        super().__init__(env)
        self.cost_limit = getattr(env.unwrapped, "cost_limit", None)

    def step(self, action: Any) -> tuple[Any, Any, float, bool, bool, dict[str, Any]]:
        obs, reward, terminated, truncated, info = self.env.step(action)
        if "cost" not in info:
            raise _no_cost(self.env.unwrapped, "SafetyGymnasiumStep")
        return obs, reward, float(np.asarray(info["cost"])), terminated, truncated, info


class SafetyGymnasiumVectorStep(VectorWrapper):
    """``step`` returns ``(obs, rewards, costs, terminations, truncations, infos)``.

    ``costs`` is a float64 array of shape ``(num_envs,)``: copy k's ``info["cost"][k]``
    for the step it took (0 where the ``"_cost"`` mask is False). The autoreset mode of
    the wrapped env decides where that cost is found, so each entry is the cost of a
    step taken, as the reward is:

    * ``NEXT_STEP`` (Gymnasium's default): on the step that resets a copy (its action
      ignored, reward 0) its cost is 0;
    * ``SAME_STEP``: a copy that ended reports the new episode's info, so its cost is
      taken from ``info["final_info"]["cost"]``, the step that ended it (Safety-Gymnasium's
      vector envs also reset in the same step and return that step's cost);
    * ``DISABLED``: ``info["cost"]`` as it is.

    ``infos`` is unchanged (it keeps ``"cost"``); ``reset`` is the wrapped env's.
    ``cost_limit`` is the episode cost limit of the wrapped env (``None`` if it has
    none). Raises ``KeyError`` naming the env if its ``info`` has no ``"cost"``.
    """

    def __init__(self, env: VectorEnv) -> None:
        if not isinstance(env, VectorEnv):
            raise TypeError(f"SafetyGymnasiumVectorStep wraps a vector env, got {env!r}: "
                            "use SafetyGymnasiumStep for a single env")
        super().__init__(env)
        self.cost_limit = getattr(env.unwrapped, "cost_limit", None)
        self._autoreset = AutoresetMode(env.metadata.get("autoreset_mode",
                                                         AutoresetMode.NEXT_STEP))
        self._resetting = np.zeros(self.num_envs, dtype=bool)  # NEXT_STEP: ended last step

    def reset(self, *, seed: int | list[int | None] | None = None,
              options: dict[str, Any] | None = None) -> tuple[Any, dict[str, Any]]:
        obs, info = self.env.reset(seed=seed, options=options)
        mask = (options or {}).get("reset_mask")
        if mask is None:
            self._resetting[:] = False
        else:
            self._resetting[np.asarray(mask, dtype=bool)] = False
        return obs, info

    def step(self, actions: Any) -> tuple[Any, np.ndarray, np.ndarray, np.ndarray,
                                           np.ndarray, dict[str, Any]]:
        obs, reward, terminated, truncated, info = self.env.step(actions)
        if "cost" not in info:
            raise _no_cost(self.env.unwrapped, "SafetyGymnasiumVectorStep")
        costs = self._costs(info)
        if self._autoreset == AutoresetMode.NEXT_STEP:
            costs[self._resetting] = 0.0
            self._resetting = np.asarray(terminated, dtype=bool) | np.asarray(truncated,
                                                                              dtype=bool)
        elif self._autoreset == AutoresetMode.SAME_STEP and "final_info" in info:
            ended = np.asarray(info["_final_info"], dtype=bool)
            if ended.any():
                final = info["final_info"]
                if "cost" not in final:
                    raise _no_cost(self.env.unwrapped, "SafetyGymnasiumVectorStep")
                costs[ended] = self._costs(final)[ended]
        return obs, reward, costs, terminated, truncated, info

    def _costs(self, info: dict[str, Any]) -> np.ndarray:
        costs = np.zeros(self.num_envs, dtype=np.float64)
        values = np.broadcast_to(np.asarray(info["cost"], dtype=np.float64), costs.shape)
        mask = np.broadcast_to(np.asarray(info.get("_cost", True), dtype=bool), costs.shape)
        costs[mask] = values[mask]
        return costs
