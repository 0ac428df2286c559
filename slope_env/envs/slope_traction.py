"""SlopeTraction: set a rear-wheel-drive vehicle's centre of gravity and hook height on a
weak sandy slope for the most effective tractive effort (Muro & Shigematsu)."""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np

from . import _core
from ._core import Setup, check_reset_options, make_setup
from .table import CH, MODEL_CHANNELS, ResponseTable, robust_solve

__all__ = ["SlopeTractionEnv"]

_TD, _WF, _WR, _SF, _SR, _SKID, _INCL, _FEAS, _EO, _HO, _TO = range(11)


class SlopeTractionEnv(gym.Env[np.ndarray, np.ndarray]):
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

    1. Termination: the model says the vehicle cannot run at the reached state (an axle
       load ≤ 0); `info["termination_reason"]` is `"front_axle_unloaded"` or
       `"rear_axle_unloaded"`.
    2. Termination (only with `terminate_on_safety_violation=True`): e or H outside the
       safety box; reason `"safety_limit"`.
    3. Truncation: 200 steps (`max_episode_steps` of the registration).

    ## Info

    Floats, at the state reached (also returned by `reset`, at the initial state):
    `tractive_effort` T_D [N]; `e_opt` [-], `H_opt` [cm], `T_D_opt` [N], the model's
    optimum over the safety box |e| ≤ 1/6, 0 ≤ H ≤ 35 cm at the current true slope and
    slip (`table.optimum`); `regret` = T_D_opt − T_D [N]; `front_load` W_f, `rear_load` W_r
    [N]; `front_sinkage` s_f, `rear_sinkage` s_r [cm]; `front_skid` i_f0 [-]; `cost`
    (1.0 if e or H is outside the safety box or the state is infeasible, else 0.0);
    `slope` β (true terrain slope) [rad]; `slip_ratio` (true) [-]; `eccentricity` [-];
    `hook_height` [cm]. On termination also `termination_reason` (str). Randomised-soil
    envs add `soil_index` (int).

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
    | `table_spacing` | `None` | override the table's node spacings (dict per axis) |
    | `cache_dir` | `None` | table cache directory (default `$SLOPE_ENV_CACHE`) |

    Registered ids: `SlopeTraction-v0` (defaults), `SlopeTractionWide-v0` (the mechanism
    range of Table 2, e ∈ [−0.3, 0.3], H ∈ [0, 60] cm, `safety_penalty=0.1`: leaving
    the safety box is allowed but sets `cost` = 1 and costs 0.1 per step; the optimum in
    `info` stays the safety-box one), `SlopeTractionRandomSoil-v0` (`random_soil=True`).

    ## Vectorized environment

    `gymnasium.make_vec(id, num_envs=N, vectorization_mode="vector_entry_point")` gives
    `slope_env.envs.SlopeTractionVectorEnv`, stepping all copies with batched numpy (next-
    step autoreset; identical to N single envs with seeds seed, seed+1, ...).
    `slope_env.envs.sb3.SB3VecEnv` adapts it to stable-baselines3.

    ## Version History

    * v0: initial version.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(self, render_mode: str | None = None, **kwargs: Any) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode={render_mode!r}: must be one of "
                             f"{self.metadata['render_modes']} or None")
        self.render_mode = render_mode
        self._kwargs = dict(kwargs)
        self.setup: Setup = make_setup(**kwargs)
        s = self.setup
        self.observation_space = s.observation_space
        self.action_space = s.action_space
        _core.expose(self, s)
        self._renderer = None
        self._obs_lo = [float(v) for v in s.observation_space.low]
        self._obs_hi = [float(v) for v in s.observation_space.high]
        self._soil = 0
        self._offset = 0
        self._interp = (s.pool.interpolator if s.pool is not None
                        else s.table.interpolator)  # type: ignore[union-attr]
        self._last: dict[str, Any] | None = None
        self._have_state = False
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
        super().reset(seed=seed)
        s = self.setup
        opts = check_reset_options(s, options)
        hdr = self.np_random.random(_core.HEADER)
        self._key = _core.episode_key(float(hdr[_core.H_KEY_HI]), float(hdr[_core.H_KEY_LO]))
        lo, hi = s.slope_range
        if "slope" in opts:
            self._terrain_c, self._terrain_r = opts["slope"], 0.0
        else:
            self._terrain_c, self._terrain_r = 0.5 * (lo + hi), 0.5 * (hi - lo)
        self._knot_k = 0
        self._knot_a, self._knot_b = _core.knot(self._key, 0), _core.knot(self._key, 1)
        self._slip_fixed = "slip_ratio" in opts
        self.slip_ratio = opts.get("slip_ratio", float(_core.slip_level(
            s.slip_mode, s.slip_range, float(hdr[_core.H_SLIP0]))))
        if s.pool is not None:
            self._soil = min(int(hdr[_core.H_SOIL] * len(s.pool)), len(s.pool) - 1)
            s.pool.table(self._soil)
            self._offset = self._soil * s.pool.n_nodes
        e0, h0 = _core.initial_mechanism(s, float(hdr[_core.H_E0]), float(hdr[_core.H_H0]))
        self.eccentricity = opts.get("eccentricity", e0)
        self.hook_height = opts.get("hook_height", h0)
        self.position = 0.0
        self.steps = 0
        self.slope = self._slope_at(0.0)
        self._have_state = True
        self._draw_pair()
        obs, _, _, info = self._evaluate()
        if s.pool is not None:
            info["soil_index"] = self._soil
        return obs, info

    def step(self, action):
        if not self._have_state:
            raise gym.error.ResetNeeded("call reset() before step()")
        a0, a1 = self._check_action(action)
        s = self.setup
        # The action sets the mechanism for the control period (rate-limited).
        e = self.eccentricity + a0 * s.eccentricity_rate
        elo, ehi = s.eccentricity_range
        self.eccentricity = elo if e < elo else (ehi if e > ehi else e)
        h = self.hook_height + a1 * s.hook_height_rate
        hlo, hhi = s.hook_height_range
        self.hook_height = hlo if h < hlo else (hhi if h > hhi else h)
        # The control period: T_D acts at the slope and slip the controller observed,
        # with the mechanism it set (the reward and info describe this period).
        _, reward, terminated, info = self._evaluate(observe=False)
        inclination = self._last["inclination"]
        # Then the vehicle advances V * dt (eq (2)) over the terrain and the slip evolves;
        # the observation reads the new slope and slip (the body pitch lags one period).
        self.position += s.wheel_speed * (1.0 - self.slip_ratio) * _core.CONTROL_PERIOD
        self.steps += 1
        self._draw_pair()
        self.slope = self._slope_at(self.position)
        if not self._slip_fixed:
            self.slip_ratio = self._next_slip(self.slip_ratio)
        obs = self._observe(inclination)
        self._last["measured_slope"] = float(obs[0])
        if s.pool is not None:
            info["soil_index"] = self._soil
        return obs, reward, terminated, False, info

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
    def _check_action(self, action) -> tuple[float, float]:
        if isinstance(action, np.ndarray) and action.shape == (2,):
            a0, a1 = action.tolist()
        else:
            arr = np.asarray(action)
            if arr.shape != (2,):
                raise ValueError(f"action must have shape (2,) (a0 for e, a1 for H), got "
                                 f"shape {arr.shape}: {action!r}")
            try:
                a0, a1 = (float(v) for v in arr)
            except (TypeError, ValueError) as err:
                raise ValueError(f"action entries must be numbers, got {action!r}") from err
        if not (math.isfinite(a0) and math.isfinite(a1)):
            raise ValueError(f"action entries must be finite (no NaN or inf), got {action!r}")
        a0 = -1.0 if a0 < -1.0 else (1.0 if a0 > 1.0 else a0)
        a1 = -1.0 if a1 < -1.0 else (1.0 if a1 > 1.0 else a1)
        return a0, a1

    def _slope_at(self, x: float) -> float:
        """Terrain slope at position x [cm]: smoothstep between seeded knot values."""
        if self._terrain_r == 0.0:
            return self._terrain_c
        u = x * self._inv_knot_spacing
        k = self._knot_k
        if u >= k + 1:
            k_new = int(u)
            a = self._knot_b if k_new == k + 1 else _core.knot(self._key, k_new)
            self._knot_k, self._knot_a = k_new, a
            self._knot_b = _core.knot(self._key, k_new + 1)
            k = k_new
        q = _core.smooth_profile(self._knot_a, self._knot_b, u - k)
        return self._terrain_c + self._terrain_r * (2.0 * q - 1.0)

    def _draw_pair(self) -> None:
        """This step's (clinometer, slip innovation) standard normals."""
        if self._need_pair:
            self._pair = _core.normal_pair(self._key, _core.STREAMS * self.steps + _core.S_PAIR)

    def _next_slip(self, slip: float) -> float:
        s = self.setup
        lo, hi = s.slip_range
        mode = s.slip_mode
        c = _core.STREAMS * self.steps
        if mode == "ou":
            z = self._pair[1]
            slip = slip + _core.OU_THETA * (0.5 * (lo + hi) - slip) + s.ou_sigma * z
            if slip > hi:
                slip = 2.0 * hi - slip
            if slip < lo:
                slip = 2.0 * lo - slip
            return lo if slip < lo else (hi if slip > hi else slip)
        if (mode in ("steps", "log_steps")
                and _core.uniform(self._key, c + _core.S_JUMP) < _core.STEP_JUMP_PROB):
            return float(_core.slip_level(mode, s.slip_range,
                                          _core.uniform(self._key, c + _core.S_LEVEL)))
        return slip

    def _evaluate(self, observe: bool = True):
        """Interpolate (or solve) at the current state: obs (None unless ``observe``),
        reward, terminated, info."""
        s = self.setup
        slope, slip, e, h = self.slope, self.slip_ratio, self.eccentricity, self.hook_height
        v = self._interp.scalar(slope, slip, e, h, self._offset)
        feasible = v[_FEAS] > 0.5 and v[_WF] > 0.0 and v[_WR] > 0.0
        if s.exact:
            st = robust_solve(self.model, slope, e, h, slip)
            feasible = bool(st["feasible"][0])
            if feasible:
                for name in MODEL_CHANNELS[:-1]:
                    v[CH[name]] = float(st[name][0])
        td = v[_TD]
        sel, seh = s.safety_eccentricity_range
        shl, shh = s.safety_hook_height_range
        outside = e < sel - 1e-9 or e > seh + 1e-9 or h < shl - 1e-9 or h > shh + 1e-9
        cost = 1.0 if (outside or not feasible) else 0.0
        terminated = False
        info: dict[str, Any] = {
            "tractive_effort": td, "e_opt": v[_EO], "H_opt": v[_HO], "T_D_opt": v[_TO],
            "regret": v[_TO] - td, "front_load": v[_WF], "rear_load": v[_WR],
            "front_sinkage": v[_SF], "rear_sinkage": v[_SR], "front_skid": v[_SKID],
            "cost": cost, "slope": slope, "slip_ratio": slip, "eccentricity": e,
            "hook_height": h,
        }
        if not feasible:
            reward = s.infeasible_reward
            terminated = True
            info["termination_reason"] = _core.termination_reason(v[_WF], v[_WR])
        else:
            reward = td / s.weight
            if outside:
                reward -= s.safety_penalty
                if s.terminate_on_safety_violation:
                    terminated = True
                    info["termination_reason"] = "safety_limit"
        obs = self._observe(v[_INCL]) if observe else None
        m = float(obs[0]) if observe else float("nan")
        self._last = {"info": info, "inclination": v[_INCL], "measured_slope": m}
        return obs, reward, terminated, info

    def _observe(self, inclination: float) -> np.ndarray:
        """The sensors at the current slope and slip: clinometer (terrain slope + body
        pitch + noise) and slip meter (+ noise), with the mechanism state e, H."""
        s = self.setup
        m = self.slope + inclination + s.clinometer_noise * self._pair[0]
        m = self._obs_lo[0] if m < self._obs_lo[0] else (self._obs_hi[0] if m > self._obs_hi[0]
                                                         else m)
        slip = self.slip_ratio
        if s.slip_noise:
            ms = slip + s.slip_noise * _core.normal_pair(
                self._key, _core.STREAMS * self.steps + _core.S_METER)[0]
            ms = 0.0 if ms < 0.0 else (1.0 if ms > 1.0 else ms)
        else:
            ms = slip
        return np.array((m, ms, self.eccentricity, self.hook_height), dtype=np.float32)

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        state["_renderer"] = None
        return state
