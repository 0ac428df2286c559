"""The stress laws under a rigid wheel, pointwise (eqs 8, 9, 11–15 and the soil's
loading and unloading laws).

Each law is written once here and used both by the rim integrals of
:mod:`slope_env.model.wheels` (with sin θ and cos θ already at hand, one transcendental
per node) and by the pointwise stress functions (for plots and tests). Angles θ are
central angles from the bottom point of the rim, positive forward; units N, cm, rad.
"""

from __future__ import annotations

import numpy as np

from .parameters import ModelOptions, SoilParams

__all__ = [
    "speed_factor", "loading_modulus", "unloading_modulus", "rebound_angle",
    "slippage_driven", "slippage_towed", "slippage_driven_from_sines",
    "slippage_towed_from_sines", "loading_law", "unloading_law", "shear_law",
    "unloading_shear", "reverse_shear", "loading_stress", "rebound_stress",
    "towed_shear_peak", "contact_state", "driven_wheel_stresses", "towed_wheel_stresses",
]


def loading_modulus(soil: SoilParams, width: float) -> float:
    """k_c / B + k_φ of the plate loading law σ = ξ (k_c/B + k_φ) z^n, N/cm^(n+2)."""
    return soil.k_c / width + soil.k_phi


def unloading_modulus(soil: SoilParams, width: float) -> float:
    """k_cr / B + k_φr of the unloading law, N/cm^(n_r+2)."""
    return soil.k_cr / width + soil.k_phir


def speed_factor(soil: SoilParams, penetration_speed: np.ndarray | float) -> np.ndarray:
    """Speed factor of the loading law and of eqs (17), (18).

    Parameters
    ----------
    soil : SoilParams
        λ, κ and the plate tests' speed V_0 [cm/s]
    penetration_speed : numeric
        penetration speed V_p [cm/s]

    Returns
    -------
    xi : ndarray
        ξ = (1 + λ V_p^κ) / (1 + λ V_0^κ) [-]
    """
    vp = np.asarray(penetration_speed, dtype=float)
    return (1.0 + soil.lam * vp**soil.kappa) / (1.0 + soil.lam * soil.V_0**soil.kappa)


def rebound_angle(sigma_max, soil: SoilParams, width: float, radius: float,
                  sinkage, options: ModelOptions) -> np.ndarray:
    """Exit angle θ_r where the rebounding soil leaves the rim.

    The unloading law σ = σ_m − (k_cr/B + k_φr)(s − z)^n_r reaches zero at an elastic
    rebound h_e = (σ_m / k_u)^(1/n_r) (capped at the sinkage); the rim rises by h_e
    at R (1 − cos θ_r) = h_e.
    """
    if options.rebound == "none":
        return np.zeros_like(np.asarray(sigma_max, dtype=float))
    h_e = (np.maximum(sigma_max, 0.0) / unloading_modulus(soil, width)) ** (1.0 / soil.n_r)
    h_e = np.minimum(h_e, sinkage)
    return np.arccos(np.maximum(1.0 - h_e / radius, -1.0))  # h_e >= 0


def slippage_driven(theta, theta_f, slip_ratio, radius: float):
    """j_dr(θ) of eq (8), cm: R {(θ_f − θ) − (1 − i_rd)(sin θ_f − sin θ)}."""
    return slippage_driven_from_sines(theta, np.sin(theta), theta_f, np.sin(theta_f),
                                      slip_ratio, radius)


def slippage_towed(theta, theta_f, skid, radius: float):
    """j_bf(θ) of eq (11), cm: R {(θ_f − θ) − (sin θ_f − sin θ) / (1 + i_fb)}."""
    return slippage_towed_from_sines(theta, np.sin(theta), theta_f, np.sin(theta_f), skid, radius)


def slippage_driven_from_sines(theta, sin_t, theta_f, sin_tf, slip_ratio, radius):
    """Eq (8) given sin θ and sin θ_f."""
    return radius * ((theta_f - theta) - (1.0 - slip_ratio) * (sin_tf - sin_t))


def slippage_towed_from_sines(theta, sin_t, theta_f, sin_tf, skid, radius):
    """Eq (11) given sin θ and sin θ_f."""
    return radius * ((theta_f - theta) - (sin_tf - sin_t) / (1.0 + skid))


def loading_law(depth, xi, k_load, n):
    """σ ahead of the bottom point: the plate loading law ξ (k_c/B + k_φ) z^n at the depth
    z = R (cos θ − cos θ_f) >= 0 below the entry point."""
    return xi * k_load * depth**n


def unloading_law(rise, sigma_max, k_unload, n_r):
    """σ behind the bottom point: unloading σ_m − (k_cr/B + k_φr)(s − z)^n_r, >= 0, at the
    rise s − z = R (1 − cos θ) above the bottom point."""
    return np.maximum(sigma_max - k_unload * rise**n_r, 0.0)


def shear_law(strength, j, a):
    """τ = (m_c + m_f σ)(1 − e^(−a j)): eq (9) of the driven wheel, and eq (12) (the
    towed wheel's loading state) with j >= 0."""
    return strength * -np.expm1(-a * j)


def unloading_shear(j, j_p, tau_p, k_0, n_0):
    """Eq (13): τ = τ_p − k_0 (j_p − j)^n_0 after the slippage peak j_p."""
    return tau_p - k_0 * np.maximum(j_p - j, 0.0) ** n_0


def reverse_shear(strength, j, j_q, a):
    """Eqs (14), (15): τ = −(m_c + m_f σ)(1 − e^(−a (j_q − j))), reloading in reverse past
    j_q (j_q = 0 in the whole-contact reverse case of eq 15)."""
    return -strength * -np.expm1(-a * np.maximum(j_q - j, 0.0))


def loading_stress(theta, theta_f, xi, k_load, n, radius):
    """σ(θ) ahead of the bottom point (:func:`loading_law` at angle θ)."""
    return loading_law(np.maximum(radius * (np.cos(theta) - np.cos(theta_f)), 0.0), xi,
                        k_load, n)


def rebound_stress(theta, sigma_max, k_unload, n_r, radius):
    """σ(θ) behind the bottom point (:func:`unloading_law` at angle θ)."""
    return unloading_law(radius * (1.0 - np.cos(theta)), sigma_max, k_unload, n_r)


def _normal_stress(theta, theta_f, xi, k_load, n, sigma_max, k_unload, n_r, radius):
    """σ(θ) anywhere on the contact (for plots; the integrals use the pieces)."""
    return np.where(theta >= 0.0, loading_stress(theta, theta_f, xi, k_load, n, radius),
                    rebound_stress(theta, sigma_max, k_unload, n_r, radius))


def towed_shear_peak(theta_f, skid, xi, k_load, soil: SoilParams, radius):
    """θ_p, j_p, τ_p and j_q of the towed wheel's shear history (eqs 11–14).

    j_bf peaks where dj/dθ = 0, cos θ_p = 1 + i_fb (θ_p = θ_f when the whole contact
    skids, i_fb < cos θ_f − 1); τ_p is the loading shear there; the unloading shear of
    eq (13) reaches zero at j_q = j_p − (τ_p / k_0)^(1/n_0).
    """
    theta_p = np.minimum(np.arccos(np.minimum(np.maximum(1.0 + skid, -1.0), 1.0)), theta_f)
    j_p = slippage_towed(theta_p, theta_f, skid, radius)
    sigma_p = loading_stress(theta_p, theta_f, xi, k_load, soil.n, radius)  # θ_p >= 0
    tau_p = shear_law(soil.m_c + soil.m_f * sigma_p, np.maximum(j_p, 0.0), soil.a)
    j_q = j_p - (tau_p / soil.k_0) ** (1.0 / soil.n_0)
    return theta_p, j_p, tau_p, j_q


def contact_state(theta_f, soil: SoilParams, width: float, radius: float, xi,
             options: ModelOptions):
    """Loading and unloading moduli, peak stress σ_m at the bottom point, exit angle θ_r."""
    k_l, k_u = loading_modulus(soil, width), unloading_modulus(soil, width)
    sinkage = radius * (1.0 - np.cos(theta_f))
    sigma_m = loading_law(sinkage, xi, k_l, soil.n)  # at the bottom point, z = s
    return k_l, k_u, sigma_m, rebound_angle(sigma_m, soil, width, radius, sinkage, options)


def driven_wheel_stresses(theta, theta_f, slip_ratio, soil: SoilParams, width: float,
                          radius: float, xi, options: ModelOptions):
    """Normal and shear stress on the driven wheel's rim at central angles θ (eqs 8, 9).

    Parameters
    ----------
    theta : numeric
        central angles θ from the bottom point, positive forward [rad]
    theta_f : float
        entry angle θ_f [rad]
    slip_ratio : float
        slip ratio i_rd [-]
    soil : SoilParams
        the rear wheel's constants (Table 1)
    width, radius : float
        wheel width B and radius R [cm]
    xi : float
        speed factor ξ [-]
    options : ModelOptions
        the rebound option sets the exit angle

    Returns
    -------
    sigma, tau : ndarray
        σ(θ), τ(θ) [N/cm²]; zero outside the contact −θ_r <= θ <= θ_f
    """
    theta = np.asarray(theta, float)
    k_l, k_u, sigma_m, theta_r = contact_state(theta_f, soil, width, radius, xi, options)
    inside = (theta >= -theta_r) & (theta <= theta_f)
    sigma = _normal_stress(theta, theta_f, xi, k_l, soil.n, sigma_m, k_u, soil.n_r, radius)
    j = slippage_driven(theta, theta_f, slip_ratio, radius)
    tau = shear_law(soil.m_c + soil.m_f * sigma, j, soil.a)
    return np.where(inside, sigma, 0.0), np.where(inside, tau, 0.0)


def towed_wheel_stresses(theta, theta_f, skid, soil: SoilParams, width: float, radius: float,
                         xi, options: ModelOptions):
    """Normal and shear stress on the towed wheel's rim at central angles θ (eqs 11–15).

    Parameters as :func:`driven_wheel_stresses`, with the skid i_fb [-] for the slip and
    the front wheel's constants.

    Returns
    -------
    sigma, tau : ndarray
        σ(θ), τ(θ) [N/cm²]: τ in the loading (θ >= θ_p), unloading (j >= j_q) or
        reverse state; zero outside the contact
    """
    theta = np.asarray(theta, float)
    k_l, k_u, sigma_m, theta_r = contact_state(theta_f, soil, width, radius, xi, options)
    theta_p, j_p, tau_p, j_q = towed_shear_peak(theta_f, skid, xi, k_l, soil, radius)
    sigma = _normal_stress(theta, theta_f, xi, k_l, soil.n, sigma_m, k_u, soil.n_r, radius)
    j = slippage_towed(theta, theta_f, skid, radius)
    strength = soil.m_c + soil.m_f * sigma
    tau = np.where(theta >= theta_p, shear_law(strength, np.maximum(j, 0.0), soil.a),
                   np.where(j >= j_q, unloading_shear(j, j_p, tau_p, soil.k_0, soil.n_0),
                            reverse_shear(strength, j, j_q, soil.a)))
    inside = (theta >= -theta_r) & (theta <= theta_f)
    return np.where(inside, sigma, 0.0), np.where(inside, tau, 0.0)
