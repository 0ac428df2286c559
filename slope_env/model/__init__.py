"""The steady-state traction model of Muro & Shigematsu (no Gymnasium import).

Units: N, cm, rad (see :mod:`slope_env.model.parameters`).

>>> from slope_env.model import TractionModel
>>> state = TractionModel().solve(slope=0.0873, eccentricity=1/6, hook_height=35.0,
...                               slip_ratio=0.25)
>>> float(state.tractive_effort) > 0
True
"""

from .optima import (
    Optimum,
    PeakTraction,
    max_slope,
    max_tractive_effort,
    optimum_at_slip,
    optimum_design,
    tractive_effort_curve,
)
from .parameters import (
    CALIBRATED,
    LITERAL,
    PAPER_FRONT_SOIL,
    PAPER_REAR_SOIL,
    PAPER_VEHICLE,
    ModelOptions,
    SoilParams,
    VehicleParams,
)
from .vehicle import InfeasibleStateError, TractionModel, VehicleState

__all__ = [
    "CALIBRATED", "LITERAL", "PAPER_FRONT_SOIL", "PAPER_REAR_SOIL", "PAPER_VEHICLE",
    "ModelOptions", "SoilParams", "VehicleParams", "TractionModel", "VehicleState",
    "InfeasibleStateError", "Optimum", "PeakTraction", "tractive_effort_curve",
    "max_tractive_effort", "optimum_at_slip", "optimum_design", "max_slope",
]
