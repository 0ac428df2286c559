"""Native vector environment: N copies of SlopeTraction stepped with batched numpy."""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import error, logger
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from ._checks import check_action, check_reset_options, check_seed
from ._core import (
    HEADER,
    INFO_KEYS,
    S_PAIR,
    STREAMS,
    advance_knots,
    clinometer,
    exact_channels,
    last_state,
    move_energy,
    move_mechanism,
    next_slip,
    outcome,
    place_mechanism,
    preview,
    reset_draws,
    slip_meter,
    speed_readings,
    terrain_ahead,
    terrain_slope,
)
from ._noise import normal_pair
from ._setup import CONTROL_PERIOD, Setup, TaskAttributes, make_setup
from .table.build import ResponseTable
from .table.grid import CH

__all__ = ["SlopeTractionVectorEnv"]


class SlopeTractionVectorEnv(TaskAttributes, VectorEnv):
    """``num_envs`` copies of :class:`~slope_env.envs.SlopeTractionEnv`, batched.

    Same keywords, spaces, rewards, ``info`` keys and episode processes as the single
    env (see its docstring); every quantity is an array over the copies and ``info``
    follows Gymnasium's vector convention (``info[key]`` an array, ``info["_" + key]``
    its mask; every key on every step, ``termination_reason`` ``""`` where a copy did
    not terminate). Its numbers equal N single envs' to float32 precision (the table is
    interpolated in float32 here: T_D within ~2.4e-4 N, observations within ~1e-6;
    tested to the tolerances of ``tests/envs/test_env_vector.py``).

    Extra keywords: ``num_envs``; ``max_episode_steps`` (truncation, 200 through the
    registration); ``autoreset_mode`` (``AutoresetMode.NEXT_STEP`` -- Gymnasium's
    default: the step after an episode ends resets that copy, ignoring its action,
    and returns reward 0 -- or ``SAME_STEP``, which resets in the same step and puts
    the last observation and info in ``info["final_obs"]``, ``info["final_info"]``, as
    used by the stable-baselines3 adapter; or ``DISABLED``).

    Seeding: ``reset(seed=s)`` seeds copy k with ``s + k`` (a list gives one seed per
    copy) and copy k then draws exactly what a single env reset with that seed draws,
    so the vector env reproduces N single envs (``SyncVectorEnv``) step for step.
    Only resets loop over copies (one generator call each); steps are pure numpy.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10,
                "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(self, num_envs: int = 1, max_episode_steps: int | None = 200,
                 render_mode: str | None = None,
                 autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
                 **kwargs: Any) -> None:
        if not (isinstance(num_envs, int | np.integer) and num_envs >= 1):
            raise ValueError(f"num_envs={num_envs!r}: needs an int >= 1")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode={render_mode!r}: must be one of "
                             f"{self.metadata['render_modes']} or None")
        if max_episode_steps is not None:
            if (isinstance(max_episode_steps, bool | np.bool_)
                    or not isinstance(max_episode_steps, int | np.integer)
                    or max_episode_steps < 1):
                raise ValueError(f"max_episode_steps={max_episode_steps!r}: must be None or "
                                 "an int >= 1")
        mode = AutoresetMode(autoreset_mode)
        self.metadata = dict(type(self).metadata, autoreset_mode=mode)
        self.autoreset_mode = mode
        self.num_envs = int(num_envs)
        self.max_episode_steps = None if max_episode_steps is None else int(max_episode_steps)
        self.render_mode = render_mode
        self.setup: Setup = make_setup(**kwargs)
        s = self.setup
        self.single_observation_space = s.observation_space
        self.single_action_space = s.action_space
        self.observation_space = batch_space(s.observation_space, self.num_envs)
        self.action_space = batch_space(s.action_space, self.num_envs)
        n = self.num_envs
        self._interp = s.interpolator
        self._rngs: list[np.random.Generator | None] = [None] * n
        self._ar = np.arange(n)
        self._key = np.zeros(n, dtype=np.uint64)
        self._need_pair = s.clinometer_noise > 0 or s.slip_mode == "ou"
        self._pair = (np.zeros(n), np.zeros(n))
        self._c = np.zeros(n)  # terrain: slope = c + r (2 q - 1), q in [0, 1]
        self._r = np.zeros(n)
        self._knot_k = np.zeros(n, dtype=np.int64)
        self._knot_a = np.zeros(n)
        self._knot_b = np.zeros(n)
        self._inv_knot_spacing = 1.0 / s.terrain_knot_spacing
        # rows: slope [rad], slip ratio [-], eccentricity [-], hook height [cm]
        self._x = np.zeros((4, n))
        self._slip_fixed = np.zeros(n, dtype=bool)
        self._any_slip_fixed = False
        self.position = np.zeros(n)
        self.steps = np.zeros(n, dtype=np.int64)
        self.soil_index = np.zeros(n, dtype=np.int64)
        self._offset = np.zeros(n, dtype=np.intp)
        self._prev_done = np.zeros(n, dtype=bool)
        self._mask_true = np.ones(n, dtype=bool)
        self._mask_true.flags.writeable = False
        self._info_masks: dict[str, np.ndarray] | None = None
        self._have_state = False
        self._last: dict[str, np.ndarray] | None = None
        self._renderer = None

    # -- public helpers -----------------------------------------------------------
    @property
    def slope(self) -> np.ndarray:
        """True terrain slope of each copy [rad] (a view of the state)."""
        return self._x[0]

    @property
    def slip_ratio(self) -> np.ndarray:
        """True slip ratio of each copy [-]."""
        return self._x[1]

    @property
    def eccentricity(self) -> np.ndarray:
        """Eccentricity e of each copy [-]."""
        return self._x[2]

    @property
    def hook_height(self) -> np.ndarray:
        """Hook height H of each copy [cm]."""
        return self._x[3]

    @property
    def table(self) -> ResponseTable:
        """The response table (randomised soil: of copy 0's soil)."""
        s = self.setup
        if s.pool is not None:
            return s.pool.table(int(self.soil_index[0]))
        return s.table  # type: ignore[return-value]

    # -- Gymnasium API ------------------------------------------------------------
    def __len__(self) -> int:
        """The number of copies (Tianshou and others size a vector env with ``len``)."""
        return self.num_envs

    def reset(self, *, seed: int | list[int | None] | None = None,
              options: dict[str, Any] | None = None):
        n = self.num_envs
        # Check everything before reseeding any copy: a failed reset seeds nothing.
        if seed is None:
            seeds: list[int | None] = [None] * n
        elif isinstance(seed, int | np.integer) and not isinstance(seed, bool | np.bool_):
            base = check_seed(seed)
            seeds = [base + k for k in range(n)]  # type: ignore[operator]
        else:
            if isinstance(seed, str | bytes) or not hasattr(seed, "__len__"):
                raise ValueError(f"seed={seed!r}: must be None, an int >= 0 or a list of "
                                 f"{n} of them")
            seeds = [check_seed(v, f"seed[{k}]") for k, v in enumerate(seed)]
            if len(seeds) != n:
                raise ValueError(f"reset(seed=list) needs {n} seeds, got {len(seeds)}")
        options = dict(options) if options else {}
        mask = options.pop("reset_mask", None)
        if mask is None:
            idx = self._ar
        else:
            mask = np.asarray(mask)
            if mask.shape != (n,) or mask.dtype != np.bool_ or not mask.any():
                raise ValueError("options['reset_mask'] must be a bool array of shape "
                                 f"({n},) with at least one True")
            if not self._have_state and not mask.all():
                raise error.ResetNeeded("the first reset must reset every copy")
            idx = np.flatnonzero(mask)
        opts = check_reset_options(self.setup, options)
        if isinstance(seed, int | np.integer):
            self._np_random, self._np_random_seed = seeding.np_random(int(seed))
        for k in idx:
            if seeds[k] is not None or self._rngs[k] is None:
                self._rngs[k], _ = seeding.np_random(seeds[k])
        self._reset_envs(idx, opts)
        self._have_state = True
        self._prev_done[idx] = False
        _, _, info, incl = self._evaluate()
        obs = self._observe(incl)
        self._last["measured_slope"] = obs[:, 0]
        return obs, info

    def step(self, actions):
        if not self._have_state:
            raise error.ResetNeeded("call reset() before step()")
        a = check_action(actions, (self.num_envs, 2), "actions")
        mode = self.autoreset_mode
        # The control period: T_D acts at the slope and slip each controller observed,
        # with the mechanism it set; then the world moves and the sensors read the new
        # slope and slip (the body pitch lags one period). Same order as the single env.
        x = self._x
        s = self.setup
        e0, h0 = x[2].copy(), x[3].copy()
        x[2], x[3] = move_mechanism(s, x[2], x[3], a[:, 0], a[:, 1])
        energy = (move_energy(s, x[0], x[2] - e0, x[3] - h0)
                  if s.mechanism_drive is not None else None)
        reward, terminated, info, inclination = self._evaluate(energy)
        if mode == AutoresetMode.NEXT_STEP:
            done = self._prev_done
            any_done = bool(done.any())
            self._move()
            obs = self._observe(inclination)
            self._last["measured_slope"] = obs[:, 0]
            if any_done:
                self._reset_envs(np.flatnonzero(done), {})
                _, _, info_r, incl_r = self._evaluate()
                obs[done] = self._observe(incl_r)[done]
                info = self._merge_info(info, info_r, done)
            truncated = self._truncated()
            if any_done:
                reward[done] = 0.0
                terminated[done] = False
                truncated[done] = False
            self._prev_done = terminated | truncated
            return obs, reward, terminated, truncated, info
        self._move()
        obs = self._observe(inclination)
        self._last["measured_slope"] = obs[:, 0]
        truncated = self._truncated()
        if mode == AutoresetMode.SAME_STEP:
            done = terminated | truncated
            if done.any():
                idx = np.flatnonzero(done)
                final_obs = np.full(self.num_envs, None, dtype=object)
                for k in idx:
                    final_obs[k] = obs[k].copy()
                final_info: dict[str, Any] = {}
                for key, val in info.items():
                    if key.startswith("_"):
                        continue
                    arr = np.zeros_like(val) if val.dtype != object else np.full(
                        self.num_envs, None, dtype=object)
                    arr[idx] = val[idx]
                    final_info[key] = arr
                    final_info["_" + key] = done & info["_" + key]
                self._reset_envs(idx, {})
                _, _, info_r, incl_r = self._evaluate()
                obs[done] = self._observe(incl_r)[done]
                info = self._merge_info(info, info_r, done)
                info["final_obs"], info["_final_obs"] = final_obs, done.copy()
                info["final_info"], info["_final_info"] = final_info, done.copy()
        return obs, reward, terminated, truncated, info

    def _merge_info(self, info: dict, info_r: dict, rows: np.ndarray) -> dict:
        """``info`` with the rows ``rows`` taken from ``info_r`` (copies just reset)."""
        return {key: (val if key.startswith("_") else np.where(rows, info_r[key], val))
                for key, val in info.items()}

    def render(self):
        if self.render_mode is None:
            logger.warn("render() called without a render_mode; "
                        'use gymnasium.make_vec(..., render_mode="rgb_array")')
            return None
        if self._last is None:
            raise error.ResetNeeded("call reset() before render()")
        if self._renderer is None:
            from .rendering import Renderer

            self._renderer = Renderer(self.setup)
        last = self._last
        frames = []
        for k in range(self.num_envs):
            info = {key: float(last["info"][key][k]) for key in INFO_KEYS}
            frames.append(self._renderer.frame(last_state(
                info, float(last["inclination"][k]), float(last["measured_slope"][k]))))
        return tuple(frames)

    def close_extras(self, **kwargs: Any) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        state["_renderer"] = None
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self._mask_true = np.ones(self.num_envs, dtype=bool)
        self._mask_true.flags.writeable = False
        self._info_masks = None

    # -- internals ----------------------------------------------------------------
    def _truncated(self) -> np.ndarray:
        if self.max_episode_steps is None:
            return np.zeros(self.num_envs, dtype=bool)
        return self.steps >= self.max_episode_steps

    def _slope_at(self, x: np.ndarray) -> np.ndarray:
        """Terrain slope of every copy at positions x [cm] (see the single env)."""
        u = x * self._inv_knot_spacing
        k, a, b = advance_knots(self._key, self._knot_k, self._knot_a, self._knot_b, u)
        return terrain_slope(self._c, self._r, a, b, u - k)

    def _reset_envs(self, idx: np.ndarray, opts: dict[str, float]) -> None:
        s = self.setup
        hdr = np.empty((len(idx), HEADER))
        for j, k in enumerate(idx):
            rng = self._rngs[k]
            if rng is None:
                rng, _ = seeding.np_random(None)
                self._rngs[k] = rng
            hdr[j] = rng.random(HEADER)
        d = reset_draws(s, hdr, opts)
        self._key[idx] = d.key
        self._knot_k[idx] = 0
        self._knot_a[idx], self._knot_b[idx] = d.knot_a, d.knot_b
        self._c[idx], self._r[idx] = d.centre, d.radius
        self.slip_ratio[idx] = d.slip_ratio
        self._slip_fixed[idx] = d.slip_fixed
        if s.pool is not None:
            s.pool.ensure(d.soil)
            self.soil_index[idx] = d.soil
            self._offset[idx] = d.soil * s.pool.n_nodes
        self.eccentricity[idx], self.hook_height[idx] = place_mechanism(
            s, d.eccentricity, d.hook_height)
        self.position[idx] = 0.0
        self.steps[idx] = 0
        self.slope[idx] = d.slope
        self._any_slip_fixed = bool(self._slip_fixed.any())
        if self._need_pair:
            za, zb = normal_pair(self._key[idx], np.full(len(idx), S_PAIR))
            self._pair[0][idx], self._pair[1][idx] = za, zb

    def _move(self) -> None:
        """Move the world one control period (all copies; copies about to be reset are
        overwritten afterwards)."""
        s = self.setup
        x = self._x
        slip = x[1].copy()
        self.position += s.wheel_speed * CONTROL_PERIOD * (1.0 - slip)
        self.steps += 1
        x[0] = self._slope_at(self.position)
        if self._need_pair:
            self._pair = normal_pair(self._key, self.steps * STREAMS + S_PAIR)
        new = next_slip(s, slip, self._pair[1], self._key, self.steps)
        x[1] = np.where(self._slip_fixed, slip, new) if self._any_slip_fixed else new

    def _evaluate(self, energy: np.ndarray | None = None):
        """Interpolate (or solve) at every copy's state: reward, terminated, info and the
        body pitch; ``energy`` [N·cm] each copy's move, counted against the drawbar work."""
        s = self.setup
        if s.pool is not None:  # the copies' soils (set by a reset or a restored state)
            s.pool.ensure(self.soil_index)
        state = self._x.copy()  # the info arrays must not change with later steps
        v = self._interp.batch4(state, self._offset if s.pool is not None else 0)
        infeasible = (exact_channels(s, v, self.soil_index, *state) if s.exact
                      else None)
        reward, terminated, info = outcome(s, v, *state, infeasible=infeasible)
        if s.mechanism_drive is not None:
            energy = np.zeros(self.num_envs) if energy is None else energy
            reward = reward - energy / (s.weight * s.wheel_distance)
            info["mechanism_energy"] = energy
            info["drawbar_work"] = info["tractive_effort"] * s.wheel_distance * (1.0 - state[1])
        if s.pool is not None:
            info["soil_index"] = self.soil_index.copy()
        if self._info_masks is None:  # the keys are fixed per env
            self._info_masks = {"_" + key: self._mask_true for key in info}
        info.update(self._info_masks)
        incl = v[CH["inclination"]]
        self._last = last_state(info, incl, None)
        return reward, terminated, info, incl

    def _observe(self, inclination: np.ndarray) -> np.ndarray:
        """Every copy's sensors at its current slope and slip: clinometer (terrain slope +
        body pitch + noise), slip meter (+ noise), and the mechanism state e, H."""
        s = self.setup
        state = self._x
        if s.slip_sensor == "meter" and not s.preview_distances:
            obs = state.T.astype(np.float32, order="C")
        else:
            obs = np.empty((self.num_envs, s.observation_space.shape[0]), dtype=np.float32)
            obs[:, :4] = state.T
        obs[:, 0] = clinometer(s, state[0], inclination, self._pair[0])
        if s.slip_sensor == "speeds":
            obs[:, 1], obs[:, 4] = speed_readings(s, state[1], self._key, self.steps)
        elif s.slip_noise:
            obs[:, 1] = slip_meter(s, state[1], self._key, self.steps)
        if s.preview_distances:
            ahead = terrain_ahead(self._key, self._c, self._r, self.position,
                                  s.terrain_knot_spacing, s.preview_distances)
            obs[:, 5 if s.slip_sensor == "speeds" else 4:] = preview(s, ahead, self._key,
                                                                     self.steps)
        return obs
