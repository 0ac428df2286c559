"""Rollouts: any controller (an :class:`Agent`) run on seeded episodes of single envs
stepped in lock-step (:class:`EnvPool`), each recorded as an :class:`Episode`; or, for the
returns and costs alone, in one native vector env (:class:`VectorPool`)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

import gymnasium as gym
import numpy as np

from agents.environments import is_slope_env, make_env, register_envs

#: per-step ``info`` entries recorded by :func:`run_episodes` (those the env provides)
INFO_KEYS = (
    "tractive_effort", "T_D_opt", "regret", "e_opt", "H_opt", "cost", "slope", "slip_ratio",
    "eccentricity", "hook_height", "front_load", "rear_load", "mechanism_energy",
    "drawbar_work",
)


#: reset ``info`` entries kept as :attr:`Episode.start`
START_KEYS = ("eccentricity", "hook_height")


class Agent(Protocol):
    """SB3's ``predict``. An agent that also has ``bind_envs(envs)`` (the oracle, which
    reads each episode's own table) is handed the envs of the rows before each call."""

    def predict(
        self, observation: np.ndarray, state: Any = None, episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]: ...


# ---------------------------------------------------------------------------- rollouts
@dataclass
class Episode:
    """One episode: the observation each action was chosen from, and what followed."""

    seed: int | None
    observations: np.ndarray  # (T, obs_dim), raw env observations
    actions: np.ndarray  # (T, act_dim)
    rewards: np.ndarray  # (T,)
    info: dict[str, np.ndarray]  # (T,) per key of INFO_KEYS present in the env's info
    terminated: bool
    truncated: bool
    termination_reason: str | None = None
    #: the mechanism at reset (``eccentricity``, ``hook_height`` of the reset info, if given)
    start: dict[str, float] = field(default_factory=dict)

    @property
    def total_reward(self) -> float:
        return float(self.rewards.sum())

    @property
    def length(self) -> int:
        return int(self.rewards.shape[0])


class EnvPool:
    """Single envs stepped in lock-step, so that one batched ``predict`` serves them all."""

    def __init__(self, env_id: str, size: int, env_kwargs: dict[str, Any] | None = None):
        self.env_id = env_id
        self.env_kwargs = dict(env_kwargs or {})
        self.envs: list[gym.Env] = [make_env(env_id, self.env_kwargs) for _ in range(size)]

    @property
    def size(self) -> int:
        return len(self.envs)

    def close(self) -> None:
        for env in self.envs:
            env.close()

    def run(
        self,
        agent: Agent,
        seeds: Sequence[int],
        options: Sequence[dict[str, Any] | None] | None = None,
        max_steps: int | None = None,
        deterministic: bool = True,
    ) -> list[Episode]:
        """Run one episode per seed (``options[k]`` passed to ``reset``), up to ``max_steps``."""
        seeds = [int(s) for s in seeds]
        options = list(options) if options is not None else [None] * len(seeds)
        if len(options) != len(seeds):
            raise ValueError("options must have one entry per seed")
        episodes: list[Episode] = []
        for start in range(0, len(seeds), self.size):
            chunk = range(start, min(start + self.size, len(seeds)))
            episodes.extend(
                self._run_chunk(agent, [seeds[k] for k in chunk], [options[k] for k in chunk],
                                max_steps, deterministic)
            )
        return episodes

    def _run_chunk(self, agent, seeds, options, max_steps, deterministic) -> list[Episode]:
        n = len(seeds)
        envs = self.envs[:n]
        resets = [env.reset(seed=s, options=o) for env, s, o in zip(envs, seeds, options,
                                                                    strict=True)]
        obs = np.stack([r[0] for r in resets])
        starts = [{k: float(r[1][k]) for k in START_KEYS if k in r[1]} for r in resets]
        logs: list[dict[str, list]] = [
            {"obs": [], "act": [], "rew": [], "info": {}} for _ in range(n)
        ]
        done = np.zeros(n, dtype=bool)
        ends: list[tuple[bool, bool, str | None]] = [(False, False, None)] * n
        # A recurrent policy (sb3-contrib's RecurrentPPO) carries its state per row: a tuple
        # (h, c), each (n_layers, n_rows, hidden); every row starts an episode at step 0.
        state: tuple[np.ndarray, ...] | None = None
        episode_starts = np.ones(n, dtype=bool)
        step = 0
        while not done.all() and (max_steps is None or step < max_steps):
            active = np.flatnonzero(~done)
            if hasattr(agent, "bind_envs"):
                agent.bind_envs([envs[k] for k in active])
            actions, new_state = agent.predict(
                obs[active], state=None if state is None else tuple(s[:, active] for s in state),
                episode_start=episode_starts[active], deterministic=deterministic)
            state = _store_state(state, new_state, active, n)
            episode_starts[active] = False
            actions = np.asarray(actions).reshape(len(active), -1)
            for j, k in enumerate(active):
                new_obs, reward, terminated, truncated, info = envs[k].step(actions[j])
                log = logs[k]
                log["obs"].append(obs[k].copy())
                log["act"].append(actions[j].copy())
                log["rew"].append(float(reward))
                for key in INFO_KEYS:
                    if key in info:
                        log["info"].setdefault(key, []).append(float(info[key]))
                obs[k] = new_obs
                if terminated or truncated:
                    done[k] = True
                    ends[k] = (bool(terminated), bool(truncated), info.get("termination_reason"))
            step += 1
        return [
            Episode(
                seed=seeds[k],
                observations=np.asarray(logs[k]["obs"], dtype=np.float64),
                actions=np.asarray(logs[k]["act"], dtype=np.float64),
                rewards=np.asarray(logs[k]["rew"], dtype=np.float64),
                info={key: np.asarray(v) for key, v in logs[k]["info"].items()},
                terminated=ends[k][0],
                truncated=ends[k][1],
                termination_reason=ends[k][2],
                start=starts[k],
            )
            for k in range(n)
        ]


class VectorPool:
    """Seeded episodes of a ``slope_env`` id in its native vector env, one copy per episode:
    one batched ``predict`` and one batched numpy step per control period, and only each
    episode's return and cost kept (no per-step ``info`` dicts, no :class:`Episode`).

    Copy k reset with seed s draws what a single env reset with s draws, so the episodes
    are :class:`EnvPool`'s; the vector env interpolates the table in float32, so returns
    agree with :class:`EnvPool`'s to ~1e-6 per 200-step episode (docs/benchmark.md). An
    agent that reads each row's env (``bind_envs``, the greedy oracle) needs
    :class:`EnvPool`.
    """

    def __init__(self, env_id: str, size: int, env_kwargs: dict[str, Any] | None = None):
        from gymnasium.vector import AutoresetMode

        if not is_slope_env(env_id):
            raise TypeError(f"{env_id} has no native vector env; use EnvPool")
        register_envs()
        self.env_id = env_id
        self.env_kwargs = dict(env_kwargs or {})
        self.venv = gym.make_vec(env_id, num_envs=int(size),
                                 vectorization_mode="vector_entry_point",
                                 autoreset_mode=AutoresetMode.DISABLED, **self.env_kwargs)

    @property
    def size(self) -> int:
        return int(self.venv.num_envs)

    def close(self) -> None:
        self.venv.close()

    def run(self, agent: Agent, seeds: Sequence[int], deterministic: bool = True
            ) -> tuple[np.ndarray, np.ndarray]:
        """Σ reward and Σ ``info["cost"]`` (NaN where the env reports none) of one episode
        per seed, ``size`` episodes at a time."""
        seeds = [int(s) for s in seeds]
        returns, costs = np.zeros(len(seeds)), np.zeros(len(seeds))
        for start in range(0, len(seeds), self.size):
            chunk = seeds[start:start + self.size]
            r, c = self._run_chunk(agent, chunk, deterministic)
            returns[start:start + len(chunk)] = r
            costs[start:start + len(chunk)] = c
        return returns, costs

    def _run_chunk(self, agent: Agent, seeds: list[int], deterministic: bool
                   ) -> tuple[np.ndarray, np.ndarray]:
        n = len(seeds)
        # a short last chunk: the spare copies replay the chunk's first seed, unscored
        obs, _ = self.venv.reset(seed=seeds + [seeds[0]] * (self.size - n))
        done = np.zeros(self.size, dtype=bool)
        returns, costs = np.zeros(self.size), np.zeros(self.size)
        has_cost = False
        state: Any = None
        episode_starts = np.ones(self.size, dtype=bool)
        while not done[:n].all():
            actions, state = agent.predict(obs, state=state, episode_start=episode_starts,
                                           deterministic=deterministic)
            episode_starts = np.zeros(self.size, dtype=bool)
            actions = np.asarray(actions, dtype=np.float32).reshape(self.size, -1)
            obs, reward, terminated, truncated, info = self.venv.step(actions)
            live = ~done
            returns[live] += np.asarray(reward, dtype=np.float64)[live]
            if "cost" in info:
                has_cost = True
                costs[live] += np.asarray(info["cost"], dtype=np.float64)[live]
            done |= np.asarray(terminated) | np.asarray(truncated)
        return returns[:n], (costs[:n] if has_cost else np.full(n, np.nan))


def _store_state(state: tuple[np.ndarray, ...] | None, new_state: Any, rows: np.ndarray,
                 n: int) -> tuple[np.ndarray, ...] | None:
    """Write a recurrent policy's returned state (a tuple of ``(layers, len(rows), ...)``
    arrays) into ``rows`` of the pool's ``(layers, n, ...)`` state; ``None`` (a feed-forward
    policy or a baseline) leaves the pool stateless."""
    if new_state is None:
        return state
    parts = tuple(np.asarray(s) for s in new_state)
    if any(p.ndim < 2 or p.shape[1] != len(rows) for p in parts):
        raise ValueError("a recurrent state must be a tuple of (layers, rows, ...) arrays, got "
                         f"shapes {[p.shape for p in parts]} for {len(rows)} rows")
    if state is None:
        state = tuple(np.zeros((p.shape[0], n, *p.shape[2:]), dtype=p.dtype) for p in parts)
    for full, part in zip(state, parts, strict=True):
        full[:, rows] = part
    return state


def reset_agent(agent: Agent, seed: int) -> None:
    """Seed an agent that draws (``agent.seed``) before it runs on a set of episodes."""
    if hasattr(agent, "seed") and callable(agent.seed):
        agent.seed(seed)  # RandomAgent: same actions on every evaluation
