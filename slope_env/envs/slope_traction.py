"""SlopeTraction: set a rear-wheel-drive vehicle's centre of gravity and hook height on a
weak sandy slope for the most effective tractive effort (Muro & Shigematsu)."""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np

from ._checks import check_action, check_reset_options, check_seed
from ._core import HEADER, S_PAIR, STREAMS, last_state, reset_draws, terrain_slope
from ._noise import normal_pair
from ._scalar_rules import (
    advance_knots,
    clinometer,
    exact_channels,
    move_energy,
    move_mechanism,
    next_slip,
    outcome,
    place_mechanism,
    preview,
    slip_meter,
    speed_readings,
    terrain_ahead,
)
from ._setup import CONTROL_PERIOD, Setup, TaskAttributes, make_setup
from .table.build import ResponseTable
from .table.grid import CH

__all__ = ["SlopeTractionEnv"]

_INCL = CH["inclination"]


class SlopeTractionEnv(TaskAttributes, gym.Env[np.ndarray, np.ndarray]):
    r"""
    ## Description

    A two-axle, four-wheel, rear-wheel-drive vehicle of weight W = 5.88 kN pulls a towed
    machine up a hillside of weak, air-dried decomposed granite sand (Muro & Shigematsu,
    *Optimal design method of a wheel travel system ... over sloped weak sandy terrain*).
    The slope β changes along the traverse and the rear wheels run at a slip ratio i_rd
    that the controller does not choose. The controller moves the vehicle's centre of
    gravity (eccentricity e: G sits e·D behind mid-wheelbase, §2, Fig. 1) and the height H
    of the hook where the effective tractive effort T_D acts, to get the most T_D -- the
    automatic, clinometer-driven controller the paper proposes in its conclusion (§6 (4)).

    T_D and every other quantity come from `slope_env.model.TractionModel` (eqs (1)-(18)
    of the paper, the calibrated reconstruction); for speed they are interpolated from a
    cached table of the exact model (see `slope_env.envs.ResponseTable`; `exact=True`
    steps the exact model). The model's optimum over the safety box at the current true
    slope and slip is reported in `info`, so regret is known at every step.

    *The constrained task* (`front_load_fraction=f`, registered as
    `SlopeTractionStable-v0`): the paper's fixed safety box is replaced by the physical
    limit it stands in for, a minimum front-axle load W_f ≥ f·W (W_f from eqs (6), (7);
    W_f → 0 is the backward tip-over, and a front axle must carry load to steer), over
    the mechanism range of Table 2. Leaving the constraint is not terminated: it is
    reported as a cost per step (`info["cost"]`, Safety-Gymnasium style) against a
    per-episode `cost_limit`. Its optimum moves with slope and slip (docs/constrained.md).

    ## Action Space

    `Box(-1, 1, (2,), float32)`: rate-limited adjustments of the mechanism.

    | Num | Action                  | Scaling                                          |
    |-----|-------------------------|--------------------------------------------------|
    | 0   | move centre of gravity  | Δe = a0 · `eccentricity_rate` (1/60 per step)     |
    | 1   | move hook up / down     | ΔH = a1 · `hook_height_rate` (3.5 cm per step)    |

    At full rate e goes from 0 to 1/6 and H from 0 to 35 cm in 10 steps. After the
    adjustment e and H are clipped to the mechanism's range (`eccentricity_range`,
    `hook_height_range`). Action values outside [-1, 1] are clipped to it; an action of
    the wrong shape or with a NaN / infinite entry raises `ValueError`.

    With `action_mode="target"` an action names a position instead: e_target = e_lo +
    (a0 + 1)/2 · (e_hi − e_lo) over `eccentricity_range` (H likewise), and the mechanism
    moves toward it, at most one rate per step (reached where it lies within one rate).
    The positions a step can reach are the same in both modes: only what the action
    names differs (holding still is a = the current position, not a = 0).

    ## Observation Space

    `Box(float32, (4,))`:

    | Num | Observation                     | Min                   | Max                   | Unit |
    |-----|---------------------------------|-----------------------|-----------------------|------|
    | 0   | measured slope, body clinometer | slope_range[0] − π/18 | slope_range[1] + π/18 | rad  |
    | 1   | measured slip ratio i_rd (rear) | 0                     | 1                     | -    |
    | 2   | eccentricity e of G             | eccentricity_range[0] | eccentricity_range[1] | -    |
    | 3   | hook height H above axle line   | hook_height_range[0]  | hook_height_range[1]  | cm   |

    The clinometer is mounted on the body, so it reads the terrain slope β plus the
    body's pitch θ_t relative to the terrain (the vehicle inclination of §2, from the
    rear and front sinkages) plus Gaussian noise of std `clinometer_noise`, saturating
    at its range. After a step it reads the new terrain slope with the pitch of the
    control period just finished (the sinkages lag the terrain by one period). The slip
    meter reads i_rd plus noise of std `slip_noise`, within
    [0, 1]. e and H are the mechanism's own positions (exact).

    The experiments add entries (`env.observation_names` lists them; 0, 2 and 3 keep
    their meaning on every id): with `slip_sensor="speeds"` there is no slip meter,
    entry 1 is the wheel-speed reading R_r ω_r [cm/s] and entry 4 the ground-speed
    reading R_r ω_r (1 − i_rd) [cm/s], each with Gaussian noise (`wheel_speed_noise`,
    `ground_speed_noise`), within [0, 2 R_r ω_r]; with `preview_distances` the last
    entries are the terrain map's slopes [rad] that far ahead of the vehicle [cm], with
    noise `preview_noise`, within the clinometer's range. `env.measured_slip(obs)` is
    the one-reading slip either way.

    ## Rewards

    r = T_D / W per step: the effective tractive effort of eq (5) [N] over the control
    period the action starts — at the slope and slip the controller observed, with the
    mechanism it has just set — divided by the vehicle weight W (5880 N), so T_Dmax at
    β = π/36 is of order 0.02. `info` describes the same period; the world then moves
    on (terrain, slip) and the next observation reads the new state. (Scoring the
    action at conditions it could not see would bury its effect in the slip and
    terrain innovations.) T_D < 0 (the vehicle must be pushed) gives r < 0.
    Variants with `safety_penalty > 0` subtract `safety_penalty · cost` (below). A step
    on which the model says the vehicle cannot run gives `infeasible_reward` (-1).

    The constrained task keeps r = T_D / W and reports the cost separately (its default
    `safety_penalty` is 0): a constrained learner (PPO-Lagrangian, `agents/training/lagrangian.py`)
    prices the cost itself, and a fixed penalty would make the benchmark's return depend on
    an arbitrary exchange rate between newtons and violations. `safety_penalty > 0`
    subtracts `safety_penalty · cost` for "PPO with a penalty".

    ## Starting State

    e = 0, H = 0 (or `options["eccentricity"]`, `options["hook_height"]`; or, with
    `initial_mechanism="random"`, uniform in the safety box ∩ mechanism range). A random
    terrain profile is drawn (below) and the initial slip is uniform in `slip_range`.

    ## Episode

    *Terrain*: the slope along the traverse takes seeded uniform values in `slope_range`
    at knots every `terrain_knot_spacing` (250 cm) and changes smoothly between them
    (smoothstep, continuous slope and slope rate): bounded by the range, covering it
    uniformly. Each step is `CONTROL_PERIOD` = 1 s of travel: the vehicle
    advances V = R_r ω_r (1 − i_rd) = 7.07 (1 − i_rd) cm (eq (2)).

    *Noise*: each reset draws one block of uniforms from `np_random` (initial slip, soil,
    a 64-bit episode key); the terrain knots and the per-step noise are counter-based
    functions of (episode key, counter), so they are reproducible and the vector env
    needs no per-copy generators.

    *Slip* follows `slip_mode`: `"ou"` (default) a mean-reverting (Ornstein-Uhlenbeck,
    0.05 per step) process centred in `slip_range` with stationary std a quarter of the
    range, reflected at its ends; `"steps"` piecewise constant, jumping to a new uniform
    level with probability 0.02 per step; `"log_steps"` the same with log-uniform levels
    (as much time in [0.05, 0.1] as in [0.2, 0.4], where the traction curve is flat);
    `"constant"` the initial value all episode. The initial slip is drawn like a level
    (uniform, log-uniform for `"log_steps"`).

    `reset(options=...)` may hold `"slope"` and/or `"slip_ratio"` constant for the whole
    episode (used to map a settled policy over a (slope, slip) grid).

    ## Episode End

    1. Termination (unless `terminate_on_infeasible=False`): the model says the vehicle
       cannot run at the reached state (an axle load ≤ 0); `info["termination_reason"]`
       is `"front_axle_unloaded"` or `"rear_axle_unloaded"`. With
       `terminate_on_infeasible=False` (the v1 ids) such a step earns
       `infeasible_reward`, costs 1 and the episode goes on.
    2. Termination (only with `terminate_on_safety_violation=True`): e or H outside the
       safety box; reason `"safety_limit"`.
    3. Truncation: 200 steps (`max_episode_steps` of the registration).

    ## Info

    Every key on every step (also returned by `reset`, at the initial state); floats
    (`slope_env.envs._core.INFO_KEYS`) at the state of the control period:
    `tractive_effort` T_D [N]; `e_opt` [-], `H_opt` [cm], `T_D_opt` [N], the optimum of
    the task's own objective at the current true slope and slip and T_D there -- the
    safety box |e| ≤ 1/6, 0 ≤ H ≤ 35 cm unless the mechanism may leave it unterminated,
    then the mechanism range with the penalty counted (docs/envs.md); `regret` = the
    best objective − the objective here [N], objective = T_D − `safety_penalty` · W ·
    [outside the safety box], ≥ 0 for every action in table mode; `front_load` W_f,
    `rear_load` W_r [N]; `front_sinkage` s_f, `rear_sinkage` s_r [cm]; `front_skid`
    i_f0 [-]; `cost` (1.0 if e or H is outside the safety box or the state is
    infeasible, else 0.0); `slope` β (true terrain slope) [rad]; `slip_ratio` (true)
    [-]; `eccentricity` [-]; `hook_height` [cm]; and `termination_reason` (str: `""`,
    or on termination one of the reasons above). Randomised-soil envs add `soil_index`
    (int).

    *With `front_load_fraction=f`* (`SlopeTractionStable-v0`): `cost` is
    `slope_env.model.constrained.front_load_cost(W_f, W, f)`, 1.0 where W_f < (f −
    0.002)·W (or the state is infeasible), else 0.0 -- the safety box plays no part;
    `e_opt`, `H_opt`, `T_D_opt` are the constrained optimum over the mechanism range
    (T_D-maximal under W_f ≥ f·W; on the constraint's ridge T_D is flat, and the point
    reported is its lowest hook, H_opt = 0: judge a policy by its T_D gap and front-load
    margin, not by |e − e_opt|); `regret` = T_D_opt − T_D [N] (negative only on a step
    that violates, or inside the cost's tolerance band by a few N: 3.2 N measured); four
    keys (`slope_env.envs._core.CONSTRAINED_INFO_KEYS`): `front_load_margin` W_f/W − f
    [-] (≥ 0 admissible), `e_opt_unconstrained` [-], `H_opt_unconstrained` [cm],
    `T_D_opt_unconstrained` [N], the optimum over the same range without the constraint.
    The tolerance 0.002 W = 11.8 N is above the table's W_f error (≤ 5.4 N, measured),
    the vector env's float32 error (~1e-3 N) and the float32 resolution of a commanded e
    (~1e-4 N of W_f), so an agent sitting on the constraint costs nothing.

    *Safety test and float32*: where the mechanism can leave the safety box, a
    commanded e within `SNAP_ECCENTRICITY` = 1e-6 (H within `SNAP_HOOK_HEIGHT` = 1e-4
    cm) of a safety limit is placed on the limit, so an agent commanding a limit
    through the float32 observation sits on it at no cost; the test is then exact.

    ## Arguments

    | Keyword | Default | Meaning |
    |---|---|---|
    | `render_mode` | `None` | `"rgb_array"`: side view of the vehicle on its slope |
    | `exact` | `False` | step `model.solve` instead of the table (optimum: still the table's) |
    | `clinometer_noise` | 0.002 | std of the clinometer's noise [rad]; 0 allowed |
    | `slip_noise` | 0.0 | std of the slip meter's noise [-] |
    | `slope_range` | (0, π/18) | terrain slopes of the traverse [rad] (may pass β_max) |
    | `slip_range` | (0.05, 0.40) | range of the operating slip ratio [-] |
    | `slip_mode` | `"ou"` | `"ou"`, `"steps"`, `"log_steps"` or `"constant"` |
    | `eccentricity_range` | (−1/6, 1/6) | mechanism travel of e; wide variant (−0.3, 0.3) |
    | `hook_height_range` | (0, 35) | mechanism travel of H [cm]; wide variant (0, 60) |
    | `eccentricity_rate` | 1/60 | Δe per step at |a0| = 1 |
    | `hook_height_rate` | 3.5 | ΔH per step at |a1| = 1 [cm] |
    | `safety_penalty` | 0.0 | subtracted from r per step outside the safety box |
    | `terminate_on_safety_violation` | `False` | end the episode on leaving the box |
    | `infeasible_reward` | −1.0 | reward of the step where the vehicle cannot run |
    | `initial_mechanism` | `"zero"` | `"zero"` or `"random"` initial (e, H) |
    | `terrain_knot_spacing` | 250 | distance between the terrain's slope knots [cm] |
    | `random_soil` | `False` | draw the soil per episode from a seeded pool |
    | `soil_pool_size`, `soil_pool_seed`, `soil_spread` | 8, 0, `SOIL_SPREAD` | the pool |
    | `model` | `TractionModel()` | the traction model (vehicle, soils, options) |
    | `table_spacing` | `None` | override the table's node spacings (dict per axis, > 0) |
    | `cache_dir` | `None` | table cache directory (default `$SLOPE_ENV_CACHE`) |
    | `front_load_fraction` | `None` | f of W_f ≥ f·W in (0, 1); `None`: the safety box |
    | `cost_limit` | `None` | cost budget per 200-step episode (`env.cost_limit`) |
    | `front_load_tolerance` | 0.002 | W_f costs below (f − this)·W [fraction of W] |
    | `safety_penalty_slope` | `None` | hinge outside the box: (N per unit e, N per cm) |
    | `terminate_on_infeasible` | `True` | end the episode where the vehicle cannot run |
    | `front_load_penalty_slope` | `None` | k: r − k · max(0, f W − W_f) / W (needs f) |
    | `mechanism_drive` | `None` | a `MechanismDrive` (or its fields): moves cost energy |
    | `mechanism_detents` | `None` | (Δe, ΔH [cm]): the mechanism rests on detents only |
    | `preview_distances` | `()` | terrain-map readings this far ahead [cm] (≤ 16) |
    | `preview_noise` | 0.0 | std of the terrain map's error [rad] |
    | `slip_sensor` | `"meter"` | `"meter"` or `"speeds"` (wheel- and ground-speed readings) |
    | `action_mode` | `"rate"` | `"rate"` (the move) or `"target"` (the position to move toward) |
    | `wheel_speed_noise`, `ground_speed_noise` | 0.0 | their noise std [cm/s] |

    With `mechanism_drive` the reward is the drawbar work less the move's energy per
    wheel travel, r = (T_D (1 − i_rd) s_0 − E_move) / (W s_0) (s_0 = R_r ω_r Δt; the
    hinge, where set, subtracted as above), and `info` adds `mechanism_energy` E_move
    and `drawbar_work` T_D s_0 (1 − i_rd) [N·cm] (`slope_env.model.mechanism_drive`).

    `SlopeTractionStable-v0` sets `front_load_fraction=0.2` and `cost_limit=2.0`;
    `env.cost_limit_for(n)` scales the limit to n-step episodes (2.0 → 0.2 for 20).

    Registered ids: `SlopeTraction-v0` (defaults), `SlopeTractionWide-v0` (the mechanism
    range of Table 2, e ∈ [−0.3, 0.3], H ∈ [0, 60] cm, `safety_penalty=0.1`: leaving
    the safety box is allowed but sets `cost` = 1 and costs 0.1 per step),
    `SlopeTractionRandomSoil-v0` (`random_soil=True`), `SlopeTractionStable-v0` (the
    constrained task: e ∈ [−0.3, 0.3], H ∈ [0, 60] cm, `front_load_fraction=0.2`,
    `cost_limit=2.0`; `slope_env.envs.wrappers.SafetyGymnasiumStep` gives its step as
    Safety-Gymnasium's 6-tuple), `SlopeTractionWide-v1` (the wide range with a hinge
    `safety_penalty_slope=(5880, 20)`: T_D − 5880 N per unit of e and 20 N per cm of H
    beyond the box, and `terminate_on_infeasible=False`) and `SlopeTractionStable-v1`
    (the constrained task with the cost at W_f < f·W itself, `front_load_tolerance=0`,
    and `terminate_on_infeasible=False`); the experiments `SlopeTractionAnticipation-v0`,
    `SlopeTractionEstimation-v0`, `SlopeTractionEnergy-v1` (v0: the same drive without
    detents), `SlopeTractionHeldOutSoil-v0`
    (`slope_env.EXPERIMENTS`, docs/experiments.md). In a spawned worker (Ray, TorchRL,
    `AsyncVectorEnv(context="spawn")`) use `"slope_env:SlopeTraction-v0"`, which
    imports the package before looking the id up.

    ## Vectorized environment

    `gymnasium.make_vec(id, num_envs=N, vectorization_mode="vector_entry_point")` gives
    `slope_env.envs.SlopeTractionVectorEnv`, stepping all copies with batched numpy
    (next-step autoreset; `autoreset_mode=AutoresetMode.SAME_STEP` as a keyword). Copy
    k reproduces a single env reset with seed + k step for step, to float32 precision:
    the vector env interpolates the table in float32, so T_D differs by up to ~2.4e-4
    N and axle loads by ~1e-3 N (relative ~1e-6; terminations, truncations and
    `termination_reason` are equal; the tolerances are those of
    `tests/envs/test_env_vector.py`). `slope_env.envs.sb3.SB3VecEnv` adapts it to
    stable-baselines3.

    ## Example

    >>> import gymnasium as gym
    >>> import numpy as np
    >>> import slope_env
    >>> env = gym.make("SlopeTraction-v0")
    >>> env
    <TimeLimit<OrderEnforcing<PassiveEnvChecker<SlopeTractionEnv<SlopeTraction-v0>>>>>
    >>> obs, info = env.reset(seed=123, options={"slope": 0.0873, "slip_ratio": 0.25})
    >>> obs.round(3)  # clinometer [rad], slip meter [-], e [-], H [cm]
    array([0.087, 0.25 , 0.   , 0.   ], dtype=float32)
    >>> round(info["e_opt"], 4), round(info["H_opt"], 2)  # the optimum at this slope, slip
    (0.1667, 35.0)
    >>> obs, reward, terminated, truncated, info = env.step(np.array([1.0, 1.0], np.float32))
    >>> obs[2:].round(4)  # e and H moved at full rate
    array([0.0167, 3.5   ], dtype=float32)
    >>> terminated, truncated, info["cost"], info["termination_reason"]
    (False, False, 0.0, '')

    ## Version History

    * v0: initial version. Within v0 (see CHANGELOG.md): `info` carries every key on
      every step (`termination_reason = ""`), the float32-robust safety test and, in
      `SlopeTractionWide-v0`, the task's own optimum in `info`.
    * `SlopeTractionStable-v0` (new id, v0): the front-load-constrained task
      (`front_load_fraction`, `cost_limit`, `CONSTRAINED_INFO_KEYS`); the other ids are
      unchanged.
    * v1 of the wide and the constrained task: `SlopeTractionWide-v1` penalises the
      distance outside the safety box (a hinge: a step 1e-5 outside costs 0.06 N, not the
      588 N of v0's 0.1 per step), `SlopeTractionStable-v1` counts the cost at the
      constraint W_f ≥ f·W itself (v0: below (f − 0.002)·W); on both a step where the
      vehicle cannot run no longer ends the episode (on v0 ending it on purpose was the
      best return on steep stretches: `slope_env.hindsight` found it).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(self, render_mode: str | None = None, **kwargs: Any) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode={render_mode!r}: must be one of "
                             f"{self.metadata['render_modes']} or None")
        self.render_mode = render_mode
        self.setup: Setup = make_setup(**kwargs)
        s = self.setup
        self.observation_space = s.observation_space
        self.action_space = s.action_space
        self._renderer = None
        self._soil = 0
        self._offset = 0
        self._scalar = s.interpolator.scalar
        self._last: dict[str, Any] | None = None
        self._have_state = False
        self._terminated = False
        self._need_pair = s.clinometer_noise > 0 or s.slip_mode == "ou"
        self._key = 0
        self._pair = (0.0, 0.0)
        self._inv_knot_spacing = 1.0 / s.terrain_knot_spacing

    # -- public helpers -----------------------------------------------------------
    @property
    def table(self) -> ResponseTable:
        """The response table of the current episode's soil (``table.optimum(...)``)."""
        s = self.setup
        return s.pool.table(self._soil) if s.pool is not None else s.table  # type: ignore

    @property
    def model(self) -> Any:
        """The traction model of the current episode's soil."""
        return self.setup.models_for(self._soil)

    @property
    def soil_index(self) -> int:
        return self._soil

    # -- Gymnasium API ------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        s = self.setup
        # Check everything before touching the generator: a failed reset seeds nothing.
        opts = check_reset_options(s, options)
        super().reset(seed=check_seed(seed))
        d = reset_draws(s, self.np_random.random(HEADER), opts)
        self._key = d.key
        self._terrain_c, self._terrain_r = d.centre, d.radius
        self._knot_k, self._knot_a, self._knot_b = 0, d.knot_a, d.knot_b
        self._slip_fixed = d.slip_fixed
        self.slip_ratio = d.slip_ratio
        if s.pool is not None:
            self._soil = d.soil
            s.pool.table(self._soil)
            self._offset = self._soil * s.pool.n_nodes
        self.eccentricity, self.hook_height = place_mechanism(s, d.eccentricity, d.hook_height)
        self.position = 0.0
        self.steps = 0
        self.slope = d.slope
        self._have_state = True
        self._terminated = False
        self._draw_pair()
        _, _, info, incl = self._evaluate()
        return self._observe(incl), info

    def step(self, action):
        if not self._have_state:
            raise gym.error.ResetNeeded("call reset() before step()")
        if self._terminated:
            raise gym.error.ResetNeeded("the episode has terminated: call reset() before "
                                        "step()")
        if type(action) is np.ndarray and action.shape == (2,) and action.dtype.kind == "f":
            a0, a1 = action.tolist()
            if not (math.isfinite(a0) and math.isfinite(a1)):
                check_action(action, (2,))  # raises, naming the action
            a0 = -1.0 if a0 < -1.0 else (1.0 if a0 > 1.0 else a0)
            a1 = -1.0 if a1 < -1.0 else (1.0 if a1 > 1.0 else a1)
        else:
            a0, a1 = check_action(action, (2,)).tolist()
        s = self.setup
        e0, h0 = self.eccentricity, self.hook_height
        # The action sets the mechanism for the control period (rate-limited).
        self.eccentricity, self.hook_height = move_mechanism(s, e0, h0, a0, a1)
        # The control period: T_D acts at the slope and slip the controller observed,
        # with the mechanism it set (the reward and info describe this period).
        energy = (move_energy(s, self.slope, self.eccentricity - e0, self.hook_height - h0)
                  if s.mechanism_drive is not None else 0.0)
        reward, terminated, info, inclination = self._evaluate(energy)
        self._terminated = terminated
        # Then the vehicle advances V * dt (eq (2)) over the terrain and the slip evolves;
        # the observation reads the new slope and slip (the body pitch lags one period).
        self.position += s.wheel_speed * (1.0 - self.slip_ratio) * CONTROL_PERIOD
        self.steps += 1
        if self._need_pair:
            self._pair = normal_pair(self._key, STREAMS * self.steps + S_PAIR)
        self.slope = self._slope_at(self.position)
        if not self._slip_fixed:
            self.slip_ratio = next_slip(s, self.slip_ratio, self._pair[1], self._key,
                                        self.steps)
        return self._observe(inclination), reward, terminated, False, info

    def render(self):
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; "
                            'use gymnasium.make(..., render_mode="rgb_array")')
            return None
        if self._last is None:
            raise gym.error.ResetNeeded("call reset() before render()")
        if self._renderer is None:
            from .rendering import Renderer

            self._renderer = Renderer(self.setup)
        return self._renderer.frame(self._last)

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    # -- internals ----------------------------------------------------------------
    def _slope_at(self, x: float) -> float:
        """Terrain slope at position x [cm]: smoothstep between seeded knot values."""
        if self._terrain_r == 0.0:
            return self._terrain_c
        u = x * self._inv_knot_spacing
        if u >= self._knot_k + 1:  # crossed a knot (every ~35 steps)
            self._knot_k, self._knot_a, self._knot_b = advance_knots(
                self._key, self._knot_k, self._knot_a, self._knot_b, u)
        return terrain_slope(self._terrain_c, self._terrain_r, self._knot_a,
                                   self._knot_b, u - self._knot_k)

    def _draw_pair(self) -> None:
        """This step's (clinometer, slip innovation) standard normals."""
        if self._need_pair:
            self._pair = normal_pair(self._key, STREAMS * self.steps + S_PAIR)

    def _evaluate(self, energy: float = 0.0):
        """Interpolate (or solve) at the current state: reward, terminated, info and the
        body pitch; ``energy`` [N·cm] the move's, counted against the drawbar work."""
        s = self.setup
        if s.pool is not None:  # the soil's rows (set by a reset or a restored state)
            s.pool.table(self._soil)
        slope, slip, e, h = self.slope, self.slip_ratio, self.eccentricity, self.hook_height
        v = self._scalar(slope, slip, e, h, self._offset)
        infeasible = (exact_channels(s, v, self._soil, slope, slip, e, h) if s.exact
                      else None)
        reward, terminated, info = outcome(s, v, slope, slip, e, h, infeasible)
        if s.mechanism_drive is not None:
            reward -= energy / (s.weight * s.wheel_distance)
            info["mechanism_energy"] = energy
            info["drawbar_work"] = info["tractive_effort"] * s.wheel_distance * (1.0 - slip)
        if s.pool is not None:
            info["soil_index"] = self._soil
        self._last = last_state(info, v[_INCL], math.nan)
        return reward, terminated, info, v[_INCL]

    def _observe(self, inclination: float) -> np.ndarray:
        """The sensors at the current slope and slip: clinometer (terrain slope + body
        pitch + noise) and slip meter (+ noise), with the mechanism state e, H."""
        s = self.setup
        m = clinometer(s, self.slope, inclination, self._pair[0])
        self._last["measured_slope"] = m
        if s.slip_sensor == "speeds":
            wheel, ground = speed_readings(s, self.slip_ratio, self._key, self.steps)
            values = [m, wheel, self.eccentricity, self.hook_height, ground]
        else:
            ms = (slip_meter(s, self.slip_ratio, self._key, self.steps) if s.slip_noise
                  else self.slip_ratio)
            values = [m, ms, self.eccentricity, self.hook_height]
        if s.preview_distances:
            ahead = (terrain_ahead(self._key, self._terrain_c, self._terrain_r, self.position,
                                   s.terrain_knot_spacing, s.preview_distances)
                     if self._terrain_r != 0.0 else [self._terrain_c] * len(s.preview_distances))
            values += preview(s, ahead, self._key, self.steps)
        return np.array(values, dtype=np.float32)

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        state["_renderer"] = None
        state.pop("_scalar", None)  # a bound method of the interpolator; rebound below
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self._scalar = self.setup.interpolator.scalar
