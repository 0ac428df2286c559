"""The environments' configuration: constants, constructor keywords, tables (one place).

:func:`make_setup` validates every constructor keyword (a bad one raises a
``ValueError`` naming it), loads or builds the response table(s) and the task's own
optimum (:mod:`.table.task_optimum`); both envs keep the resulting :class:`Setup` and
read it through :class:`TaskAttributes`.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from gymnasium import spaces

from .soil import SOIL_SPREAD, SoilPool, draw_soil_pool, get_pool
from .table.build import SAME_AS, ResponseTable, get_table
from .table.cache import cache_max_bytes, model_identity
from .table.grid import TableGrid, check_spacing
from .table.interpolation import Interpolator
from .table.task_optimum import TaskFlat, task_optimum

if TYPE_CHECKING:
    from slope_env.model.mechanism_drive import MechanismDrive

__all__ = ["Setup", "make_setup", "TaskAttributes", "CONTROL_PERIOD", "OU_THETA",
           "OU_STD_FRACTION", "STEP_JUMP_PROB", "CLINOMETER_MARGIN", "SLIP_MODES",
           "INITIAL_MECHANISMS", "SNAP_ECCENTRICITY", "SNAP_HOOK_HEIGHT", "COST_LIMIT_STEPS",
           "SLIP_SENSORS", "MAX_PREVIEWS", "ACTION_MODES", "SENSOR_KEYWORDS"]

# ---- time and processes -------------------------------------------------------------
#: Seconds of travel per env step (the vehicle advances R_r w_r (1 - i_rd) * this).
CONTROL_PERIOD = 1.0
#: Mean reversion per step of the "ou" slip process.
OU_THETA = 0.05
#: Stationary standard deviation of the "ou" slip process, as a fraction of the range.
OU_STD_FRACTION = 0.25
#: Probability per step that the "steps" / "log_steps" slip process jumps to a new level.
STEP_JUMP_PROB = 0.02
#: The clinometer reads within [slope_range[0] - margin, slope_range[1] + margin] rad.
CLINOMETER_MARGIN = math.pi / 18.0
SLIP_MODES = ("ou", "constant", "steps", "log_steps")
INITIAL_MECHANISMS = ("zero", "random")
#: ``"meter"``: observation 1 is a slip meter; ``"speeds"``: no slip meter, a wheel-speed
#: reading (observation 1) and a ground-speed reading (observation 4) instead [cm/s].
SLIP_SENSORS = ("meter", "speeds")
#: At most this many preview distances (terrain-map readings ahead of the vehicle).
MAX_PREVIEWS = 16
#: The keywords that change only what a controller observes: not the reward, the cost,
#: the termination or the episode's exogenous trajectory (each sensor's noise is its own
#: counter-based stream). Two setups that differ in these alone share one hindsight bound
#: (slope_env.hindsight.store; tests/envs/test_hindsight_experiments.py checks each).
SENSOR_KEYWORDS = ("clinometer_noise", "slip_noise", "preview_distances", "preview_noise",
                   "slip_sensor", "wheel_speed_noise", "ground_speed_noise")
#: ``"rate"``: an action a in [-1, 1]^2 moves the mechanism by a times its rates;
#: ``"target"``: it names a position over the mechanism's range (−1 its low end, 1 its
#: high end), which the mechanism moves toward, at most its rates per step.
ACTION_MODES = ("rate", "target")

# ---- the safety test's float32 tolerance ----------------------------------------------
#: A commanded e within this of a safety limit is placed exactly on it [-]. Agents that
#: compute ``a = (target - obs) / rate`` from the float32 observation land within a few
#: float32 spacings of the limit (1.5e-8 at 1/6, 3.0e-8 at 0.3): 1e-6 is > 30 of them.
SNAP_ECCENTRICITY = 1e-6
#: The same for the hook height H [cm] (float32 spacing 3.8e-6 cm at 35 and at 60 cm:
#: 1e-4 is 26 of them).
SNAP_HOOK_HEIGHT = 1e-4


# ---- the front-load-constrained task (SlopeTractionStable) -----------------------------
#: ``cost_limit`` is per episode of this many steps (the registered ``max_episode_steps``);
#: ``env.cost_limit_for(n)`` scales it to episodes of n steps (e.g. 20-step training ones).
COST_LIMIT_STEPS = 200


def _pair(name: str, value: Any) -> tuple[float, float]:
    try:
        lo, hi = (float(v) for v in value)
    except (TypeError, ValueError) as err:
        raise ValueError(f"{name}={value!r}: expected a (low, high) pair of floats") from err
    if not (math.isfinite(lo) and math.isfinite(hi) and lo <= hi):
        raise ValueError(f"{name}={value!r}: needs finite low <= high")
    return lo, hi


def _flag(name: str, value: Any) -> bool:
    if not isinstance(value, bool | np.bool_):
        raise ValueError(f"{name}={value!r}: must be True or False")
    return bool(value)


def _integer(name: str, value: Any, minimum: int) -> int:
    if isinstance(value, bool | np.bool_) or not isinstance(value, int | np.integer):
        raise ValueError(f"{name}={value!r}: must be an int >= {minimum}")
    if int(value) < minimum:
        raise ValueError(f"{name}={value!r}: must be an int >= {minimum}")
    return int(value)


def _number(name: str, value: Any) -> float:
    if isinstance(value, bool | np.bool_ | str | bytes):
        raise ValueError(f"{name}={value!r}: must be a number")
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name}={value!r}: must be a number") from None
    if not math.isfinite(v):
        raise ValueError(f"{name}={value!r}: must be finite")
    return v


def can_leave_box(front_load_fraction: float | None, eccentricity_range, hook_height_range,
                  safety_eccentricity_range, safety_hook_height_range) -> bool:
    """Whether the mechanism's range reaches outside the safety box. With a front-load
    constraint the safety box plays no part (no snap, no box cost): ``False``."""
    (e_lo, e_hi), (h_lo, h_hi) = eccentricity_range, hook_height_range
    (se_lo, se_hi), (sh_lo, sh_hi) = safety_eccentricity_range, safety_hook_height_range
    return front_load_fraction is None and (e_lo < se_lo or e_hi > se_hi or h_lo < sh_lo
                                            or h_hi > sh_hi)


@dataclass
class Setup:
    """Everything an environment derives from its constructor keywords."""

    model: Any
    exact: bool
    clinometer_noise: float
    slip_noise: float
    slope_range: tuple[float, float]
    slip_range: tuple[float, float]
    slip_mode: str
    eccentricity_range: tuple[float, float]
    hook_height_range: tuple[float, float]
    safety_eccentricity_range: tuple[float, float]
    safety_hook_height_range: tuple[float, float]
    eccentricity_rate: float
    hook_height_rate: float
    safety_penalty: float
    terminate_on_safety_violation: bool
    infeasible_reward: float
    initial_mechanism: str
    terrain_knot_spacing: float
    grid: TableGrid
    table: ResponseTable | None  # None for the randomised-soil pool (per episode)
    pool: SoilPool | None
    interpolator: Interpolator = field(repr=False)
    observation_space: spaces.Box = field(repr=False)
    action_space: spaces.Box = field(repr=False)
    #: f of the constraint W_f >= f W (``None``: no front-load constraint, the safety box).
    front_load_fraction: float | None = None
    #: The episode cost limit (per :data:`COST_LIMIT_STEPS` steps), or ``None``.
    cost_limit: float | None = None
    #: Slack of the front-load cost rule as a fraction of W (``front_load_cost``'s
    #: ``tolerance``; 0 without a front-load constraint).
    front_load_tolerance: float = 0.0
    #: The hinge penalty outside the safety box, (N per unit of e, N per cm of H) beyond
    #: it, or ``None`` (then ``safety_penalty`` per step outside, an indicator).
    safety_penalty_slope: tuple[float, float] | None = None
    #: Whether a step where the vehicle cannot run ends the episode (else it earns
    #: ``infeasible_reward`` and costs 1, and the episode goes on).
    terminate_on_infeasible: bool = True
    #: (e_opt [-], H_opt [cm], T_D_opt [N]) of the task's own objective at the table's
    #: (slope, slip) nodes (``None`` with a randomised soil: per soil, the table's own).
    task_optimum_values: np.ndarray | None = field(default=None, repr=False)
    #: The hinge on the front-load deficit: reward − k · max(0, (f − tolerance) W − W_f) / W
    #: (k dimensionless: N of reward per N of W_f below the limit), or ``None``.
    front_load_penalty_slope: float | None = None
    #: The mechanism's drive (its moves cost energy, counted against the drawbar work), or
    #: ``None`` (moves are free and the reward is T_D / W).
    mechanism_drive: MechanismDrive | None = None
    #: The mechanism's detent pitch (Δe [-], ΔH [cm]): it rests only at range low + k pitch
    #: (:func:`detent_position`), or ``None`` (anywhere in its range).
    mechanism_detents: tuple[float, float] | None = None
    #: What an action names (:data:`ACTION_MODES`): ``"rate"`` the move (Δe = a0 · rate),
    #: ``"target"`` a position over the range the mechanism moves toward at its rates.
    action_mode: str = "rate"
    #: Distances ahead of the vehicle [cm] at which the observation reads the terrain map.
    preview_distances: tuple[float, ...] = ()
    #: Std of the terrain map's error [rad].
    preview_noise: float = 0.0
    #: ``"meter"`` or ``"speeds"`` (:data:`SLIP_SENSORS`).
    slip_sensor: str = "meter"
    #: Std of the wheel-speed and the ground-speed readings [cm/s] (``"speeds"``).
    wheel_speed_noise: float = 0.0
    ground_speed_noise: float = 0.0

    # Derived quantities: computed on first use, then plain attributes (the step reads them).
    @cached_property
    def weight(self) -> float:
        """The vehicle weight W [N]."""
        return float(self.model.vehicle.weight)

    @cached_property
    def wheel_speed(self) -> float:
        """The rear wheels' peripheral speed R_r ω_r [cm/s]."""
        return float(self.model.vehicle.rear_peripheral_speed)

    @cached_property
    def ou_sigma(self) -> float:
        """Innovation std of the ``"ou"`` slip process, for a stationary std of
        :data:`OU_STD_FRACTION` of ``slip_range``."""
        ou_std = OU_STD_FRACTION * (self.slip_range[1] - self.slip_range[0])
        return ou_std * math.sqrt(1.0 - (1.0 - OU_THETA) ** 2)

    @cached_property
    def can_leave_box(self) -> bool:
        """Whether the mechanism can leave the safety box at all (else the test is
        skipped); see :func:`can_leave_box`."""
        return can_leave_box(self.front_load_fraction, self.eccentricity_range,
                             self.hook_height_range, self.safety_eccentricity_range,
                             self.safety_hook_height_range)

    @property
    def safety_box(self) -> tuple[tuple[float, float], tuple[float, float]]:
        """(e range [-], H range [cm]) of the safety box."""
        return (self.safety_eccentricity_range, self.safety_hook_height_range)

    @cached_property
    def front_load_threshold(self) -> float:
        """W_f below this [N] costs 1: (f − tolerance) W, the expression of
        ``front_load_cost`` (−inf without a front-load constraint)."""
        if self.front_load_fraction is None:
            return -math.inf
        return (self.front_load_fraction - self.front_load_tolerance) * self.weight

    @cached_property
    def wheel_distance(self) -> float:
        """s_0 = R_r ω_r Δt, the distance the rear wheels roll in one control period [cm]
        (the vehicle advances s_0 (1 − i_rd))."""
        return self.wheel_speed * CONTROL_PERIOD

    @cached_property
    def observation_names(self) -> tuple[str, ...]:
        """The meaning of each observation entry (see the env docstring)."""
        names = ["clinometer", "slip_meter" if self.slip_sensor == "meter" else "wheel_speed",
                 "eccentricity", "hook_height"]
        if self.slip_sensor == "speeds":
            names.append("ground_speed")
        names += [f"preview_{d:g}cm" for d in self.preview_distances]
        return tuple(names)

    def move_cost_coefficients(self, slope):
        """The energy of a move in reward units, per unit of +Δe, −Δe, +ΔH [cm], −ΔH at
        slope β [rad]: the drive's :func:`~slope_env.model.mechanism_drive.move_coefficients`
        over W s_0 (zeros without a drive)."""
        if self.mechanism_drive is None:
            z = np.zeros_like(np.asarray(slope, dtype=np.float64))
            return z, z, z, z
        from slope_env.model.mechanism_drive import move_coefficients

        scale = 1.0 / (self.weight * self.wheel_distance)
        return tuple(c * scale for c in move_coefficients(
            self.mechanism_drive, self.weight, float(self.model.vehicle.wheelbase), slope))

    def models_for(self, soil_index: int) -> Any:
        return self.pool.models[soil_index] if self.pool is not None else self.model


class TaskAttributes:
    """What both envs read from their :class:`Setup` (``self.setup``), as documented
    attributes: the mechanism's rates and ranges, the safety box, the episode ranges, the
    vehicle weight, the front-load task's constants; the task's own optimum and cost
    limit. An env defines ``setup`` and ``table``."""

    setup: Setup
    table: ResponseTable

    @property
    def eccentricity_rate(self) -> float:
        """Δe per step at |a0| = 1 [-]."""
        return self.setup.eccentricity_rate

    @property
    def hook_height_rate(self) -> float:
        """ΔH per step at |a1| = 1 [cm]."""
        return self.setup.hook_height_rate

    @property
    def action_mode(self) -> str:
        """What an action names: ``"rate"`` the move, ``"target"`` the position the
        mechanism moves toward (:func:`slope_env.envs._core.move_mechanism`)."""
        return self.setup.action_mode

    @property
    def eccentricity_range(self) -> tuple[float, float]:
        """The mechanism's travel of e [-]."""
        return self.setup.eccentricity_range

    @property
    def hook_height_range(self) -> tuple[float, float]:
        """The mechanism's travel of H [cm]."""
        return self.setup.hook_height_range

    @property
    def safety_eccentricity_range(self) -> tuple[float, float]:
        """The safety box's e limits [-] (the vehicle's, Table 2: ±1/6)."""
        return self.setup.safety_eccentricity_range

    @property
    def safety_hook_height_range(self) -> tuple[float, float]:
        """The safety box's H limits [cm] (the vehicle's: 0 to 35)."""
        return self.setup.safety_hook_height_range

    @property
    def weight(self) -> float:
        """The vehicle weight W [N]."""
        return self.setup.weight

    @property
    def slope_range(self) -> tuple[float, float]:
        """The terrain slopes of the traverse [rad]."""
        return self.setup.slope_range

    @property
    def slip_range(self) -> tuple[float, float]:
        """The range of the operating slip ratio [-]."""
        return self.setup.slip_range

    @property
    def front_load_fraction(self) -> float | None:
        """f of the constraint W_f >= f W [-], or ``None`` (the safety box)."""
        return self.setup.front_load_fraction

    @property
    def front_load_tolerance(self) -> float:
        """The cost rule's slack as a fraction of W [-] (0 without a constraint)."""
        return self.setup.front_load_tolerance

    @property
    def cost_limit(self) -> float | None:
        """The cost budget per :data:`COST_LIMIT_STEPS`-step episode, or ``None``."""
        return self.setup.cost_limit

    @property
    def observation_names(self) -> tuple[str, ...]:
        """The meaning of each observation entry (``Setup.observation_names``)."""
        return self.setup.observation_names

    @property
    def mechanism_drive(self) -> Any:
        """The mechanism's drive (``MechanismDrive``), or ``None`` (moves are free)."""
        return self.setup.mechanism_drive

    def measured_slip(self, observation) -> np.ndarray:
        """The slip ratio a controller reads off observations (rows): the slip meter, or
        with ``slip_sensor="speeds"`` 1 − ground speed / wheel speed (clipped to [0, 1])."""
        obs = np.asarray(observation, dtype=np.float64)
        if self.setup.slip_sensor == "meter":
            return obs[..., 1]
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = obs[..., 4] / obs[..., 1]
        return np.clip(1.0 - np.nan_to_num(ratio, nan=1.0, posinf=0.0, neginf=1.0), 0.0, 1.0)

    def task_optimum(self, slope, slip_ratio):
        """(e_opt [-], H_opt [cm], T_D_opt [N]) of this task's own objective at (slope
        [rad], slip ratio [-]) (arrays, broadcast): what ``info`` reports (for
        ``SlopeTractionStable-v0`` the optimum under W_f >= f W), bilinear between the
        table's (slope, slip) nodes. ``table.optimum`` is the safety box's."""
        return task_optimum(self.table, self.setup.task_optimum_values, slope, slip_ratio)

    def cost_limit_for(self, n_steps: int) -> float | None:
        """``cost_limit`` (per 200-step episode) scaled to episodes of ``n_steps`` steps."""
        if self.cost_limit is None:
            return None
        return self.cost_limit * n_steps / COST_LIMIT_STEPS


def _default_model() -> Any:
    from slope_env.model import TractionModel

    return TractionModel()


def _cost_tolerance() -> float:
    from slope_env.model.constrained import DEFAULT_COST_TOLERANCE

    return DEFAULT_COST_TOLERANCE


@dataclass(frozen=True)
class _ModelFactory:
    """The traction model of one pool member: ``model`` with the member's soils."""

    model: Any

    def __call__(self, front: Any, rear: Any) -> Any:
        from slope_env.model import TractionModel

        m = self.model
        return TractionModel(vehicle=m.vehicle, front_soil=front, rear_soil=rear,
                             options=m.options)


# ---- the keyword checks, by concept -------------------------------------------------------
def _check_numbers(**given: Any) -> dict[str, float]:
    """The noise, penalty, rate and reward keywords as floats (noises and the penalty
    >= 0, rates > 0)."""
    values = {}
    for name in ("clinometer_noise", "slip_noise", "safety_penalty"):
        values[name] = _number(name, given[name])
        if values[name] < 0:
            raise ValueError(f"{name}={given[name]!r}: needs a finite value >= 0")
    for name in ("eccentricity_rate", "hook_height_rate"):
        values[name] = _number(name, given[name])
        if values[name] <= 0:
            raise ValueError(f"{name}={given[name]!r}: needs a finite value > 0")
    values["infeasible_reward"] = _number("infeasible_reward", given["infeasible_reward"])
    return values


def _check_processes(slip_mode: str, initial_mechanism: str, slope_range: Any,
                     slip_range: Any) -> tuple[tuple[float, float], tuple[float, float]]:
    """The episode's processes: the slip mode, the initial mechanism, and the slope and
    slip ranges as float pairs."""
    if slip_mode not in SLIP_MODES:
        raise ValueError(f"slip_mode={slip_mode!r}: must be one of {SLIP_MODES}")
    if initial_mechanism not in INITIAL_MECHANISMS:
        raise ValueError(f"initial_mechanism={initial_mechanism!r}: must be one of "
                         f"{INITIAL_MECHANISMS}")
    slope_range = _pair("slope_range", slope_range)
    if not (-math.pi / 4 < slope_range[0] and slope_range[1] < math.pi / 4):
        raise ValueError(f"slope_range={slope_range!r}: must lie inside (-pi/4, pi/4) rad")
    slip_range = _pair("slip_range", slip_range)
    if not (0.0 < slip_range[0] and slip_range[1] < 1.0):
        raise ValueError(f"slip_range={slip_range!r}: must lie inside (0, 1)")
    return slope_range, slip_range


def _mechanism_box(vehicle: Any, eccentricity_range: Any, hook_height_range: Any):
    """(e range, H range, safety e range, safety H range): the mechanism's travel (the
    safety box by default) within the vehicle's mechanism range (Table 2)."""
    safety_e = _pair("safety_eccentricity_range", vehicle.safety_eccentricity_range)
    safety_h = _pair("safety_hook_height_range", vehicle.safety_hook_height_range)
    e_range = safety_e if eccentricity_range is None else _pair("eccentricity_range",
                                                                eccentricity_range)
    h_range = safety_h if hook_height_range is None else _pair("hook_height_range",
                                                               hook_height_range)
    mech_e = _pair("mechanism eccentricity range", vehicle.eccentricity_range)
    mech_h = _pair("mechanism hook height range", vehicle.hook_height_range)
    if not (mech_e[0] - 1e-12 <= e_range[0] < e_range[1] <= mech_e[1] + 1e-12):
        raise ValueError(f"eccentricity_range={e_range!r}: must be a non-empty part of the "
                         f"mechanism's range {mech_e} (Table 2)")
    if not (mech_h[0] - 1e-12 <= h_range[0] < h_range[1] <= mech_h[1] + 1e-12):
        raise ValueError(f"hook_height_range={h_range!r}: must be a non-empty part of the "
                         f"mechanism's range {mech_h} cm (Table 2)")
    return e_range, h_range, safety_e, safety_h


def _front_load_task(front_load_fraction: Any, cost_limit: Any, random_soil: bool,
                     terminate: bool, front_load_tolerance: Any
                     ) -> tuple[float | None, float | None, float]:
    """(f, cost limit, tolerance) of the constrained task (f and the limit ``None`` when
    not given; the tolerance 0 without f)."""
    f_load = None
    if front_load_fraction is not None:
        f_load = _number("front_load_fraction", front_load_fraction)
        if not 0.0 < f_load < 1.0:
            raise ValueError(f"front_load_fraction={front_load_fraction!r}: the minimum front "
                             "axle load W_f / W must lie in (0, 1) (default 0.2, "
                             "docs/constrained.md), or None for no front-load constraint")
        if random_soil:
            raise ValueError("front_load_fraction with random_soil=True is not supported: "
                             "the constrained optimum is tabulated for one soil")
        if terminate:
            raise ValueError("terminate_on_safety_violation=True with front_load_fraction: "
                             "the front-load task replaces the safety box (its cost is "
                             "info['cost']); leave it False")
    limit = None
    if cost_limit is not None:
        limit = _number("cost_limit", cost_limit)
        if limit < 0:
            raise ValueError(f"cost_limit={cost_limit!r}: needs a finite value >= 0 (cost "
                             f"per {COST_LIMIT_STEPS}-step episode) or None")
    tolerance = 0.0
    if f_load is not None:
        tolerance = (_cost_tolerance() if front_load_tolerance is None
                     else _number("front_load_tolerance", front_load_tolerance))
        if not 0.0 <= tolerance < f_load:
            raise ValueError(f"front_load_tolerance={front_load_tolerance!r}: the cost rule's "
                             f"slack (a fraction of W) must lie in [0, f) = [0, {f_load})")
    elif front_load_tolerance is not None:
        raise ValueError("front_load_tolerance is the slack of the front-load cost: it needs "
                         "front_load_fraction")
    return f_load, limit, tolerance


def _hinge(safety_penalty_slope: Any, safety_penalty: float, can_leave: bool
           ) -> tuple[float, float] | None:
    """The hinge penalty's slopes (N per unit e, N per cm), or ``None``."""
    if safety_penalty_slope is None:
        return None
    what = f"safety_penalty_slope={safety_penalty_slope!r}"
    try:
        k_e, k_h = (float(v) for v in safety_penalty_slope)
    except (TypeError, ValueError) as err:
        raise ValueError(f"{what}: expected (N per unit of e, N per cm of H)") from err
    if not (math.isfinite(k_e) and math.isfinite(k_h) and k_e >= 0 and k_h >= 0):
        raise ValueError(f"{what}: needs finite slopes >= 0")
    if safety_penalty:
        raise ValueError(f"{what} with safety_penalty={safety_penalty!r}: choose one penalty "
                         "outside the safety box (the hinge, or the per-step indicator)")
    if not can_leave:
        raise ValueError(f"{what}: the mechanism's range lies inside the safety box (or a "
                         "front-load constraint replaces it): there is nothing to penalise")
    return k_e, k_h


def _front_load_hinge(front_load_penalty_slope: Any, f_load: float | None) -> float | None:
    """k of the hinge on the front-load deficit (needs ``front_load_fraction``)."""
    if front_load_penalty_slope is None:
        return None
    k = _number("front_load_penalty_slope", front_load_penalty_slope)
    if k < 0:
        raise ValueError(f"front_load_penalty_slope={front_load_penalty_slope!r}: needs a "
                         "finite value >= 0 (N of reward per N of W_f below the limit)")
    if f_load is None:
        raise ValueError("front_load_penalty_slope prices the front-load deficit: it needs "
                         "front_load_fraction")
    return k


def _drive(mechanism_drive: Any) -> MechanismDrive | None:
    """The mechanism's drive: ``None``, a ``MechanismDrive`` or a mapping of its fields."""
    from slope_env.model.mechanism_drive import MechanismDrive

    if mechanism_drive is None or isinstance(mechanism_drive, MechanismDrive):
        return mechanism_drive
    if not isinstance(mechanism_drive, Mapping):
        raise ValueError(f"mechanism_drive={mechanism_drive!r}: expected None, a "
                         "MechanismDrive or a mapping of its fields")
    fields = set(MechanismDrive.__dataclass_fields__)
    unknown = sorted(set(mechanism_drive) - fields)
    if unknown:
        raise ValueError(f"mechanism_drive: unknown field(s) {unknown}; the fields are "
                         f"{sorted(fields)}")
    return MechanismDrive(**dict(mechanism_drive))


def detent_position(x, low: float, high: float, pitch: float):
    """The detent nearest ``x`` (arrays or floats): low + k pitch, k = round((x − low) /
    pitch) (half to even), at most ``high``. The hindsight search's detent lattice is
    computed by the same expression, so its nodes are the positions bit for bit."""
    k = np.round((np.asarray(x, dtype=np.float64) - low) / pitch)
    return np.minimum(low + k * pitch, high)


def _detents(mechanism_detents: Any, rates: tuple[float, float], ranges: tuple, can_leave: bool
             ) -> tuple[float, float] | None:
    """The detent pitch on each axis, checked: each rate and each range a whole number of
    pitches, and a mechanism that cannot leave the safety box (a snap onto its limits would
    put it between detents)."""
    if mechanism_detents is None:
        return None
    try:
        pitch = tuple(float(v) for v in mechanism_detents)
    except (TypeError, ValueError) as err:
        raise ValueError(f"mechanism_detents={mechanism_detents!r}: expected a (Δe, ΔH) pair "
                         "of floats") from err
    if len(pitch) != 2:
        raise ValueError(f"mechanism_detents={mechanism_detents!r}: expected a (Δe, ΔH) pair "
                         "of floats")
    for name, p, rate, (lo, hi) in zip(("e", "H"), pitch, rates, ranges, strict=True):
        if not (math.isfinite(p) and p > 0.0):
            raise ValueError(f"mechanism_detents={mechanism_detents!r}: the {name} pitch must "
                             "be a finite number > 0")
        for what, span in (("rate", rate), ("range", hi - lo)):
            w = span / p
            if abs(w - round(w)) > 1e-9 * max(1.0, w) or round(w) < 1:
                raise ValueError(f"mechanism_detents={mechanism_detents!r}: the {name} {what} "
                                 f"{span!r} is not a whole number of pitches ({w!r})")
    if can_leave:
        raise ValueError("mechanism_detents needs a mechanism that cannot leave the safety "
                         "box (a front-load task, or a range inside the box)")
    return pitch[0], pitch[1]


def _sensors(preview_distances: Any, preview_noise: Any, slip_sensor: Any,
             wheel_speed_noise: Any, ground_speed_noise: Any, slip_noise: float
             ) -> tuple[tuple[float, ...], float, str, float, float]:
    """The terrain preview's distances and noise, and the slip sensor with its noises."""
    if isinstance(preview_distances, str | bytes) or not hasattr(preview_distances, "__iter__"):
        raise ValueError(f"preview_distances={preview_distances!r}: expected a sequence of "
                         "distances ahead [cm]")
    distances = tuple(_number("preview_distances", d) for d in preview_distances)
    if any(d <= 0 for d in distances) or len(distances) > MAX_PREVIEWS:
        raise ValueError(f"preview_distances={preview_distances!r}: needs at most "
                         f"{MAX_PREVIEWS} distances > 0 [cm]")
    noises = {}
    for name, value in (("preview_noise", preview_noise),
                        ("wheel_speed_noise", wheel_speed_noise),
                        ("ground_speed_noise", ground_speed_noise)):
        noises[name] = _number(name, value)
        if noises[name] < 0:
            raise ValueError(f"{name}={value!r}: needs a finite value >= 0")
    if slip_sensor not in SLIP_SENSORS:
        raise ValueError(f"slip_sensor={slip_sensor!r}: must be one of {SLIP_SENSORS}")
    if slip_sensor == "speeds" and slip_noise:
        raise ValueError("slip_noise is the slip meter's: with slip_sensor='speeds' there is "
                         "none (use wheel_speed_noise, ground_speed_noise)")
    if slip_sensor == "meter" and (noises["wheel_speed_noise"] or noises["ground_speed_noise"]):
        raise ValueError("wheel_speed_noise / ground_speed_noise need slip_sensor='speeds'")
    if noises["preview_noise"] and not distances:
        raise ValueError("preview_noise needs preview_distances")
    return (distances, noises["preview_noise"], slip_sensor, noises["wheel_speed_noise"],
            noises["ground_speed_noise"])


def _check_knot_spacing(terrain_knot_spacing: Any) -> float:
    spacing = _number("terrain_knot_spacing", terrain_knot_spacing)
    if spacing <= 0:
        raise ValueError(f"terrain_knot_spacing={terrain_knot_spacing!r}: needs > 0 (cm)")
    return spacing


# ---- the tables and the spaces -------------------------------------------------------------
def _draw_pool(model: Any, grid: TableGrid, directory: Path | None, flat_of: TaskFlat,
               pool_size: int, pool_seed: int, spread: dict[str, float]) -> SoilPool:
    soils = draw_soil_pool(model.front_soil, model.rear_soil, pool_size, pool_seed, spread)
    return SoilPool(soils, _ModelFactory(model), grid, directory, flat_of=flat_of,
                    same_as=None if flat_of.own_optimum else SAME_AS)


def _soil_pool(model: Any, grid: TableGrid, directory: Path | None, flat_of: TaskFlat,
               pool_size: int, pool_seed: int, soil_spread: Mapping[str, float] | None
               ) -> SoilPool:
    """The randomised soil's pool (one per process and key; tables built on first use)."""
    spread = SOIL_SPREAD if soil_spread is None else dict(soil_spread)
    key = (model_identity(model), pool_size, pool_seed, tuple(sorted(spread.items())),
           tuple(map(tuple, grid.spec().values())), flat_of.own_optimum, flat_of.penalty_n,
           flat_of.hinge)
    return get_pool(key, functools.partial(_draw_pool, model, grid, directory, flat_of,
                                           pool_size, pool_seed, spread))


def _one_table(model: Any, grid: TableGrid, directory: Path | None, flat_of: TaskFlat
               ) -> tuple[ResponseTable, Interpolator, np.ndarray]:
    """The table of one soil, its interpolator with the task's optimum and those optimum
    channels at the (slope, slip) nodes."""
    table = get_table(model, grid, directory)
    task_values = flat_of.values(table, model)
    flat = flat_of(table, model)
    interpolator = table.interpolator if flat is table.flat else Interpolator(grid, flat)
    return table, interpolator, task_values


def _observation_space(slope_range, e_range, h_range, slip_sensor: str, n_previews: int,
                       wheel_speed: float) -> spaces.Box:
    """Clinometer [rad], slip meter [-] (or wheel speed [cm/s]), e [-], H [cm], then the
    ground speed [cm/s] with ``slip_sensor="speeds"``, then the terrain previews [rad]
    (see the env docstring)."""
    margin = CLINOMETER_MARGIN
    s_lo, s_hi = slope_range[0] - margin, slope_range[1] + margin
    speed_hi = 2.0 * wheel_speed
    low = [s_lo, 0.0, e_range[0], h_range[0]]
    high = [s_hi, 1.0 if slip_sensor == "meter" else speed_hi, e_range[1], h_range[1]]
    if slip_sensor == "speeds":
        low.append(0.0)
        high.append(speed_hi)
    low += [s_lo] * n_previews
    high += [s_hi] * n_previews
    return spaces.Box(np.array(low, dtype=np.float32), np.array(high, dtype=np.float32),
                      dtype=np.float32)


def make_setup(*, exact: bool = False, clinometer_noise: float = 0.002,
               slip_noise: float = 0.0,
               slope_range: tuple[float, float] = (0.0, math.pi / 18.0),
               slip_range: tuple[float, float] = (0.05, 0.40), slip_mode: str = "ou",
               eccentricity_range: tuple[float, float] | None = None,
               hook_height_range: tuple[float, float] | None = None,
               eccentricity_rate: float = 1.0 / 60.0, hook_height_rate: float = 3.5,
               safety_penalty: float = 0.0, terminate_on_safety_violation: bool = False,
               infeasible_reward: float = -1.0, initial_mechanism: str = "zero",
               terrain_knot_spacing: float = 250.0,
               random_soil: bool = False, soil_pool_size: int = 8, soil_pool_seed: int = 0,
               soil_spread: Mapping[str, float] | None = None, model: Any = None,
               table_spacing: Mapping[str, float] | None = None,
               cache_dir: str | Path | None = None,
               front_load_fraction: float | None = None,
               cost_limit: float | None = None,
               front_load_tolerance: float | None = None,
               safety_penalty_slope: tuple[float, float] | None = None,
               terminate_on_infeasible: bool = True,
               front_load_penalty_slope: float | None = None,
               mechanism_drive: Any = None, mechanism_detents: Any = None,
               preview_distances: Any = (), preview_noise: float = 0.0,
               slip_sensor: str = "meter", wheel_speed_noise: float = 0.0,
               ground_speed_noise: float = 0.0, action_mode: str = "rate") -> Setup:
    """Validate the constructor keywords and load (or build) the response table(s)."""
    exact = _flag("exact", exact)
    terminate = _flag("terminate_on_safety_violation", terminate_on_safety_violation)
    stop_infeasible = _flag("terminate_on_infeasible", terminate_on_infeasible)
    random_soil = _flag("random_soil", random_soil)
    pool_size = _integer("soil_pool_size", soil_pool_size, 1)
    pool_seed = _integer("soil_pool_seed", soil_pool_seed, 0)
    spacing_override = check_spacing(table_spacing)
    cache_max_bytes()  # $SLOPE_ENV_CACHE_MAX_MB is checked before any table is built
    model = _default_model() if model is None else model
    values = _check_numbers(clinometer_noise=clinometer_noise, slip_noise=slip_noise,
                            safety_penalty=safety_penalty,
                            eccentricity_rate=eccentricity_rate,
                            hook_height_rate=hook_height_rate,
                            infeasible_reward=infeasible_reward)
    slope_range, slip_range = _check_processes(slip_mode, initial_mechanism, slope_range,
                                               slip_range)
    e_range, h_range, safety_e, safety_h = _mechanism_box(model.vehicle, eccentricity_range,
                                                          hook_height_range)
    f_load, limit, tolerance = _front_load_task(front_load_fraction, cost_limit, random_soil,
                                                terminate, front_load_tolerance)
    spacing = _check_knot_spacing(terrain_knot_spacing)
    fl_hinge = _front_load_hinge(front_load_penalty_slope, f_load)
    drive = _drive(mechanism_drive)
    if not (isinstance(action_mode, str) and action_mode in ACTION_MODES):
        raise ValueError(f"action_mode={action_mode!r}: expected one of {ACTION_MODES}")
    previews, p_noise, sensor, w_noise, g_noise = _sensors(
        preview_distances, preview_noise, slip_sensor, wheel_speed_noise, ground_speed_noise,
        values["slip_noise"])

    grid = TableGrid.covering(slope_range, slip_range, e_range, h_range, safety_e, safety_h,
                              spacing=spacing_override)
    directory = Path(cache_dir) if cache_dir is not None else None
    # The info's optimum is the task's own: beyond the safety box when the mechanism can
    # leave it without ending the episode (then T_D there is worth T_D - penalty).
    can_leave = can_leave_box(f_load, e_range, h_range, safety_e, safety_h)
    hinge = _hinge(safety_penalty_slope, values["safety_penalty"], can_leave)
    detents = _detents(mechanism_detents, (values["eccentricity_rate"],
                                           values["hook_height_rate"]), (e_range, h_range),
                       can_leave)
    own_optimum = can_leave and not terminate
    penalty_n = values["safety_penalty"] * float(model.vehicle.weight)
    flat_of = TaskFlat(own_optimum, (e_range, h_range), penalty_n, directory, f_load,
                       hinge, (safety_e, safety_h))
    table, pool, task_values = None, None, None
    if random_soil:
        pool = _soil_pool(model, grid, directory, flat_of, pool_size, pool_seed, soil_spread)
        interpolator = pool.interpolator
    else:
        table, interpolator, task_values = _one_table(model, grid, directory, flat_of)
    return Setup(
        model=model, exact=exact, slope_range=slope_range, slip_range=slip_range,
        slip_mode=slip_mode, eccentricity_range=e_range, hook_height_range=h_range,
        safety_eccentricity_range=safety_e, safety_hook_height_range=safety_h,
        terminate_on_safety_violation=terminate, initial_mechanism=initial_mechanism,
        terrain_knot_spacing=spacing, grid=grid, table=table, pool=pool,
        interpolator=interpolator,
        observation_space=_observation_space(slope_range, e_range, h_range, sensor,
                                             len(previews),
                                             float(model.vehicle.rear_peripheral_speed)),
        action_space=spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32),
        front_load_fraction=f_load, cost_limit=limit, front_load_tolerance=tolerance,
        safety_penalty_slope=hinge, terminate_on_infeasible=stop_infeasible,
        task_optimum_values=None if task_values is None else task_values[..., :3].copy(),
        front_load_penalty_slope=fl_hinge, mechanism_drive=drive, mechanism_detents=detents,
        action_mode=action_mode,
        preview_distances=previews, preview_noise=p_noise, slip_sensor=sensor,
        wheel_speed_noise=w_noise, ground_speed_noise=g_noise,
        **values,
    )
