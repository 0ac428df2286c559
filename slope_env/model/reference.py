"""A slow, scalar reference solution of the same model, for tests and benchmarks.

Written independently of the vectorised path: adaptive quadrature
(:func:`scipy.integrate.quad`, split at the shear-state changes) of the stress
distributions instead of fixed Gauss–Legendre rules, a bracketed root (brentq) for the
angle θ_q of the shear reversal, and MINPACK's hybrid method for the four equations of
one operating point instead of the batched Newton iteration. Only the stress laws
themselves are shared (``wheels``' pointwise functions). About 0.2 s per point.
"""

from __future__ import annotations

import math
import warnings
from typing import TYPE_CHECKING

import numpy as np
from scipy.integrate import IntegrationWarning, quad
from scipy.optimize import brentq, fsolve

from .axles import resultant_angle
from .stresses import (
    contact_state,
    loading_modulus,
    loading_stress,
    rebound_stress,
    slippage_driven,
    slippage_towed,
    speed_factor,
)
from .wheels import compaction_resistance

if TYPE_CHECKING:
    from .vehicle import TractionModel

__all__ = ["reference_solve", "ReferenceSolveError", "SpuriousRootError"]


class ReferenceSolveError(RuntimeError):
    """The reference path found no steady state at the operating point."""


class SpuriousRootError(ReferenceSolveError):
    """MINPACK stopped at a point that is not a steady state (see :func:`_check_root`)."""

_Q = {"epsabs": 1e-10, "epsrel": 1e-10, "limit": 100}


def _xi(model: TractionModel, soil, theta_f, peripheral, speed):
    o = model.options
    if o.penetration_speed == "plate":
        return 1.0
    vp = o.penetration_speed_factor * (speed if o.penetration_speed == "fraction"
                                       else peripheral * math.sin(theta_f))
    return float(speed_factor(soil, vp))


def _normal_stress_fn(theta_f, soil, width, radius, xi, options):
    """σ(θ) as a scalar function, with σ_m and the exit angle θ_r."""
    kl, ku, sm, tr = (float(x) for x in contact_state(theta_f, soil, width, radius, xi, options))

    def sigma(t):
        return float(loading_stress(t, theta_f, xi, kl, soil.n, radius) if t >= 0
                     else rebound_stress(t, sm, ku, soil.n_r, radius))

    return sigma, sm, tr


def _rear(model: TractionModel, theta_f, slip):
    v, s, o = model.vehicle, model.rear_soil, model.options
    R, B = v.rear_radius, v.rear_width
    xi = _xi(model, s, theta_f, v.rear_peripheral_speed, v.rear_peripheral_speed * (1 - slip))
    sigma, sm, tr = _normal_stress_fn(theta_f, s, B, R, xi, o)

    def tau(t):
        j = float(slippage_driven(t, theta_f, slip, R))
        return (s.m_c + s.m_f * sigma(t)) * (1 - math.exp(-s.a * j))

    vert = sum(quad(lambda t: sigma(t) * math.cos(t) + tau(t) * math.sin(t), a, b, **_Q)[0]
               for a, b in ((-tr, 0.0), (0.0, theta_f)))
    torq = sum(quad(tau, a, b, **_Q)[0] for a, b in ((-tr, 0.0), (0.0, theta_f)))
    j_exit = abs(float(slippage_driven(-tr, theta_f, slip, R)))
    return {"vertical": 2 * B * R * vert, "torque": 2 * B * R * R * torq, "xi": xi,
            "theta_r": tr, "j_exit": j_exit, "length": R * (math.sin(theta_f) + math.sin(tr)),
            "sigma_m": sm}


def _front(model: TractionModel, theta_f, skid, slip):
    v, s, o = model.vehicle, model.front_soil, model.options
    R, B = v.front_radius, v.front_width
    speed = v.rear_peripheral_speed * (1 - slip)
    xi = _xi(model, s, theta_f, speed * (1 + skid), speed)
    sigma, sm, tr = _normal_stress_fn(theta_f, s, B, R, xi, o)

    def j(t):
        return float(slippage_towed(t, theta_f, skid, R))

    tp = math.acos(1 + skid) if 1 + skid > math.cos(theta_f) else theta_f
    jp = j(tp)
    taup = (s.m_c + s.m_f * sigma(tp)) * (1 - math.exp(-s.a * max(jp, 0.0)))
    jq = jp - (taup / s.k_0) ** (1 / s.n_0)
    if j(-tr) >= jq:
        tq = -tr
    else:
        tq = brentq(lambda t: j(t) - jq, -tr, tp, xtol=1e-15) if tp > -tr else tp

    def tau(t):
        jj = j(t)
        strength = s.m_c + s.m_f * sigma(t)
        if t >= tp:
            return strength * (1 - math.exp(-s.a * max(jj, 0.0)))
        if t >= tq:
            return taup - s.k_0 * max(jp - jj, 0.0) ** s.n_0
        return -strength * (1 - math.exp(-s.a * max(jq - jj, 0.0)))

    pts = sorted({-tr, 0.0, min(max(tq, -tr), tp), tp, theta_f})
    segs = [(a, b) for a, b in zip(pts[:-1], pts[1:], strict=True) if b > a]
    vert = sum(quad(lambda t: sigma(t) * math.cos(t) + tau(t) * math.sin(t), a, b, **_Q)[0]
               for a, b in segs)
    torq = sum(quad(tau, a, b, **_Q)[0] for a, b in segs)
    j_exit = abs(j(-tr))
    return {"vertical": 2 * B * R * vert, "torque": 2 * B * R * R * torq, "xi": xi,
            "theta_r": tr, "j_exit": j_exit, "length": R * (math.sin(theta_f) + math.sin(tr)),
            "sigma_m": sm}


def _slip_sinkage(model, piece, load, soil, width):
    o = model.options
    if o.slip_sinkage == "none":
        return 0.0
    p = (load / (2 * width * piece["length"]) if o.slip_sinkage_pressure == "mean"
         else piece["sigma_m"])
    return soil.c_0 * (o.slip_sinkage_pressure_scale * p) ** soil.c_1 * piece["j_exit"] ** soil.c_2


def reference_solve(model: TractionModel, slope: float, eccentricity: float,
                    hook_height: float, slip_ratio: float) -> dict:
    """T_D and the state at one operating point, by the slow scalar path.

    The four equations (each wheel pair's vertical balance, Q_fb = 0, eq (7)) are
    solved by MINPACK's hybrid method (:func:`scipy.optimize.fsolve`) on adaptive
    quadratures, from a static initial guess of its own.

    Parameters
    ----------
    model : TractionModel
        the parameters and options
    slope : float
        terrain slope β [rad]
    eccentricity : float
        eccentricity e [-]
    hook_height : float
        hook height H [cm]
    slip_ratio : float
        rear slip ratio i_rd [-]

    Returns
    -------
    dict of float
        ``tractive_effort``, ``rear_load``, ``front_load``, ``driving_force``,
        ``rear_compaction``, ``front_compaction`` [N]; ``rear_sinkage``,
        ``front_sinkage``, ``rear_static_sinkage``, ``front_static_sinkage`` [cm];
        ``front_skid`` [-]; ``inclination``, ``rear_entry_angle``, ``front_entry_angle``
        [rad]; ``residual``: the largest scaled residual of the four equations.

    Raises
    ------
    ReferenceSolveError
        MINPACK did not converge.
    SpuriousRootError
        it stopped at a point that is not a steady state (outside the box, a residual
        above 1e-8 without the box penalty, an axle without load or sinkage).
    """
    v = model.vehicle
    W, D, hg = v.weight, v.wheelbase, v.cg_height
    beta, e, h, slip = map(float, (slope, eccentricity, hook_height, slip_ratio))

    lower = np.array([1e-5, 1e-5, -0.95, 1.0])
    upper = np.array([1.4, 1.4, -1e-9, W * math.cos(beta) - 1.0])

    def state(x):
        # MINPACK steps freely: evaluate at the nearest admissible point and add the
        # distance to it, so the iteration is pushed back into the physical domain
        x = np.asarray(x, float)
        xc = np.clip(x, lower, upper)
        penalty = float(np.sum(np.abs(x - xc) / (upper - lower)))
        th_r, th_f, skid, w_r = map(float, xc)
        rear = _rear(model, th_r, slip)
        front = _front(model, th_f, skid, slip)
        w_f = W * math.cos(beta) - w_r                                               # (6)
        s_r = v.rear_radius * (1 - math.cos(th_r)) + _slip_sinkage(
            model, rear, w_r, model.rear_soil, v.rear_width)
        s_f = v.front_radius * (1 - math.cos(th_f)) + _slip_sinkage(
            model, front, w_f, model.front_soil, v.front_width)
        l_r = float(compaction_resistance(s_r, model.rear_soil, v.rear_width, rear["xi"]))
        l_f = float(compaction_resistance(s_f, model.front_soil, v.front_width, front["xi"]))
        q = rear["torque"]
        th_red = float(resultant_angle(w_r, l_r, q, v.rear_radius, iterations=30))
        t_d = q / v.rear_radius * math.cos(th_red) - l_r - l_f - W * math.sin(beta)   # (5)
        th_t = math.asin(((v.front_radius - s_f) - (v.rear_radius - s_r)) / D)
        ct, st = math.cos(th_t), math.sin(th_t)
        arm = D / 2 - (e * D + hg * math.tan(th_t))
        m7 = (w_f * D * ct + l_f * D * st - W * math.cos(beta) * arm * ct + h * t_d * ct
              - (v.hitch_distance - D / 2) * t_d * st
              + W * math.sin(beta) * (hg / ct + arm * st))                            # (7)
        raw = [(rear["vertical"] - w_r) / W, (front["vertical"] - w_f) / W,
               front["torque"] / (W * v.front_radius), m7 / (W * D)]
        out = {"tractive_effort": t_d, "rear_load": w_r, "front_load": w_f,
               "rear_sinkage": s_r, "front_sinkage": s_f, "front_skid": skid,
               "inclination": th_t, "driving_force": q / v.rear_radius,
               "rear_compaction": l_r, "front_compaction": l_f,
               "rear_entry_angle": th_r, "front_entry_angle": th_f,
               "rear_static_sinkage": v.rear_radius * (1 - math.cos(th_r)),
               "front_static_sinkage": v.front_radius * (1 - math.cos(th_f)),
               "outside_box": penalty, "raw": raw}
        return [r + penalty for r in raw], out

    # static guess: loads from eq (7) with T_D = 0, θ_t = 0; sinkage from the plate law
    w_f0 = W * math.cos(beta) * (0.5 - e) - W * math.sin(beta) * hg / D
    w_r0 = W * math.cos(beta) - w_f0
    guess = []
    for load, soil, width, radius in ((w_r0, model.rear_soil, v.rear_width, v.rear_radius),
                                      (w_f0, model.front_soil, v.front_width, v.front_radius)):
        k = loading_modulus(soil, width)
        xi, th = 1.0, 0.3
        for _ in range(4):  # the plate law with the speed factor at the guessed angle
            s0 = (load / (1.5 * width * xi * k * math.sqrt(2 * radius))) ** (1 / (soil.n + 0.5))
            th = math.acos(max(1 - s0 / radius, 0.2))
            xi = _xi(model, soil, th, v.rear_peripheral_speed,
                     v.rear_peripheral_speed * (1 - slip))
        guess.append(th)
    x0 = [guess[0], guess[1], 0.6 * (math.cos(guess[1]) - 1), w_r0]
    with warnings.catch_warnings():  # quad's accuracy notes; the residual is checked below
        warnings.simplefilter("ignore", IntegrationWarning)
        x, info, ier, msg = fsolve(lambda x: state(x)[0], x0, full_output=True, xtol=1e-12)
        res, out = state(x)
    point = (beta, e, h, slip)
    if ier != 1:
        raise ReferenceSolveError(f"reference solve failed at {point}: {msg}")
    _check_root(point, out, W)
    raw = out.pop("raw")
    out["residual"] = max(abs(r) for r in raw)
    out.pop("outside_box")
    return {k: float(np.asarray(val)) for k, val in out.items()}


def _check_root(point, out: dict, weight: float) -> None:
    """Refuse a root that is not a steady state of the model.

    MINPACK works on the residuals plus the distance to the box, so it can stop outside
    the box where that penalty cancels a residual: (0.1396, −0.24, 60, 0.3948) "converged"
    to W_r = 470.6 N on a rear wheel with 7.5e-10 cm of sinkage, which carries no load.
    A root is accepted only if it lies in the box, every equation's own residual (no
    penalty) is below 1e-8, both axles carry load with a sinkage that can carry it (the
    vertical balance of each wheel, checked by those residuals, and a static sinkage
    above 1e-6 cm, well below any sinkage of a loaded wheel on this soil).
    """
    problems = []
    if out["outside_box"] > 1e-12:
        problems.append(f"the root lies outside the box of the unknowns "
                        f"(distance {out['outside_box']:.3g})")
    names = ("rear vertical balance", "front vertical balance", "front torque Q_fb (16)",
             "moment balance (7)")
    for name, r in zip(names, out["raw"], strict=True):
        if not abs(r) <= 1e-8:
            problems.append(f"{name} residual {r:.3g} (scaled)")
    for axle in ("rear", "front"):
        if not out[f"{axle}_load"] > 1e-7 * weight:
            problems.append(f"{axle} axle load {out[f'{axle}_load']:.4g} N")
        if not out[f"{axle}_static_sinkage"] > 1e-6:
            problems.append(f"{axle} static sinkage {out[f'{axle}_static_sinkage']:.3g} cm "
                            f"under a load of {out[f'{axle}_load']:.4g} N")
    if problems:
        raise SpuriousRootError(f"reference solve at {point} stopped at a point that is not "
                                f"a steady state: " + "; ".join(problems))
