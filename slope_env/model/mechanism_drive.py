"""The energy it takes to move the mechanism: a ballast shifting the centre of gravity, and
the hook's carriage on its rail (not in the paper: our model, docs/experiments.md).

The paper sets e and H and asks nothing of how they are moved. A vehicle that moves them
while it climbs pays for it from the same engine that does the drawbar work
T_D · V (1 − i) · Δt, so a controller that chases the per-step optimum can lose more than
it gains. Units as the traction model: N, cm (energies in N·cm; 100 N·cm = 1 J).

*Centre of gravity.* G moves by D·Δe along the body (D the wheelbase; e > 0 puts G
behind mid-wheelbase, i.e. downhill on a climb) when a ballast of weight W_b moves by
D·Δe·W / W_b. The drive pushes the ballast against its guide's friction μ_b W_b cos β and
against the slope component of its weight, W_b sin β, when it moves it uphill (Δe < 0),
or is helped by it when it moves it downhill (Δe > 0); it recovers nothing (no
regeneration), and its efficiency is η. So the work is

    E_e = W · D · |Δe| · max(0, μ_b cos β ∓ sin β) / η    (− for Δe > 0, + for Δe < 0)

and W_b cancels: moving G itself against gravity and friction costs the same whatever
weight carries it.

*Hook.* The hook's carriage (weight W_h) slides on a vertical rail against a friction
F_h: raising it by ΔH costs (W_h + F_h) ΔH / η, lowering it max(0, F_h − W_h) |ΔH| / η.

Both are piecewise linear in the move with direction-dependent slopes
(:func:`move_coefficients`), which is what the hindsight search (``slope_env.hindsight``)
needs to price a path exactly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["MechanismDrive", "move_coefficients", "move_energy"]


@dataclass(frozen=True)
class MechanismDrive:
    """The mechanism's drive.

    Parameters
    ----------
    ballast_friction : float
        μ_b, the friction coefficient of the ballast's guide [-].
    efficiency : float
        η in (0, 1], the drive's efficiency from engine to mechanism [-].
    hook_carriage_weight : float
        W_h, the weight of the hook's carriage [N].
    hook_rail_friction : float
        F_h, the friction force on the hook's rail [N].
    """

    ballast_friction: float = 0.05
    efficiency: float = 0.8
    hook_carriage_weight: float = 100.0
    hook_rail_friction: float = 50.0

    def __post_init__(self) -> None:
        for name in ("ballast_friction", "hook_carriage_weight", "hook_rail_friction"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int | float) or not (
                    math.isfinite(v) and v >= 0):
                raise ValueError(f"MechanismDrive.{name}={v!r}: needs a finite number >= 0")
        eta = self.efficiency
        if isinstance(eta, bool) or not isinstance(eta, int | float) or not (
                math.isfinite(eta) and 0.0 < eta <= 1.0):
            raise ValueError(f"MechanismDrive.efficiency={eta!r}: needs a number in (0, 1]")


def move_coefficients(drive: MechanismDrive, weight: float, wheelbase: float, slope):
    """The slopes of the move energy at slope β [rad] (arrays broadcast):
    ``(per +Δe, per −Δe, per +ΔH, per −ΔH)`` in N·cm per unit of e and per cm of H, each
    >= 0, so that ``E = c_e+ max(Δe, 0) + c_e− max(−Δe, 0) + c_h+ max(ΔH, 0) + c_h−
    max(−ΔH, 0)``."""
    beta = np.asarray(slope, dtype=np.float64)
    scale = weight * wheelbase / drive.efficiency
    friction = drive.ballast_friction * np.cos(beta)
    gravity = np.sin(beta)
    e_plus = scale * np.maximum(friction - gravity, 0.0)  # G moves downhill (rearwards)
    e_minus = scale * np.maximum(friction + gravity, 0.0)  # G moves uphill
    h_plus = (drive.hook_carriage_weight + drive.hook_rail_friction) / drive.efficiency
    h_minus = max(drive.hook_rail_friction - drive.hook_carriage_weight, 0.0) / drive.efficiency
    return e_plus, e_minus, np.full_like(beta, h_plus), np.full_like(beta, h_minus)


def move_energy(drive: MechanismDrive, weight: float, wheelbase: float, slope, d_eccentricity,
                d_hook_height):
    """The energy [N·cm] of moving e by ``d_eccentricity`` [-] and H by ``d_hook_height``
    [cm] at slope β [rad] (arrays broadcast; see the module docstring)."""
    ep, em, hp, hm = move_coefficients(drive, weight, wheelbase, slope)
    de = np.asarray(d_eccentricity, dtype=np.float64)
    dh = np.asarray(d_hook_height, dtype=np.float64)
    return (ep * np.maximum(de, 0.0) + em * np.maximum(-de, 0.0)
            + hp * np.maximum(dh, 0.0) + hm * np.maximum(-dh, 0.0))
