"""The episode rules on numpy arrays (one entry per copy: the vector env), and the
rules both environments share.

The single env steps the same rules on Python floats, written out in
:mod:`._scalar_rules` under the same names: on one-element arrays a step costs about
ten times as much (measured with ``benchmarks/bench_env.py``'s references: the single
env at 1.30 x Pendulum-v1's rate on floats, the vector env at ``num_envs=1`` at 0.11 x;
docs/envs.md). A vector env and N single envs with the same seeds produce the same
episodes (tested, to the vector env's float32 tolerance).

Shared (one body for floats and arrays): :func:`reset_draws` (episode key, terrain, slip
level, soil, mechanism), :func:`terrain_slope`, :func:`slip_level`,
:func:`initial_mechanism`, :func:`outside_safety_box`, :func:`step_info` (the ``info``
dict), :func:`last_state`. On arrays (their float versions in :mod:`._scalar_rules`):
:func:`advance_knots`, :func:`place_mechanism`, :func:`move_mechanism` (rate limit, range,
float32 snap to the safety limits), :func:`next_slip` (the reflected OU / step
processes), :func:`outcome` (reward, termination, ``info``), :func:`termination_reason`,
:func:`exact_channels` (``exact=True``), :func:`clinometer` and :func:`slip_meter`
(sensor noise). The argument checks are :mod:`._checks`.

Random draws: every ``reset`` makes exactly one call on the env's generator,
``random(HEADER)``: the initial slip, the soil index, the initial mechanism and a 64-bit
episode key; the terrain and the per-step noise are counter-based (:mod:`._noise`).
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np

from slope_env.model.retry import robust_solve

from ._noise import PREVIEW_COUNTER, episode_key, knot, normal_pair, uniform
from ._setup import (
    CLINOMETER_MARGIN,
    MAX_PREVIEWS,
    OU_THETA,
    SNAP_ECCENTRICITY,
    SNAP_HOOK_HEIGHT,
    STEP_JUMP_PROB,
    Setup,
    detent_position,
)
from .table.grid import CH, CH_UNCONSTRAINED, MODEL_CHANNELS
from .table.task_optimum import hinge_penalty

__all__ = [
    "HEADER", "STREAMS", "S_PAIR", "S_METER", "S_JUMP", "S_LEVEL", "INFO_KEYS",
    "INFO_STR_KEYS", "CONSTRAINED_INFO_KEYS", "ResetDraws", "reset_draws", "terrain_slope",
    "slip_level", "initial_mechanism", "outside_safety_box", "step_info", "last_state",
    "advance_knots", "place_mechanism", "move_mechanism", "action_target", "action_toward",
    "next_slip", "outcome", "termination_reason", "exact_channels", "clinometer", "slip_meter",
    "move_energy", "terrain_ahead", "preview", "speed_readings", "ENERGY_INFO_KEYS",
]

# ---- random-draw layout -------------------------------------------------------------
HEADER = 16
H_SLIP0, H_SOIL, H_E0, H_H0, H_KEY_HI, H_KEY_LO = 0, 1, 2, 3, 4, 5
# Noise streams: counter c = STREAMS * step + stream.
STREAMS = 4
# stream S_PAIR: (clinometer noise, OU slip innovation); S_METER: slip-meter noise (first
# of the pair); S_JUMP, S_LEVEL: the "steps" / "log_steps" slip process's uniforms.
S_PAIR, S_METER, S_JUMP, S_LEVEL = 0, 1, 2, 3

#: The float keys of ``info`` (see the env docstring), in order; every step has them.
INFO_KEYS = ("tractive_effort", "e_opt", "H_opt", "T_D_opt", "regret", "front_load",
             "rear_load", "front_sinkage", "rear_sinkage", "front_skid", "cost", "slope",
             "slip_ratio", "eccentricity", "hook_height")
#: The string keys of ``info``, on every step too (``""`` when not terminating).
INFO_STR_KEYS = ("termination_reason",)
#: The float keys a front-load-constrained task (``front_load_fraction`` set, e.g.
#: ``SlopeTractionStable-v0``) adds on every step: W_f / W − f [-] and the unconstrained
#: optimum over the same mechanism box (e [-], H [cm], T_D [N]).
CONSTRAINED_INFO_KEYS = ("front_load_margin", "e_opt_unconstrained", "H_opt_unconstrained",
                         "T_D_opt_unconstrained")

#: The float keys a task with a mechanism drive adds on every step: the energy of the
#: step's move [N·cm] and the drawbar work T_D s_0 (1 − i_rd) of its control period [N·cm].
ENERGY_INFO_KEYS = ("mechanism_energy", "drawbar_work")

_TD, _WF, _WR, _SF, _SR, _SKID = (CH[k] for k in ("tractive_effort", "front_load",
                                                  "rear_load", "front_sinkage",
                                                  "rear_sinkage", "front_skid"))
_FEAS, _EO, _HO, _TO, _JO = (CH[k] for k in ("feasible", "e_opt", "H_opt", "T_D_opt",
                                             "objective_opt"))
_EXACT = tuple((CH[name], name) for name in MODEL_CHANNELS[:-1])
_EU, _HU, _TU = (CH_UNCONSTRAINED[k] for k in ("e_opt_unconstrained", "H_opt_unconstrained",
                                               "T_D_opt_unconstrained"))


# ---- elementwise helpers on arrays ----------------------------------------------------
def _clip(x: np.ndarray, lo: float, hi: float) -> np.ndarray:
    out = np.maximum(x, lo)  # two ufuncs: ~5x faster than np.clip on small arrays
    return np.minimum(out, hi, out=out)


def _snap(x, lo: float, hi: float, tol: float):
    """``x`` within ``tol`` of ``lo`` or ``hi`` placed exactly on it."""
    x = np.where(np.abs(x - lo) <= tol, lo, x)
    return np.where(np.abs(x - hi) <= tol, hi, x)


# ---- the rules both envs share ------------------------------------------------------------
def terrain_slope(centre, radius, knot_a, knot_b, f):
    """The terrain slope [rad] at fraction ``f`` between two knots of value a, b in [0, 1]:
    ``centre + radius (2 q - 1)``, q the smoothstep between them (C1: continuous slope
    and slope rate)."""
    q = knot_a + (knot_b - knot_a) * (f * f * (3.0 - 2.0 * f))
    return centre + radius * (2.0 * q - 1.0)


def slip_level(mode: str, slip_range: tuple[float, float], u):
    """A slip level from uniform(s) ``u`` in [0, 1): uniform over ``slip_range``, or for
    ``"log_steps"`` log-uniform (equal time in every octave of slip)."""
    lo, hi = slip_range
    if mode == "log_steps":
        return lo * (hi / lo) ** u
    return lo + (hi - lo) * u


def initial_mechanism(setup: Setup, u_e, u_h):
    """The initial (e, H) from uniforms ``u_e``, ``u_h`` in [0, 1): for ``"random"``
    uniform in the safety box ∩ the mechanism's range, else (0, 0) clipped to the range."""
    s = setup
    if s.initial_mechanism == "random":
        elo = max(s.eccentricity_range[0], s.safety_eccentricity_range[0])
        ehi = min(s.eccentricity_range[1], s.safety_eccentricity_range[1])
        hlo = max(s.hook_height_range[0], s.safety_hook_height_range[0])
        hhi = min(s.hook_height_range[1], s.safety_hook_height_range[1])
        return elo + (ehi - elo) * u_e, hlo + (hhi - hlo) * u_h
    return (min(max(0.0, s.eccentricity_range[0]), s.eccentricity_range[1]),
            min(max(0.0, s.hook_height_range[0]), s.hook_height_range[1]))


class ResetDraws(NamedTuple):
    """What a reset draws for one episode (floats) or for several copies (arrays)."""

    key: Any  # int, or uint64 array
    centre: Any  # terrain: slope = centre + radius (2 q - 1) [rad]
    radius: Any
    knot_a: Any  # the terrain's first two knot values in [0, 1]
    knot_b: Any
    slip_ratio: Any
    slip_fixed: bool
    soil: Any  # pool member index (0 without a pool)
    eccentricity: Any  # as drawn or asked for; the env places it with place_mechanism
    hook_height: Any
    slope: Any  # at position 0


def reset_draws(setup: Setup, header: np.ndarray, opts: dict[str, float]) -> ResetDraws:
    """The episode's draws from the generator's ``header`` (shape ``(HEADER,)`` for one
    episode, Python floats out; ``(m, HEADER)`` for m copies, arrays out) and the checked
    reset ``opts``."""
    s = setup
    h = header.tolist() if header.ndim == 1 else header.T
    key = episode_key(h[H_KEY_HI], h[H_KEY_LO])
    lo, hi = s.slope_range
    if "slope" in opts:
        centre, radius = opts["slope"], 0.0
    else:
        centre, radius = 0.5 * (lo + hi), 0.5 * (hi - lo)
    knot_a, knot_b = knot(key, 0), knot(key, 1)
    slip_fixed = "slip_ratio" in opts
    slip = opts["slip_ratio"] if slip_fixed else slip_level(s.slip_mode, s.slip_range,
                                                             h[H_SLIP0])
    soil: Any = 0
    if s.pool is not None:
        n = len(s.pool)
        u = h[H_SOIL]
        soil = (min(int(u * n), n - 1) if header.ndim == 1
                else np.minimum((u * n).astype(np.int64), n - 1))
    e0, h0 = initial_mechanism(s, h[H_E0], h[H_H0])
    return ResetDraws(key, centre, radius, knot_a, knot_b, slip, slip_fixed, soil,
                      opts.get("eccentricity", e0), opts.get("hook_height", h0),
                      terrain_slope(centre, radius, knot_a, knot_b, 0.0))


def outside_safety_box(setup: Setup, eccentricity, hook_height):
    """Whether (e, H) lies outside the safety box (exact comparison: positions within the
    float32 tolerance of a limit were snapped onto it by ``move_mechanism``)."""
    s = setup
    if not s.can_leave_box:
        return False
    (elo, ehi), (hlo, hhi) = s.safety_eccentricity_range, s.safety_hook_height_range
    return ((eccentricity < elo) | (eccentricity > ehi) | (hook_height < hlo)
            | (hook_height > hhi))


def step_info(setup: Setup, v, slope, slip, eccentricity, hook_height, regret, cost,
              reason) -> dict[str, Any]:
    """The ``info`` of a control period (:data:`INFO_KEYS`, ``termination_reason``, and
    with a front-load constraint :data:`CONSTRAINED_INFO_KEYS`) from the channels ``v``
    at the state and the rule's ``regret`` [N], ``cost`` and ``reason``."""
    info: dict[str, Any] = {
        "tractive_effort": v[_TD], "e_opt": v[_EO], "H_opt": v[_HO], "T_D_opt": v[_TO],
        "regret": regret, "front_load": v[_WF], "rear_load": v[_WR],
        "front_sinkage": v[_SF], "rear_sinkage": v[_SR], "front_skid": v[_SKID],
        "cost": cost, "slope": slope, "slip_ratio": slip, "eccentricity": eccentricity,
        "hook_height": hook_height, "termination_reason": reason,
    }
    if setup.front_load_fraction is not None:
        info["front_load_margin"] = v[_WF] / setup.weight - setup.front_load_fraction
        info["e_opt_unconstrained"] = v[_EU]
        info["H_opt_unconstrained"] = v[_HU]
        info["T_D_opt_unconstrained"] = v[_TU]
    return info


def last_state(info: dict[str, Any], inclination, measured_slope) -> dict[str, Any]:
    """What the renderer draws (one layout for both envs; arrays for the vector env)."""
    return {"info": info, "inclination": inclination, "measured_slope": measured_slope}


# ---- the rules on arrays (the vector env) ---------------------------------------------------
def advance_knots(key, knot_k, knot_a, knot_b, u):
    """The terrain's knot interval after each copy reached ``u`` knot spacings along the
    traverse: ``(k, a, b)`` of the interval [k, k + 1] holding u and its two knot values
    (unchanged while u < k + 1). The arrays are updated in place."""
    crossed = u >= knot_k + 1
    if crossed.any():
        j = np.flatnonzero(crossed)
        k_new = u[j].astype(np.int64)
        knot_a[j] = np.where(k_new == knot_k[j] + 1, knot_b[j], knot(key[j], k_new))
        knot_b[j] = knot(key[j], k_new + 1)
        knot_k[j] = k_new
    return knot_k, knot_a, knot_b


def place_mechanism(setup: Setup, eccentricity, hook_height):
    """Where the mechanism comes to rest at (e, H): within :data:`SNAP_ECCENTRICITY` /
    :data:`SNAP_HOOK_HEIGHT` of a safety limit exactly on it (only where the mechanism can
    leave the box: a set-point agent commanding a limit through the float32 observation
    sits on it, at no cost); with ``mechanism_detents`` on the nearest detent
    (:func:`~slope_env.envs._setup.detent_position`)."""
    s = setup
    if s.mechanism_detents is not None:
        (elo, ehi), (hlo, hhi), (pe, ph) = (s.eccentricity_range, s.hook_height_range,
                                            s.mechanism_detents)
        return detent_position(eccentricity, elo, ehi, pe), detent_position(hook_height, hlo,
                                                                            hhi, ph)
    if not s.can_leave_box:
        return eccentricity, hook_height
    return (_snap(eccentricity, *s.safety_eccentricity_range, SNAP_ECCENTRICITY),
            _snap(hook_height, *s.safety_hook_height_range, SNAP_HOOK_HEIGHT))


def move_mechanism(setup: Setup, eccentricity, hook_height, a0, a1):
    """The mechanism after actions a0, a1 in [-1, 1]: rate-limited, clipped to its range,
    placed (:func:`place_mechanism`). With ``action_mode="target"`` the actions name a
    position over the range (:func:`action_target`), reached where it lies within one
    rate, else approached by one rate."""
    s = setup
    if s.action_mode == "target":
        e = _toward(eccentricity, action_target(a0, s.eccentricity_range), s.eccentricity_rate)
        h = _toward(hook_height, action_target(a1, s.hook_height_range), s.hook_height_rate)
        return place_mechanism(s, e, h)
    e = _clip(eccentricity + a0 * s.eccentricity_rate, *s.eccentricity_range)
    h = _clip(hook_height + a1 * s.hook_height_rate, *s.hook_height_range)
    return place_mechanism(s, e, h)


def action_toward(mechanism: Any, eccentricity, hook_height, e_target, h_target) -> np.ndarray:
    """The action (``(..., 2)``, in [-1, 1]) that moves the mechanism from (e, H) toward
    (e_target, H_target) as fast as its rates allow, in ``mechanism``'s action mode:
    ``"rate"`` (target − now) / rate, ``"target"`` the target's own position over the range
    (whatever the mechanism's now). ``mechanism``: anything with the attributes
    ``action_mode`` (``"rate"`` if absent), ``eccentricity_rate``, ``hook_height_rate``,
    ``eccentricity_range``, ``hook_height_range`` (a :class:`Setup`, an env, a baseline's
    ``mechanism``)."""
    axes = ((eccentricity, e_target, mechanism.eccentricity_rate, mechanism.eccentricity_range),
            (hook_height, h_target, mechanism.hook_height_rate, mechanism.hook_height_range))
    if getattr(mechanism, "action_mode", "rate") == "target":
        a = [2.0 * (np.asarray(x, dtype=np.float64) - lo) / (hi - lo) - 1.0
             for _, x, _, (lo, hi) in axes]
    else:
        a = [(np.asarray(x, dtype=np.float64) - now) / rate for now, x, rate, _ in axes]
    return np.clip(np.stack(np.broadcast_arrays(*a), axis=-1), -1.0, 1.0)


def action_target(a, bounds):
    """The position an action a in [-1, 1] names over ``bounds`` (low, high):
    low + (a + 1) / 2 · (high − low), at most high."""
    lo, hi = bounds
    return np.minimum(lo + (a + 1.0) * 0.5 * (hi - lo), hi)


def _toward(x, target, rate):
    """``target`` where it lies within ``rate`` of ``x``, else ``x`` ± ``rate``."""
    return np.minimum(np.maximum(target, x - rate), x + rate)


def next_slip(setup: Setup, slip, z, key, step):
    """The slip ratio of the next step: ``"ou"`` mean-reverting with innovation ``z``
    (the second normal of the step's pair), reflected into ``slip_range``; ``"steps"`` /
    ``"log_steps"`` a jump to a new level with probability :data:`STEP_JUMP_PROB`;
    ``"constant"`` unchanged. ``step`` is the new step count (the noise counter)."""
    s = setup
    lo, hi = s.slip_range
    mode = s.slip_mode
    if mode == "ou":
        new = slip + OU_THETA * (0.5 * (lo + hi) - slip) + s.ou_sigma * z
        new = np.where(new > hi, 2.0 * hi - new, new)
        new = np.where(new < lo, 2.0 * lo - new, new)
        return _clip(new, lo, hi)
    if mode in ("steps", "log_steps"):
        c = STREAMS * step
        jump = uniform(key, c + S_JUMP) < STEP_JUMP_PROB
        return np.where(jump, slip_level(mode, s.slip_range, uniform(key, c + S_LEVEL)), slip)
    return slip


def termination_reason(infeasible, terminated, front_load, rear_load):
    """Per copy: ``""`` (not terminating), ``"front_axle_unloaded"`` /
    ``"rear_axle_unloaded"`` (the model's axle load <= 0) or ``"safety_limit"`` (an
    object array)."""
    if not terminated.any():
        return _no_reasons(terminated.shape)
    reason = np.full(terminated.shape, "", dtype=object)
    reason[terminated] = "safety_limit"
    stopped = infeasible & terminated
    reason[stopped & (front_load <= rear_load)] = "front_axle_unloaded"
    reason[stopped & (front_load > rear_load)] = "rear_axle_unloaded"
    return reason


_NO_REASONS: dict[tuple[int, ...], np.ndarray] = {}


def _no_reasons(shape: tuple[int, ...]) -> np.ndarray:
    """A read-only object array of ``""`` (shared: most steps terminate no copy)."""
    arr = _NO_REASONS.get(shape)
    if arr is None:
        arr = np.full(shape, "", dtype=object)
        arr.flags.writeable = False
        _NO_REASONS[shape] = arr
    return arr


def outcome(setup: Setup, v, slope, slip, eccentricity, hook_height, infeasible=None):
    """Reward, termination and ``info`` of a control period.

    ``v`` holds the channels (``v[CH[name]]``, rows of arrays) at the state;
    ``infeasible`` overrides the table's verdict (``exact=True``). Reward T_D / W, minus
    ``safety_penalty`` outside the safety box, ``infeasible_reward`` where the vehicle
    cannot run; ``regret`` = the task's best objective − its objective at the state
    (objective = T_D − safety_penalty · W · outside) [N].

    With a front-load constraint (W_f >= f W, Safety-Gymnasium style): cost =
    :func:`slope_env.model.constrained.front_load_cost` (1 where W_f < (f − tolerance) W)
    or infeasible; reward T_D / W − ``safety_penalty`` · cost (the penalty is 0 unless
    asked for: the cost is a signal of its own); regret = T_D_opt − T_D [N] against the
    constrained optimum (negative on a step that violates).
    """
    s = setup
    td, wf, wr = v[_TD], v[_WF], v[_WR]
    if infeasible is None:
        infeasible = (v[_FEAS] <= 0.5) | (wf <= 0.0) | (wr <= 0.0)
    stops = infeasible if s.terminate_on_infeasible else np.zeros_like(infeasible)
    # with a mechanism drive the reward is drawbar work per wheel travel: T_D (1 - i) / W
    gain = td * (1.0 - slip) if s.mechanism_drive is not None else td
    if s.front_load_fraction is not None:
        violates = ~(wf >= s.front_load_threshold)  # NaN violates, as in front_load_cost
        cost = (violates | infeasible).astype(np.float64)
        terminated = stops.copy()
        reward = gain / s.weight - s.safety_penalty * cost if s.safety_penalty else gain / s.weight
        if s.front_load_penalty_slope is not None:  # a hinge of the W_f deficit [N]
            reward = reward - (s.front_load_penalty_slope / s.weight) * np.maximum(
                s.front_load_threshold - wf, 0.0)
        regret = v[_TO] - td
    else:
        outside = s.can_leave_box and outside_safety_box(s, eccentricity, hook_height)
        terminated = stops | (outside & s.terminate_on_safety_violation)
        cost = (outside | infeasible).astype(np.float64)
        if s.safety_penalty_slope is not None:  # a hinge of the distance outside [N]
            penalty_n = hinge_penalty(s.safety_penalty_slope, s.safety_box, eccentricity,
                                      hook_height)
            reward, regret = (gain - penalty_n) / s.weight, v[_JO] - (td - penalty_n)
        else:
            penalty = s.safety_penalty * outside
            reward = gain / s.weight - penalty if s.can_leave_box else gain / s.weight
            regret = (v[_JO] - (td - penalty * s.weight)) if s.can_leave_box else v[_JO] - td
    if infeasible.any():
        reward = np.where(infeasible, s.infeasible_reward, reward)
    reason = termination_reason(infeasible, terminated, wf, wr)
    return reward, terminated, step_info(s, v, slope, slip, eccentricity, hook_height,
                                         regret, cost, reason)


def exact_channels(setup: Setup, v, soil, slope, slip, eccentricity, hook_height):
    """``exact=True``: overwrite the model channels of ``v`` (rows of arrays) with the
    exact model's (``robust_solve``; per pool member for a randomised soil, ``soil`` the
    member indices); returns ``infeasible``."""
    s = setup
    n = len(slope)
    groups = ([(np.arange(n), s.model)] if s.pool is None else
              [(np.flatnonzero(soil == k), s.pool.models[k]) for k in np.unique(soil)])
    feasible = np.zeros(n, dtype=bool)
    for idx, model in groups:
        st = robust_solve(model, slope[idx], eccentricity[idx], hook_height[idx], slip[idx])
        ok = st["feasible"]
        feasible[idx] = ok
        for k, name in _EXACT:
            v[k, idx] = np.where(ok, st[name], v[k, idx])
    return ~feasible


def move_energy(setup: Setup, slope, d_eccentricity, d_hook_height):
    """The energy of the mechanism's move [N·cm] at slope β [rad]
    (:func:`slope_env.model.mechanism_drive.move_energy`; 0 without a drive)."""
    drive = setup.mechanism_drive
    if drive is None:
        return np.zeros_like(np.asarray(slope, dtype=np.float64))
    from slope_env.model.mechanism_drive import move_energy as energy

    return energy(drive, setup.weight, float(setup.model.vehicle.wheelbase), slope,
                  d_eccentricity, d_hook_height)


def terrain_ahead(key, centre, radius, position, spacing: float, distances):
    """The terrain slope [rad] at ``position + d`` [cm] for each preview distance d: rows
    (copies) by columns (distances), from the episode's knots."""
    u = (np.asarray(position, dtype=np.float64)[:, None] + np.asarray(distances)[None, :]) \
        / spacing
    k = np.floor(u)
    keys = np.broadcast_to(np.asarray(key)[:, None], u.shape)
    a, b = knot(keys, k.astype(np.int64)), knot(keys, k.astype(np.int64) + 1)
    return terrain_slope(np.asarray(centre)[:, None], np.asarray(radius)[:, None], a, b, u - k)


def preview(setup: Setup, ahead, key, step):
    """The terrain map's readings of the slopes ``ahead`` (rows by distances) [rad]: plus
    noise of std ``preview_noise`` (counter-based: :data:`PREVIEW_COUNTER`), within the
    clinometer's range."""
    s = setup
    if s.preview_noise:
        n_d = ahead.shape[1]
        c = (PREVIEW_COUNTER + np.asarray(step, dtype=np.int64)[:, None] * MAX_PREVIEWS
             + np.arange(n_d)[None, :]).astype(np.uint64)
        keys = np.broadcast_to(np.asarray(key)[:, None], ahead.shape)
        ahead = ahead + s.preview_noise * normal_pair(keys, c)[0]
    return _clip(ahead, s.slope_range[0] - CLINOMETER_MARGIN,
                 s.slope_range[1] + CLINOMETER_MARGIN)


def speed_readings(setup: Setup, slip, key, step):
    """``slip_sensor="speeds"``: the wheel-speed and ground-speed readings [cm/s], R_r ω_r
    and R_r ω_r (1 − i_rd) plus noise (the pair of the slip meter's stream), within
    [0, 2 R_r ω_r]."""
    s = setup
    z_w, z_g = normal_pair(key, STREAMS * step + S_METER)
    hi = 2.0 * s.wheel_speed
    wheel = _clip(s.wheel_speed + s.wheel_speed_noise * z_w, 0.0, hi)
    ground = _clip(s.wheel_speed * (1.0 - slip) + s.ground_speed_noise * z_g, 0.0, hi)
    return wheel, ground


def clinometer(setup: Setup, slope, inclination, z):
    """The body clinometer's reading: terrain slope + body pitch + noise (std
    ``clinometer_noise``, standard normal ``z``), within its range [rad]."""
    s = setup
    lo = s.slope_range[0] - CLINOMETER_MARGIN
    hi = s.slope_range[1] + CLINOMETER_MARGIN
    return _clip(slope + inclination + s.clinometer_noise * z, lo, hi)


def slip_meter(setup: Setup, slip, key, step):
    """The slip meter's reading: slip + noise of std ``slip_noise``, within [0, 1]."""
    s = setup
    if not s.slip_noise:
        return slip
    z = normal_pair(key, STREAMS * step + S_METER)[0]
    return _clip(slip + s.slip_noise * z, 0.0, 1.0)
