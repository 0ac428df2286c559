"""The part of an episode no controller can change: the terrain slope and the slip path.

In every SlopeTraction task the vehicle advances R_r ω_r (1 − i) per control period over
a terrain drawn at reset, and the slip ratio follows its own seeded process: neither
depends on the mechanism (e, H). So an episode's exogenous trajectory — the slope and the
slip of each control period, the soil and the starting mechanism — is fixed by its seed,
and the return of any controller is a function of its (e, H) path alone. This module
records that trajectory by running the env itself (the mechanism held still), so the
bound is computed on exactly the episodes a controller is scored on.
"""

from __future__ import annotations

import multiprocessing
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np


class BoundError(RuntimeError):
    """The hindsight bound cannot be computed or certified for this env or episode."""


def refuse_while_a_worker_starts() -> None:
    """Raise :class:`BoundError` where this process is a spawned worker still importing its
    parent's main script: a script that asks for a bound at its top level, without
    ``if __name__ == "__main__":``, would ask again in each worker the bound starts (and
    wait for ever on the parent's lock file) instead of failing."""
    if getattr(multiprocessing.current_process(), "_inheriting", False):
        raise BoundError("a hindsight bound was asked for while a worker process was "
                         "starting: the bound runs in spawned processes, so the script that "
                         "asks for it must do so under `if __name__ == \"__main__\":`")


@dataclass(frozen=True)
class Trajectory:
    """One episode's exogenous trajectory (units as the env's ``info``).

    ``slope[t]`` [rad] and ``slip_ratio[t]`` [-] are the state of control period t (what
    the reward of the t-th action is computed at); ``soil`` the soil-pool member (0
    without a pool); ``start`` the mechanism (e [-], H [cm]) after reset.
    """

    seed: int
    slope: np.ndarray
    slip_ratio: np.ndarray
    soil: int
    start: tuple[float, float]

    @property
    def n_steps(self) -> int:
        return int(self.slope.shape[0])


def make_episode_env(env_id: str, env_kwargs: dict[str, Any] | None = None) -> gym.Env:
    """The env a suite episode runs in: ``gymnasium.make(env_id, **env_kwargs)``."""
    import slope_env  # noqa: F401 - registers the ids

    return gym.make(env_id, **(env_kwargs or {}))


def record_trajectories(env: gym.Env, seeds: Sequence[int]) -> list[Trajectory]:
    """The exogenous trajectory of the episode of each seed, run to its time limit with
    the mechanism held still (zero actions). Raises :class:`BoundError` if the env has no
    time limit or an episode ends before it (the trajectory past that step would be
    unobserved)."""
    horizon = getattr(env.spec, "max_episode_steps", None)
    if horizon is None:
        raise BoundError(f"{env.spec.id if env.spec else env}: the hindsight bound needs an "
                         "episode time limit (max_episode_steps)")
    hold = np.zeros(2)
    out = []
    for seed in seeds:
        _, info = env.reset(seed=int(seed))
        start = (float(info["eccentricity"]), float(info["hook_height"]))
        slope, slip = np.empty(horizon), np.empty(horizon)
        soil = int(info.get("soil_index", 0))
        for t in range(horizon):
            _, _, terminated, truncated, info = env.step(hold)
            slope[t], slip[t] = info["slope"], info["slip_ratio"]
            if terminated or (truncated and t + 1 < horizon):
                raise BoundError(f"seed {seed}: the episode ended at step {t + 1} of "
                                 f"{horizon} with the mechanism held at {start} "
                                 f"({info.get('termination_reason', '')!r}); the rest of its "
                                 "exogenous trajectory is not observed")
        out.append(Trajectory(int(seed), slope, slip, soil, start))
    return out
