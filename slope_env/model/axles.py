"""The vehicle's equations as functions: axle stresses, assembly, residuals, Jacobian.

The steady state of the two-axle, rear-wheel-drive vehicle at an operating point
(slope β, eccentricity e, hook height H, rear slip ratio i_rd) has four unknowns

* θ_fr — entry angle of the rear wheel (static sinkage s_r0 = R_r (1 − cos θ_fr)),
* θ_ff — entry angle of the front wheel,
* i_f0 — skid of the front wheel in unpowered rolling (Q_fb = 0, eq 16),
* W_r  — rear axle load (W_f = W cos β − W_r, eq 6),

stacked in this order as the last axis of ``x``, and four equations
(:func:`residuals`): the vertical balance of each wheel pair (stresses against axle
load; normal *and* shear stresses carry load), Q_fb = 0, and the moment balance about
the rear axle, eq (7), with T_D from eqs (3)–(5). Every function is vectorised over
operating points (1-D arrays). ``system`` is anything with the attributes ``vehicle``
(:class:`~slope_env.model.parameters.VehicleParams`), ``front_soil``, ``rear_soil``
(:class:`~slope_env.model.parameters.SoilParams`) and ``options``
(:class:`~slope_env.model.parameters.ModelOptions`), such as a
:class:`~slope_env.model.vehicle.TractionModel`. The choices behind each step are in
``docs/model.md``.
"""

from __future__ import annotations

import dataclasses
from typing import NamedTuple, Protocol

import numpy as np

from .parameters import ModelOptions, SoilParams, VehicleParams
from .stresses import loading_modulus, speed_factor
from .wheels import WheelForces, compaction_resistance, driven_wheel, slip_sinkage, towed_wheel

__all__ = [
    "VehicleSystem", "Axle", "resultant_angle", "penetration_speed_factor", "rear_axle",
    "front_axle", "assemble", "residuals", "residual_jacobian", "static_guess", "box",
    "MAX_STEP", "FD_STEP", "INPUTS",
]

#: Names of the operating-point inputs, in the order of ``solve``'s arguments.
INPUTS = ("slope", "eccentricity", "hook_height", "slip_ratio")


class VehicleSystem(Protocol):
    """What the functions of this module need: the parameter objects of one model."""

    vehicle: VehicleParams
    front_soil: SoilParams
    rear_soil: SoilParams
    options: ModelOptions


class Axle(NamedTuple):
    """One wheel pair's forces at its entry angle θ_f, with its speed factor ξ."""

    wheel: WheelForces
    xi: np.ndarray
    theta_f: np.ndarray

    def take(self, rows: np.ndarray) -> Axle:
        """The rows ``rows`` of every array."""
        return Axle(type(self.wheel)(**{f.name: getattr(self.wheel, f.name)[rows]
                                        for f in dataclasses.fields(self.wheel)}),
                    self.xi[rows], self.theta_f[rows])

    @staticmethod
    def concatenate(axles: list[Axle]) -> Axle:
        """Axles joined along the point axis."""
        wheel = type(axles[0].wheel)(**{
            f.name: np.concatenate([getattr(a.wheel, f.name) for a in axles])
            for f in dataclasses.fields(axles[0].wheel)})
        return Axle(wheel, np.concatenate([a.xi for a in axles]),
                    np.concatenate([a.theta_f for a in axles]))


def resultant_angle(load, compaction, torque, radius: float, iterations: int = 3):
    """Angle θ_red at which the rear wheel's ground reaction acts (Fig. 1).

    The normal stresses on a rigid rim are radial, so the reactions other than the
    tangential Q_rd / R_r pass through the axle: tan θ = L / (W − Q sin θ / R), solved by
    Newton's method from the closed form with Q = 0 (see ``docs/model.md``, "Resultant
    angles").

    Parameters
    ----------
    load : numeric
        axle load W [N]
    compaction : numeric
        compaction resistance L of the axle, eq (18) [N]
    torque : numeric
        driving torque Q of the axle, eq (10) [N·cm]
    radius : float
        wheel radius R [cm]
    iterations : int, default 3
        Newton steps (three reach machine precision over the operating range)

    Returns
    -------
    theta : ndarray
        θ_red [rad]
    """
    load = np.asarray(load, float)
    f_t = np.asarray(torque, float) / radius
    theta = np.arctan2(compaction, np.maximum(load, 1e-12))
    theta = np.arctan2(compaction, np.maximum(load - f_t * np.sin(theta), 1e-12))
    for _ in range(iterations):
        g = (load - f_t * np.sin(theta)) * np.sin(theta) - compaction * np.cos(theta)
        dg = (load * np.cos(theta) - f_t * np.sin(2 * theta) + compaction * np.sin(theta))
        theta = theta - g / np.where(np.abs(dg) > 1e-12, dg, 1e-12)
    return theta


def penetration_speed_factor(options: ModelOptions, soil: SoilParams, theta_f,
                             peripheral_speed, vehicle_speed) -> np.ndarray:
    """Speed factor ξ of the loading law and of eqs (17), (18) for the chosen V_p.

    Parameters
    ----------
    options : ModelOptions
        ``penetration_speed`` picks V_p: ``"plate"`` (ξ = 1), ``"fraction"``
        (α V) or ``"entry"`` (α R ω sin θ_f), α = ``penetration_speed_factor``
    soil : SoilParams
        λ, κ, V_0 of the speed factor
    theta_f : numeric
        entry angle θ_f [rad]
    peripheral_speed : numeric
        rim speed R ω of the wheel [cm/s]
    vehicle_speed : numeric
        vehicle speed V, eq (2) [cm/s]

    Returns
    -------
    xi : ndarray
        ξ [-]
    """
    o = options
    if o.penetration_speed == "plate":
        return np.ones_like(np.asarray(theta_f, float))
    if o.penetration_speed == "fraction":
        vp = o.penetration_speed_factor * vehicle_speed
        vp = np.broadcast_to(vp, np.broadcast_shapes(np.shape(vp), np.shape(theta_f)))
    else:  # "entry": normal speed of the rim at the entry point
        vp = o.penetration_speed_factor * peripheral_speed * np.sin(theta_f)
    return speed_factor(soil, vp)


def rear_axle(system: VehicleSystem, theta_fr, slip_ratio) -> Axle:
    """The driven rear wheel pair at entry angle θ_fr [rad] and slip i_rd [-] (eqs 8–10)."""
    v, s = system.vehicle, system.rear_soil
    rw = v.rear_peripheral_speed
    xi = penetration_speed_factor(system.options, s, theta_fr, rw, rw * (1.0 - slip_ratio))
    wheel = driven_wheel(theta_fr, slip_ratio, s, v.rear_width, v.rear_radius, xi,
                         system.options)
    return Axle(wheel, xi, theta_fr)


def front_axle(system: VehicleSystem, theta_ff, skid, slip_ratio) -> Axle:
    """The towed front wheel pair at entry angle θ_ff [rad] and skid i_fb [-] (eqs 11–16);
    the rear slip i_rd sets the vehicle speed V (eq 2)."""
    v, s = system.vehicle, system.front_soil
    speed = v.rear_peripheral_speed * (1.0 - slip_ratio)                   # V, eq (2)
    xi = penetration_speed_factor(system.options, s, theta_ff, speed * (1.0 + skid),
                                  speed)                                  # R_f ω_f, eq (1)
    wheel = towed_wheel(theta_ff, skid, s, v.front_width, v.front_radius, xi, system.options)
    return Axle(wheel, xi, theta_ff)


def assemble(system: VehicleSystem, rear: Axle, front: Axle, rear_load, inputs: dict) -> dict:
    """Everything downstream of the wheel stresses, and the moment of eq (7).

    Returns a dict of arrays: ``w_f`` (eq 6), the sinkages ``s_r0``, ``s_f0`` (static),
    ``s_rs``, ``s_fs`` (slip), ``s_r``, ``s_f``; ``l_rcd``, ``l_fcb`` (eqs 18, 17), ``q_rd``
    (eq 10), ``th_red``, ``t_rd``, ``t_fb``, ``t_d`` (eqs 3–5), ``th_t`` (inclination) and
    ``moment`` (eq 7, N·cm, zero at the steady state).
    """
    v, o = system.vehicle, system.options
    beta, e, h = inputs["slope"], inputs["eccentricity"], inputs["hook_height"]
    W, D, hg = v.weight, v.wheelbase, v.cg_height
    w_r = rear_load
    w_f = W * np.cos(beta) - w_r                                             # eq (6)
    rw, fw = rear.wheel, front.wheel
    s_r0 = v.rear_radius * (1.0 - np.cos(rear.theta_f))
    s_f0 = v.front_radius * (1.0 - np.cos(front.theta_f))
    s_rs = slip_sinkage(rw, w_r, system.rear_soil, v.rear_width, o)
    s_fs = slip_sinkage(fw, w_f, system.front_soil, v.front_width, o)
    s_r, s_f = s_r0 + s_rs, s_f0 + s_fs
    l_rcd = compaction_resistance(s_r, system.rear_soil, v.rear_width, rear.xi)     # (18)
    l_fcb = compaction_resistance(s_f, system.front_soil, v.front_width, front.xi)  # (17)
    q_rd = rw.torque
    th_red = resultant_angle(w_r, l_rcd, q_rd, v.rear_radius)
    t_rd = q_rd / v.rear_radius * np.cos(th_red) - l_rcd - w_r * np.tan(beta)  # eq (3)
    t_fb = -l_fcb - w_f * np.tan(beta)                                         # eq (4)
    t_d = t_rd + t_fb                                                          # eq (5)
    sin_t = ((v.front_radius - s_f) - (v.rear_radius - s_r)) / D
    th_t = np.arcsin(np.minimum(np.maximum(sin_t, -1.0), 1.0))
    ct, st, tt = np.cos(th_t), np.sin(th_t), np.tan(th_t)
    arm = D / 2.0 - (e * D + hg * tt)
    moment = (w_f * D * ct + l_fcb * D * st - W * np.cos(beta) * arm * ct        # eq (7)
              + h * t_d * ct - (v.hitch_distance - D / 2.0) * t_d * st
              + W * np.sin(beta) * (hg / ct + arm * st))
    return {
        "w_f": w_f, "s_r0": s_r0, "s_f0": s_f0, "s_rs": s_rs, "s_fs": s_fs,
        "s_r": s_r, "s_f": s_f, "l_rcd": l_rcd, "l_fcb": l_fcb, "q_rd": q_rd,
        "th_red": th_red, "t_rd": t_rd, "t_fb": t_fb, "t_d": t_d, "th_t": th_t,
        "moment": moment,
    }


def residuals(system: VehicleSystem, rear: Axle, front: Axle, rear_load,
              assembled: dict) -> np.ndarray:
    """The four scaled residuals (n, 4): rear and front vertical balance (/ W), front
    torque Q_fb (/ W R_f, eq 16) and eq (7) (/ W D)."""
    v = system.vehicle
    W = v.weight
    return np.stack([
        (rear.wheel.vertical - rear_load) / W,
        (front.wheel.vertical - assembled["w_f"]) / W,
        front.wheel.torque / (W * v.front_radius),
        assembled["moment"] / (W * v.wheelbase),
    ], axis=-1)


def evaluate(system: VehicleSystem, x: np.ndarray, inputs: dict):
    """Both axles, the assembly and the residuals at unknowns ``x`` (n, 4)."""
    slip = inputs["slip_ratio"]
    rear = rear_axle(system, x[:, 0], slip)
    front = front_axle(system, x[:, 1], x[:, 2], slip)
    asm = assemble(system, rear, front, x[:, 3], inputs)
    return rear, front, asm, residuals(system, rear, front, x[:, 3], asm)


#: Largest change of each unknown per Newton step (θ_fr, θ_ff [rad], i_f [-], W_r / W).
MAX_STEP = np.array([0.1, 0.1, 0.05, 0.25])
#: Forward-difference step of each unknown (W_r's as a fraction of W).
FD_STEP = np.array([1e-7, 1e-7, 1e-8, 1e-4])


def residual_jacobian(system: VehicleSystem, x: np.ndarray, inputs: dict, rear: Axle,
                      front: Axle, r: np.ndarray) -> np.ndarray:
    """d residuals / dx (n, 4, 4) by forward differences, given the axles and the
    residuals ``r`` at ``x``.

    The system is block-sparse: the rear wheel depends on θ_fr only, the front on θ_ff
    and i_f only, so the four columns cost one extra rear and two extra front
    evaluations, all in one call per wheel.
    """
    n = x.shape[0]
    fd = FD_STEP * np.array([1.0, 1.0, 1.0, system.vehicle.weight])
    slip = inputs["slip_ratio"]
    rear_p = rear_axle(system, x[:, 0] + fd[0], slip)
    front_p = front_axle(system, np.concatenate([x[:, 1] + fd[1], x[:, 1]]),
                         np.concatenate([x[:, 2], x[:, 2] + fd[2]]),
                         np.concatenate([slip, slip]))
    # the four perturbed states side by side: θ_fr, θ_ff, i_f, W_r
    rear4 = Axle.concatenate([rear_p, rear, rear, rear])
    front4 = Axle.concatenate([front, front_p, front])
    w_r4 = np.concatenate([x[:, 3], x[:, 3], x[:, 3], x[:, 3] + fd[3]])
    inp4 = {k: np.tile(a, 4) for k, a in inputs.items()}
    asm = assemble(system, rear4, front4, w_r4, inp4)
    r4 = residuals(system, rear4, front4, w_r4, asm).reshape(4, n, -1)
    return np.moveaxis((r4 - r[None]) / fd[:, None, None], 0, -1)


def static_guess(system: VehicleSystem, inputs: dict) -> np.ndarray:
    """Unknowns (n, 4) from statics: axle loads from eq (7) with T_D = 0 and θ_t = 0,
    entry angles from the plate law's sinkage under those loads, skid 0.6 (cos θ_ff − 1)."""
    v = system.vehicle
    beta, e, slip = inputs["slope"], inputs["eccentricity"], inputs["slip_ratio"]
    W, D = v.weight, v.wheelbase
    w_f = W * np.cos(beta) * (0.5 - e) - W * np.sin(beta) * v.cg_height / D
    w_f = np.clip(w_f, 0.05 * W, 0.9 * W * np.cos(beta))
    w_r = W * np.cos(beta) - w_f
    theta = []
    for load, soil, width, radius in ((w_r, system.rear_soil, v.rear_width, v.rear_radius),
                                      (w_f, system.front_soil, v.front_width,
                                       v.front_radius)):
        k = loading_modulus(soil, width)
        xi = 1.0
        for _ in range(3):
            s = (load / (1.5 * width * xi * k * np.sqrt(2 * radius))) ** (1 / (soil.n + 0.5))
            th = np.arccos(np.clip(1 - s / radius, 0.2, 1.0))
            xi = penetration_speed_factor(system.options, soil, th, v.rear_peripheral_speed,
                                          v.rear_peripheral_speed * (1 - slip))
        theta.append(th)
    skid = 0.6 * (np.cos(theta[1]) - 1.0)
    return np.stack([theta[0], theta[1], skid, w_r], axis=-1)


def box(system: VehicleSystem, slope: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper bounds (n, 4) of the unknowns: angles in (0, 1.4] rad, a skid in
    [−0.95, 0), both axle loads > 0."""
    W = system.vehicle.weight
    n = slope.size
    lower = np.stack([np.full(n, 1e-5), np.full(n, 1e-5), np.full(n, -0.95),
                      np.full(n, 1e-7 * W)], axis=-1)
    upper = np.stack([np.full(n, 1.4), np.full(n, 1.4), np.full(n, -1e-9),
                      W * np.cos(slope) * (1 - 1e-7)], axis=-1)
    return lower, upper
