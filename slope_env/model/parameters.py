"""Parameter objects of the traction model: soil, vehicle and modelling options.

Unit system (the paper's own, used everywhere inside :mod:`slope_env.model`):

=================  ==========================================
quantity           unit
=================  ==========================================
length             cm
force              N
stress, pressure   N/cm² (1 N/cm² = 10 kPa)
torque             N·cm
angle              rad
speed              cm/s
=================  ==========================================

Conversions (kN, kPa, m) are done only at the edges: reports, figures, renderings.

The presets are Table 1 (terrain-wheel system constants, measured separately for the
front and the rear wheel) and Table 2 (vehicle dimensions) of Muro & Shigematsu.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import numbers
from dataclasses import dataclass, field

import numpy as np

__all__ = [
    "SoilParams",
    "VehicleParams",
    "ModelOptions",
    "PAPER_FRONT_SOIL",
    "PAPER_REAR_SOIL",
    "PAPER_VEHICLE",
    "CALIBRATED",
    "LITERAL",
    "parameters_key",
]


def _require(cond: bool, name: str, value: object, what: str) -> None:
    if not cond:
        raise ValueError(f"{name}={value!r}: {what}")


def _finite(obj: object) -> None:
    """Every numeric field (and every entry of a tuple field) a finite real number,
    stored as a Python float; a ValueError naming the field otherwise.

    Numbers of any type count: ``np.float32('inf')`` is not a ``float`` and would slip
    past an ``isinstance(v, float)`` test, so the check converts with ``float()`` first.
    """
    for f in dataclasses.fields(obj):
        v = getattr(obj, f.name)
        if f.type in ("str", "int"):  # ModelOptions' choices and node count, checked there
            continue
        entries = v if isinstance(v, tuple) else (v,)
        values = []
        for x in entries:
            if isinstance(x, bool | np.bool_) or not isinstance(x, numbers.Real | np.ndarray):
                raise ValueError(f"{type(obj).__name__}.{f.name}={v!r}: must be a real number")
            try:
                x = float(x)
            except (TypeError, ValueError):
                raise ValueError(f"{type(obj).__name__}.{f.name}={v!r}: must be a real number"
                                 ) from None
            if not math.isfinite(x):
                raise ValueError(f"{type(obj).__name__}.{f.name}={v!r}: must be finite")
            values.append(x)
        object.__setattr__(obj, f.name, tuple(values) if isinstance(v, tuple) else values[0])


@dataclass(frozen=True)
class SoilParams:
    """Terrain-wheel system constants of one wheel (Table 1).

    Attributes
    ----------
    k_c : float
        Cohesive modulus of the loading (plate sinkage) law, N/cm^(n+1).
    k_phi : float
        Frictional modulus of the loading law, N/cm^(n+2).
    n : float
        Sinkage exponent of the loading law, in (0, 2).
    k_cr, k_phir, n_r : float
        Moduli (N/cm^(n_r+1), N/cm^(n_r+2)) and exponent (in (0, 2)) of the unloading
        (elastic rebound) law.
    lam, kappa : float
        λ and κ of the speed factor ξ = (1 + λ V_p^κ) / (1 + λ V_0^κ) (V in cm/s).
    k_0, n_0 : float
        Shear unloading modulus (N/cm^(n_0+2)) and exponent of eq (13); the paper
        gives them for the front (towed) wheel only. ``k_0 = 0`` means "not given".
    V_0 : float
        Penetration speed of the plate tests, cm/s.
    m_c : float
        Cohesive term of the shear law, N/cm² (the paper: 0 kPa).
    m_f : float
        Friction coefficient of the shear law, eq (9).
    a : float
        Shear deformation modulus, 1/cm, eq (9).
    c_0, c_1, c_2 : float
        Muro's slip-sinkage law s_s = c_0 p^c_1 j^c_2 (see ``ModelOptions``).
    """

    k_c: float
    k_phi: float
    n: float
    k_cr: float
    k_phir: float
    n_r: float
    lam: float
    kappa: float
    V_0: float
    m_c: float
    m_f: float
    a: float
    c_0: float
    c_1: float
    c_2: float
    k_0: float = 0.0
    n_0: float = 1.0

    def __post_init__(self) -> None:
        _finite(self)
        for name in ("k_c", "k_phi", "k_cr", "k_phir", "lam", "k_0", "m_c", "c_0"):
            _require(getattr(self, name) >= 0, name, getattr(self, name), "must be >= 0")
        _require(self.k_c + self.k_phi > 0, "k_phi", self.k_phi, "k_c + k_phi must be > 0")
        _require(self.k_cr + self.k_phir > 0, "k_phir", self.k_phir,
                 "k_cr + k_phir must be > 0")
        for name in ("n", "n_r"):
            v = getattr(self, name)
            _require(0 < v < 2, name, v, "sinkage exponent must lie in (0, 2)")
        _require(self.n_0 > 0, "n_0", self.n_0, "must be > 0")
        _require(self.kappa > 0, "kappa", self.kappa, "must be > 0")
        _require(self.V_0 > 0, "V_0", self.V_0, "must be > 0 (cm/s)")
        _require(self.m_f > 0, "m_f", self.m_f, "must be > 0")
        _require(self.a > 0, "a", self.a, "must be > 0 (1/cm)")
        _require(self.c_1 >= 0, "c_1", self.c_1, "must be >= 0")
        _require(self.c_2 > 0, "c_2", self.c_2, "must be > 0")


@dataclass(frozen=True)
class VehicleParams:
    """Dimensions of the two-axle, rear-wheel-drive vehicle (Table 2, Fig. 1).

    Attributes
    ----------
    weight : float
        W, N.
    front_radius, rear_radius : float
        R_f, R_r, cm.
    front_width, rear_width : float
        B_f, B_r, cm (each axle has two wheels).
    cg_height : float
        h_g, height of the centre of gravity G above the axle line O_f O_r, cm.
    hitch_distance : float
        L, distance from the vehicle's central axis (mid-wheelbase) back to the point F
        where the effective tractive effort T_D acts, cm.
    wheelbase : float
        D, cm.
    rear_peripheral_speed : float
        R_r ω_r, cm/s.
    eccentricity_range, hook_height_range : tuple
        The mechanism's travel of e (-) and H (cm) (Table 2).
    safety_eccentricity_range, safety_hook_height_range : tuple
        The paper's safety box: |e| <= 1/6 (resultant within the middle third, §3) and
        0 <= H <= 35 cm (clearance and hook position, §4).
    """

    weight: float = 5880.0
    front_radius: float = 15.0
    rear_radius: float = 15.0
    front_width: float = 10.0
    rear_width: float = 10.0
    cg_height: float = 20.0
    hitch_distance: float = 50.0
    wheelbase: float = 50.0
    rear_peripheral_speed: float = 7.07
    eccentricity_range: tuple[float, float] = (-0.30, 0.30)
    hook_height_range: tuple[float, float] = (0.0, 60.0)
    safety_eccentricity_range: tuple[float, float] = (-1.0 / 6.0, 1.0 / 6.0)
    safety_hook_height_range: tuple[float, float] = (0.0, 35.0)

    def __post_init__(self) -> None:
        _finite(self)
        for name in ("weight", "front_radius", "rear_radius", "front_width", "rear_width",
                     "wheelbase", "rear_peripheral_speed"):
            _require(getattr(self, name) > 0, name, getattr(self, name), "must be > 0")
        _require(self.cg_height >= 0, "cg_height", self.cg_height, "must be >= 0")
        _require(self.hitch_distance >= 0, "hitch_distance", self.hitch_distance,
                 "must be >= 0")
        for name in ("eccentricity_range", "safety_eccentricity_range"):
            lo, hi = getattr(self, name)
            _require(-0.5 < lo <= hi < 0.5, name, (lo, hi),
                     "needs -1/2 < low <= high < 1/2 (|e| >= 1/2 puts G outside the wheelbase)")
        for name in ("hook_height_range", "safety_hook_height_range"):
            lo, hi = getattr(self, name)
            _require(0 <= lo <= hi and math.isfinite(hi), name, (lo, hi),
                     "needs 0 <= low <= high (cm)")


# Table 1, front-wheel column. Moduli in N/cm^(n+1), N/cm^(n+2); m_c = 0 kPa.
PAPER_FRONT_SOIL = SoilParams(
    k_c=85.9, k_phi=9.85, n=0.554, k_cr=180.0, k_phir=49.3, n_r=0.174,
    lam=0.4, kappa=1.6, V_0=0.035, m_c=0.0, m_f=0.434, a=2.66,
    c_0=3.58e-3, c_1=0.773, c_2=1.446, k_0=2.08, n_0=1.04,
)
# Table 1, rear-wheel column (k_0, n_0 not given for the driven wheel).
PAPER_REAR_SOIL = SoilParams(
    k_c=87.3, k_phi=9.89, n=0.551, k_cr=179.0, k_phir=49.6, n_r=0.174,
    lam=0.4, kappa=1.6, V_0=0.035, m_c=0.0, m_f=0.434, a=2.68,
    c_0=3.51e-3, c_1=0.772, c_2=1.443,
)
PAPER_VEHICLE = VehicleParams()


@dataclass(frozen=True)
class ModelOptions:
    """The modelling choices the paper leaves open (``docs/model.md``, "Choices").

    Attributes
    ----------
    penetration_speed : {"plate", "fraction", "entry"}
        V_p in the speed factor ξ of eqs (17), (18) and of the loading law.
        ``"plate"``: V_p = V_0, so ξ = 1 (the plate tests' own speed; literal).
        ``"fraction"``: V_p = ``penetration_speed_factor`` · V, V the vehicle speed.
        ``"entry"``: V_p = ``penetration_speed_factor`` · R ω sin θ_f, the rim's speed
        normal to the surface at the entry point.
    penetration_speed_factor : float
        Multiplier of the chosen V_p (continuous calibration knob, >= 0).
    rebound : {"unloading", "none"}
        Normal stress behind the bottom point: elastic rebound with the unloading law
        σ = σ_m − (k_cr/B + k_φr)(s − z)^n_r (default), or no rear contact (θ_r = 0).
    slip_sinkage : {"rut", "none"}
        ``"rut"``: the slip sinkage s_s = c_0 p^c_1 j^c_2 deepens the rut behind the
        wheel: it adds to the sinkage used by eqs (17)/(18) and by θ_t, while the
        stresses act on the static contact. ``"none"``: s = static sinkage.
    slip_sinkage_pressure : {"mean", "peak"}
        p in the slip-sinkage law: the mean contact pressure (wheel load over B times
        the projected contact length) or the peak normal stress σ_m.
    slip_sinkage_pressure_scale : float
        The unit p is expressed in inside the dimensional slip-sinkage law, as the number
        of those units per N/cm²: 10 reads p in kPa (the literal default), 1 in N/cm².
        The paper does not say; values between the two readings are allowed (a
        continuous calibration knob, bounded to [1, 10] by the calibration).
    quadrature_nodes : int
        Gauss–Legendre nodes per integration segment.
    """

    penetration_speed: str = "plate"
    penetration_speed_factor: float = 1.0
    rebound: str = "unloading"
    slip_sinkage: str = "rut"
    slip_sinkage_pressure: str = "mean"
    slip_sinkage_pressure_scale: float = 10.0
    quadrature_nodes: int = 12
    name: str = field(default="custom", compare=False)

    def __post_init__(self) -> None:
        _finite(self)
        choices = {
            "penetration_speed": ("plate", "fraction", "entry"),
            "rebound": ("unloading", "none"),
            "slip_sinkage": ("rut", "none"),
            "slip_sinkage_pressure": ("mean", "peak"),
        }
        for name, allowed in choices.items():
            v = getattr(self, name)
            _require(v in allowed, name, v, f"must be one of {allowed}")
        v = self.penetration_speed_factor
        _require(math.isfinite(v) and v >= 0, "penetration_speed_factor", v,
                 "must be finite and >= 0")
        v = self.slip_sinkage_pressure_scale
        _require(math.isfinite(v) and v > 0, "slip_sinkage_pressure_scale", v,
                 "must be finite and > 0 (units per N/cm²)")
        _require(isinstance(self.quadrature_nodes, int) and 4 <= self.quadrature_nodes <= 200,
                 "quadrature_nodes", self.quadrature_nodes, "must be an int in [4, 200]")


# The uncalibrated, literal reading: ξ = 1 (the plate tests' speed), slip sinkage as
# Muro's law states it with the mean contact pressure in kPa.
LITERAL = ModelOptions(name="literal")

# Calibrated default: V_p = α R ω sin θ_f (the rim's normal speed at entry, scaled) and
# the peak normal stress in the slip-sinkage law in units of (1/q) N/cm², with (α, q)
# fitted to P3–P6 by ``python -m slope_env.model.calibration`` (Nelder–Mead over both
# discrete pressure choices; its output is docs/reproduction/calibration.log).
CALIBRATED = ModelOptions(
    penetration_speed="entry",
    penetration_speed_factor=1.897,
    slip_sinkage_pressure="peak",
    slip_sinkage_pressure_scale=1.107,
    name="calibrated",
)


def parameters_key(*objs: object) -> str:
    """A stable hex digest of parameter and option objects (for caches)."""
    payload = [
        {"type": type(o).__name__, **{k: v for k, v in dataclasses.asdict(o).items()
                                      if k != "name"}}
        for o in objs
    ]
    text = json.dumps(payload, sort_keys=True, default=repr)
    return hashlib.sha256(text.encode()).hexdigest()[:16]
