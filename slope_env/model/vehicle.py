"""Steady state of the two-axle, rear-wheel-drive vehicle on a slope (eqs 1–18).

For a slope β, eccentricity e, hook height H and rear slip ratio i_rd the unknowns are

* θ_fr — entry angle of the rear wheel (static sinkage s_r0 = R_r (1 − cos θ_fr)),
* θ_ff — entry angle of the front wheel,
* i_f0 — skid of the front wheel in unpowered rolling (Q_fb = 0, eq 16),
* W_r  — rear axle load (W_f = W cos β − W_r, eq 6),

and the four equations are the vertical balance of each wheel pair (stresses against
axle load; normal *and* shear stresses carry load), Q_fb = 0, and the moment balance
about the rear axle, eq (7), with T_D from eqs (3)–(5). They are solved together by a
batched, bounded quasi-Newton iteration (:mod:`slope_env.model.solver`): vectorised over
the operating points, a fixed-order Gauss–Legendre rule over the rim, no Python loop over
points or nodes.

Where the time goes, and why it is small: each iteration evaluates both wheels once.
The iteration starts from unknowns *and* Jacobians interpolated off a grid of solved
states over the operating range (built once per parameter set and process, ~0.5 s, in
two levels: a coarse grid from a static guess, a finer one from the coarse; models with
the same parameters share it), and keeps the Jacobian current
by Broyden updates, so a solve needs no finite differences: about four evaluations of
each wheel per point from a guess ~1e-3 off to residuals below 1e-10. A point's last
evaluation is at its solution and is kept, not repeated; batches are solved in chunks
that keep the (points × nodes) arrays in the CPU cache.

Resultant angle θ_red: on a rigid rim the normal stresses are radial, so the reactions
other than the tangential Q_rd/R_r (the normal reaction W_r − Q_rd sin θ_red / R_r and
the compaction resistance L_rcd) pass through the axle. Their moment about the axle
vanishes when tan θ_red = L_rcd / (W_r − Q_rd sin θ_red / R_r) (model-notes.md).
Likewise tan θ_feb = L_fcb / W_f for the front wheel.

Inclination: sin θ_t = ((R_f − s_f) − (R_r − s_r)) / D, the difference of the axle
heights above the terrain surface over the wheelbase (positive: nose up).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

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
from .solver import batched_newton
from .wheels import (
    compaction_resistance,
    driven_wheel,
    slip_sinkage,
    speed_factor,
    towed_wheel,
)

__all__ = ["TractionModel", "VehicleState", "InfeasibleStateError", "resultant_angle"]


class InfeasibleStateError(ValueError):
    """The model has no steady state at the requested operating point(s)."""


def resultant_angle(load, compaction, torque, radius: float, iterations: int = 3):
    """θ_red with tan θ = L / (W − Q sin θ / R): the ground reaction through the axle."""
    load = np.asarray(load, float)
    f_t = np.asarray(torque, float) / radius
    theta = np.arctan2(compaction, np.maximum(load, 1e-12))
    theta = np.arctan2(compaction, np.maximum(load - f_t * np.sin(theta), 1e-12))
    for _ in range(iterations):
        g = (load - f_t * np.sin(theta)) * np.sin(theta) - compaction * np.cos(theta)
        dg = (load * np.cos(theta) - f_t * np.sin(2 * theta) + compaction * np.sin(theta))
        theta = theta - g / np.where(np.abs(dg) > 1e-12, dg, 1e-12)
    return theta


@dataclass(frozen=True)
class VehicleState:
    """Steady state at each operating point (arrays of the broadcast input shape).

    Forces in N, lengths in cm, angles in rad.

    Attributes
    ----------
    slope, eccentricity, hook_height, slip_ratio : ndarray
        The inputs β, e, H (cm), i_rd.
    tractive_effort : ndarray
        T_D, eq (5).
    rear_thrust, front_resistance : ndarray
        T_rd (eq 3) and T_fb (eq 4).
    driving_force : ndarray
        Q_rd / R_r.
    rear_torque : ndarray
        Q_rd, N·cm (eq 10).
    front_load, rear_load : ndarray
        W_f, W_r (eqs 6, 7).
    front_sinkage, rear_sinkage : ndarray
        s_f, s_r (static + slip sinkage).
    rear_static_sinkage, rear_slip_sinkage, front_static_sinkage, front_slip_sinkage
        The two parts of each sinkage.
    vehicle_sinkage : ndarray
        Sinkage of the axle line below the centre of gravity,
        s_r + (s_f − s_r)(1/2 − e).
    front_skid : ndarray
        i_f0, the skid at which Q_fb = 0 (eqs 11–16).
    inclination : ndarray
        θ_t.
    front_compaction, rear_compaction : ndarray
        L_fcb (eq 17), L_rcd (eq 18).
    rear_resultant_angle, front_resultant_angle : ndarray
        θ_red, θ_feb.
    rear_entry_angle, rear_exit_angle, front_entry_angle, front_exit_angle : ndarray
    feasible : ndarray of bool
        False where no steady state exists (an axle load <= 0 or no convergence).
    residual : ndarray
        Largest relative residual of the four equations and of eq (5), feasible points.
    residuals : dict
        Each residual separately: ``rear_vertical``, ``front_vertical`` (relative to W),
        ``front_torque`` (relative to W R_f), ``moment_eq7`` (relative to W D),
        ``force_eq5`` (relative to W).
    """

    slope: np.ndarray
    eccentricity: np.ndarray
    hook_height: np.ndarray
    slip_ratio: np.ndarray
    tractive_effort: np.ndarray
    rear_thrust: np.ndarray
    front_resistance: np.ndarray
    driving_force: np.ndarray
    rear_torque: np.ndarray
    front_load: np.ndarray
    rear_load: np.ndarray
    front_sinkage: np.ndarray
    rear_sinkage: np.ndarray
    rear_static_sinkage: np.ndarray
    rear_slip_sinkage: np.ndarray
    front_static_sinkage: np.ndarray
    front_slip_sinkage: np.ndarray
    vehicle_sinkage: np.ndarray
    front_skid: np.ndarray
    inclination: np.ndarray
    front_compaction: np.ndarray
    rear_compaction: np.ndarray
    rear_resultant_angle: np.ndarray
    front_resultant_angle: np.ndarray
    rear_entry_angle: np.ndarray
    rear_exit_angle: np.ndarray
    front_entry_angle: np.ndarray
    front_exit_angle: np.ndarray
    feasible: np.ndarray
    residual: np.ndarray
    residuals: dict

    def __getitem__(self, index) -> VehicleState:
        """The state at ``index`` of the batch (numpy indexing on every field)."""
        values = {}
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            values[f.name] = ({k: np.asarray(a)[index] for k, a in v.items()}
                              if isinstance(v, dict) else np.asarray(v)[index])
        return VehicleState(**values)


def _take(piece: dict, pos: np.ndarray) -> dict:
    """Rows ``pos`` of a wheel piece (dict of arrays and a WheelForces)."""
    out = {}
    for k, v in piece.items():
        if dataclasses.is_dataclass(v):
            out[k] = type(v)(**{f.name: getattr(v, f.name)[pos] for f in dataclasses.fields(v)})
        else:
            out[k] = v[pos]
    return out


#: Predictor grids by (model key, grid levels): models with the same parameters share one.
_PREDICTORS: dict[tuple[str, int], tuple] = {}

#: The 16 corners of a cell of the predictor grid, as 0/1 offsets along the 4 axes.
_CORNER_BITS = (np.arange(16)[:, None] >> np.arange(4)[None, :]) & 1


def _cat(pieces: list[dict]) -> dict:
    """Wheel pieces (dicts of arrays and a WheelForces) joined along the point axis."""
    out = {}
    for k, v in pieces[0].items():
        if dataclasses.is_dataclass(v):
            out[k] = type(v)(**{f.name: np.concatenate([getattr(p[k], f.name) for p in pieces])
                                for f in dataclasses.fields(v)})
        else:
            out[k] = np.concatenate([p[k] for p in pieces])
    return out


class TractionModel:
    """The traction model of one vehicle on one soil, with one set of modelling options.

    A convenience over the functions of :mod:`slope_env.model.wheels`: it holds the
    parameters and solves the vehicle's steady state (see the module docstring).

    Parameters
    ----------
    vehicle : VehicleParams
        Table 2 by default.
    front_soil, rear_soil : SoilParams
        Table 1's front- and rear-wheel columns by default.
    options : ModelOptions
        The choices the paper leaves open; the calibrated default by default.
    """

    # Newton tolerance on the scaled residuals, iterations, and unknowns' box
    tol = 1e-10
    maxiter = 60
    #: points per Newton batch: large enough to amortise numpy's per-call cost, small
    #: enough that the (points × nodes) arrays of a wheel stay in the CPU cache
    chunk_size = 1024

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
        self._predictor = None  # coarse pre-solved grid for initial guesses (lazy)

    def optimum_at_slip(self, slope, slip_ratio, eccentricity_bounds=(-1.0 / 6.0, 1.0 / 6.0),
                        hook_height_bounds=(0.0, 35.0)):
        """See :func:`slope_env.model.optima.optimum_at_slip`."""
        from .optima import optimum_at_slip

        return optimum_at_slip(self, slope, slip_ratio, eccentricity_bounds, hook_height_bounds)

    def __repr__(self) -> str:
        return f"TractionModel(options={self.options.name!r}, key={self.cache_key})"

    def with_options(self, **changes) -> TractionModel:
        """A copy with some modelling options changed."""
        return TractionModel(self.vehicle, self.front_soil, self.rear_soil,
                             dataclasses.replace(self.options, **changes))

    # ---------------------------------------------------------------- speed factors
    def _xi(self, soil: SoilParams, theta_f, peripheral_speed, vehicle_speed):
        o = self.options
        if o.penetration_speed == "plate":
            return np.ones_like(np.asarray(theta_f, float))
        if o.penetration_speed == "fraction":
            vp = o.penetration_speed_factor * vehicle_speed
            vp = np.broadcast_to(vp, np.broadcast_shapes(np.shape(vp), np.shape(theta_f)))
        else:  # "entry": normal speed of the rim at the entry point
            vp = o.penetration_speed_factor * peripheral_speed * np.sin(theta_f)
        return speed_factor(soil, vp)

    # ---------------------------------------------------------------- wheel pieces
    def _rear(self, theta_fr, slip, w_r):
        v, s, o = self.vehicle, self.rear_soil, self.options
        rw = v.rear_peripheral_speed
        xi = self._xi(s, theta_fr, rw, rw * (1.0 - slip))
        wheel = driven_wheel(theta_fr, slip, s, v.rear_width, v.rear_radius, xi, o)
        return {"wheel": wheel, "xi": xi, "theta_f": theta_fr}

    def _front(self, theta_ff, skid, slip):
        v, s, o = self.vehicle, self.front_soil, self.options
        speed = v.rear_peripheral_speed * (1.0 - slip)          # V, eq (2)
        xi = self._xi(s, theta_ff, speed * (1.0 + skid), speed)  # R_f ω_f from eq (1)
        wheel = towed_wheel(theta_ff, skid, s, v.front_width, v.front_radius, xi, o)
        return {"wheel": wheel, "xi": xi, "theta_f": theta_ff}

    def _assemble(self, rear, front, w_r, inp):
        """Everything downstream of the wheel stresses, and the moment residual eq (7)."""
        v, o = self.vehicle, self.options
        beta, e, h = inp["slope"], inp["eccentricity"], inp["hook_height"]
        W, D, hg = v.weight, v.wheelbase, v.cg_height
        w_f = W * np.cos(beta) - w_r                                        # eq (6)
        rw, fw = rear["wheel"], front["wheel"]
        s_r0 = v.rear_radius * (1.0 - np.cos(rear["theta_f"]))
        s_f0 = v.front_radius * (1.0 - np.cos(front["theta_f"]))
        s_rs = slip_sinkage(rw, w_r, self.rear_soil, v.rear_width, o)
        s_fs = slip_sinkage(fw, w_f, self.front_soil, v.front_width, o)
        s_r, s_f = s_r0 + s_rs, s_f0 + s_fs
        l_rcd = compaction_resistance(s_r, self.rear_soil, v.rear_width, rear["xi"])    # (18)
        l_fcb = compaction_resistance(s_f, self.front_soil, v.front_width, front["xi"])  # (17)
        q_rd = rw.torque
        th_red = resultant_angle(w_r, l_rcd, q_rd, v.rear_radius)
        t_rd = q_rd / v.rear_radius * np.cos(th_red) - l_rcd - w_r * np.tan(beta)  # eq (3)
        t_fb = -l_fcb - w_f * np.tan(beta)                                         # eq (4)
        t_d = t_rd + t_fb                                                          # eq (5)
        sin_t = ((v.front_radius - s_f) - (v.rear_radius - s_r)) / D
        th_t = np.arcsin(np.minimum(np.maximum(sin_t, -1.0), 1.0))
        ct, st, tt = np.cos(th_t), np.sin(th_t), np.tan(th_t)
        arm = D / 2.0 - (e * D + hg * tt)
        moment = (w_f * D * ct + l_fcb * D * st - W * np.cos(beta) * arm * ct        # eq (7)
                  + h * t_d * ct - (v.hitch_distance - D / 2.0) * t_d * st
                  + W * np.sin(beta) * (hg / ct + arm * st))
        return {
            "w_f": w_f, "s_r0": s_r0, "s_f0": s_f0, "s_rs": s_rs, "s_fs": s_fs,
            "s_r": s_r, "s_f": s_f, "l_rcd": l_rcd, "l_fcb": l_fcb, "q_rd": q_rd,
            "th_red": th_red, "t_rd": t_rd, "t_fb": t_fb, "t_d": t_d, "th_t": th_t,
            "moment": moment,
        }

    def _residuals(self, rear, front, w_r, inp, asm):
        v = self.vehicle
        W = v.weight
        return np.stack([
            (rear["wheel"].vertical - w_r) / W,
            (front["wheel"].vertical - asm["w_f"]) / W,
            front["wheel"].torque / (W * v.front_radius),
            asm["moment"] / (W * v.wheelbase),
        ], axis=-1)

    # ---------------------------------------------------------------- initial guess
    def _initial_guess(self, inp):
        v = self.vehicle
        beta, e, slip = inp["slope"], inp["eccentricity"], inp["slip_ratio"]
        W, D = v.weight, v.wheelbase
        w_f = W * np.cos(beta) * (0.5 - e) - W * np.sin(beta) * v.cg_height / D
        w_f = np.clip(w_f, 0.05 * W, 0.9 * W * np.cos(beta))
        w_r = W * np.cos(beta) - w_f
        theta = []
        for load, soil, width, radius in ((w_r, self.rear_soil, v.rear_width, v.rear_radius),
                                          (w_f, self.front_soil, v.front_width,
                                           v.front_radius)):
            k = soil.k_c / width + soil.k_phi
            xi = 1.0
            for _ in range(3):
                s = (load / (1.5 * width * xi * k * np.sqrt(2 * radius))) ** (1 / (soil.n + 0.5))
                th = np.arccos(np.clip(1 - s / radius, 0.2, 1.0))
                xi = self._xi(soil, th, v.rear_peripheral_speed,
                              v.rear_peripheral_speed * (1 - slip))
            theta.append(th)
        skid = 0.6 * (np.cos(theta[1]) - 1.0)
        return np.stack([theta[0], theta[1], skid, w_r], axis=-1)

    # ---------------------------------------------------------------- single wheels
    def rear_wheel(self, load, slip_ratio) -> dict:
        """The driven rear axle alone under an axle load W_r (N) at slip i_rd (eqs 8–10, 18).

        Solves the vertical balance of the rim stresses for the entry angle and returns
        arrays (broadcast shape): ``entry_angle``, ``exit_angle`` (rad), ``static_sinkage``,
        ``slip_sinkage``, ``sinkage`` (cm), ``torque`` Q_rd (N·cm), ``driving_force``
        Q_rd/R_r, ``compaction`` L_rcd, ``resultant_angle`` θ_red, ``speed_factor`` ξ,
        ``residual`` (vertical balance / W_r) and ``stresses``: a function θ ↦ (σ, τ)
        in N/cm² for one point (scalar inputs).
        """
        v, o = self.vehicle, self.options
        load, slip = np.broadcast_arrays(np.asarray(load, float), np.asarray(slip_ratio, float))
        if np.any(load <= 0) or not np.all(np.isfinite(load)):
            raise ValueError("load: an axle load must be finite and > 0 N")
        if np.any((slip <= 0) | (slip >= 1)):
            raise ValueError("slip_ratio: must lie in (0, 1) for a driven wheel")
        shape = load.shape
        w, i = load.ravel(), slip.ravel()

        def fun(x, active):
            return ((self._rear(x[:, 0], i[active], w[active])["wheel"].vertical - w[active])
                    / w[active])[:, None]

        x0 = self._initial_guess({"slope": np.zeros_like(w), "eccentricity": np.zeros_like(w),
                                  "slip_ratio": i})[:, :1]
        res = batched_newton(fun, x0, np.array([1e-5]), np.array([1.4]), np.array([0.1]),
                             np.array([1e-7]), tol=1e-11, maxiter=self.maxiter)
        if not np.all(res.converged):
            raise InfeasibleStateError("rear wheel: the vertical balance did not converge")
        th = res.x[:, 0]
        rear = self._rear(th, i, w)
        wheel = rear["wheel"]
        s0 = v.rear_radius * (1.0 - np.cos(th))
        ss = slip_sinkage(wheel, w, self.rear_soil, v.rear_width, o)
        comp = compaction_resistance(s0 + ss, self.rear_soil, v.rear_width, rear["xi"])
        out = {"entry_angle": th, "exit_angle": wheel.exit_angle, "static_sinkage": s0,
               "slip_sinkage": ss, "sinkage": s0 + ss, "torque": wheel.torque,
               "driving_force": wheel.torque / v.rear_radius, "compaction": comp,
               "resultant_angle": resultant_angle(w, comp, wheel.torque, v.rear_radius),
               "speed_factor": rear["xi"], "residual": (wheel.vertical - w) / w}
        out = {k: a.reshape(shape) for k, a in out.items()}
        if th.size == 1:
            from .wheels import driven_wheel_stresses

            args = (float(th[0]), float(i[0]), self.rear_soil, v.rear_width, v.rear_radius,
                    float(rear["xi"][0]), o)
            out["stresses"] = lambda theta: driven_wheel_stresses(theta, *args)
        return out

    def front_wheel(self, load, slip_ratio=0.2) -> dict:
        """The towed front axle alone in unpowered rolling under an axle load W_f (N).

        Finds the entry angle and the skid i_f0 with Q_fb = 0 and the vertical balance
        (eqs 11–17). ``slip_ratio`` (the rear wheel's) sets the vehicle speed
        V = R_r ω_r (1 − i_rd), which the speed factor may depend on. Returns arrays:
        ``skid``, ``entry_angle``, ``exit_angle``, ``static_sinkage``, ``slip_sinkage``,
        ``sinkage``, ``compaction`` L_fcb, ``resultant_angle`` θ_feb, ``speed_factor``,
        ``residual`` (the larger of the relative vertical balance and Q_fb / (W_f R_f)),
        and ``stresses`` (θ ↦ (σ, τ), N/cm², for one point).
        """
        v, o = self.vehicle, self.options
        load, slip = np.broadcast_arrays(np.asarray(load, float), np.asarray(slip_ratio, float))
        if np.any(load <= 0) or not np.all(np.isfinite(load)):
            raise ValueError("load: an axle load must be finite and > 0 N")
        shape = load.shape
        w, i = load.ravel(), slip.ravel()

        def fun(x, active):
            f = self._front(x[:, 0], x[:, 1], i[active])["wheel"]
            return np.stack([(f.vertical - w[active]) / w[active],
                             f.torque / (w[active] * v.front_radius)], axis=-1)

        g = self._initial_guess({"slope": np.zeros_like(w), "eccentricity": np.zeros_like(w),
                                 "slip_ratio": i})
        k = self.front_soil.k_c / v.front_width + self.front_soil.k_phi
        s = (w / (1.5 * v.front_width * k * np.sqrt(2 * v.front_radius))) ** (
            1 / (self.front_soil.n + 0.5))
        th0 = np.arccos(np.clip(1 - s / v.front_radius, 0.2, 1.0))
        x0 = np.stack([np.where(np.isfinite(th0), th0, g[:, 1]), 0.6 * (np.cos(th0) - 1)], -1)
        res = batched_newton(fun, x0, np.array([1e-5, -0.95]), np.array([1.4, -1e-9]),
                             np.array([0.1, 0.05]), np.array([1e-7, 1e-8]), tol=1e-11,
                             maxiter=self.maxiter)
        if not np.all(res.converged):
            raise InfeasibleStateError("front wheel: no unpowered rolling state found")
        th, skid = res.x[:, 0], res.x[:, 1]
        front = self._front(th, skid, i)
        wheel = front["wheel"]
        s0 = v.front_radius * (1.0 - np.cos(th))
        ss = slip_sinkage(wheel, w, self.front_soil, v.front_width, o)
        comp = compaction_resistance(s0 + ss, self.front_soil, v.front_width, front["xi"])
        out = {"skid": skid, "entry_angle": th, "exit_angle": wheel.exit_angle,
               "static_sinkage": s0, "slip_sinkage": ss, "sinkage": s0 + ss,
               "compaction": comp, "resultant_angle": np.arctan2(comp, w),
               "speed_factor": front["xi"],
               "residual": np.max(np.abs(res.residual), axis=1)}
        out = {k: a.reshape(shape) for k, a in out.items()}
        if th.size == 1:
            from .wheels import towed_wheel_stresses

            args = (float(th[0]), float(skid[0]), self.front_soil, v.front_width,
                    v.front_radius, float(front["xi"][0]), o)
            out["stresses"] = lambda theta: towed_wheel_stresses(theta, *args)
        return out

    # ---------------------------------------------------------------- predictor
    # Newton converges in a few steps from a guess within ~1e-3 of the root: solve grids
    # over the operating range once per model (a coarse one from the static guess, then a
    # finer one from the coarse) and interpolate the unknowns from the finer. The nodes
    # include the safety box (e = ±1/6, H = 35 cm), where the env spends its time.
    _PRED_LEVELS = (
        (np.linspace(0.0, 0.3, 4), np.linspace(-0.3, 0.3, 5), np.linspace(0.0, 60.0, 4),
         np.array([0.01, 0.04, 0.1, 0.2, 0.35, 0.55, 0.9])),
        (np.array([0.0, 0.05, 0.1, 0.15, 0.2, 0.3]),
         np.array([-0.3, -1 / 6, -0.08, 0.0, 0.08, 1 / 6, 0.3]),
         np.array([0.0, 12.0, 24.0, 35.0, 60.0]),
         np.array([0.01, 0.03, 0.06, 0.1, 0.15, 0.22, 0.3, 0.4, 0.55, 0.7, 0.9])),
    )

    def _predict(self, inp):
        """Unknowns (n, 4) and their Jacobians (n, 4, 4) interpolated from the grid (NaN
        where there is none)."""
        n = inp["slope"].size
        if self._predictor is None:
            self._predictor = _PREDICTORS.get((self.cache_key, id(self._PRED_LEVELS)))
        if self._predictor is None:
            self._predictor = False  # re-entrancy: the first grid is solved without one
            for axes in self._PRED_LEVELS:
                jac: list = []
                st = self._solve(*np.meshgrid(*axes, indexing="ij"), on_infeasible="flag",
                                 jacobian_out=jac)
                x = np.stack([st.rear_entry_angle, st.front_entry_angle, st.front_skid,
                              st.rear_load], axis=-1)
                self._predictor = (axes, np.concatenate(
                    [x, jac[0].reshape(x.shape[:-1] + (16,))], axis=-1))
            _PREDICTORS[(self.cache_key, id(self._PRED_LEVELS))] = self._predictor
        if self._predictor is False:
            return np.full((n, 4), np.nan), np.full((n, 4, 4), np.nan)
        axes, table = self._predictor
        idx = np.empty((4, n), dtype=np.intp)
        frac = np.empty((4, n))
        for d, (ax, name) in enumerate(zip(axes, ("slope", "eccentricity", "hook_height",
                                                  "slip_ratio"), strict=True)):
            x = np.minimum(np.maximum(inp[name], ax[0]), ax[-1])
            k = np.minimum(np.maximum(np.searchsorted(ax, x) - 1, 0), ax.size - 2)
            idx[d] = k
            frac[d] = (x - ax[k]) / (ax[k + 1] - ax[k])
        bits = _CORNER_BITS[:, :, None]                                      # (16, 4, 1)
        corner = idx[None] + bits                                            # (16, 4, n)
        val = table[corner[:, 0], corner[:, 1], corner[:, 2], corner[:, 3]]  # (16, n, 4)
        w = np.prod(np.where(bits == 1, frac[None], 1.0 - frac[None]), axis=1)  # (16, n)
        ok = np.all(np.isfinite(val[..., :4]), axis=2)
        w = np.where(ok, w, 0.0)
        total = w.sum(axis=0)
        out = np.einsum("cn,cnk->nk", w, np.where(ok[..., None], val, 0.0))  # x and J
        # infeasible corners (no steady state there) are left out and the weights of the
        # others renormalised; with too little feasible weight the static guess is used
        with np.errstate(invalid="ignore", divide="ignore"):
            out /= total[:, None]
        out[total < 0.25] = np.nan
        return out[:, :4], out[:, 4:].reshape(n, 4, 4)

    # ---------------------------------------------------------------- solve
    def solve(self, slope, eccentricity, hook_height, slip_ratio,
              on_infeasible: str = "raise", initial: VehicleState | None = None) -> VehicleState:
        """Steady state at operating points (β rad, e -, H cm, i_rd -), broadcast.

        ``initial``: a nearby solved state (broadcastable to the inputs) to start the
        iteration from (its feasible points; the static guess elsewhere). It changes the
        work done, not the answer.

        Parameters
        ----------
        on_infeasible : {"raise", "flag"}
            ``"raise"``: raise :class:`InfeasibleStateError` naming the first operating
            point without a steady state. ``"flag"``: return it with ``feasible=False``
            and NaN in its float fields.
        """
        return self._solve(slope, eccentricity, hook_height, slip_ratio, on_infeasible, initial)

    def _solve(self, slope, eccentricity, hook_height, slip_ratio, on_infeasible="raise",
               initial=None, jacobian_out: list | None = None) -> VehicleState:
        """:meth:`solve`; with ``jacobian_out`` (a list) it also appends the residuals'
        Jacobians (n, 4, 4) at the solutions (for the predictor grid)."""
        if on_infeasible not in ("raise", "flag"):
            raise ValueError(f"on_infeasible={on_infeasible!r}: must be 'raise' or 'flag'")
        arrays = np.broadcast_arrays(*(np.asarray(x, dtype=float) for x in
                                       (slope, eccentricity, hook_height, slip_ratio)))
        shape = arrays[0].shape
        names = ("slope", "eccentricity", "hook_height", "slip_ratio")
        for name, arr in zip(names, arrays, strict=True):
            if not np.all(np.isfinite(arr)):
                raise ValueError(f"{name}: must be finite, got {arr[~np.isfinite(arr)][:3]}")
        beta, e, h, slip = arrays
        checks = (
            ("slope", beta, (beta > -np.pi / 2) & (beta < np.pi / 2), "must lie in (-π/2, π/2)"),
            ("eccentricity", e, np.abs(e) < 0.5, "|e| must be < 1/2"),
            ("hook_height", h, h >= 0, "must be >= 0 cm"),
            ("slip_ratio", slip, (slip > 0) & (slip < 1),
             "must lie in (0, 1) for a driven wheel"),
        )
        for name, arr, ok, what in checks:
            if not np.all(ok):
                raise ValueError(f"{name}={arr[~ok].ravel()[0]!r}: {what}")
        inp_all = {n: a.ravel() for n, a in zip(names, arrays, strict=True)}
        npts = inp_all["slope"].size
        # start from a nearby solved state if given, else the predictor grid, else the
        # static guess (each only where the one before has nothing)
        x0 = np.full((npts, 4), np.nan)
        jac0 = np.full((npts, 4, 4), np.nan)
        if initial is not None:
            x0[:] = np.stack([np.broadcast_to(np.asarray(getattr(initial, f), float),
                                              shape).ravel()
                              for f in ("rear_entry_angle", "front_entry_angle", "front_skid",
                                        "rear_load")], axis=-1)
        missing = ~np.all(np.isfinite(x0), axis=1)
        if missing.any():
            rows = np.flatnonzero(missing)
            x0[rows], jac0[rows] = self._predict({k: a[rows] for k, a in inp_all.items()})
            missing[rows] = ~np.all(np.isfinite(x0[rows]), axis=1)
        if missing.any():
            rows = np.flatnonzero(missing)
            x0[rows] = self._initial_guess({k: a[rows] for k, a in inp_all.items()})
        W = self.vehicle.weight
        lower = np.stack([np.full(npts, 1e-5), np.full(npts, 1e-5), np.full(npts, -0.95),
                          np.full(npts, 1e-7 * W)], axis=-1)
        upper = np.stack([np.full(npts, 1.4), np.full(npts, 1.4), np.full(npts, -1e-9),
                          W * np.cos(inp_all["slope"]) * (1 - 1e-7)], axis=-1)

        # the points are solved in chunks whose working arrays stay in the CPU cache;
        # ``base`` is the first point of the chunk being solved
        base = [0]

        def sub(active):
            return {k: a[active] for k, a in inp_all.items()}

        cache = {}
        # every evaluation's results, scattered by point: a converged point's last
        # evaluation is at its solution, so it need not be evaluated again
        kept: dict[str, np.ndarray] = {}
        kept_x = np.full((npts, 4), np.nan)

        def keep(x, active, rear, front, asm, r):
            values = dict(asm, r=r, rear_exit=rear["wheel"].exit_angle,
                          front_exit=front["wheel"].exit_angle)
            for name, val in values.items():
                if name not in kept:
                    kept[name] = np.full((npts,) + val.shape[1:], np.nan)
                kept[name][active] = val
            kept_x[active] = x

        def fun(x, active):
            active = active + base[0]
            inp = sub(active)
            rear = self._rear(x[:, 0], inp["slip_ratio"], x[:, 3])
            front = self._front(x[:, 1], x[:, 2], inp["slip_ratio"])
            asm = self._assemble(rear, front, x[:, 3], inp)
            cache.update(active=active, rear=rear, front=front, inp=inp)
            r = self._residuals(rear, front, x[:, 3], inp, asm)
            keep(x, active, rear, front, asm, r)
            return r

        fd = np.array([1e-7, 1e-7, 1e-8, 1e-4 * W])

        def jacobian(x, active, r):
            # forward differences, every column in one call per wheel: the points still
            # iterating are a subset of those of the last fun() call, whose wheels are kept
            active = active + base[0]
            inp, rear, front = cache["inp"], cache["rear"], cache["front"]
            if active.size != cache["active"].size:
                pos = np.searchsorted(cache["active"], active)
                inp = {n: a[pos] for n, a in inp.items()}
                rear, front = _take(rear, pos), _take(front, pos)
            n = active.size
            slip = inp["slip_ratio"]
            rear_p = self._rear(x[:, 0] + fd[0], slip, x[:, 3])
            front_p = self._front(np.concatenate([x[:, 1] + fd[1], x[:, 1]]),
                                  np.concatenate([x[:, 2], x[:, 2] + fd[2]]),
                                  np.concatenate([slip, slip]))
            # the four perturbed states side by side: θ_fr, θ_ff, i_f, W_r
            rear4 = _cat([rear_p, rear, rear, rear])
            front4 = _cat([front, front_p, front])
            w_r4 = np.concatenate([x[:, 3], x[:, 3], x[:, 3], x[:, 3] + fd[3]])
            inp4 = {k: np.tile(a, 4) for k, a in inp.items()}
            asm = self._assemble(rear4, front4, w_r4, inp4)
            r4 = self._residuals(rear4, front4, w_r4, inp4, asm).reshape(4, n, -1)
            return np.moveaxis((r4 - r[None]) / fd[:, None, None], 0, -1)

        x = np.empty_like(x0)
        max_step = np.array([0.1, 0.1, 0.05, 0.25 * W])
        for start in range(0, npts, self.chunk_size):
            part = slice(start, min(start + self.chunk_size, npts))
            base[0] = start
            res = batched_newton(fun, x0[part], lower[part], upper[part], max_step=max_step,
                                 fd_step=fd, tol=self.tol, maxiter=self.maxiter,
                                 jacobian=jacobian, jac0=jac0[part])
            x[part] = res.x
        base[0] = 0
        stale = np.flatnonzero(~np.all(kept_x == x, axis=1))  # moved after their last evaluation
        if stale.size or npts == 0:
            fun(x[stale], stale)
        asm, r = kept, kept["r"]
        eq5 = (asm["q_rd"] / self.vehicle.rear_radius * np.cos(asm["th_red"])
               - asm["l_rcd"] - asm["l_fcb"] - W * np.sin(inp_all["slope"]) - asm["t_d"]) / W
        # an axle unloading to zero: the iteration ran into (or towards) a face of the box
        w_lim = 0.01 * W
        at_bound = (x[:, 3] < w_lim) | (x[:, 3] > upper[:, 3] - w_lim)
        ok = np.all(np.abs(r) < 1e-8, axis=1) & np.all(np.isfinite(r), axis=1)
        ok &= (x[:, 3] > 0) & (asm["w_f"] > 0)
        if jacobian_out is not None:  # forward differences at the solutions
            jac = np.full((npts, 4, 4), np.nan)
            rows = np.flatnonzero(ok)
            if rows.size:
                r_ok = r[rows].copy()
                fun(x[rows], rows)
                jac[rows] = jacobian(x[rows], rows, r_ok)
            jacobian_out.append(jac)
        if on_infeasible == "raise" and not np.all(ok):
            bad = int(np.flatnonzero(~ok)[0])
            why = ("an axle load <= 0 (no moment balance with both axles loaded)" if at_bound[bad]
                   else "the Newton iteration did not converge")
            raise InfeasibleStateError(
                f"no steady state at slope={inp_all['slope'][bad]:.6g} rad, "
                f"eccentricity={inp_all['eccentricity'][bad]:.6g}, "
                f"hook_height={inp_all['hook_height'][bad]:.6g} cm, "
                f"slip_ratio={inp_all['slip_ratio'][bad]:.6g}: {why}; "
                "use on_infeasible='flag' to get a mask instead")
        v = self.vehicle
        out = {
            "tractive_effort": asm["t_d"], "rear_thrust": asm["t_rd"],
            "front_resistance": asm["t_fb"],
            "driving_force": asm["q_rd"] / v.rear_radius, "rear_torque": asm["q_rd"],
            "front_load": asm["w_f"], "rear_load": x[:, 3],
            "front_sinkage": asm["s_f"], "rear_sinkage": asm["s_r"],
            "rear_static_sinkage": asm["s_r0"], "rear_slip_sinkage": asm["s_rs"],
            "front_static_sinkage": asm["s_f0"], "front_slip_sinkage": asm["s_fs"],
            "vehicle_sinkage": asm["s_r"] + (asm["s_f"] - asm["s_r"])
            * (0.5 - inp_all["eccentricity"]),
            "front_skid": x[:, 2], "inclination": asm["th_t"],
            "front_compaction": asm["l_fcb"], "rear_compaction": asm["l_rcd"],
            "rear_resultant_angle": asm["th_red"],
            "front_resultant_angle": np.arctan2(asm["l_fcb"], asm["w_f"]),
            "rear_entry_angle": x[:, 0], "rear_exit_angle": asm["rear_exit"],
            "front_entry_angle": x[:, 1], "front_exit_angle": asm["front_exit"],
        }
        residuals = {"rear_vertical": r[:, 0], "front_vertical": r[:, 1],
                     "front_torque": r[:, 2], "moment_eq7": r[:, 3], "force_eq5": eq5}
        resid = np.max(np.abs(np.column_stack([r, eq5])), axis=1)
        for k in out:
            out[k] = np.where(ok, out[k], np.nan).reshape(shape)
        residuals = {k: np.where(ok, a, np.nan).reshape(shape) for k, a in residuals.items()}
        return VehicleState(
            slope=arrays[0], eccentricity=arrays[1], hook_height=arrays[2],
            slip_ratio=arrays[3], feasible=ok.reshape(shape),
            residual=np.where(ok, resid, np.nan).reshape(shape), residuals=residuals, **out)
