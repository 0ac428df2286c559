"""The paper's claims P1–P9 (listed in ``docs/reproduction/claims.md``) evaluated on a model.

Each claim is computed from the model, never typed in: :func:`evaluate_claims` returns
one :class:`ClaimResult` per claim with the paper's value, the model's value, the
tolerance and the verdict. The calibration (:mod:`slope_env.model.calibration`) fits
P3–P6; the reproduction (:mod:`slope_env.reproduce`) writes them to claims.json/.md.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np

from .optima import find_first_root, max_slope, max_tractive_effort, optimum_design
from .vehicle import TractionModel

__all__ = ["ClaimResult", "evaluate_claims", "fit_targets", "band_distance", "PI36", "PI18",
           "P3_TARGET", "P4_BAND", "P5_BAND", "P7_TARGET"]

PI36, PI18 = np.pi / 36, np.pi / 18
P3_TARGET = 145.0                 # N, T_Dmax at β = π/36, e = 1/6, H = 35 cm (§3, §4)
P3_TOL = 0.15                     # relative
P4_BAND = (0.15, 0.20)            # paper: T_D peaks at i_rd ≈ 15–20 % (§5)
P4_ACCEPT = (0.10, 0.25)
P5_BAND = (-0.075, -0.052)        # paper: front skid −5.2 … −7.5 % (§3)
P5_TOL = 0.015                    # ± 1.5 points
P6_TOL = 0.05                     # zero crossing of T_Dmax(e) within ±0.05 of e = 0
P7_TARGET = 0.146                 # rad, β_max at e = 1/6, H = 35 cm (§5, §6)
P7_TOL = 0.1                      # relative (reported; see the P3/P7 analysis)
E_SAFE = 1.0 / 6.0
H_SAFE = 35.0
P5_ECC = np.linspace(-0.15, 0.15, 7)


@dataclass
class ClaimResult:
    """One claim: ``id``, ``claim``, ``paper``, ``model``, ``tolerance``, ``ok``, ``details``."""

    id: str
    claim: str
    paper: object
    model: object
    tolerance: str
    ok: bool
    details: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        return _jsonable(asdict(self))


def _jsonable(x):
    if isinstance(x, dict):
        return {k: _jsonable(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return _jsonable(x.tolist())
    if isinstance(x, np.bool_ | bool):
        return bool(x)
    if isinstance(x, np.floating | float):
        return None if not np.isfinite(x) else round(float(x), 6)
    if isinstance(x, np.integer):
        return int(x)
    return x


def _tdmax_or_minus_weight(e, model, slope, hook_height):
    td = max_tractive_effort(model, slope, e, hook_height, xtol=1e-4).tractive_effort
    return np.where(np.isfinite(td), td, -model.vehicle.weight)


def _zero_crossing_in_e(model: TractionModel, slope=PI36, hook_height=H_SAFE):
    """e where T_Dmax(e) crosses zero (T_Dmax rises with e), searched in [−0.3, 0.3]."""
    root = find_first_root(_tdmax_or_minus_weight, [-0.3], [0.3],
                           (model, [slope], [hook_height]), ftol=1e-3)
    return float(root[0])


def fit_targets(model: TractionModel) -> dict:
    """The quantities the calibration fits (P3–P6), computed from the model."""
    slopes4 = np.array([0.0, PI36, PI18])
    # one batch: P3's point, P4's three slopes (H = 15 cm), P5's eccentricities
    b = np.concatenate([[PI36], slopes4, np.full(P5_ECC.size, PI36)])
    e = np.concatenate([[E_SAFE], np.full(3, E_SAFE), P5_ECC])
    h = np.concatenate([[H_SAFE], np.full(3, 15.0), np.full(P5_ECC.size, H_SAFE)])
    p = max_tractive_effort(model, b, e, h, xtol=1e-4)
    return {
        "P3": float(p.tractive_effort[0]),
        "P4": p.slip_ratio[1:4],
        "P4_slopes": slopes4,
        "P5": p.front_skid[4:],
        "P6": _zero_crossing_in_e(model),
    }


def band_distance(x, band):
    """How far ``x`` lies outside the interval ``band`` = (low, high) (0 inside)."""
    x = np.asarray(x, float)
    return np.maximum(0.0, np.maximum(band[0] - x, x - band[1]))


def evaluate_claims(model: TractionModel, n_slopes: int = 5) -> list[ClaimResult]:
    """The claims P1–P9 for ``model``, plus the P3/P7 consistency numbers."""
    t = fit_targets(model)
    out: list[ClaimResult] = []
    slopes = np.linspace(0.0, PI18, n_slopes)
    opt = optimum_design(model, slopes)
    beta_max = float(max_slope(model, E_SAFE, H_SAFE))

    e_dev = np.abs(opt.eccentricity - E_SAFE)
    out.append(ClaimResult(
        "P1", "e_opt = 1/6 (upper safety bound) for 0 <= beta <= pi/18 (§3, §6)",
        E_SAFE, opt.eccentricity, "exact (|e_opt - 1/6| < 1e-3 at every slope)",
        bool(np.all(e_dev < 1e-3)),
        {"slopes_rad": slopes, "T_Dmax_at_optimum_N": opt.tractive_effort}))

    pos = opt.tractive_effort > 0
    h_ok = np.where(pos, np.abs(opt.hook_height - H_SAFE) < 1e-2, True)
    out.append(ClaimResult(
        "P2", "H_opt = 35 cm (upper bound) wherever T_Dmax > 0, i.e. 0 <= beta < beta_max "
        "(§4, §6; where T_Dmax < 0 eq (7) makes H = 0 best)",
        H_SAFE, opt.hook_height, "exact (within 0.01 cm) where T_Dmax > 0",
        bool(np.all(h_ok)), {"slopes_rad": slopes, "T_Dmax_positive": pos}))

    out.append(ClaimResult(
        "P3", "T_Dmax = 0.145 kN at beta = pi/36, e = 1/6, H = 35 cm (§3, §4)",
        P3_TARGET, t["P3"], "±15 %", bool(abs(t["P3"] / P3_TARGET - 1) <= P3_TOL),
        {"relative_error": t["P3"] / P3_TARGET - 1}))

    out.append(ClaimResult(
        "P4", "T_D peaks at i_rd ≈ 15–20 % (e = 1/6, H = 15 cm, several beta; §5)",
        list(P4_BAND), t["P4"], "peak slip within 10–25 % at every slope",
        bool(np.all(band_distance(t["P4"], P4_ACCEPT) == 0)),
        {"slopes_rad": t["P4_slopes"]}))

    dist5 = band_distance(t["P5"], P5_BAND)
    out.append(ClaimResult(
        "P5", "front skid in unpowered rolling −5.2 % … −7.5 % over e at beta = pi/36, "
        "H = 35 cm (§3)",
        list(P5_BAND), t["P5"], "every skid within ±1.5 points of the band",
        bool(np.all(dist5 <= P5_TOL)), {"eccentricities": P5_ECC,
                                        "largest_distance": float(np.max(dist5))}))

    out.append(ClaimResult(
        "P6", "at beta = pi/36, H = 35 cm, T_Dmax > 0 only for e >= 0 (§3, Fig. 5)",
        0.0, t["P6"], "zero crossing of T_Dmax(e) within ±0.05 of e = 0",
        bool(abs(t["P6"]) <= P6_TOL)))

    # P3/P7 consistency: the slope of T_Dmax(beta) at pi/36
    h = 0.01
    tdb = max_tractive_effort(model, np.array([PI36 - h, PI36 + h]), E_SAFE, H_SAFE, xtol=1e-5)
    dtd = float((tdb.tractive_effort[1] - tdb.tractive_effort[0]) / (2 * h))
    implied = -P3_TARGET / (P7_TARGET - PI36)
    out.append(ClaimResult(
        "P7", "beta_max ≈ 0.146 rad at e = 1/6, H = 35 cm (§5, §6)",
        P7_TARGET, beta_max, "±10 % (cannot hold together with P3; see details)",
        bool(abs(beta_max / P7_TARGET - 1) <= P7_TOL),
        {"dTDmax_dbeta_N_per_rad": dtd, "implied_by_P3_and_P7_N_per_rad": implied,
         "gravity_alone_N_per_rad": -model.vehicle.weight * np.cos(PI36),
         "beta_max_predicted_from_P3_rad": PI36 + P3_TARGET / -dtd,
         "T_Dmax_needed_for_P7_N": -dtd * (P7_TARGET - PI36)}))

    # P8: Fig. 3 / Fig. 4 (beta = pi/36, H = 35 cm, e = 1/6)
    slips = np.linspace(0.05, 0.40, 15)   # the operating range (the env's default)
    st = model.solve(PI36, E_SAFE, H_SAFE, slips, on_infeasible="flag")
    q_gt = bool(np.all(st.driving_force > st.tractive_effort))
    sr_up = bool(np.all(np.diff(st.rear_sinkage) > 0))
    sv_up = bool(np.all(np.diff(st.vehicle_sinkage) > 0))
    sf_var = float(np.max(st.front_sinkage) - np.min(st.front_sinkage))
    sr_var = float(np.max(st.rear_sinkage) - np.min(st.rear_sinkage))
    out.append(ClaimResult(
        "P8", "Q_rd/R_r > T_D at every slip (Fig. 3); s_r and the vehicle sinkage grow "
        "with slip, s_f nearly constant (Fig. 4)",
        "qualitative",
        {"Q_over_R_gt_T_D": q_gt, "s_r_increasing": sr_up, "s_vehicle_increasing": sv_up,
         "s_f_range_cm": sf_var, "s_r_range_cm": sr_var},
        "all hold over 5–40 % slip; s_f changes by under half as much as s_r",
        q_gt and sr_up and sv_up and sf_var < 0.5 * sr_var))

    # P9: Figs. 9, 10
    bs = np.linspace(0.0, PI18, 6)
    es = np.array([-E_SAFE, 0.0, E_SAFE])
    hs = np.array([0.0, 15.0, H_SAFE])
    rows_e = np.stack(np.broadcast_arrays(bs[None, :], es[:, None], H_SAFE))
    rows_h = np.stack(np.broadcast_arrays(bs[None, :], E_SAFE, hs[:, None]))
    rows = np.concatenate([rows_e, rows_h], axis=1)
    td = max_tractive_effort(model, *rows, xtol=1e-3).tractive_effort
    # no feasible slip (T_Dmax = −inf) counts as the lowest value: −W
    td = np.where(np.isfinite(td), td, -model.vehicle.weight)
    td_e, td_h = td[:3], td[3:]
    falls = bool(np.all(np.diff(td_e, axis=1) < 0) and np.all(np.diff(td_h, axis=1) < 0))
    e_up = bool(np.all(np.diff(td_e, axis=0) > 0))
    pos_h = td_h[-1] > 0
    h_up = bool(np.all((np.diff(td_h, axis=0) > 0)[:, pos_h]))
    out.append(ClaimResult(
        "P9", "T_Dmax falls with beta; larger for e moved rearward and H moved up "
        "(Figs. 9, 10)",
        "qualitative",
        {"falls_with_slope": falls, "rises_with_e": e_up, "rises_with_H_where_positive": h_up},
        "all hold on the grid of Figs. 9, 10", falls and e_up and h_up,
        {"slopes_rad": bs, "T_Dmax_by_e_N": td_e, "T_Dmax_by_H_N": td_h}))
    return out
