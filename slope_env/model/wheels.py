"""Stress distributions and axle forces of the driven rear and the towed front wheel.

Plain functions on numpy arrays (any broadcastable shape); units N, cm, rad (see
:mod:`slope_env.model.parameters`). Angles θ are central angles measured from the
bottom point of the rim (normal to the terrain), positive forward; the contact runs
from the exit angle −θ_r behind the bottom to the entry angle θ_f ahead of it.

Every integral is a fixed-order Gauss–Legendre rule, vectorised over points and nodes
(the node axis is the last axis). Integrable endpoint singularities (z^n at the entry,
(1 − cos θ)^n_r at the bottom) are removed by the substitutions θ = θ_f (1 − u²) and
θ = −θ_r u², so the rules converge fast.

Each axle carries two identical wheels: the factor 2 of eqs (10), (16)–(18). The
stress laws themselves are in :mod:`slope_env.model.stresses`.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from .parameters import ModelOptions, SoilParams
from .stresses import (
    contact_state,
    loading_law,
    loading_modulus,
    reverse_shear,
    shear_law,
    slippage_driven,
    slippage_driven_from_sines,
    slippage_towed,
    slippage_towed_from_sines,
    towed_shear_peak,
    unloading_law,
    unloading_shear,
)

__all__ = ["WheelForces", "gauss_legendre", "driven_wheel", "towed_wheel",
           "compaction_resistance", "slip_sinkage"]


@lru_cache(maxsize=16)
def gauss_legendre(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Nodes and weights of the n-point Gauss–Legendre rule on [0, 1]."""
    x, w = np.polynomial.legendre.leggauss(n)
    return (x + 1.0) / 2.0, w / 2.0


@dataclass(frozen=True)
class WheelForces:
    """Axle forces of one wheel pair from its stress distribution.

    Attributes
    ----------
    vertical : ndarray
        2 B R ∫ (σ cos θ + τ sin θ) dθ, the load the axle carries, N.
    torque : ndarray
        2 B R² ∫ τ dθ, eq (10) or (16), N·cm.
    exit_angle : ndarray
        θ_r, rad.
    exit_slippage : ndarray
        |j| at the exit angle (the slippage a soil element has undergone), cm.
    contact_length : ndarray
        R (sin θ_f + sin θ_r), the projected contact length, cm.
    peak_stress : ndarray
        σ_m, the normal stress at the bottom point, N/cm².
    """

    vertical: np.ndarray
    torque: np.ndarray
    exit_angle: np.ndarray
    exit_slippage: np.ndarray
    contact_length: np.ndarray
    peak_stress: np.ndarray


def _as_arrays(*values):
    """Float arrays of one broadcast shape (no copy when they already share a shape)."""
    arrays = [np.asarray(v, dtype=float) for v in values]
    shape = arrays[0].shape
    if all(a.shape == shape for a in arrays[1:]):
        return arrays
    return np.broadcast_arrays(*arrays)


def _sin_cos(theta):
    """sin θ and cos θ for |θ| < π/2 (every contact angle), cos from sin: one
    transcendental per node instead of two, to ~1e-15 relative."""
    sn = np.sin(theta)
    return sn, np.sqrt((1.0 - sn) * (1.0 + sn))


def _segments(bounds, counts: tuple[int, ...]):
    """Gauss–Legendre nodes θ (…, n) and weights dθ on consecutive segments.

    ``bounds`` is (…, k + 1): the ends of k segments, ``counts`` their node numbers. On
    each segment [lo, hi], θ = hi − (hi − lo) u², dθ = 2 (hi − lo) u du on u ∈ [0, 1]
    (nodes clustered at ``hi``): it removes a (hi − θ)^p endpoint singularity (the z^n of
    the loading law at the entry angle, the (1 − cos θ)^n_r of the unloading law at the
    bottom point) and costs nothing on a smooth integrand. All segments in one array.
    """
    seg, u2, w2 = _segment_rule(counts)
    hi = bounds[..., 1:]
    span = hi - bounds[..., :-1]
    # np.take, not hi[..., seg]: fancy indexing of the last axis returns a column-major
    # array for a batch of points (row-major for one point), and the node sums would then
    # run in a different order, so a point's forces would depend on its batch in the last bits
    hi_n, span_n = np.take(hi, seg, axis=-1), np.take(span, seg, axis=-1)
    return hi_n - span_n * u2, span_n * w2


@lru_cache(maxsize=16)
def _segment_rule(counts: tuple[int, ...]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Segment index, u² and 2 u w of each node (see :func:`_segments`)."""
    seg = np.concatenate([np.full(n, k) for k, n in enumerate(counts)])
    u, w = zip(*(gauss_legendre(n) for n in counts), strict=True)
    u, w = np.concatenate(u), np.concatenate(w)
    return seg, u * u, 2.0 * u * w


def _axle_forces(sigma, tau, cos_t, sin_t, weights, width, radius, theta_f, theta_r,
                 j_exit, sigma_m) -> WheelForces:
    """Integrate the rim stresses of one wheel pair (factor 2: two wheels per axle)."""
    vertical = np.einsum("...k,...k->...", sigma * cos_t + tau * sin_t, weights)
    torque = np.einsum("...k,...k->...", tau, weights)
    return WheelForces(2.0 * width * radius * vertical, 2.0 * width * radius**2 * torque,
                       theta_r, np.abs(j_exit), radius * (np.sin(theta_f) + np.sin(theta_r)),
                       sigma_m)


def driven_wheel(theta_f, slip_ratio, soil: SoilParams, width: float, radius: float,
                 xi, options: ModelOptions) -> WheelForces:
    """Axle forces of the driven rear wheel pair (eqs 8–10).

    Normal stress: the plate loading law ahead of the bottom point, the unloading law
    behind it (``docs/model.md``, choice 1). Shear: eq (9) with the slippage of eq (8).
    Torque: eq (10).

    Parameters
    ----------
    theta_f : numeric
        entry angle θ_f [rad] (static sinkage R (1 − cos θ_f))
    slip_ratio : numeric
        slip ratio i_rd [-], eq (2)
    soil : SoilParams
        the rear wheel's constants (Table 1)
    width : float
        wheel width B [cm]
    radius : float
        wheel radius R [cm]
    xi : numeric
        speed factor ξ [-]
    options : ModelOptions
        ``quadrature_nodes`` and ``rebound``

    Returns
    -------
    WheelForces
        vertical load carried [N], torque Q_rd [N·cm], exit angle [rad], exit slippage
        [cm], projected contact length [cm], peak normal stress [N/cm²], for the pair
    """
    theta_f, slip_ratio, xi = _as_arrays(theta_f, slip_ratio, xi)
    n_q = options.quadrature_nodes
    k_l, k_u, sigma_m, theta_r = contact_state(theta_f, soil, width, radius, xi, options)

    tf, sl, xn = theta_f[..., None], slip_ratio[..., None], xi[..., None]
    # one node array: [behind the bottom point | ahead of it]
    n_b = max(n_q // 2, 4)
    th, wt = _segments(np.stack([-theta_r, np.zeros_like(theta_f), theta_f], axis=-1),
                       (n_b, n_q))
    sn, c = _sin_cos(th)
    sigma = loading_law(np.maximum(radius * (c - np.cos(tf)), 0.0), xn, k_l, soil.n)
    sigma[..., :n_b] = unloading_law(radius * (1.0 - c[..., :n_b]), sigma_m[..., None], k_u,
                                      soil.n_r)
    j = slippage_driven_from_sines(th, sn, tf, np.sin(tf), sl, radius)                  # eq (8)
    tau = shear_law(soil.m_c + soil.m_f * sigma, j, soil.a)                      # eq (9)
    j_exit = slippage_driven(-theta_r, theta_f, slip_ratio, radius)
    return _axle_forces(sigma, tau, c, sn, wt, width, radius, theta_f, theta_r, j_exit,
                        sigma_m)                                           # eq (10)


def towed_wheel(theta_f, skid, soil: SoilParams, width: float, radius: float, xi,
                options: ModelOptions) -> WheelForces:
    """Forces of the towed (unpowered) front wheel pair for entry angle θ_f, skid i_fb.

    For cos θ_f − 1 <= i_fb < 0 the soil element under the rim is first loaded in
    shear (eq 12) from the entry to θ_p = arccos(1 + i_fb), where the slippage j_bf of
    eq (11) peaks at j_p with τ_p; then unloaded (eq 13) until τ reaches zero at
    j_q = j_p − (τ_p / k_0)^(1/n_0) (angle θ_q), then loaded in reverse (eq 14). For
    i_fb < cos θ_f − 1 the slippage is negative over the whole contact and the shear
    is reversed throughout (eq 15, read with |j| so that the shear brakes the wheel);
    that is the limit θ_p = θ_f, j_p = τ_p = j_q = 0 of the three-state history, so
    both cases share one code path. Torque: eq (16).

    Parameters
    ----------
    theta_f : numeric
        entry angle θ_f [rad]
    skid : numeric
        skid i_fb [-], eq (1), < 0
    soil : SoilParams
        the front wheel's constants (Table 1), with k_0 > 0
    width, radius : float
        wheel width B and radius R [cm]
    xi : numeric
        speed factor ξ [-]
    options : ModelOptions
        ``quadrature_nodes`` and ``rebound``

    Returns
    -------
    WheelForces
        as :func:`driven_wheel`; ``torque`` is Q_fb [N·cm], zero in unpowered rolling
    """
    theta_f, skid, xi = _as_arrays(theta_f, skid, xi)
    if soil.k_0 <= 0:
        raise ValueError("k_0: the towed wheel needs the shear unloading modulus k_0 > 0")
    n_q = options.quadrature_nodes
    k_l, k_u, sigma_m, theta_r = contact_state(theta_f, soil, width, radius, xi, options)

    theta_p, j_p, tau_p, j_q = towed_shear_peak(theta_f, skid, xi, k_l, soil, radius)
    # θ_q: j_bf(θ_q) = j_q on [−θ_r, θ_p], where j_bf increases with θ. Newton from
    # θ_p's side is monotone on the concave part; clipping keeps it in the bracket.
    lo = -theta_r
    j_exit = slippage_towed(lo, theta_f, skid, radius)
    no_reverse = j_exit >= j_q
    # (four steps reach machine precision over the operating range)
    theta_q = np.minimum(0.0, theta_p)
    c_f = radius * (theta_f - np.sin(theta_f) / (1.0 + skid)) - j_q
    inv = radius / (1.0 + skid)
    for _ in range(4):
        g = c_f - radius * theta_q + inv * np.sin(theta_q)   # j_bf(θ_q) − j_q, eq (11)
        dg = np.maximum(inv * np.cos(theta_q) - radius, 1e-12)
        theta_q = np.minimum(np.maximum(theta_q - g / dg, lo), theta_p)
    theta_q = np.where(no_reverse, lo, theta_q)

    tf, sk, xn = theta_f[..., None], skid[..., None], xi[..., None]
    sm, jp, tp, jq = sigma_m[..., None], j_p[..., None], tau_p[..., None], j_q[..., None]
    theta_q0 = np.minimum(np.maximum(theta_q, 0.0), theta_p)
    # one node array: [behind the bottom point | reverse reloading (eq 14/15) |
    # unloading (eq 13) | loading (eq 12)]; ahead of the bottom point each segment is in
    # one shear state, behind it the state changes at θ_q if θ_q < 0
    n_b = max(n_q // 2, 4)
    th, wt = _segments(np.stack([lo, np.zeros_like(theta_f), theta_q0, theta_p, theta_f],
                                axis=-1), (n_b, n_q, n_q, n_q))
    b, r, u = slice(0, n_b), slice(n_b, n_b + n_q), slice(n_b + n_q, n_b + 2 * n_q)
    ld = slice(n_b + 2 * n_q, None)
    sn, c = _sin_cos(th)
    sigma = loading_law(np.maximum(radius * (c - np.cos(tf)), 0.0), xn, k_l, soil.n)
    sigma[..., b] = unloading_law(radius * (1.0 - c[..., b]), sm, k_u, soil.n_r)
    j = slippage_towed_from_sines(th, sn, tf, np.sin(tf), sk, radius)                   # eq (11)
    strength = soil.m_c + soil.m_f * sigma
    tau = np.empty_like(th)
    tau[..., ld] = shear_law(strength[..., ld], np.maximum(j[..., ld], 0.0), soil.a)  # (12)
    tau[..., u] = unloading_shear(j[..., u], jp, tp, soil.k_0, soil.n_0)         # (13)
    tau[..., r] = reverse_shear(strength[..., r], j[..., r], jq, soil.a)         # (14)
    jb = j[..., b]
    tau[..., b] = np.where(jb >= jq, unloading_shear(jb, jp, tp, soil.k_0, soil.n_0),
                           reverse_shear(strength[..., b], jb, jq, soil.a))
    return _axle_forces(sigma, tau, c, sn, wt, width, radius, theta_f, theta_r, j_exit,
                        sigma_m)                                           # eq (16)


def compaction_resistance(sinkage, soil: SoilParams, width: float, xi) -> np.ndarray:
    """Compaction resistance L_fcb / L_rcd of one axle, eqs (17), (18).

    2 (k_c/B + k_φ) ξ B ∫_0^s z^n dz = 2 ξ (k_c/B + k_φ) B s^(n+1) / (n+1).

    Parameters
    ----------
    sinkage : numeric
        the wheel's sinkage s (static + slip) [cm]
    soil : SoilParams
        k_c, k_φ, n
    width : float
        wheel width B [cm]
    xi : numeric
        speed factor ξ [-]

    Returns
    -------
    compaction : ndarray
        L [N] for the pair of wheels
    """
    s = np.maximum(np.asarray(sinkage, float), 0.0)
    return 2.0 * xi * loading_modulus(soil, width) * width * s ** (soil.n + 1.0) / (soil.n + 1.0)


def slip_sinkage(wheel: WheelForces, load, soil: SoilParams, width: float,
                 options: ModelOptions) -> np.ndarray:
    """Muro's slip sinkage s_s = c_0 p^c_1 j^c_2, p as ``options`` choose (``docs/model.md``,
    choice 2).

    Parameters
    ----------
    wheel : WheelForces
        the wheel pair's forces (its contact length, peak stress and exit slippage j [cm])
    load : numeric
        the axle load [N]
    soil : SoilParams
        c_0, c_1, c_2
    width : float
        wheel width B [cm]
    options : ModelOptions
        ``slip_sinkage``; p is the mean contact pressure (load / (2 B × contact
        length)) or the peak normal stress, in the unit ``slip_sinkage_pressure_scale``
        chooses (kPa: 10, N/cm²: 1)

    Returns
    -------
    slip_sinkage : ndarray
        s_s [cm]
    """
    if options.slip_sinkage == "none":
        return np.zeros_like(wheel.vertical)
    if options.slip_sinkage_pressure == "mean":
        p = np.maximum(load, 0.0) / (2.0 * width * np.maximum(wheel.contact_length, 1e-12))
    else:
        p = np.maximum(wheel.peak_stress, 0.0)
    p = options.slip_sinkage_pressure_scale * p
    return soil.c_0 * p**soil.c_1 * wheel.exit_slippage**soil.c_2
