"""The episode rules on Python floats: one episode, the single environment.

Each function is its namesake in :mod:`._core` (same arguments, same results) written
with float arithmetic, because numpy on one-element arrays would cost the single env
about ten times its step (docs/envs.md, "Speed"). The vector env runs :mod:`._core`;
tests/envs/test_env_vector.py checks N single envs against it step for step.
"""

from __future__ import annotations

import math

from slope_env.model.retry import robust_solve

from ._core import (
    S_JUMP,
    S_LEVEL,
    S_METER,
    STREAMS,
    outside_safety_box,
    slip_level,
    step_info,
    terrain_slope,
)
from ._noise import PREVIEW_COUNTER, knot, normal_pair, uniform
from ._setup import (
    CLINOMETER_MARGIN,
    MAX_PREVIEWS,
    OU_THETA,
    SNAP_ECCENTRICITY,
    SNAP_HOOK_HEIGHT,
    STEP_JUMP_PROB,
    Setup,
)
from .table.grid import CH, MODEL_CHANNELS

__all__ = ["advance_knots", "place_mechanism", "move_mechanism", "next_slip", "outcome",
           "termination_reason", "exact_channels", "clinometer", "slip_meter", "move_energy",
           "terrain_ahead", "preview", "speed_readings"]

_TD, _WF, _WR, _FEAS, _TO, _JO = (CH[k] for k in ("tractive_effort", "front_load",
                                                  "rear_load", "feasible", "T_D_opt",
                                                  "objective_opt"))
_EXACT = tuple((CH[name], name) for name in MODEL_CHANNELS[:-1])


def _clip(x: float, lo: float, hi: float) -> float:
    return lo if x < lo else (hi if x > hi else x)


def _snap(x: float, lo: float, hi: float, tol: float) -> float:
    """``x`` within ``tol`` of ``lo`` or ``hi`` placed exactly on it."""
    if -tol <= x - lo <= tol:
        return lo
    return hi if -tol <= x - hi <= tol else x


def advance_knots(key: int, knot_k: int, knot_a: float, knot_b: float, u: float):
    """The terrain's knot interval after the vehicle reached ``u`` knot spacings along
    the traverse: ``(k, a, b)`` of the interval [k, k + 1] holding u and its two knot
    values (unchanged while u < k + 1)."""
    if u < knot_k + 1:
        return knot_k, knot_a, knot_b
    k_new = int(u)
    a = knot_b if k_new == knot_k + 1 else knot(key, k_new)
    return k_new, a, knot(key, k_new + 1)


def place_mechanism(setup: Setup, eccentricity: float, hook_height: float):
    """Where the mechanism comes to rest at (e, H): on a safety limit within the snap
    tolerance (only where the mechanism can leave the box), or on the nearest detent
    (``mechanism_detents``; the same expression as the array rules')."""
    s = setup
    if s.mechanism_detents is not None:
        (elo, ehi), (hlo, hhi), (pe, ph) = (s.eccentricity_range, s.hook_height_range,
                                            s.mechanism_detents)
        return (min(elo + round((eccentricity - elo) / pe) * pe, ehi),
                min(hlo + round((hook_height - hlo) / ph) * ph, hhi))
    if not s.can_leave_box:
        return eccentricity, hook_height
    return (_snap(eccentricity, *s.safety_eccentricity_range, SNAP_ECCENTRICITY),
            _snap(hook_height, *s.safety_hook_height_range, SNAP_HOOK_HEIGHT))


def move_mechanism(setup: Setup, eccentricity: float, hook_height: float, a0: float,
                   a1: float):
    """The mechanism after actions a0, a1 in [-1, 1]: rate-limited, clipped to its range
    (or, with ``action_mode="target"``, moved toward the position they name), placed
    (:func:`place_mechanism`)."""
    s = setup
    if s.action_mode == "target":  # toward the named position (:func:`._core.move_mechanism`)
        e = _toward(eccentricity, a0, s.eccentricity_range, s.eccentricity_rate)
        h = _toward(hook_height, a1, s.hook_height_range, s.hook_height_rate)
    else:
        e = eccentricity + a0 * s.eccentricity_rate
        h = hook_height + a1 * s.hook_height_rate
        lo, hi = s.eccentricity_range
        e = lo if e < lo else (hi if e > hi else e)
        lo, hi = s.hook_height_range
        h = lo if h < lo else (hi if h > hi else h)
    if not s.can_leave_box and s.mechanism_detents is None:
        return e, h
    return place_mechanism(s, e, h)


def _toward(x: float, a: float, bounds: tuple[float, float], rate: float) -> float:
    """The position after an action ``a`` naming a target over ``bounds``: the same
    expressions as :func:`._core.action_target` and :func:`._core._toward`, in floats."""
    lo, hi = bounds
    target = lo + (a + 1.0) * 0.5 * (hi - lo)
    target = hi if target > hi else target
    return min(max(target, x - rate), x + rate)


def next_slip(setup: Setup, slip: float, z: float, key: int, step: int) -> float:
    """The slip ratio of the next step (see :func:`._core.next_slip`)."""
    s = setup
    lo, hi = s.slip_range
    mode = s.slip_mode
    if mode == "ou":
        new = slip + OU_THETA * (0.5 * (lo + hi) - slip) + s.ou_sigma * z
        if new > hi:
            new = 2.0 * hi - new
        if new < lo:
            new = 2.0 * lo - new
        return lo if new < lo else (hi if new > hi else new)
    if mode in ("steps", "log_steps"):
        c = STREAMS * step
        if not uniform(key, c + S_JUMP) < STEP_JUMP_PROB:
            return slip
        return slip_level(mode, s.slip_range, uniform(key, c + S_LEVEL))
    return slip


def termination_reason(infeasible: bool, terminated: bool, front_load: float,
                       rear_load: float) -> str:
    """``""`` (not terminating), ``"front_axle_unloaded"`` / ``"rear_axle_unloaded"``
    (the model's axle load <= 0) or ``"safety_limit"``."""
    if not terminated:
        return ""
    if infeasible:
        return "front_axle_unloaded" if front_load <= rear_load else "rear_axle_unloaded"
    return "safety_limit"


def outcome(setup: Setup, v: list[float], slope: float, slip: float, eccentricity: float,
            hook_height: float, infeasible: bool | None = None):
    """Reward, termination and ``info`` of a control period (see :func:`._core.outcome`);
    ``v`` the channels at the state as a list of floats."""
    s = setup
    td, wf, wr = v[_TD], v[_WF], v[_WR]
    if infeasible is None:
        infeasible = (v[_FEAS] <= 0.5) | (wf <= 0.0) | (wr <= 0.0)
    stops = infeasible and s.terminate_on_infeasible
    gain = td * (1.0 - slip) if s.mechanism_drive is not None else td
    if s.front_load_fraction is not None:
        violates = not (wf >= s.front_load_threshold)  # NaN violates, as in front_load_cost
        cost = 1.0 if (violates or infeasible) else 0.0
        terminated = stops
        reward = gain / s.weight - s.safety_penalty * cost
        if s.front_load_penalty_slope is not None and wf < s.front_load_threshold:
            reward -= (s.front_load_penalty_slope / s.weight) * (s.front_load_threshold - wf)
        if infeasible:
            reward = s.infeasible_reward
        regret = v[_TO] - td
    else:
        outside = s.can_leave_box and outside_safety_box(s, eccentricity, hook_height)
        terminated = stops or (outside and s.terminate_on_safety_violation)
        cost = 1.0 if (outside or infeasible) else 0.0
        if s.safety_penalty_slope is not None:  # a hinge of the distance outside [N]
            (elo, ehi), (hlo, hhi) = s.safety_box
            k_e, k_h = s.safety_penalty_slope
            penalty_n = (k_e * max(elo - eccentricity, eccentricity - ehi, 0.0)
                         + k_h * max(hlo - hook_height, hook_height - hhi, 0.0))
            reward = s.infeasible_reward if infeasible else (gain - penalty_n) / s.weight
            regret = v[_JO] - (td - penalty_n)
        else:
            penalty = s.safety_penalty if outside else 0.0
            reward = s.infeasible_reward if infeasible else gain / s.weight - penalty
            regret = (v[_JO] - (td - penalty * s.weight)) if s.can_leave_box else v[_JO] - td
    reason = termination_reason(infeasible, terminated, wf, wr) if terminated else ""
    return reward, terminated, step_info(s, v, slope, slip, eccentricity, hook_height,
                                         regret, cost, reason)


def exact_channels(setup: Setup, v: list[float], soil: int, slope: float, slip: float,
                   eccentricity: float, hook_height: float) -> bool:
    """``exact=True``: overwrite the model channels of ``v`` with the exact model's
    (``robust_solve``, the episode's pool member for a randomised soil); returns
    ``infeasible``."""
    st = robust_solve(setup.models_for(soil), slope, eccentricity, hook_height, slip)
    if not st["feasible"][0]:
        return True
    for k, name in _EXACT:
        v[k] = float(st[name][0])
    return False


def move_energy(setup: Setup, slope: float, d_eccentricity: float, d_hook_height: float
                ) -> float:
    """The energy of the mechanism's move [N·cm] (see :func:`._core.move_energy`)."""
    drive = setup.mechanism_drive
    if drive is None:
        return 0.0
    scale = setup.weight * float(setup.model.vehicle.wheelbase)
    friction, gravity = drive.ballast_friction * math.cos(slope), math.sin(slope)
    if d_eccentricity > 0.0:
        e = scale * max(friction - gravity, 0.0) * d_eccentricity
    else:
        e = scale * max(friction + gravity, 0.0) * -d_eccentricity
    if d_hook_height > 0.0:
        h = (drive.hook_carriage_weight + drive.hook_rail_friction) * d_hook_height
    else:
        h = max(drive.hook_rail_friction - drive.hook_carriage_weight, 0.0) * -d_hook_height
    return (e + h) / drive.efficiency


def terrain_ahead(key: int, centre: float, radius: float, position: float, spacing: float,
                  distances: tuple[float, ...]) -> list[float]:
    """The terrain slope [rad] at ``position + d`` for each preview distance d."""
    out = []
    for d in distances:
        u = (position + d) / spacing
        k = int(math.floor(u))
        out.append(terrain_slope(centre, radius, knot(key, k), knot(key, k + 1), u - k))
    return out


def preview(setup: Setup, ahead: list[float], key: int, step: int) -> list[float]:
    """The terrain map's readings of the slopes ``ahead`` (see :func:`._core.preview`)."""
    s = setup
    lo = s.slope_range[0] - CLINOMETER_MARGIN
    hi = s.slope_range[1] + CLINOMETER_MARGIN
    out = []
    for j, a in enumerate(ahead):
        if s.preview_noise:
            a += s.preview_noise * normal_pair(key, PREVIEW_COUNTER + step * MAX_PREVIEWS + j)[0]
        out.append(_clip(a, lo, hi))
    return out


def speed_readings(setup: Setup, slip: float, key: int, step: int) -> tuple[float, float]:
    """The wheel-speed and ground-speed readings [cm/s] (see :func:`._core.speed_readings`)."""
    s = setup
    z_w, z_g = normal_pair(key, STREAMS * step + S_METER)
    hi = 2.0 * s.wheel_speed
    return (_clip(s.wheel_speed + s.wheel_speed_noise * z_w, 0.0, hi),
            _clip(s.wheel_speed * (1.0 - slip) + s.ground_speed_noise * z_g, 0.0, hi))


def clinometer(setup: Setup, slope: float, inclination: float, z: float) -> float:
    """The body clinometer's reading: terrain slope + body pitch + noise, within its
    range [rad]."""
    s = setup
    lo = s.slope_range[0] - CLINOMETER_MARGIN
    hi = s.slope_range[1] + CLINOMETER_MARGIN
    m = slope + inclination + s.clinometer_noise * z
    return lo if m < lo else (hi if m > hi else m)


def slip_meter(setup: Setup, slip: float, key: int, step: int) -> float:
    """The slip meter's reading: slip + noise of std ``slip_noise``, within [0, 1]."""
    s = setup
    if not s.slip_noise:
        return slip
    z = normal_pair(key, STREAMS * step + S_METER)[0]
    return _clip(slip + s.slip_noise * z, 0.0, 1.0)
