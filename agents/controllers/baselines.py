"""Baseline controllers with the same ``predict`` interface as a stable-baselines3 model.

Every agent maps a batch of observations ``[slope (rad), slip_ratio (-), e (-), H (cm)]``
(the ``SlopeTraction`` observation, see ``slope_env/envs/slope_traction.py``) to actions in
``[-1, 1]^2``, the rate-limited adjustments ``Δe = a0 * eccentricity_rate`` and
``ΔH = a1 * hook_height_rate``. A set-point agent steers toward its target as fast as the
rates allow: ``a = clip((target - current) / rate, -1, 1)``, so it lands exactly on the
target and then holds it (``a = 0``).

======================  =================================================================
name                    target
======================  =================================================================
``oracle``              the task's own optimum ``env.task_optimum(terrain slope, measured
                        slip)`` (the one ``info`` reports) on the table of each episode's
                        soil, the terrain slope read off the clinometer by taking away the
                        body pitch the model predicts at the current (e, H); on a
                        front-load-constrained task (W_f >= f W) it keeps a front-load
                        margin :data:`ORACLE_FRONT_LOAD_MARGIN`
``paper_rule``          the paper's recommendation e = 1/6, H = 35 cm (the safety-box corner)
``reachable_greedy``    the best next (e, H) the rate limits reach in one step: the task's
                        per-step reward on the episode's table at the oracle's terrain
                        slope and the measured slip, over a grid of the reachable box
                        (the one-step, gamma-0 optimum of what the oracle knows)
``fitted_rule``         a closed-form rule of the observation alone, its constants fitted
                        offline on the id's training distribution
                        (:mod:`agents.controllers.fitted_rule`)
``untuned``             the vehicle as built: e = 0, H = 0 cm
``front_load_tracker``  H = 0 and the e at which rigid-body statics puts W_f at (f + margin)
                        W on the *measured* slope: no soil model, no table
``random``              uniform random actions (seeded)
======================  =================================================================
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np

from agents.controllers.fitted_rule import load_rule
from slope_env.envs import action_toward

OBS_SLOPE, OBS_SLIP, OBS_ECCENTRICITY, OBS_HOOK_HEIGHT = 0, 1, 2, 3

PAPER_ECCENTRICITY = 1.0 / 6.0  # paper's rule: CG moved forward to the safety limit (-)
PAPER_HOOK_HEIGHT = 35.0  # paper's rule: hook raised to the safety limit (cm)

#: The oracle's front-load margin on a constrained task, as a fraction of W: it targets
#: W_f = (f + margin) W, not the boundary itself, because it acts on the noisy clinometer
#: (std 0.002 rad moves its W_f estimate by ~0.001 W) -- measured in docs/envs.md.
ORACLE_FRONT_LOAD_MARGIN = 0.002
#: The oracle's margin on the experiments (front-load limit priced by a hinge): the best of
#: 0, 0.0005, 0.001, 0.002, 0.004, 0.008, 0.012, 0.016 W for the oracle itself on training
#: seeds, measured by ``python -m agents.evaluation.experiment_search --fit-margins``
#: (docs/experiments.md).
ORACLE_MARGINS: dict[str, float] = {
    "SlopeTractionAnticipation-v0": 0.0005,
    "SlopeTractionAnticipationNoMap-v0": 0.0005,  # the same task, the map not observed
    "SlopeTractionAnticipation-v1": 0.001,
    "SlopeTractionAnticipationNoMap-v1": 0.001,
    "SlopeTractionAnticipation-v2": 0.001,  # v1's episodes and rewards, actions as targets
    "SlopeTractionAnticipationNoMap-v2": 0.001,
    # v3 (returns -22.66 at 0.012 W against -22.70 at 0.008, -22.98 at 0.016, 32 seeds)
    "SlopeTractionAnticipation-v3": 0.012,
    "SlopeTractionAnticipationNoMap-v3": 0.012,
    "SlopeTractionEstimation-v0": 0.008,
    "SlopeTractionEnergy-v0": 0.0005,
    "SlopeTractionEnergy-v1": 0.004,
}
#: ``reachable_greedy``'s own margins, chosen as the oracle's (``--fit-margins``): where
#: none is given, the oracle's.
REACHABLE_MARGINS: dict[str, float] = {
    "SlopeTractionAnticipation-v0": 0.0005,
    "SlopeTractionAnticipationNoMap-v0": 0.0005,
    "SlopeTractionAnticipation-v1": 0.004,
    "SlopeTractionAnticipationNoMap-v1": 0.004,
    "SlopeTractionAnticipation-v2": 0.004,
    "SlopeTractionAnticipationNoMap-v2": 0.004,
    # v3 (returns -7.29 at 0.001 W against -7.48 at 0.0005, -7.40 at 0.002, 32 seeds)
    "SlopeTractionAnticipation-v3": 0.001,
    "SlopeTractionAnticipationNoMap-v3": 0.001,
}
#: The tracker's margin (fraction of W) over the statics estimate of W_f: statics ignores
#: the sinkage pitch, the rolling resistances and the drawbar pull -- measured in
#: docs/envs.md.
TRACKER_FRONT_LOAD_MARGIN = 0.005


def _unwrapped(env: gym.Env | Any) -> Any:
    return getattr(env, "unwrapped", env)


def measured_slip(env: Any, obs: np.ndarray) -> np.ndarray:
    """The slip ratio read off observation rows: the env's ``measured_slip`` (the slip meter,
    or 1 − ground speed / wheel speed without one), else observation 1."""
    reader = getattr(env, "measured_slip", None)
    return reader(obs) if reader is not None else obs[:, OBS_SLIP]


def _require(env: Any, names: tuple[str, ...]) -> None:
    missing = [n for n in names if not hasattr(env, n)]
    if missing:
        raise TypeError(
            f"{type(env).__name__} lacks {missing}; the baselines need a SlopeTraction env"
        )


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


@dataclass(frozen=True)
class Mechanism:
    """The env's mechanism as an action moves it (``slope_env.envs.action_toward``)."""

    action_mode: str
    eccentricity_rate: float
    hook_height_rate: float
    eccentricity_range: tuple[float, float]
    hook_height_range: tuple[float, float]


class SetpointAgent(BaselineAgent):
    """Steer (e, H) toward a target as fast as the env's rate limits allow."""

    name = "setpoint"

    def __init__(self, env: gym.Env, eccentricity: float = 0.0, hook_height: float = 0.0):
        base = _unwrapped(env)
        _require(base, ("eccentricity_rate", "hook_height_rate", "eccentricity_range",
                        "hook_height_range"))
        self.eccentricity_rate = float(base.eccentricity_rate)
        self.hook_height_rate = float(base.hook_height_rate)
        # what an action means (the env's mechanism, whatever range a subclass clips its
        # targets to): what slope_env.envs.action_toward reads
        self.mechanism = Mechanism(str(getattr(base, "action_mode", "rate")),
                                   self.eccentricity_rate, self.hook_height_rate,
                                   tuple(map(float, base.eccentricity_range)),
                                   tuple(map(float, base.hook_height_range)))
        # a target outside the mechanism's range could never be reached: clip it
        self.eccentricity = float(np.clip(eccentricity, *base.eccentricity_range))
        self.hook_height = float(np.clip(hook_height, *base.hook_height_range))

    def targets(self, obs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        n = obs.shape[0]
        return np.full(n, self.eccentricity), np.full(n, self.hook_height)

    def _actions(self, obs: np.ndarray) -> np.ndarray:
        e_target, h_target = self.targets(obs)
        return action_toward(self.mechanism, obs[:, OBS_ECCENTRICITY],
                             obs[:, OBS_HOOK_HEIGHT], e_target, h_target)


class PaperRuleAgent(SetpointAgent):
    """The paper's rule: e = 1/6, H = 35 cm whatever the slope."""

    name = "paper_rule"

    def __init__(self, env: gym.Env):
        super().__init__(env, PAPER_ECCENTRICITY, PAPER_HOOK_HEIGHT)


class FittedRuleAgent(SetpointAgent):
    """The env id's fitted rule (``agents/controllers/fitted_rules.yml``): targets from the
    clinometer and slip-meter readings alone, clipped to the mechanism's range."""

    name = "fitted_rule"

    def __init__(self, env: gym.Env):
        super().__init__(env)
        base = _unwrapped(env)
        spec = getattr(env, "spec", None) or getattr(base, "spec", None)
        if spec is None:
            raise TypeError(f"{type(base).__name__} has no spec: the fitted rule is looked "
                            "up by the env id it was made with (gymnasium.make)")
        self.env_id = spec.id
        self.rule = load_rule(self.env_id)
        self.eccentricity_range = tuple(base.eccentricity_range)
        self.hook_height_range = tuple(base.hook_height_range)
        self.env = base

    def targets(self, obs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        e, h = self.rule.targets(obs[:, OBS_SLOPE], measured_slip(self.env, obs))
        return np.clip(e, *self.eccentricity_range), np.clip(h, *self.hook_height_range)


class UntunedAgent(SetpointAgent):
    """The untuned vehicle: e = 0, H = 0 cm (score 0 by definition)."""

    name = "untuned"

    def __init__(self, env: gym.Env):
        super().__init__(env, 0.0, 0.0)


class OracleAgent(SetpointAgent):
    """Steer toward the per-step model optimum at the observed slope and slip (greedy: it
    never looks ahead; the scores' 1 is the hindsight bound, slope_env.hindsight).

    The clinometer reads the terrain slope plus the body's pitch θ_t, and the pitch moves
    with e and H (load transfer changes the sinkages). The oracle knows the model, so it
    reads the terrain slope β off the measurement m by solving m = β + θ_t(β, i, e, H)
    (fixed point on the table's inclination; θ_t changes by ~1 % of a change of β, so
    three passes leave ~1e-8 rad). Targeting the optimum at m itself would move the
    target with the mechanism and, next to the T_D = 0 line where H_opt jumps between 0
    and 35 cm, settle H in between.
    """

    name = "greedy_oracle"

    def __init__(self, env: gym.Env, front_load_margin: float | None = None):
        super().__init__(env)
        base = _unwrapped(env)
        spec = getattr(env, "spec", None) or getattr(base, "spec", None)
        if front_load_margin is None and spec is not None and spec.id in ORACLE_MARGINS:
            front_load_margin = ORACLE_MARGINS[spec.id]
        if front_load_margin is None:
            # ORACLE_FRONT_LOAD_MARGIN above the cost line of a task with the model's
            # default tolerance (f - 0.002), and as far above the line itself elsewhere
            from slope_env.model.constrained import DEFAULT_COST_TOLERANCE

            tolerance = (float(base.front_load_tolerance)
                         if getattr(base, "front_load_fraction", None) is not None
                         else DEFAULT_COST_TOLERANCE)
            front_load_margin = ORACLE_FRONT_LOAD_MARGIN + DEFAULT_COST_TOLERANCE - tolerance
        _require(base, ("table",))
        self.env = base
        self.row_envs: list[Any] | None = None
        self.eccentricity_range = tuple(base.eccentricity_range)
        self.hook_height_range = tuple(base.hook_height_range)
        # the task's own optimum (what info reports, e.g. the constrained one), else the
        # safety box's optimum of the table
        self.own_optimum = getattr(getattr(base, "setup", None), "task_optimum_values",
                                   None) is not None
        self.front_load_fraction = getattr(base, "front_load_fraction", None)
        self.weight = float(getattr(base, "weight", 5880.0))
        if not (np.isfinite(front_load_margin) and 0.0 <= front_load_margin < 0.5):
            raise ValueError(f"front_load_margin={front_load_margin!r}: needs a fraction of "
                             "W in [0, 0.5)")
        self.front_load_margin = float(front_load_margin)

    def bind_envs(self, envs: list[gym.Env]) -> None:
        """The envs of the rows of the next ``predict`` (:class:`~agents.evaluation.rollouts.
        EnvPool` calls it before each one): each row is steered on its own env's table, the
        table of that episode's soil. Without it every row uses the env the oracle was
        built on, with that env's current soil."""
        self.row_envs = [_unwrapped(e) for e in envs]

    @property
    def table(self) -> Any:
        """The table of the current episode of the env the oracle was built on."""
        return self.env.table

    def _row_groups(self, n: int) -> list[tuple[Any, np.ndarray]]:
        """(env, rows) pairs: the rows whose episodes share one table."""
        if self.row_envs is None or len(self.row_envs) != n:
            return [(self.env, np.arange(n))]
        groups: dict[int, tuple[Any, list[int]]] = {}
        for k, env in enumerate(self.row_envs):
            groups.setdefault(id(env.table), (env, []))[1].append(k)
        return [(env, np.array(rows)) for env, rows in groups.values()]

    def terrain_slope(self, obs: np.ndarray, table: Any = None) -> np.ndarray:
        """The terrain slope β (rad) with β + θ_t(β, i, e, H) = the measured slope, on
        ``table`` (default: :attr:`table`)."""
        table = self.table if table is None else table
        measured = obs[:, OBS_SLOPE]
        args = (measured_slip(self.env, obs), obs[:, OBS_ECCENTRICITY], obs[:, OBS_HOOK_HEIGHT])
        beta = measured
        for _ in range(3):
            pitch = table.lookup(beta, *args)["inclination"]
            beta = np.where(np.isfinite(pitch), measured - pitch, beta)
        return beta

    def targets(self, obs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        e_out, h_out = np.empty(obs.shape[0]), np.empty(obs.shape[0])
        for env, rows in self._row_groups(obs.shape[0]):
            e_out[rows], h_out[rows] = self._targets_on(env, obs[rows])
        return e_out, h_out

    def _targets_on(self, env: Any, obs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        table = env.table
        beta, slip = self.terrain_slope(obs, table), measured_slip(env, obs)
        optimum = env.task_optimum if self.own_optimum else table.optimum
        e_opt, h_opt, _ = optimum(beta, slip)
        e_opt = np.clip(np.broadcast_to(e_opt, obs.shape[:1]), *self.eccentricity_range)
        h_opt = np.clip(np.broadcast_to(h_opt, obs.shape[:1]), *self.hook_height_range)
        if self.front_load_fraction is not None and self.front_load_margin > 0:
            e_opt = self.eccentricity_at_front_load(
                beta, slip, h_opt, (self.front_load_fraction + self.front_load_margin)
                * self.weight, e_opt, table=table)
        return e_opt, h_opt

    def eccentricity_at_front_load(self, slope, slip, hook_height, front_load, e_start,
                                   iterations: int = 4, table: Any = None) -> np.ndarray:
        """The e [-] where the table's W_f(slope, slip, e, H) equals ``front_load`` [N] at
        the lowest e <= ``e_start`` reachable by Newton steps (W_f falls with e; it is
        piecewise linear in e on the table, so a few steps land on it), clipped to the
        mechanism's range. T_D depends on (e, H) only through W_f (docs/constrained.md),
        so moving e at fixed H is the whole margin. ``table``: default :attr:`table`."""
        table = self.table if table is None else table
        e = np.array(e_start, dtype=np.float64)
        lo, hi = self.eccentricity_range
        de = 1e-4
        for _ in range(iterations):
            w0 = table.lookup(slope, slip, e, hook_height)["front_load"]
            w1 = table.lookup(slope, slip, e - de, hook_height)["front_load"]
            slope_w = (w1 - w0) / de  # -dW_f/de > 0
            step = np.where(slope_w > 0, (w0 - front_load) / np.maximum(slope_w, 1e-9), 0.0)
            e = np.clip(e + step, lo, hi)
        return np.minimum(e, e_start)


class ReachableGreedyAgent(OracleAgent):
    """The best next mechanism the actuators reach in one step, for the step's own reward.

    Where the oracle steers towards the task's optimum of the slope it stands on (as if
    both axes could get there), this agent picks, among the (e, H) within one step of the
    current setting (``|Δe| <= eccentricity_rate``, ``|ΔH| <= hook_height_rate``, inside
    the mechanism's range), the one whose reward on the episode's table is highest at the
    oracle's terrain slope and the measured slip: the reward rule of the env itself
    (:func:`slope_env.envs._core.outcome`: T_D / W, the front-load hinge or cost, the
    infeasible reward; less the move's energy where a drive prices it). With a slow axis
    this sets the fast one for where the slow one *is*. It is the per-step (gamma 0)
    optimum of the oracle's information, up to the candidate grid.

    Candidates per row: a ``grid`` x ``grid`` lattice over the reachable box (its corners
    included), the oracle's target clipped to the box, and on each of the lattice's H
    columns the e where W_f = (f + margin) W (the oracle's Newton steps), clipped to the
    box. The front-load rule is scored with a margin (the limit raised by
    ``front_load_margin`` W, against the clinometer's noise): :data:`REACHABLE_MARGINS`
    for the id, else the oracle's.
    """

    name = "reachable_greedy"

    def __init__(self, env: gym.Env, front_load_margin: float | None = None, grid: int = 9):
        spec = getattr(env, "spec", None) or getattr(_unwrapped(env), "spec", None)
        if front_load_margin is None and spec is not None:
            front_load_margin = REACHABLE_MARGINS.get(spec.id)
        super().__init__(env, front_load_margin)
        from dataclasses import replace

        if int(grid) < 2:
            raise ValueError(f"grid={grid!r}: needs at least 2 points per axis")
        self.grid = int(grid)
        setup = self.env.setup
        # the reward rule scored with the margin: the front-load limit raised by it
        self.scoring_setup = (setup if self.front_load_fraction is None else replace(
            setup, front_load_tolerance=setup.front_load_tolerance - self.front_load_margin))

    def candidates(self, env: Any, obs: np.ndarray, beta: np.ndarray, slip: np.ndarray
                   ) -> tuple[np.ndarray, np.ndarray]:
        """(e, H) candidates per row, arrays ``(rows, k)``, all within one step."""
        e0, h0 = obs[:, OBS_ECCENTRICITY], obs[:, OBS_HOOK_HEIGHT]
        e_lo = np.maximum(e0 - self.eccentricity_rate, self.eccentricity_range[0])
        e_hi = np.minimum(e0 + self.eccentricity_rate, self.eccentricity_range[1])
        h_lo = np.maximum(h0 - self.hook_height_rate, self.hook_height_range[0])
        h_hi = np.minimum(h0 + self.hook_height_rate, self.hook_height_range[1])
        u = np.linspace(0.0, 1.0, self.grid)
        e_axis = e_lo[:, None] + (e_hi - e_lo)[:, None] * u[None, :]
        h_axis = h_lo[:, None] + (h_hi - h_lo)[:, None] * u[None, :]
        e_c = [np.repeat(e_axis, self.grid, axis=1)]
        h_c = [np.tile(h_axis, (1, self.grid))]
        e_t, h_t = OracleAgent._targets_on(self, env, obs)
        e_c.append(np.clip(e_t, e_lo, e_hi)[:, None])
        h_c.append(np.clip(h_t, h_lo, h_hi)[:, None])
        if self.front_load_fraction is not None:
            n = obs.shape[0]
            rows = np.repeat(np.arange(n), self.grid)
            h_col = h_axis.ravel()
            e_line = self.eccentricity_at_front_load(
                beta[rows], slip[rows], h_col,
                (self.front_load_fraction + self.front_load_margin) * self.weight,
                np.full(h_col.shape, self.eccentricity_range[1]), table=env.table)
            e_c.append(np.clip(e_line, e_lo[rows], e_hi[rows]).reshape(n, self.grid))
            h_c.append(h_axis)
        return np.concatenate(e_c, axis=1), np.concatenate(h_c, axis=1)

    def rewards(self, env: Any, obs: np.ndarray, beta: np.ndarray, slip: np.ndarray,
                e: np.ndarray, h: np.ndarray) -> np.ndarray:
        """The step's reward (rows, k) at candidates (e, H) of shape (rows, k), on ``env``'s
        table at terrain slope ``beta`` and slip ``slip`` (rows), the move's energy taken
        off where a drive prices it."""
        from slope_env.envs._core import move_energy, outcome

        k = e.shape[1]
        b, i = np.repeat(beta, k), np.repeat(slip, k)
        v = env.table.interpolator.batch(b, i, e.ravel(), h.ravel())
        s = self.scoring_setup
        extra = s.interpolator.flat.shape[1] - v.shape[0]
        if extra > 0:  # the task's info-only channels (the unconstrained optimum): unread
            v = np.vstack([v, np.full((extra, v.shape[1]), np.nan)])
        reward = outcome(s, v, b, i, e.ravel(), h.ravel())[0]
        if s.mechanism_drive is not None:
            d_e = e - obs[:, OBS_ECCENTRICITY, None]
            d_h = h - obs[:, OBS_HOOK_HEIGHT, None]
            reward = reward - move_energy(s, b, d_e.ravel(), d_h.ravel()) / (
                s.weight * s.wheel_distance)
        return reward.reshape(e.shape)

    def _targets_on(self, env: Any, obs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        beta, slip = self.terrain_slope(obs, env.table), measured_slip(env, obs)
        e, h = self.candidates(env, obs, beta, slip)
        best = np.argmax(self.rewards(env, obs, beta, slip, e, h), axis=1)
        rows = np.arange(obs.shape[0])
        return e[rows, best], h[rows, best]


class FrontLoadTrackerAgent(SetpointAgent):
    """A constraint-tracking heuristic: hold the hook at its lowest (H = 0) and set e where
    rigid-body statics (eq (7) without sinkage pitch, rolling resistance or drawbar pull)
    puts the front axle load at (f + margin) W on the *measured* slope m:

        W_f / W = (1/2 − e) cos m − (h_g / D) sin m
        ⇒  e = 1/2 − ((f + margin) + (h_g / D) sin m) / cos m

    Information used: the clinometer reading (pitch and noise included), the vehicle's
    wheelbase D and height of G h_g, and f -- no soil model, no table, no slip. f is the
    env's ``front_load_fraction`` (the default 0.2 on envs without one, where the target
    is then clipped to the safety box, their constraint: e = 1/6, H = 0).
    """

    name = "front_load_tracker"

    def __init__(self, env: gym.Env, front_load_margin: float = TRACKER_FRONT_LOAD_MARGIN):
        super().__init__(env, 0.0, 0.0)
        base = _unwrapped(env)
        _require(base, ("model", "eccentricity_range", "hook_height_range"))
        from slope_env.model.constrained import DEFAULT_FRONT_LOAD_FRACTION

        vehicle = base.model.vehicle
        self.cg_ratio = float(vehicle.cg_height) / float(vehicle.wheelbase)
        f = getattr(base, "front_load_fraction", None)
        self.front_load_fraction = float(DEFAULT_FRONT_LOAD_FRACTION if f is None else f)
        self.front_load_margin = float(front_load_margin)
        e_range, h_range = tuple(base.eccentricity_range), tuple(base.hook_height_range)
        if f is None and hasattr(base, "safety_eccentricity_range"):
            # no front-load constraint: the safety box is the task's limit, stay inside it
            e_range = (max(e_range[0], base.safety_eccentricity_range[0]),
                       min(e_range[1], base.safety_eccentricity_range[1]))
            h_range = (max(h_range[0], base.safety_hook_height_range[0]),
                       min(h_range[1], base.safety_hook_height_range[1]))
        self.eccentricity_range, self.hook_height_range = e_range, h_range

    def targets(self, obs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        m = obs[:, OBS_SLOPE]
        share = self.front_load_fraction + self.front_load_margin
        e = 0.5 - (share + self.cg_ratio * np.sin(m)) / np.cos(m)
        e = np.clip(e, *self.eccentricity_range)
        return e, np.full(obs.shape[0], self.hook_height_range[0])


class DeadBandAgent(BaselineAgent):
    """A set-point agent with a dead band on each axis: an axis holds (action 0) while its
    target is within ``band`` of the current setting, and steers to the target as the
    agent would once it is farther. Where moving the mechanism costs energy
    (``mechanism_drive``) this stops the chase of the readings' noise and of small
    changes of the optimum that pay less than the move.

    ``eccentricity_band`` [-] and ``hook_height_band`` [cm] >= 0 (0: the agent itself)."""

    name = "dead_band"

    def __init__(self, agent: SetpointAgent, eccentricity_band: float,
                 hook_height_band: float):
        if not (np.isfinite(eccentricity_band) and np.isfinite(hook_height_band)
                and eccentricity_band >= 0 and hook_height_band >= 0):
            raise ValueError(f"bands ({eccentricity_band!r}, {hook_height_band!r}): need "
                             "finite numbers >= 0")
        self.agent = agent
        self.bands = (float(eccentricity_band), float(hook_height_band))
        if hasattr(agent, "bind_envs"):
            self.bind_envs = agent.bind_envs

    def _actions(self, obs: np.ndarray) -> np.ndarray:
        now = (obs[:, OBS_ECCENTRICITY], obs[:, OBS_HOOK_HEIGHT])
        held = [np.where(np.abs(target - x) <= band, x, target)  # in the band: stay
                for target, x, band in zip(self.agent.targets(obs), now, self.bands,
                                           strict=True)]
        return action_toward(self.agent.mechanism, *now, *held)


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
    "greedy_oracle": OracleAgent,
    "paper_rule": PaperRuleAgent,
    "reachable_greedy": ReachableGreedyAgent,
    "fitted_rule": FittedRuleAgent,
    "untuned": UntunedAgent,
    "front_load_tracker": FrontLoadTrackerAgent,
    "random": RandomAgent,
}


def make_baseline(name: str, env: gym.Env, seed: int = 0) -> BaselineAgent:
    """Build a baseline by name (a key of :data:`BASELINES`: ``greedy_oracle``,
    ``reachable_greedy``, ``paper_rule``, ``fitted_rule``, ``untuned``,
    ``front_load_tracker``, ``random``)."""
    if name not in BASELINES:
        raise ValueError(f"unknown baseline {name!r}; choose from {sorted(BASELINES)}")
    cls = BASELINES[name]
    return cls(env, seed=seed) if cls is RandomAgent else cls(env)
