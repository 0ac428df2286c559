"""Baseline controllers with the same ``predict`` interface as a stable-baselines3 model.

Every agent maps a batch of observations ``[slope (rad), slip_ratio (-), e (-), H (cm)]``
(the ``SlopeTraction`` observation, see ``slope_env/envs/slope_traction.py``) to actions in
``[-1, 1]^2``, the rate-limited adjustments ``Δe = a0 * eccentricity_rate`` and
``ΔH = a1 * hook_height_rate``. A set-point agent steers toward its target as fast as the
rates allow: ``a = clip((target - current) / rate, -1, 1)``, so it lands exactly on the
target and then holds it (``a = 0``).

=============  ==========================================================================
name           target
=============  ==========================================================================
``oracle``     the analytical optimum ``table.optimum(terrain slope, measured slip)``, the
               terrain slope read off the clinometer by taking away the body pitch the
               model predicts at the current (e, H)
``paper_rule`` the paper's recommendation e = 1/6, H = 35 cm (the safety-box corner)
``untuned``    the vehicle as built: e = 0, H = 0 cm
``random``     uniform random actions (seeded)
=============  ==========================================================================
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

OBS_SLOPE, OBS_SLIP, OBS_ECCENTRICITY, OBS_HOOK_HEIGHT = 0, 1, 2, 3

PAPER_ECCENTRICITY = 1.0 / 6.0  # paper's rule: CG moved forward to the safety limit (-)
PAPER_HOOK_HEIGHT = 35.0  # paper's rule: hook raised to the safety limit (cm)


def _unwrapped(env: gym.Env | Any) -> Any:
    return getattr(env, "unwrapped", env)


def _require(env: Any, names: tuple[str, ...]) -> None:
    missing = [n for n in names if not hasattr(env, n)]
    if missing:
        raise TypeError(
            f"{type(env).__name__} lacks {missing}; the baselines need a SlopeTraction env"
        )


def optimum_setpoint(table: Any, slope: np.ndarray, slip_ratio: np.ndarray):
    """``(e_opt, H_opt, T_D_opt)`` from ``table.optimum`` (a tuple or an ``Optimum``)."""
    opt = table.optimum(slope, slip_ratio)
    if hasattr(opt, "eccentricity"):
        return opt.eccentricity, opt.hook_height, opt.tractive_effort
    e_opt, h_opt, td_opt = opt
    return e_opt, h_opt, td_opt


class BaselineAgent:
    """Base class: ``predict(obs, state=None, episode_start=None, deterministic=True)``."""

    name = "baseline"

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, None]:
        obs = np.asarray(observation, dtype=np.float64)
        single = obs.ndim == 1
        actions = self._actions(np.atleast_2d(obs))
        actions = np.clip(actions, -1.0, 1.0).astype(np.float32)
        return (actions[0] if single else actions), None

    def _actions(self, obs: np.ndarray) -> np.ndarray:  # pragma: no cover - abstract
        raise NotImplementedError


class SetpointAgent(BaselineAgent):
    """Steer (e, H) toward a target as fast as the env's rate limits allow."""

    name = "setpoint"

    def __init__(self, env: gym.Env, eccentricity: float = 0.0, hook_height: float = 0.0):
        base = _unwrapped(env)
        _require(base, ("eccentricity_rate", "hook_height_rate", "eccentricity_range",
                        "hook_height_range"))
        self.eccentricity_rate = float(base.eccentricity_rate)
        self.hook_height_rate = float(base.hook_height_rate)
        # a target outside the mechanism's range could never be reached: clip it
        self.eccentricity = float(np.clip(eccentricity, *base.eccentricity_range))
        self.hook_height = float(np.clip(hook_height, *base.hook_height_range))

    def targets(self, obs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        n = obs.shape[0]
        return np.full(n, self.eccentricity), np.full(n, self.hook_height)

    def _actions(self, obs: np.ndarray) -> np.ndarray:
        e_target, h_target = self.targets(obs)
        a_e = (e_target - obs[:, OBS_ECCENTRICITY]) / self.eccentricity_rate
        a_h = (h_target - obs[:, OBS_HOOK_HEIGHT]) / self.hook_height_rate
        return np.stack([a_e, a_h], axis=1)


class PaperRuleAgent(SetpointAgent):
    """The paper's rule: e = 1/6, H = 35 cm whatever the slope."""

    name = "paper_rule"

    def __init__(self, env: gym.Env):
        super().__init__(env, PAPER_ECCENTRICITY, PAPER_HOOK_HEIGHT)


class UntunedAgent(SetpointAgent):
    """The untuned vehicle: e = 0, H = 0 cm (score 0 by definition)."""

    name = "untuned"

    def __init__(self, env: gym.Env):
        super().__init__(env, 0.0, 0.0)


class OracleAgent(SetpointAgent):
    """Steer toward the analytical optimum for the observed slope and slip (score 1).

    The clinometer reads the terrain slope plus the body's pitch θ_t, and the pitch moves
    with e and H (load transfer changes the sinkages). The oracle knows the model, so it
    reads the terrain slope β off the measurement m by solving m = β + θ_t(β, i, e, H)
    (fixed point on the table's inclination; θ_t changes by ~1 % of a change of β, so
    three passes leave ~1e-8 rad). Targeting the optimum at m itself would move the
    target with the mechanism and, next to the T_D = 0 line where H_opt jumps between 0
    and 35 cm, settle H in between.
    """

    name = "oracle"

    def __init__(self, env: gym.Env):
        super().__init__(env)
        base = _unwrapped(env)
        _require(base, ("table",))
        self.table = base.table
        self.eccentricity_range = tuple(base.eccentricity_range)
        self.hook_height_range = tuple(base.hook_height_range)

    def terrain_slope(self, obs: np.ndarray) -> np.ndarray:
        """The terrain slope β (rad) with β + θ_t(β, i, e, H) = the measured slope."""
        measured = obs[:, OBS_SLOPE]
        args = (obs[:, OBS_SLIP], obs[:, OBS_ECCENTRICITY], obs[:, OBS_HOOK_HEIGHT])
        beta = measured
        for _ in range(3):
            pitch = self.table.lookup(beta, *args)["inclination"]
            beta = np.where(np.isfinite(pitch), measured - pitch, beta)
        return beta

    def targets(self, obs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        e_opt, h_opt, _ = optimum_setpoint(self.table, self.terrain_slope(obs), obs[:, OBS_SLIP])
        e_opt = np.clip(np.broadcast_to(e_opt, obs.shape[:1]), *self.eccentricity_range)
        h_opt = np.clip(np.broadcast_to(h_opt, obs.shape[:1]), *self.hook_height_range)
        return e_opt, h_opt


class RandomAgent(BaselineAgent):
    """Uniform random actions in ``[-1, 1]^d`` from a seeded generator."""

    name = "random"

    def __init__(self, env: gym.Env, seed: int = 0):
        self.action_shape = tuple(env.action_space.shape)
        self.low = np.broadcast_to(env.action_space.low, self.action_shape)
        self.high = np.broadcast_to(env.action_space.high, self.action_shape)
        self.seed(seed)

    def seed(self, seed: int) -> None:
        self.rng = np.random.default_rng(seed)

    def _actions(self, obs: np.ndarray) -> np.ndarray:
        return self.rng.uniform(self.low, self.high, size=(obs.shape[0], *self.action_shape))


BASELINES: dict[str, type[BaselineAgent]] = {
    "oracle": OracleAgent,
    "paper_rule": PaperRuleAgent,
    "untuned": UntunedAgent,
    "random": RandomAgent,
}


def make_baseline(name: str, env: gym.Env, seed: int = 0) -> BaselineAgent:
    """Build a baseline by name (``oracle``, ``paper_rule``, ``untuned``, ``random``)."""
    if name not in BASELINES:
        raise ValueError(f"unknown baseline {name!r}; choose from {sorted(BASELINES)}")
    cls = BASELINES[name]
    return cls(env, seed=seed) if cls is RandomAgent else cls(env)
