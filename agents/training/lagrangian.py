"""PPO-Lagrangian on stable-baselines3: a penalised-reward wrapper and a dual-ascent callback.

The constrained task reports a per-step cost in ``info["cost"]`` (Safety-
Gymnasium's convention) and a limit on the expected cost per episode, ``cost_limit``.
PPO-Lagrangian solves ``max_π J_r(π)  s.t.  J_c(π) <= cost_limit`` through its
Lagrangian ``J_r − λ (J_c − cost_limit)``: the policy maximises the penalised reward
``r − λ c`` for the current λ, and λ >= 0 follows the constraint violation by (projected)
dual ascent, or by the PID update of Stooke, Achiam & Abbeel (2020), "Responsive Safety in
Reinforcement Learning by PID Lagrangian Methods" (ICML), :doi:`10.48550/arXiv.2007.03964`:

* :class:`LagrangianRewardWrapper` — a :class:`~stable_baselines3.common.vec_env.VecEnvWrapper`
  replacing each step's reward by ``r − λ c`` (optionally divided by ``1 + λ``, which keeps
  the reward scale bounded as λ grows), recording each finished episode's cost;
* :class:`LagrangeMultiplierCallback` — a :class:`~stable_baselines3.common.callbacks.BaseCallback`
  that after every rollout sets λ from the mean cost of the episodes finished in it, and
  logs ``lagrangian/lambda``, ``lagrangian/episode_cost`` and ``lagrangian/cost_limit``;
* :func:`pid_lagrangian_update` — the update rule itself (plain dual ascent is
  ``kp = kd = 0``, ``ki`` = the dual learning rate);
* :func:`load_lagrangian_hyperparams` — ``agents/config/zoo/ppo_lagrangian.yml`` (RL-Zoo
  format; the Lagrangian settings sit in one ``lagrangian: "dict(...)"`` key per env id);
* :class:`LagrangianHooks` — ``ppo_lagrangian``'s training hooks (the registry names them):
  the wrapper, the callback, λ's state in each checkpoint, its settings in ``config.yml``.

Why not a safe-RL library: OmniSafe 0.5.0 (the last release, May 2024) requires
``safety-gymnasium>=0.2`` and ``pandas==2.0.3``; safety-gymnasium 1.0.0 pins
``gymnasium==0.28.1``, ``mujoco==2.3.3`` and ``pygame==2.1.0``. This project runs
gymnasium 1.4 and numpy 2.4 (pandas 2.0.3 is built against numpy 1), so neither installs
beside it; SB3 is already the project's learner, and a Lagrangian on it is ~100 lines.

Order of wrappers: ``env → VecEnv (with "cost" in its info) → LagrangianRewardWrapper →
VecNormalize`` (the penalty is applied in raw reward units; normalisation, if any, sees
the penalised reward); :func:`make_lagrangian_training_env` builds it, as ``train.py --algo
ppo_lagrangian`` does (docs/constrained.md, "PPO-Lagrangian on SlopeTractionStable-v0").

>>> wrapper = LagrangianRewardWrapper(venv)                                 # doctest: +SKIP
>>> callback = LagrangeMultiplierCallback(wrapper, cost_limit=2.0, ki=1e-3)  # doctest: +SKIP
>>> PPO("MlpPolicy", VecNormalize(wrapper)).learn(6e5, callback=callback)   # doctest: +SKIP
"""

from __future__ import annotations

import dataclasses
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper

from agents.config.algorithms import algorithm
from agents.config.expressions import HyperparamsError
from agents.config.hyperparams import Hyperparams, parse_hyperparams
from agents.config.lagrangian_settings import LagrangianConfig, split_lagrangian_hyperparams
from agents.environments import make_training_env, register_envs
from agents.training.hooks import TrainingHooks

LAGRANGIAN_STATE_FORMAT = "slope_env.lagrangian_state/1"
DEFAULT_LAGRANGIAN_HYPERPARAMS_FILE = algorithm("ppo_lagrangian").hyperparams_file


class LagrangianRewardWrapper(VecEnvWrapper):
    """Replace each step's reward r by ``r − λ c`` (c = ``info[cost_key]``), or by
    ``(r − λ c) / (1 + λ)`` with ``normalize_by_lambda``.

    Each step's ``info`` gains ``"reward_unpenalized"`` (r); an episode's end gains
    ``"episode_cost"`` (its summed cost), which is also kept until
    :meth:`pop_episode_costs` reads it. A step whose ``info`` lacks the cost raises
    ``KeyError`` (an env adapter that filters ``info`` keys must keep it).
    """

    def __init__(self, venv: VecEnv, lagrange_multiplier: float = 0.0,
                 cost_key: str = "cost", normalize_by_lambda: bool = False) -> None:
        super().__init__(venv)
        if not (np.isfinite(lagrange_multiplier) and lagrange_multiplier >= 0):
            raise ValueError(f"lagrange_multiplier={lagrange_multiplier!r}: must be >= 0")
        self.lagrange_multiplier = float(lagrange_multiplier)
        self.cost_key = cost_key
        self.normalize_by_lambda = bool(normalize_by_lambda)
        self._running_cost = np.zeros(self.num_envs)
        self._finished: list[float] = []

    def reset(self):
        self._running_cost[:] = 0.0
        return self.venv.reset()

    def step_wait(self):
        obs, rewards, dones, infos = self.venv.step_wait()
        try:
            costs = np.array([float(info[self.cost_key]) for info in infos])
        except KeyError as exc:
            raise KeyError(f"info has no {self.cost_key!r}: the env must report a per-step "
                           "cost (keep it in the adapter's info_keys)") from exc
        lam = self.lagrange_multiplier
        penalised = rewards - lam * costs
        if self.normalize_by_lambda:
            penalised = penalised / (1.0 + lam)
        self._running_cost += costs
        for i, info in enumerate(infos):
            info["reward_unpenalized"] = float(rewards[i])
            if dones[i]:
                info["episode_cost"] = float(self._running_cost[i])
                self._finished.append(float(self._running_cost[i]))
                self._running_cost[i] = 0.0
        return obs, penalised.astype(np.asarray(rewards).dtype, copy=False), dones, infos

    def pop_episode_costs(self) -> list[float]:
        """The costs of the episodes finished since the last call (and forget them)."""
        out, self._finished = self._finished, []
        return out


def find_lagrangian_wrapper(venv: VecEnv) -> LagrangianRewardWrapper:
    """The :class:`LagrangianRewardWrapper` inside a chain of VecEnv wrappers."""
    v: Any = venv
    while v is not None:
        if isinstance(v, LagrangianRewardWrapper):
            return v
        v = getattr(v, "venv", None)
    raise ValueError("no LagrangianRewardWrapper in this VecEnv chain: wrap the env with it "
                     "before VecNormalize")


@dataclass
class PIDState:
    """Integral and last cost of the PID Lagrangian."""

    integral: float = 0.0
    previous_cost: float | None = None


def pid_lagrangian_update(state: PIDState, episode_cost: float, config: LagrangianConfig
                          ) -> float:
    """λ after one update from the mean episode cost J_c (Stooke et al. 2020, Alg. 2).

    ``e = J_c − cost_limit``; ``I ← max(0, I + ki e)``; ``D = max(0, J_c − J_c,prev)``;
    ``λ = clip(kp e + I + kd D, 0, lambda_max)``. With kp = kd = 0 this is projected dual
    ascent, λ ← max(0, λ + ki (J_c − cost_limit)). ``state`` is updated in place.
    """
    error = float(episode_cost) - config.cost_limit
    state.integral = max(0.0, state.integral + config.ki * error)
    prev = episode_cost if state.previous_cost is None else state.previous_cost
    derivative = max(0.0, float(episode_cost) - prev)
    state.previous_cost = float(episode_cost)
    lam = config.kp * error + state.integral + config.kd * derivative
    return float(min(max(lam, 0.0), config.lambda_max))


class LagrangeMultiplierCallback(BaseCallback):
    """Update λ of a :class:`LagrangianRewardWrapper` after every rollout.

    The update uses the mean cost of the episodes that finished during the rollout; a
    rollout in which none finished leaves λ unchanged. Logged each rollout (to the
    model's logger, e.g. TensorBoard): ``lagrangian/lambda``, ``lagrangian/episode_cost``
    (NaN if no episode finished), ``lagrangian/cost_limit``. ``history`` keeps
    ``(num_timesteps, λ, mean episode cost)`` of every update.
    """

    def __init__(self, wrapper: LagrangianRewardWrapper | None = None,
                 config: LagrangianConfig | None = None, verbose: int = 0,
                 **config_kwargs: Any) -> None:
        super().__init__(verbose)
        if config is not None and config_kwargs:
            raise TypeError("pass either config or its keywords, not both")
        self.config = config if config is not None else LagrangianConfig(**config_kwargs)
        self.wrapper = wrapper
        self.pid = PIDState(integral=self.config.lambda_init)
        self.history: list[tuple[int, float, float]] = []
        #: λ to put into the wrapper when learning starts (lambda_init, or a checkpoint's)
        self.lagrange_multiplier = min(self.config.lambda_init, self.config.lambda_max)

    # -- checkpointing: plain data (JSON), so that a resumed run continues λ exactly
    def state_dict(self) -> dict[str, Any]:
        """λ, the PID state and the update history as JSON values (NaN costs as None)."""
        lam = (self.wrapper.lagrange_multiplier if self.wrapper is not None
               else self.lagrange_multiplier)
        return {
            "format": LAGRANGIAN_STATE_FORMAT,
            "lagrange_multiplier": float(lam),
            "pid": {"integral": float(self.pid.integral),
                    "previous_cost": (None if self.pid.previous_cost is None
                                      else float(self.pid.previous_cost))},
            "history": [[int(t), float(lam_t), None if not np.isfinite(c) else float(c)]
                        for t, lam_t, c in self.history],
            "config": config_dict(self.config),
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restore :meth:`state_dict` (checked: a damaged file is a ``ValueError``)."""
        try:
            if state.get("format") != LAGRANGIAN_STATE_FORMAT:
                raise ValueError(f"format {state.get('format')!r}")
            lam = float(state["lagrange_multiplier"])
            integral = float(state["pid"]["integral"])
            prev = state["pid"]["previous_cost"]
            prev = None if prev is None else float(prev)
            history = [(int(t), float(v), float("nan") if c is None else float(c))
                       for t, v, c in state["history"]]
        except (KeyError, TypeError, ValueError, AttributeError) as exc:
            raise ValueError(f"not a Lagrange-multiplier state: {exc!r}") from exc
        if not (np.isfinite(lam) and lam >= 0 and np.isfinite(integral) and integral >= 0):
            raise ValueError(f"Lagrange-multiplier state out of range: λ={lam}, I={integral}")
        self.lagrange_multiplier = lam
        self.pid = PIDState(integral=integral, previous_cost=prev)
        self.history = history
        if self.wrapper is not None:
            self.wrapper.lagrange_multiplier = lam

    def _init_callback(self) -> None:
        if self.wrapper is None:
            self.wrapper = find_lagrangian_wrapper(self.training_env)
        self.wrapper.lagrange_multiplier = self.lagrange_multiplier
        self.wrapper.cost_key = self.config.cost_key
        self.wrapper.normalize_by_lambda = self.config.normalize_by_lambda

    def _on_step(self) -> bool:
        return True

    def _on_rollout_end(self) -> None:
        assert self.wrapper is not None
        costs = self.wrapper.pop_episode_costs()
        mean_cost = float(np.mean(costs)) if costs else float("nan")
        if costs:
            self.wrapper.lagrange_multiplier = pid_lagrangian_update(self.pid, mean_cost,
                                                                     self.config)
        lam = self.wrapper.lagrange_multiplier
        self.lagrange_multiplier = lam
        self.history.append((int(self.num_timesteps), lam, mean_cost))
        self.logger.record("lagrangian/lambda", lam)
        self.logger.record("lagrangian/episode_cost", mean_cost)
        self.logger.record("lagrangian/cost_limit", self.config.cost_limit)
        if self.verbose >= 1:
            print(f"[lagrangian] t={self.num_timesteps} cost/episode={mean_cost:.3f} "
                  f"(limit {self.config.cost_limit:g}) lambda={lam:.4f}")


def load_lagrangian_hyperparams(env_id: str, path: str | Path | None = None):
    """Read ``env_id`` from ``ppo_lagrangian.yml``: (:class:`Hyperparams` of the PPO part,
    :class:`LagrangianConfig`)."""
    path = Path(path) if path is not None else DEFAULT_LAGRANGIAN_HYPERPARAMS_FILE
    data = yaml.safe_load(path.read_text()) or {}
    if env_id not in data:
        raise HyperparamsError(f"{path} has no entry for {env_id!r} (entries: "
                               f"{', '.join(sorted(data))})")
    ppo_raw, config = split_lagrangian_hyperparams(data[env_id])
    return parse_hyperparams(env_id, ppo_raw), config


def config_dict(config: LagrangianConfig) -> dict[str, Any]:
    """The config as plain values (for ``config.yml`` records)."""
    return asdict(config)


def training_cost_limit(env_id: str, env_kwargs: dict[str, Any] | None, cost_limit: float
                        ) -> tuple[float, int | None, int | None]:
    """The limit per *training* episode for a limit ``cost_limit`` per *registered* episode.

    ``cost_limit`` is in the unit of the env's own ``cost_limit`` (docs/envs.md: per
    episode of the registered length, 200 steps for ``SlopeTractionStable-v0``); the
    training episodes (``agents.environments.TRAINING_ENV_KWARGS``: ``max_episode_steps=20``) are
    shorter, so the limit is scaled by their length, keeping the same violation rate:
    ``cost_limit × T_train / T_registered`` (2.0 per 200 steps -> 0.2 per 20 steps). Returns
    (the training limit, T_train, T_registered); an env without a registered episode
    length, or trained at that length, keeps ``cost_limit``.
    """
    import gymnasium as gym

    register_envs()
    registered = gym.spec(env_id).max_episode_steps
    train_steps = (env_kwargs or {}).get("max_episode_steps", registered)
    if registered is None or train_steps is None:
        return float(cost_limit), train_steps, registered
    return float(cost_limit) * int(train_steps) / int(registered), int(train_steps), registered


def make_lagrangian_training_env(env_id: str, n_envs: int, seed: int,
                                 env_kwargs: dict[str, Any] | None = None,
                                 normalize: bool = False,
                                 normalize_kwargs: dict[str, Any] | None = None,
                                 cost_key: str = "cost") -> VecEnv:
    """:func:`agents.environments.make_training_env`'s VecEnv with the cost kept and the
    reward penalised:

    ``env → VecMonitor → LagrangianRewardWrapper → VecNormalize``.

    VecMonitor sits inside, so the logged episode return (``rollout/ep_rew_mean``) is the
    task's reward; VecNormalize sits outside, so it normalises the *penalised* reward r − λc
    that PPO maximises (its return statistics follow λ as it moves; normalising the raw
    reward and penalising after would make λ's scale depend on the reward statistics).
    """
    return make_training_env(env_id, n_envs, seed, env_kwargs, normalize=normalize,
                             normalize_kwargs=normalize_kwargs, info_keys=[cost_key],
                             wrap=lambda venv: LagrangianRewardWrapper(venv, cost_key=cost_key))


def lagrangian_settings(env_id: str, env_kwargs: dict[str, Any], hp: Hyperparams
                        ) -> tuple[LagrangianConfig, dict[str, Any]]:
    """The multiplier's :class:`LagrangianConfig` for training (its ``cost_limit`` scaled to
    the training episodes) and what ``config.yml`` records of the scaling.

    The Zoo entry's ``lagrangian: dict(cost_limit=...)`` is per episode of the env's
    registered length (the unit of the env's own ``cost_limit``, docs/envs.md); the
    training episodes are shorter (``max_episode_steps=20`` in the training distribution),
    so the multiplier compares the cost per training episode with
    ``cost_limit × T_train / T_registered`` (:func:`training_cost_limit`).
    """
    _, config = split_lagrangian_hyperparams({"lagrangian": hp.extra.get("lagrangian", {})})
    limit, t_train, t_registered = training_cost_limit(env_id, env_kwargs, config.cost_limit)
    record = {"cost_limit_per_episode": config.cost_limit, "registered_episode_steps":
              t_registered, "training_episode_steps": t_train,
              "cost_limit_per_training_episode": limit}
    return dataclasses.replace(config, cost_limit=limit), record


class LagrangianHooks(TrainingHooks):
    """``ppo_lagrangian``'s training: the cost kept in the env's info and the reward
    penalised (:class:`LagrangianRewardWrapper`), λ updated after each rollout
    (:class:`LagrangeMultiplierCallback`), λ's state in each checkpoint
    (``ckpt_N_lagrangian.json``), the settings in ``config.yml`` and λ and the training cost
    in each held-out evaluation."""

    info_keys = ("cost",)
    state_name = "lagrangian"

    def __init__(self, env_id: str, env_kwargs: dict[str, Any], hyperparams: Hyperparams):
        super().__init__(env_id, env_kwargs, hyperparams)
        self.settings, self.scaling = lagrangian_settings(env_id, env_kwargs, hyperparams)
        self.callback = LagrangeMultiplierCallback(config=self.settings)

    def wrap_env(self, venv: VecEnv) -> VecEnv:
        return LagrangianRewardWrapper(venv, cost_key="cost")

    def callbacks(self, venv: VecEnv) -> list[BaseCallback]:
        wrapper = find_lagrangian_wrapper(venv)
        # the multiplier resumed from the checkpoint at once (a state file repeats it)
        wrapper.lagrange_multiplier = self.callback.lagrange_multiplier
        self.callback.wrapper = wrapper
        return [self.callback]

    def state_dict(self) -> dict[str, Any]:
        return self.callback.state_dict()

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.callback.load_state_dict(state)

    def record(self) -> dict[str, Any]:
        return {"lagrangian": {**config_dict(self.settings), **self.scaling}}

    def evaluation_entries(self) -> dict[str, Any]:
        history = self.callback.history
        last = history[-1] if history else None
        cost = None if last is None or not np.isfinite(last[2]) else last[2]
        return {"lagrange_multiplier": float(self.callback.wrapper.lagrange_multiplier),
                "train_episode_cost": cost,
                "train_cost_limit": self.callback.config.cost_limit}
