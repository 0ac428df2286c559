"""The table's schema: its channels and its grid of (slope, slip, e, H) nodes."""

from __future__ import annotations

import logging
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["MODEL_CHANNELS", "OPTIMUM_CHANNELS", "CHANNELS", "CH", "UNCONSTRAINED_CHANNELS",
           "CH_UNCONSTRAINED", "TableGrid",
           "check_spacing"]

log = logging.getLogger("slope_env.envs.table")

#: Quantities tabulated from ``model.solve`` (``VehicleState`` field names), in order.
#: ``feasible`` is 1.0 at a feasible node and 0.0 at an infeasible one.
MODEL_CHANNELS: tuple[str, ...] = (
    "tractive_effort",  # T_D [N]
    "front_load",  # W_f [N]
    "rear_load",  # W_r [N]
    "front_sinkage",  # s_f [cm]
    "rear_sinkage",  # s_r [cm]
    "front_skid",  # i_f0 [-]
    "inclination",  # theta_t [rad]
    "feasible",  # [-]
)
#: The optimum at the node's (slope, slip): e_opt [-], H_opt [cm], T_D_opt [N] (T_D at the
#: optimum) and ``objective_opt`` [N], the task objective there (T_D minus any penalty, in
#: N; equal to T_D_opt for a table's own safety-box optimum).
OPTIMUM_CHANNELS: tuple[str, ...] = ("e_opt", "H_opt", "T_D_opt", "objective_opt")
CHANNELS: tuple[str, ...] = MODEL_CHANNELS + OPTIMUM_CHANNELS
#: A front-load-constrained task's interpolator carries, after :data:`CHANNELS`, the
#: unconstrained optimum over the same mechanism box at each (slope, slip) node (e [-],
#: H [cm], T_D [N]), at these column indices (:data:`CH_UNCONSTRAINED`).
UNCONSTRAINED_CHANNELS: tuple[str, ...] = ("e_opt_unconstrained", "H_opt_unconstrained",
                                           "T_D_opt_unconstrained")
#: Channel name -> index on the last axis of ``ResponseTable.flat`` (the one naming).
CH: dict[str, int] = {name: k for k, name in enumerate(CHANNELS)}
CH_UNCONSTRAINED: dict[str, int] = {name: len(CHANNELS) + k
                                    for k, name in enumerate(UNCONSTRAINED_CHANNELS)}

#: The spacing keys ``table_spacing`` may set.
AXES = ("slope", "slip_ratio", "eccentricity", "hook_height")


def check_spacing(spacing: Mapping[str, Any] | None) -> dict[str, float]:
    """Validate a ``table_spacing`` mapping: known axes, finite values > 0."""
    if spacing is None:
        return {}
    if not isinstance(spacing, Mapping):
        raise ValueError(f"table_spacing={spacing!r}: expected a dict of axis -> spacing")
    unknown = sorted(set(spacing) - set(AXES))
    if unknown:
        raise ValueError(f"table_spacing: unknown axis {unknown}; known: {AXES}")
    out = {}
    for name, value in spacing.items():
        try:
            v = float(value)
        except (TypeError, ValueError):
            raise ValueError(f"table_spacing[{name!r}]={value!r}: must be a number") from None
        if isinstance(value, bool) or not (math.isfinite(v) and v > 0.0):
            raise ValueError(f"table_spacing[{name!r}]={value!r}: needs a finite spacing > 0")
        out[name] = v
    return out


def aligned_axis(lo: float, hi: float, target: float, must_include: Sequence[float] = ()
                 ) -> tuple[float, float, int]:
    """(lo, hi, n_nodes) of a uniform axis with spacing <= ``target``.

    If possible the spacing is chosen so that every value of ``must_include`` (e.g. the
    safety limits) is a node: then the table is exact there and the optimum stored in the
    table can never be beaten by interpolation inside the safety box.
    """
    if not (math.isfinite(lo) and math.isfinite(hi) and hi > lo):
        raise ValueError(f"table axis needs finite low < high, got ({lo}, {hi})")
    if not (math.isfinite(target) and target > 0.0):
        raise ValueError(f"table axis spacing {target!r}: needs a finite spacing > 0")
    span = hi - lo
    n_min = max(1, math.ceil(span / target - 1e-9))
    inside = [p for p in must_include if lo - 1e-12 <= p <= hi + 1e-12]
    for n in range(n_min, 8 * n_min + 1):
        step = span / n
        if all(abs((p - lo) / step - round((p - lo) / step)) < 1e-6 for p in inside):
            return (float(lo), float(hi), n + 1)
    log.warning("no spacing <= %g puts %s on nodes of [%g, %g]", target, inside, lo, hi)
    return (float(lo), float(hi), n_min + 1)


@dataclass(frozen=True)
class TableGrid:
    """The nodes of a response table: four uniform axes and the safety box.

    Each axis is ``(low, high, n_nodes)``; units: slope rad, slip ratio -, eccentricity
    -, hook height cm. ``safety_*`` is the box over which the stored optimum is taken.
    """

    slope: tuple[float, float, int]
    slip_ratio: tuple[float, float, int]
    eccentricity: tuple[float, float, int]
    hook_height: tuple[float, float, int]
    safety_eccentricity: tuple[float, float] = (-1.0 / 6.0, 1.0 / 6.0)
    safety_hook_height: tuple[float, float] = (0.0, 35.0)

    #: Default node spacings: 1 deg of slope, 0.025 of slip, 1/30 of e, 5 cm of H (the
    #: calibrated model's worst T_D error is then a few N; see docs/envs.md).
    SPACING = {"slope": math.pi / 180.0, "slip_ratio": 0.025,
               "eccentricity": 1.0 / 30.0, "hook_height": 5.0}

    def __post_init__(self) -> None:
        for name in AXES:
            lo, hi, n = getattr(self, name)
            if not (math.isfinite(lo) and math.isfinite(hi) and hi > lo and int(n) >= 2):
                raise ValueError(f"TableGrid.{name}={(lo, hi, n)!r}: needs low < high, n >= 2")

    @classmethod
    def covering(cls, slope_range: tuple[float, float], slip_range: tuple[float, float],
                 eccentricity_range: tuple[float, float],
                 hook_height_range: tuple[float, float],
                 safety_eccentricity: tuple[float, float] = (-1.0 / 6.0, 1.0 / 6.0),
                 safety_hook_height: tuple[float, float] = (0.0, 35.0),
                 spacing: Mapping[str, float] | None = None) -> TableGrid:
        """The default grid for an environment's ranges.

        The slope axis always covers [0, pi/18] and the slip axis [0.05, 0.40] (the
        default ranges, so most configurations share one cached table), extended to
        the requested ranges. The e and H axes are the mechanism's range, with nodes
        on the safety limits. ``spacing`` overrides node spacings (keys: ``slope``,
        ``slip_ratio``, ``eccentricity``, ``hook_height``; values > 0).
        """
        sp = dict(cls.SPACING)
        sp.update(check_spacing(spacing))
        s_lo, s_hi = min(0.0, slope_range[0]), max(math.pi / 18.0, slope_range[1])
        i_lo, i_hi = min(0.05, slip_range[0]), max(0.40, slip_range[1])
        e_lo, e_hi = eccentricity_range
        h_lo, h_hi = hook_height_range
        return cls(
            slope=aligned_axis(s_lo, s_hi, sp["slope"]),
            slip_ratio=aligned_axis(i_lo, i_hi, sp["slip_ratio"]),
            eccentricity=aligned_axis(e_lo, e_hi, sp["eccentricity"], safety_eccentricity),
            hook_height=aligned_axis(h_lo, h_hi, sp["hook_height"], safety_hook_height),
            safety_eccentricity=tuple(map(float, safety_eccentricity)),
            safety_hook_height=tuple(map(float, safety_hook_height)),
        )

    @property
    def axes(self) -> tuple[tuple[float, float, int], ...]:
        return (self.slope, self.slip_ratio, self.eccentricity, self.hook_height)

    @property
    def shape(self) -> tuple[int, int, int, int]:
        return tuple(int(a[2]) for a in self.axes)  # type: ignore[return-value]

    def nodes(self, axis: int) -> np.ndarray:
        lo, hi, n = self.axes[axis]
        return np.linspace(lo, hi, int(n))

    def spec(self) -> dict[str, Any]:
        """JSON-able description (part of the cache key)."""
        r = lambda v: float(f"{v:.12g}")  # noqa: E731
        out: dict[str, Any] = {name: [r(a[0]), r(a[1]), int(a[2])]
                               for name, a in zip(AXES, self.axes, strict=True)}
        out["safety_eccentricity"] = [r(v) for v in self.safety_eccentricity]
        out["safety_hook_height"] = [r(v) for v in self.safety_hook_height]
        return out
