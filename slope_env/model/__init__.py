"""The steady-state traction model of Muro & Shigematsu [1]_ (no Gymnasium import).

A two-axle vehicle with a driven rear and a towed front wheel pair climbs a slope of
weak sand; for a slope β, eccentricity e of the centre of gravity, hook height H and
rear slip ratio i_rd the model gives the effective tractive effort T_D (eq 5), the axle
loads, sinkages and the front skid, from the stresses under each rigid rim (eqs 8–18)
and the vehicle's force and moment balances (eqs 1–7). Equations, units, the choices
the paper leaves open and the solver: ``docs/model.md``.

Units: N, cm, rad (stresses N/cm²); see :mod:`slope_env.model.parameters`.

* :class:`TractionModel` — the parameters, and ``solve`` for the steady state
  (:class:`VehicleState`) at arrays of operating points;
* :func:`max_tractive_effort`, :func:`optimum_at_slip`, :func:`optimum_design`,
  :func:`max_slope` — T_Dmax and the optima (:mod:`slope_env.model.optima`);
* the physics as functions: :mod:`~slope_env.model.wheels` (stresses and axle forces),
  :mod:`~slope_env.model.axles` (the vehicle's equations),
  :mod:`~slope_env.model.steady_state` (the batched solve).

>>> from slope_env.model import TractionModel
>>> state = TractionModel().solve(slope=0.0873, eccentricity=1/6, hook_height=35.0,
...                               slip_ratio=0.25)
>>> float(state.tractive_effort) > 0
True

References
----------
.. [1] T. Muro and T. Shigematsu, "Optimal design method of a wheel travel system for
   special purpose and robotic vehicle operating over sloped weak sandy terrain",
   Civil and Environmental Engineering, Faculty of Engineering, Ehime University,
   Japan. (The paper's text as we hold it gives no venue, year or DOI.)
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
from .state import InfeasibleStateError, VehicleState
from .vehicle import TractionModel

__all__ = [
    "CALIBRATED", "LITERAL", "PAPER_FRONT_SOIL", "PAPER_REAR_SOIL", "PAPER_VEHICLE",
    "ModelOptions", "SoilParams", "VehicleParams", "TractionModel", "VehicleState",
    "InfeasibleStateError", "Optimum", "PeakTraction", "tractive_effort_curve",
    "max_tractive_effort", "optimum_at_slip", "optimum_design", "max_slope",
]
