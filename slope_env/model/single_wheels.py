"""One axle alone under a given load: the driven rear and the towed front wheel pair.

Useful to look at one wheel's sinkage, stresses and forces (Figs. 3, 4) without the
vehicle's moment balance. ``system`` as in :mod:`slope_env.model.axles`.
"""

from __future__ import annotations

import numpy as np

from .axles import VehicleSystem, front_axle, rear_axle, resultant_angle, static_guess
from .solver import batched_newton
from .state import InfeasibleStateError
from .steady_state import MAXITER
from .stresses import driven_wheel_stresses, loading_modulus, towed_wheel_stresses
from .wheels import compaction_resistance, slip_sinkage

__all__ = ["rear_wheel_alone", "front_wheel_alone"]


def _loads(load, slip_ratio):
    load, slip = np.broadcast_arrays(np.asarray(load, float), np.asarray(slip_ratio, float))
    if np.any(load <= 0) or not np.all(np.isfinite(load)):
        raise ValueError("load: an axle load must be finite and > 0 N")
    return load.shape, load.ravel(), slip.ravel()


def _level(slip: np.ndarray) -> dict:
    zero = np.zeros_like(slip)
    return {"slope": zero, "eccentricity": zero, "slip_ratio": slip}


def rear_wheel_alone(system: VehicleSystem, load, slip_ratio) -> dict:
    """The driven rear axle alone under an axle load at a slip (eqs 8–10, 18).

    Solves the vertical balance of the rim stresses for the entry angle.

    Parameters
    ----------
    system : VehicleSystem
        the parameters (a :class:`~slope_env.model.vehicle.TractionModel`)
    load : numeric
        axle load W_r [N], > 0
    slip_ratio : numeric
        slip ratio i_rd [-], in (0, 1)

    Returns
    -------
    dict of ndarray (broadcast shape)
        ``entry_angle``, ``exit_angle`` [rad], ``static_sinkage``, ``slip_sinkage``,
        ``sinkage`` [cm], ``torque`` Q_rd [N·cm], ``driving_force`` Q_rd/R_r [N],
        ``compaction`` L_rcd [N], ``resultant_angle`` θ_red [rad], ``speed_factor`` ξ [-],
        ``residual`` (vertical balance / W_r) and, for one point, ``stresses``: a function
        θ ↦ (σ, τ) [N/cm²].
    """
    v, o = system.vehicle, system.options
    if np.any((np.asarray(slip_ratio) <= 0) | (np.asarray(slip_ratio) >= 1)):
        raise ValueError("slip_ratio: must lie in (0, 1) for a driven wheel")
    shape, w, i = _loads(load, slip_ratio)

    def fun(x, active):
        return ((rear_axle(system, x[:, 0], i[active]).wheel.vertical - w[active])
                / w[active])[:, None]

    x0 = static_guess(system, _level(i))[:, :1]
    res = batched_newton(fun, x0, np.array([1e-5]), np.array([1.4]), np.array([0.1]),
                         np.array([1e-7]), tol=1e-11, maxiter=MAXITER)
    if not np.all(res.converged):
        raise InfeasibleStateError("rear wheel: the vertical balance did not converge")
    th = res.x[:, 0]
    rear = rear_axle(system, th, i)
    wheel = rear.wheel
    s0 = v.rear_radius * (1.0 - np.cos(th))
    ss = slip_sinkage(wheel, w, system.rear_soil, v.rear_width, o)
    comp = compaction_resistance(s0 + ss, system.rear_soil, v.rear_width, rear.xi)
    out = {"entry_angle": th, "exit_angle": wheel.exit_angle, "static_sinkage": s0,
           "slip_sinkage": ss, "sinkage": s0 + ss, "torque": wheel.torque,
           "driving_force": wheel.torque / v.rear_radius, "compaction": comp,
           "resultant_angle": resultant_angle(w, comp, wheel.torque, v.rear_radius),
           "speed_factor": rear.xi, "residual": (wheel.vertical - w) / w}
    out = {k: a.reshape(shape) for k, a in out.items()}
    if th.size == 1:
        args = (float(th[0]), float(i[0]), system.rear_soil, v.rear_width, v.rear_radius,
                float(rear.xi[0]), o)
        out["stresses"] = lambda theta: driven_wheel_stresses(theta, *args)
    return out


def front_wheel_alone(system: VehicleSystem, load, slip_ratio=0.2) -> dict:
    """The towed front axle alone in unpowered rolling under an axle load (eqs 11–17).

    Finds the entry angle and the skid i_f0 with Q_fb = 0 and the vertical balance.

    Parameters
    ----------
    system : VehicleSystem
        the parameters (a :class:`~slope_env.model.vehicle.TractionModel`)
    load : numeric
        axle load W_f [N], > 0
    slip_ratio : numeric, default 0.2
        the rear wheel's slip i_rd [-]; it sets the vehicle speed V = R_r ω_r (1 − i_rd)
        (eq 2), which the speed factor may depend on

    Returns
    -------
    dict of ndarray (broadcast shape)
        ``skid`` i_f0 [-], ``entry_angle``, ``exit_angle`` [rad], ``static_sinkage``,
        ``slip_sinkage``, ``sinkage`` [cm], ``compaction`` L_fcb [N], ``resultant_angle``
        θ_feb [rad], ``speed_factor`` ξ [-], ``residual`` (the larger of the relative
        vertical balance and Q_fb / (W_f R_f)) and, for one point, ``stresses``
        (θ ↦ (σ, τ) [N/cm²]).
    """
    v, o = system.vehicle, system.options
    shape, w, i = _loads(load, slip_ratio)

    def fun(x, active):
        f = front_axle(system, x[:, 0], x[:, 1], i[active]).wheel
        return np.stack([(f.vertical - w[active]) / w[active],
                         f.torque / (w[active] * v.front_radius)], axis=-1)

    g = static_guess(system, _level(i))
    k = loading_modulus(system.front_soil, v.front_width)
    s = (w / (1.5 * v.front_width * k * np.sqrt(2 * v.front_radius))) ** (
        1 / (system.front_soil.n + 0.5))
    th0 = np.arccos(np.clip(1 - s / v.front_radius, 0.2, 1.0))
    x0 = np.stack([np.where(np.isfinite(th0), th0, g[:, 1]), 0.6 * (np.cos(th0) - 1)], -1)
    res = batched_newton(fun, x0, np.array([1e-5, -0.95]), np.array([1.4, -1e-9]),
                         np.array([0.1, 0.05]), np.array([1e-7, 1e-8]), tol=1e-11,
                         maxiter=MAXITER)
    if not np.all(res.converged):
        raise InfeasibleStateError("front wheel: no unpowered rolling state found")
    th, skid = res.x[:, 0], res.x[:, 1]
    front = front_axle(system, th, skid, i)
    wheel = front.wheel
    s0 = v.front_radius * (1.0 - np.cos(th))
    ss = slip_sinkage(wheel, w, system.front_soil, v.front_width, o)
    comp = compaction_resistance(s0 + ss, system.front_soil, v.front_width, front.xi)
    out = {"skid": skid, "entry_angle": th, "exit_angle": wheel.exit_angle,
           "static_sinkage": s0, "slip_sinkage": ss, "sinkage": s0 + ss,
           "compaction": comp, "resultant_angle": np.arctan2(comp, w),
           "speed_factor": front.xi,
           "residual": np.max(np.abs(res.residual), axis=1)}
    out = {k: a.reshape(shape) for k, a in out.items()}
    if th.size == 1:
        args = (float(th[0]), float(skid[0]), system.front_soil, v.front_width,
                v.front_radius, float(front.xi[0]), o)
        out["stresses"] = lambda theta: towed_wheel_stresses(theta, *args)
    return out
