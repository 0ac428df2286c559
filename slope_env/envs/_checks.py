"""The argument checks of the single and the vector environment: ``reset`` options
(:func:`check_reset_options`), seeds (:func:`check_seed`) and actions (:func:`check_action`)."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from ._setup import Setup

__all__ = ["check_reset_options", "check_seed", "check_action"]


def check_reset_options(setup: Setup, options: dict[str, Any] | None) -> dict[str, float]:
    """Validate ``reset`` options; returns the recognised ones as floats."""
    if not options:
        return {}
    if not isinstance(options, dict):
        raise ValueError(f"options must be a dict, got {type(options).__name__}")
    known = ("slope", "slip_ratio", "eccentricity", "hook_height")
    unknown = set(options) - set(known) - {"reset_mask"}
    if unknown:
        raise ValueError(f"unknown reset option(s) {sorted(unknown)}; known: {known}")
    out: dict[str, float] = {}
    g = setup.grid
    bounds = {
        "slope": (g.slope[0], g.slope[1]),
        "slip_ratio": (g.slip_ratio[0], g.slip_ratio[1]),
        "eccentricity": setup.eccentricity_range,
        "hook_height": setup.hook_height_range,
    }
    for name in known:
        if name in options and options[name] is not None:
            try:
                v = float(options[name])
            except (TypeError, ValueError):
                v = math.nan
            lo, hi = bounds[name]
            if not (math.isfinite(v) and lo - 1e-12 <= v <= hi + 1e-12):
                raise ValueError(f"options[{name!r}]={options[name]!r}: must lie in "
                                 f"[{lo:.6g}, {hi:.6g}]")
            out[name] = min(max(v, lo), hi)
    return out


def check_seed(seed: Any, name: str = "seed") -> int | None:
    """``None`` or a non-negative int (a ``ValueError`` naming ``name`` otherwise)."""
    if seed is None:
        return None
    if isinstance(seed, bool | np.bool_) or not isinstance(seed, int | np.integer) or seed < 0:
        raise ValueError(f"{name}={seed!r}: must be None or an int >= 0")
    return int(seed)


def check_action(action: Any, shape: tuple[int, ...], name: str = "action") -> np.ndarray:
    """``action`` as a new float64 array of ``shape``, clipped to [-1, 1]; a
    ``ValueError`` naming the action, its dtype and shape unless it is real and finite."""
    try:
        arr = np.asarray(action)
    except (TypeError, ValueError) as err:
        raise ValueError(f"{name} must be real numbers of shape {shape}, got {action!r}"
                         ) from err
    if arr.dtype.kind not in "fiu" or arr.shape != shape:
        what = "a0 for e, a1 for H" + (" per copy" if len(shape) > 1 else "")
        raise ValueError(f"{name} must be real numbers (float or int) of shape {shape} "
                         f"({what}), got dtype {arr.dtype} and shape {arr.shape}: "
                         f"{action!r}")
    a = arr.astype(np.float64)
    finite = np.isfinite(a)
    if not finite.all():
        where = ""
        if a.ndim > 1:
            where = f"; copies {np.flatnonzero(~finite.all(axis=1))[:10].tolist()}"
        raise ValueError(f"{name} must be finite (no NaN or inf){where}: {action!r}")
    np.maximum(a, -1.0, out=a)
    np.minimum(a, 1.0, out=a)
    return a
