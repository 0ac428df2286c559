"""Native vector environment: N copies of SlopeTraction stepped with batched numpy."""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import error, logger
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from . import _core
from ._core import (
    INFO_KEYS,
    Setup,
    check_reset_options,
    make_setup,
)
from .table import CH, MODEL_CHANNELS, ResponseTable, robust_solve

__all__ = ["SlopeTractionVectorEnv"]


class SlopeTractionVectorEnv(VectorEnv):
    """``num_envs`` copies of :class:`~slope_env.envs.SlopeTractionEnv`, batched.

    Same keywords, spaces, rewards, ``info`` keys and episode processes as the single
    env (see its docstring); every quantity is an array over the copies and ``info``
    follows Gymnasium's vector convention (``info[key]`` an array, ``info["_" + key]``
    its mask; ``termination_reason`` present only when some copy terminated).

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
        mode = AutoresetMode(autoreset_mode)
        self.metadata = dict(type(self).metadata, autoreset_mode=mode)
        self.autoreset_mode = mode
        self.num_envs = int(num_envs)
        self.max_episode_steps = (None if max_episode_steps is None or max_episode_steps < 0
                                  else int(max_episode_steps))
        self.render_mode = render_mode
        self._kwargs = dict(kwargs)
        self.setup: Setup = make_setup(**kwargs)
        s = self.setup
        self.single_observation_space = s.observation_space
        self.single_action_space = s.action_space
        self.observation_space = batch_space(s.observation_space, self.num_envs)
        self.action_space = batch_space(s.action_space, self.num_envs)
        _core.expose(self, s)
        n = self.num_envs
        self._interp = (s.pool.interpolator if s.pool is not None
                        else s.table.interpolator)  # type: ignore[union-attr]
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
        self._rates = np.array([[s.eccentricity_rate], [s.hook_height_rate]])
        self._mech_lo = np.array([[s.eccentricity_range[0]], [s.hook_height_range[0]]])
        self._mech_hi = np.array([[s.eccentricity_range[1]], [s.hook_height_range[1]]])
        self._can_leave_box = (
            s.eccentricity_range[0] < s.safety_eccentricity_range[0] - 1e-9
            or s.eccentricity_range[1] > s.safety_eccentricity_range[1] + 1e-9
            or s.hook_height_range[0] < s.safety_hook_height_range[0] - 1e-9
            or s.hook_height_range[1] > s.safety_hook_height_range[1] + 1e-9)
        self.position = np.zeros(n)
        self.steps = np.zeros(n, dtype=np.int64)
        self.soil_index = np.zeros(n, dtype=np.int64)
        self._offset = np.zeros(n, dtype=np.intp)
        self._prev_done = np.zeros(n, dtype=bool)
        self._mask_true = np.ones(n, dtype=bool)
        self._mask_true.flags.writeable = False
        self._mask_false = np.zeros(n, dtype=bool)
        self._mask_false.flags.writeable = False
        self._obs_lo = s.observation_space.low.astype(np.float64)
        self._obs_hi = s.observation_space.high.astype(np.float64)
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
        """The response table (randomised soil: of copy 0's soil; see ``tables``)."""
        s = self.setup
        if s.pool is not None:
            return s.pool.table(int(self.soil_index[0]))
        return s.table  # type: ignore[return-value]

    def table_of(self, k: int) -> ResponseTable:
        """The response table of copy ``k``'s current soil."""
        s = self.setup
        return s.pool.table(int(self.soil_index[k])) if s.pool is not None else s.table

    # -- Gymnasium API ------------------------------------------------------------
    def reset(self, *, seed: int | list[int | None] | None = None,
              options: dict[str, Any] | None = None):
        n = self.num_envs
        if seed is None:
            seeds: list[int | None] = [None] * n
        elif isinstance(seed, int | np.integer):
            seeds = [int(seed) + k for k in range(n)]
            self._np_random, self._np_random_seed = seeding.np_random(int(seed))
        else:
            seeds = list(seed)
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
        for k in idx:
            if seeds[k] is not None or self._rngs[k] is None:
                self._rngs[k], _ = seeding.np_random(seeds[k])
        self._reset_envs(idx, check_reset_options(self.setup, options))
        self._have_state = True
        self._prev_done[idx] = False
        obs, _, _, info = self._evaluate()
        return obs, info

    def step(self, actions):
        if not self._have_state:
            raise error.ResetNeeded("call reset() before step()")
        a = self._check_actions(actions)
        mode = self.autoreset_mode
        # The control period: T_D acts at the slope and slip each controller observed,
        # with the mechanism it set; then the world moves and the sensors read the new
        # slope and slip (the body pitch lags one period). Same order as the single env.
        self._apply(a)
        _, reward, terminated, info = self._evaluate(observe=False)
        inclination = self._last["inclination"]
        if mode == AutoresetMode.NEXT_STEP:
            done = self._prev_done
            any_done = bool(done.any())
            self._move(~done if any_done else None)
            obs = self._observe(inclination)
            self._last["measured_slope"] = obs[:, 0]
            if any_done:
                self._reset_envs(np.flatnonzero(done), {})
                obs_r, _, _, info_r = self._evaluate()
                obs[done] = obs_r[done]
                info = self._merge_info(info, info_r, done)
            truncated = self._truncated()
            if any_done:
                reward[done] = 0.0
                terminated[done] = False
                truncated[done] = False
            self._prev_done = terminated | truncated
            return obs, reward, terminated, truncated, info
        self._move(None)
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
                obs_r, _, _, info_r = self._evaluate()
                obs[done] = obs_r[done]
                info = self._merge_info(info, info_r, done)
                info["final_obs"], info["_final_obs"] = final_obs, done.copy()
                info["final_info"], info["_final_info"] = final_info, done.copy()
        return obs, reward, terminated, truncated, info

    def _merge_info(self, info: dict, info_r: dict, rows: np.ndarray) -> dict:
        """``info`` with the rows ``rows`` taken from ``info_r`` (copies just reset)."""
        out: dict[str, Any] = {}
        for key, val in info.items():
            if key.startswith("_") or key == "termination_reason":
                continue
            out[key] = np.where(rows, info_r[key], val)
            out["_" + key] = info["_" + key]
        if "termination_reason" in info:
            keep = info["_termination_reason"] & ~rows
            if keep.any():
                reason = info["termination_reason"].copy()
                reason[rows] = None
                out["termination_reason"], out["_termination_reason"] = reason, keep
        return out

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
        frames = []
        for k in range(self.num_envs):
            info = {key: float(self._last[key][k]) for key in INFO_KEYS}
            frames.append(self._renderer.frame({
                "info": info, "inclination": float(self._last["inclination"][k]),
                "measured_slope": float(self._last["measured_slope"][k])}))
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
        self._mask_false = np.zeros(self.num_envs, dtype=bool)
        self._mask_false.flags.writeable = False

    # -- internals ----------------------------------------------------------------
    def _check_actions(self, actions) -> np.ndarray:
        try:
            a = np.array(actions, dtype=np.float64)
        except (TypeError, ValueError) as err:
            raise ValueError(f"actions must be numbers of shape ({self.num_envs}, 2), got "
                             f"{actions!r}") from err
        if a.shape != (self.num_envs, 2):
            raise ValueError(f"actions must have shape ({self.num_envs}, 2) (a0 for e, a1 for "
                             f"H per copy), got shape {a.shape}")
        if not np.isfinite(a).all():
            bad = np.flatnonzero(~np.isfinite(a).all(axis=1))
            raise ValueError(f"actions must be finite (no NaN or inf); copies {bad[:10].tolist()}"
                             " have non-finite entries")
        np.maximum(a, -1.0, out=a)
        np.minimum(a, 1.0, out=a)
        return a

    def _truncated(self) -> np.ndarray:
        if self.max_episode_steps is None:
            return np.zeros(self.num_envs, dtype=bool)
        return self.steps >= self.max_episode_steps

    def _slope_at(self, x: np.ndarray, idx=slice(None)) -> np.ndarray:
        """Terrain slope of copies ``idx`` at positions x [cm] (see the single env)."""
        u = x * self._inv_knot_spacing
        k = self._knot_k[idx]
        crossed = u >= k + 1
        if crossed.any():
            j = np.flatnonzero(crossed)
            sel = j if isinstance(idx, slice) else idx[j]
            k_new = u[j].astype(np.int64)
            step_one = k_new == k[j] + 1
            a = np.where(step_one, self._knot_b[sel], _core.knots(self._key[sel], k_new))
            self._knot_k[sel], self._knot_a[sel] = k_new, a
            self._knot_b[sel] = _core.knots(self._key[sel], k_new + 1)
            k = self._knot_k[idx]
        f = u - k
        a = self._knot_a[idx]
        q = a + (self._knot_b[idx] - a) * (f * f * (3.0 - 2.0 * f))
        return self._c[idx] + self._r[idx] * (2.0 * q - 1.0)

    def _reset_envs(self, idx: np.ndarray, opts: dict[str, float]) -> None:
        s = self.setup
        m = len(idx)
        hdr = np.empty((m, _core.HEADER))
        for j, k in enumerate(idx):
            rng = self._rngs[k]
            if rng is None:
                rng, _ = seeding.np_random(None)
                self._rngs[k] = rng
            hdr[j] = rng.random(_core.HEADER)
        self._key[idx] = _core.episode_keys(hdr[:, _core.H_KEY_HI], hdr[:, _core.H_KEY_LO])
        self._knot_k[idx] = 0
        self._knot_a[idx] = _core.knots(self._key[idx], np.zeros(m, dtype=np.int64))
        self._knot_b[idx] = _core.knots(self._key[idx], np.ones(m, dtype=np.int64))
        lo, hi = s.slope_range
        if "slope" in opts:
            self._c[idx], self._r[idx] = opts["slope"], 0.0
        else:
            self._c[idx], self._r[idx] = 0.5 * (lo + hi), 0.5 * (hi - lo)
        if "slip_ratio" in opts:
            self.slip_ratio[idx] = opts["slip_ratio"]
            self._slip_fixed[idx] = True
        else:
            self.slip_ratio[idx] = _core.slip_level(s.slip_mode, s.slip_range,
                                                    hdr[:, _core.H_SLIP0])
            self._slip_fixed[idx] = False
        if s.pool is not None:
            k = np.minimum((hdr[:, _core.H_SOIL] * len(s.pool)).astype(np.int64),
                           len(s.pool) - 1)
            s.pool.ensure(k)
            self.soil_index[idx] = k
            self._offset[idx] = k * s.pool.n_nodes
        e0, h0 = _core.initial_mechanism(s, hdr[:, _core.H_E0], hdr[:, _core.H_H0])
        self.eccentricity[idx] = opts.get("eccentricity", e0)
        self.hook_height[idx] = opts.get("hook_height", h0)
        self.position[idx] = 0.0
        self.steps[idx] = 0
        self.slope[idx] = self._slope_at(np.zeros(m), idx)
        self._any_slip_fixed = bool(self._slip_fixed.any())
        if self._need_pair:
            za, zb = _core.normal_pairs(self._key[idx], np.full(m, _core.S_PAIR))
            self._pair[0][idx], self._pair[1][idx] = za, zb

    def _apply(self, a: np.ndarray) -> None:
        """Move every copy's mechanism (e, H) by its rate-limited action, clipped."""
        mech = self._x[2:]
        mech += a.T * self._rates
        np.maximum(mech, self._mech_lo, out=mech)
        np.minimum(mech, self._mech_hi, out=mech)

    def _move(self, active: np.ndarray | None) -> None:
        """Move the world one control period (all copies; copies about to be reset are
        overwritten afterwards, but draw nothing)."""
        s = self.setup
        x = self._x
        slip = x[1].copy()
        self.position += s.wheel_speed * _core.CONTROL_PERIOD * (1.0 - slip)
        steps = self.steps
        steps += 1
        counter = steps * _core.STREAMS
        x[0] = self._slope_at(self.position)
        lo, hi = s.slip_range
        if self._need_pair:
            self._pair = _core.normal_pairs(self._key, counter + _core.S_PAIR)
        if s.slip_mode == "ou":
            z = self._pair[1]
            new = slip + _core.OU_THETA * (0.5 * (lo + hi) - slip) + s.ou_sigma * z
            new = np.where(new > hi, 2.0 * hi - new, new)
            new = np.where(new < lo, 2.0 * lo - new, new)
            np.maximum(new, lo, out=new)
            np.minimum(new, hi, out=new)
        elif s.slip_mode in ("steps", "log_steps"):
            jump = _core.uniforms(self._key, counter + _core.S_JUMP) < _core.STEP_JUMP_PROB
            level = _core.slip_level(s.slip_mode, s.slip_range,
                                     _core.uniforms(self._key, counter + _core.S_LEVEL))
            new = np.where(jump, level, slip)
        else:
            new = slip
        x[1] = np.where(self._slip_fixed, slip, new) if self._any_slip_fixed else new

    def _evaluate(self, observe: bool = True):
        """Interpolate (or solve) at every copy's state: obs (None unless ``observe``),
        reward, terminated, info."""
        s = self.setup
        state = self._x.copy()  # the info arrays must not change with later steps
        slope, slip, e, h = state
        v = self._interp.batch4(state, self._offset if s.pool is not None else 0)
        wf, wr = v[CH["front_load"]], v[CH["rear_load"]]
        feasible = (v[CH["feasible"]] > 0.5) & (wf > 0.0) & (wr > 0.0)
        if s.exact:
            feasible = self._solve_exact(v, feasible)
        td, to = v[CH["tractive_effort"]], v[CH["T_D_opt"]]
        infeasible = ~feasible
        if self._can_leave_box:
            sel, seh = s.safety_eccentricity_range
            shl, shh = s.safety_hook_height_range
            outside = (e < sel - 1e-9) | (e > seh + 1e-9) | (h < shl - 1e-9) | (
                h > shh + 1e-9)
            cost = (outside | infeasible).astype(np.float64)
        else:
            outside = self._mask_false
            cost = infeasible.astype(np.float64)
        reward = td / s.weight
        if s.safety_penalty and self._can_leave_box:
            reward -= s.safety_penalty * outside
        info: dict[str, Any] = {
            "tractive_effort": td, "e_opt": v[CH["e_opt"]], "H_opt": v[CH["H_opt"]],
            "T_D_opt": to, "regret": to - td, "front_load": wf, "rear_load": wr,
            "front_sinkage": v[CH["front_sinkage"]], "rear_sinkage": v[CH["rear_sinkage"]],
            "front_skid": v[CH["front_skid"]], "cost": cost, "slope": slope,
            "slip_ratio": slip, "eccentricity": e, "hook_height": h,
        }
        mask = self._mask_true
        for key in INFO_KEYS:
            info["_" + key] = mask
        if s.pool is not None:
            info["soil_index"] = self.soil_index.copy()
            info["_soil_index"] = mask
        terminated = infeasible
        if s.terminate_on_safety_violation:
            terminated = terminated | outside
        if terminated.any():
            reward[infeasible] = s.infeasible_reward
            reason = np.full(self.num_envs, None, dtype=object)
            reason[terminated & outside] = "safety_limit"
            reason[infeasible & (wf <= wr)] = "front_axle_unloaded"
            reason[infeasible & (wf > wr)] = "rear_axle_unloaded"
            info["termination_reason"] = reason
            info["_termination_reason"] = terminated.copy()
        obs = self._observe(v[CH["inclination"]]) if observe else None
        self._last = dict(info, inclination=v[CH["inclination"]],
                          measured_slope=obs[:, 0] if observe else None)
        return obs, reward, terminated, info

    def _observe(self, inclination: np.ndarray) -> np.ndarray:
        """Every copy's sensors at its current slope and slip: clinometer (terrain slope +
        body pitch + noise), slip meter (+ noise), and the mechanism state e, H."""
        s = self.setup
        state = self._x
        m = state[0] + inclination
        if s.clinometer_noise:
            m += s.clinometer_noise * self._pair[0]
        np.maximum(m, self._obs_lo[0], out=m)
        np.minimum(m, self._obs_hi[0], out=m)
        obs = state.T.astype(np.float32, order="C")
        obs[:, 0] = m
        if s.slip_noise:
            ms = state[1] + s.slip_noise * _core.normal_pairs(
                self._key, self.steps * _core.STREAMS + _core.S_METER)[0]
            np.maximum(ms, 0.0, out=ms)
            np.minimum(ms, 1.0, out=ms)
            obs[:, 1] = ms
        return obs

    def _solve_exact(self, v: np.ndarray, feasible: np.ndarray) -> np.ndarray:
        s = self.setup
        groups = ([(np.arange(self.num_envs), s.model)] if s.pool is None else
                  [(np.flatnonzero(self.soil_index == k), s.pool.models[k])
                   for k in np.unique(self.soil_index)])
        feasible = feasible.copy()
        for idx, model in groups:
            st = robust_solve(model, self.slope[idx], self.eccentricity[idx],
                              self.hook_height[idx], self.slip_ratio[idx])
            ok = st["feasible"]
            feasible[idx] = ok
            for name in MODEL_CHANNELS[:-1]:
                v[CH[name], idx] = np.where(ok, st[name], v[CH[name], idx])
        return feasible
