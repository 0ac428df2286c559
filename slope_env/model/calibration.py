"""Calibration of the modelling choices the paper leaves open (``docs/model.md``).

Only unstated choices are calibrated; the paper's constants (Tables 1, 2) never are.
The discrete choices (how V_p is read, which pressure enters the slip-sinkage law) are
enumerated; two continuous knobs are fitted by an optimiser:

* ``penetration_speed_factor`` α — V_p = α R ω sin θ_f, the rim's normal speed at the
  entry point, scaled (``penetration_speed="entry"``);
* ``slip_sinkage_pressure_scale`` q — the unit of p in Muro's slip-sinkage law,
  relaxed between its two readings (1: N/cm², 10: kPa).

The objective is the sum of squared misses of P3–P6, each in units of its tolerance
(a miss is the distance outside the paper's band or value), with P3 held inside its
tolerance by a penalty (P3 is the claim honoured over P7). P1 and P2 are checked
afterwards (they hold structurally). Run ``python -m slope_env.model.calibration`` to
refit and print the residuals; the fitted values are pinned in
:data:`slope_env.model.parameters.CALIBRATED`.
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import numpy as np
from scipy.optimize import minimize

from .claims import (
    P3_TARGET,
    P3_TOL,
    P4_BAND,
    P5_BAND,
    P5_TOL,
    P6_TOL,
    band_distance,
    fit_targets,
)
from .parameters import ModelOptions
from .vehicle import TractionModel

__all__ = ["misses", "objective", "calibrate", "KNOB_BOUNDS"]

KNOB_BOUNDS = {"penetration_speed_factor": (0.0, 3.0), "slip_sinkage_pressure_scale": (1.0, 10.0)}


def misses(model: TractionModel) -> dict:
    """P3–P6 misses in units of their tolerances (0 = inside the paper's band)."""
    t = fit_targets(model)
    return {
        "P3": (t["P3"] / P3_TARGET - 1.0) / P3_TOL,
        "P4": float(np.max(band_distance(t["P4"], P4_BAND))) / 0.05,
        "P5": float(np.max(band_distance(t["P5"], P5_BAND))) / P5_TOL,
        "P6": t["P6"] / P6_TOL,
        "values": t,
    }


def objective(model: TractionModel) -> float:
    """Sum of squared misses of P3–P6, with P3 held inside its tolerance.

    P3 (the paper's headline T_Dmax = 0.145 kN) is the claim the calibration honours
    (P3 and P7 cannot both hold; see claims.md): leaving its ±15 % band costs a steep
    penalty, so the fit trades P4–P6 only within it.
    """
    m = misses(model)
    j = float(sum(m[k] ** 2 for k in ("P3", "P4", "P5", "P6")))
    return j + 100.0 * max(0.0, abs(m["P3"]) - 1.0) ** 2


def calibrate(base: ModelOptions, x0=(1.4, 1.6), verbose: bool = True, maxfev: int = 30):
    """Fit (α, q) for the discrete choices in ``base``; returns (options, misses)."""
    names = list(KNOB_BOUNDS)
    bounds = [KNOB_BOUNDS[n] for n in names]
    history = []

    def f(x):
        opts = dataclasses.replace(base, **dict(zip(names, map(float, x), strict=True)))
        val = objective(TractionModel(options=opts))
        history.append((*x, val))
        if verbose:
            print(f"  alpha={x[0]:.4f} q={x[1]:.4f} J={val:.4f}", flush=True)
        return val

    res = minimize(f, np.asarray(x0, float), method="Nelder-Mead", bounds=bounds,
                   options={"maxfev": maxfev, "xatol": 1e-3, "fatol": 1e-3})
    best = dataclasses.replace(base, **dict(zip(names, map(float, res.x), strict=True)))
    return best, misses(TractionModel(options=best)), res


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--maxfev", type=int, default=30)
    args = ap.parse_args(argv)
    results = []
    for pressure in ("mean", "peak"):
        base = ModelOptions(penetration_speed="entry", slip_sinkage_pressure=pressure,
                            name="calibrated")
        t0 = time.perf_counter()
        print(f"discrete choice: penetration_speed=entry, slip_sinkage_pressure={pressure}")
        best, m, res = calibrate(base, maxfev=args.maxfev)
        print(f"  -> alpha={best.penetration_speed_factor:.4f} "
              f"q={best.slip_sinkage_pressure_scale:.4f} J={res.fun:.4f} "
              f"({time.perf_counter() - t0:.0f} s)")
        print("  residuals (tolerance units): "
              + ", ".join(f"{k}={m[k]:+.3f}" for k in ("P3", "P4", "P5", "P6")))
        results.append((res.fun, best, m))
    j, best, m = min(results, key=lambda r: r[0])
    print(f"best: {best}\n  J={j:.4f}")


if __name__ == "__main__":
    main()
