"""The traction model of one vehicle on one soil: :class:`TractionModel`.

A convenience class in pvlib's sense: it holds the parameter objects and calls the
functions that do the work, adding nothing to them —

* :mod:`slope_env.model.wheels` — the stress laws and axle forces (eqs 8–18),
* :mod:`slope_env.model.axles` — the vehicle's equations (eqs 1–7): assembly,
  residuals, Jacobian, static guess,
* :mod:`slope_env.model.steady_state` — the batched solve,
* :mod:`slope_env.model.predictor` — the starting points off a pre-solved grid,
* :mod:`slope_env.model.single_wheels` — one axle alone under a given load,
* :mod:`slope_env.model.optima` — T_Dmax, the optima, β_max (functions of a model).

The equations, the unit system and every choice the paper leaves open are in
``docs/model.md``.
"""

from __future__ import annotations

import dataclasses

from .parameters import (
    CALIBRATED,
    PAPER_FRONT_SOIL,
    PAPER_REAR_SOIL,
    PAPER_VEHICLE,
    ModelOptions,
    SoilParams,
    VehicleParams,
    parameters_key,
)
from .predictor import Predictor, predictor_for
from .single_wheels import front_wheel_alone, rear_wheel_alone
from .state import VehicleState
from .steady_state import CHUNK_SIZE, MAXITER, TOL, solve_nodes, solve_steady_state

__all__ = ["TractionModel"]


class TractionModel:
    """The traction model of one vehicle on one soil, with one set of modelling options.

    Parameters
    ----------
    vehicle : VehicleParams, default PAPER_VEHICLE
        dimensions and weight (Table 2)
    front_soil, rear_soil : SoilParams, default PAPER_FRONT_SOIL, PAPER_REAR_SOIL
        terrain-wheel system constants of the front and the rear wheel (Table 1)
    options : ModelOptions, default CALIBRATED
        the choices the paper leaves open (``docs/model.md``)

    Attributes
    ----------
    cache_key : str
        a stable hash of every parameter and option (models with equal keys give equal
        answers and share one predictor grid per process)
    """

    #: Newton tolerance on the scaled residuals and iterations per pass
    tol = TOL
    maxiter = MAXITER
    #: points per Newton chunk (the (points × nodes) arrays stay in the CPU cache)
    chunk_size = CHUNK_SIZE

    def __init__(self, vehicle: VehicleParams = PAPER_VEHICLE,
                 front_soil: SoilParams = PAPER_FRONT_SOIL,
                 rear_soil: SoilParams = PAPER_REAR_SOIL,
                 options: ModelOptions = CALIBRATED) -> None:
        for name, obj, cls in (("vehicle", vehicle, VehicleParams),
                               ("front_soil", front_soil, SoilParams),
                               ("rear_soil", rear_soil, SoilParams),
                               ("options", options, ModelOptions)):
            if not isinstance(obj, cls):
                raise TypeError(f"{name} must be a {cls.__name__}, got {type(obj).__name__}")
        if front_soil.k_0 <= 0:
            raise ValueError("front_soil.k_0: the towed front wheel needs k_0 > 0 (eq 13)")
        self.vehicle, self.front_soil, self.rear_soil, self.options = (
            vehicle, front_soil, rear_soil, options)
        self.cache_key = parameters_key(vehicle, front_soil, rear_soil, options)

    def __repr__(self) -> str:
        return f"TractionModel(options={self.options.name!r}, key={self.cache_key})"

    def with_options(self, **changes) -> TractionModel:
        """A copy with some modelling options changed."""
        return TractionModel(self.vehicle, self.front_soil, self.rear_soil,
                             dataclasses.replace(self.options, **changes))

    @property
    def predictor(self) -> Predictor:
        """The pre-solved grid the iteration starts from (built on first use, ~0.5 s,
        shared by the models with this :attr:`cache_key`)."""
        return predictor_for(self.cache_key, lambda *args: solve_nodes(self, *args))

    def solve(self, slope, eccentricity, hook_height, slip_ratio,
              on_infeasible: str = "raise", initial: VehicleState | None = None) -> VehicleState:
        """The steady state at operating points: eqs (1)–(18) solved together.

        The four unknowns (θ_fr, θ_ff, i_f0, W_r) and equations (each axle's vertical
        balance, Q_fb = 0 of eq (16), the moment balance eq (7)) are described in
        :mod:`slope_env.model.axles`; the solver in :mod:`slope_env.model.steady_state`.
        A point's answer does not depend on the other points of the batch.

        Parameters
        ----------
        slope : numeric
            terrain slope β [rad], in (−π/2, π/2)
        eccentricity : numeric
            eccentricity e of the centre of gravity [-], |e| < 1/2 (positive: rearward)
        hook_height : numeric
            height H of the point where T_D acts [cm], >= 0
        slip_ratio : numeric
            rear slip ratio i_rd [-], in (0, 1), eq (1)
        on_infeasible : {"raise", "flag"}, default "raise"
            ``"raise"``: raise :class:`~slope_env.model.state.InfeasibleStateError`
            naming the first operating point without a steady state (an axle load <= 0,
            or no convergence).
            ``"flag"``: return it with ``feasible=False`` and NaN in its float fields.
        initial : VehicleState, optional
            a nearby solved state (broadcastable to the inputs) to start from (its
            feasible points; the predictor grid elsewhere). It changes the work done,
            not the answer.

        Returns
        -------
        VehicleState
            every field an array of the broadcast shape of the inputs; forces [N],
            lengths [cm], angles [rad]; ``residual`` the largest scaled residual.
        """
        return solve_steady_state(self, slope, eccentricity, hook_height, slip_ratio,
                                  on_infeasible, initial, self.predictor, self.tol,
                                  self.maxiter, self.chunk_size)

    def rear_wheel(self, load, slip_ratio) -> dict:
        """See :func:`slope_env.model.single_wheels.rear_wheel_alone`."""
        return rear_wheel_alone(self, load, slip_ratio)

    def front_wheel(self, load, slip_ratio=0.2) -> dict:
        """See :func:`slope_env.model.single_wheels.front_wheel_alone`."""
        return front_wheel_alone(self, load, slip_ratio)
