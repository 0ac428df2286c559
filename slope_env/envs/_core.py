"""Configuration and episode processes shared by the single and the vector environment.

The single env (:mod:`.slope_traction`) steps with scalar Python arithmetic for speed and
the vector env (:mod:`.vector`) with numpy arrays; both take their constants and the
random-draw layout from here, so that a vector env and N single envs with the same
seeds produce the same episodes (tested).

Random draws: every ``reset`` makes exactly one call on the env's generator,
``random(HEADER)``: the initial slip, the soil index, the initial mechanism and a 64-bit
episode key. The terrain's knot values and the per-step noise are pure functions of
(episode key, counter) -- SplitMix64 of a counter, Box-Muller for normals -- so a
vector env computes every copy's noise in a few array operations, without a Python loop
over per-copy generators, and still reproduces single envs exactly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from gymnasium import spaces

from .soil import SOIL_SPREAD, SoilPool, draw_soil_pool, get_pool
from .table import ResponseTable, TableGrid, get_table, model_identity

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

# ---- random-draw layout -------------------------------------------------------------
HEADER = 16
H_SLIP0, H_SOIL, H_E0, H_H0, H_KEY_HI, H_KEY_LO = 0, 1, 2, 3, 4, 5
# Noise streams: counter c = STREAMS * step + stream.
STREAMS = 4
# stream S_PAIR: (clinometer noise, OU slip innovation); S_METER: slip-meter noise (first
# of the pair); S_JUMP, S_LEVEL: the "steps" / "log_steps" slip process's uniforms.
S_PAIR, S_METER, S_JUMP, S_LEVEL = 0, 1, 2, 3

_MASK = 0xFFFFFFFFFFFFFFFF
_GOLDEN, _M1, _M2 = 0x9E3779B97F4A7C15, 0xBF58476D1CE4E5B9, 0x94D049BB133111EB
_TWO_PI = 2.0 * math.pi
_2_32, _2_53 = 2.0 ** -32, 2.0 ** -53


def episode_key(u_hi: float, u_lo: float) -> int:
    """The 64-bit noise key of an episode, from two header uniforms."""
    return (int(u_hi * 4294967296.0) << 32) | int(u_lo * 4294967296.0)


def _hash(key: int, counter: int) -> int:
    """SplitMix64: the ``counter``-th output of the generator seeded with ``key``."""
    z = (key + counter * _GOLDEN) & _MASK
    z = ((z ^ (z >> 30)) * _M1) & _MASK
    z = ((z ^ (z >> 27)) * _M2) & _MASK
    return z ^ (z >> 31)


def normal_pair(key: int, counter: int) -> tuple[float, float]:
    """Two independent standard normals (Box-Muller on the two 32-bit halves)."""
    h = _hash(key, counter)
    r = math.sqrt(-2.0 * math.log(((h >> 32) + 0.5) * _2_32))
    a = _TWO_PI * ((h & 0xFFFFFFFF) * _2_32)
    return r * math.cos(a), r * math.sin(a)


def uniform(key: int, counter: int) -> float:
    """A uniform in [0, 1) (53 bits)."""
    return (_hash(key, counter) >> 11) * _2_53


#: Counters of the terrain knots (disjoint from the per-step counters).
TERRAIN_COUNTER = 1 << 63


def knot(key: int, k: int) -> float:
    """The terrain profile's value in [0, 1] at knot ``k`` (position k * spacing)."""
    return uniform(key, TERRAIN_COUNTER + k)


def smooth_profile(a: float, b: float, f: float) -> float:
    """C1 (smoothstep) interpolation between knot values a (f = 0) and b (f = 1)."""
    return a + (b - a) * (f * f * (3.0 - 2.0 * f))


def episode_keys(u_hi: np.ndarray, u_lo: np.ndarray) -> np.ndarray:
    """:func:`episode_key` for arrays (uint64)."""
    hi = (u_hi * 4294967296.0).astype(np.uint64)
    lo = (u_lo * 4294967296.0).astype(np.uint64)
    return (hi << np.uint64(32)) | lo


def _hash_array(key: np.ndarray, counter: np.ndarray) -> np.ndarray:
    z = key + counter.astype(np.uint64) * np.uint64(_GOLDEN)  # uint64 arithmetic wraps
    z ^= z >> np.uint64(30)
    z *= np.uint64(_M1)
    z ^= z >> np.uint64(27)
    z *= np.uint64(_M2)
    z ^= z >> np.uint64(31)
    return z


def normal_pairs(key: np.ndarray, counter: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`normal_pair` for arrays (the transcendental part in float32, ~8x faster;
    within ~1e-6 of the scalar version)."""
    h = _hash_array(key, counter)
    u1 = (h >> np.uint64(32)).astype(np.float32)
    u1 += 0.5
    u1 *= _2_32
    r = np.log(u1)
    r *= -2.0
    np.sqrt(r, out=r)
    a = (h & np.uint64(0xFFFFFFFF)).astype(np.float32)
    a *= _TWO_PI * _2_32
    return r * np.cos(a), r * np.sin(a)


def uniforms(key: np.ndarray, counter: np.ndarray) -> np.ndarray:
    """:func:`uniform` for arrays."""
    return (_hash_array(key, counter) >> np.uint64(11)).astype(np.float64) * _2_53


def knots(key: np.ndarray, k: np.ndarray) -> np.ndarray:
    """:func:`knot` for arrays."""
    return uniforms(key, np.uint64(TERRAIN_COUNTER) + np.asarray(k).astype(np.uint64))


#: The float keys of ``info`` (see the env docstring), in order.
INFO_KEYS = ("tractive_effort", "e_opt", "H_opt", "T_D_opt", "regret", "front_load",
             "rear_load", "front_sinkage", "rear_sinkage", "front_skid", "cost", "slope",
             "slip_ratio", "eccentricity", "hook_height")

def _pair(name: str, value: Any) -> tuple[float, float]:
    try:
        lo, hi = (float(v) for v in value)
    except (TypeError, ValueError) as err:
        raise ValueError(f"{name}={value!r}: expected a (low, high) pair of floats") from err
    if not (math.isfinite(lo) and math.isfinite(hi) and lo <= hi):
        raise ValueError(f"{name}={value!r}: needs finite low <= high")
    return lo, hi


@dataclass
class Setup:
    """Everything an environment derives from its constructor keywords."""

    model: Any
    weight: float
    wheel_speed: float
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
    observation_space: spaces.Box = field(repr=False)
    action_space: spaces.Box = field(repr=False)
    ou_sigma: float = 0.0

    @property
    def random_soil(self) -> bool:
        return self.pool is not None

    def models_for(self, soil_index: int) -> Any:
        return self.pool.models[soil_index] if self.pool is not None else self.model


def _default_model() -> Any:
    from slope_env.model import TractionModel

    return TractionModel()


def _model_factory(model: Any):
    from slope_env.model import TractionModel

    def make(front, rear):
        return TractionModel(vehicle=model.vehicle, front_soil=front, rear_soil=rear,
                             options=model.options)

    return make


def slip_level(mode: str, slip_range: tuple[float, float], u):
    """A slip level from uniform(s) ``u`` in [0, 1): uniform over ``slip_range``, or for
    ``"log_steps"`` log-uniform (equal time in every octave of slip)."""
    lo, hi = slip_range
    if mode == "log_steps":
        return lo * (hi / lo) ** u
    return lo + (hi - lo) * u


def initial_mechanism(setup: Setup, u_e, u_h):
    """The initial (e, H) from uniforms ``u_e``, ``u_h`` in [0, 1): for ``"random"``
    uniform in the safety box ∩ the mechanism's range, else (0, 0) clipped to the range."""
    s = setup
    if s.initial_mechanism == "random":
        elo = max(s.eccentricity_range[0], s.safety_eccentricity_range[0])
        ehi = min(s.eccentricity_range[1], s.safety_eccentricity_range[1])
        hlo = max(s.hook_height_range[0], s.safety_hook_height_range[0])
        hhi = min(s.hook_height_range[1], s.safety_hook_height_range[1])
        return elo + (ehi - elo) * u_e, hlo + (hhi - hlo) * u_h
    return (min(max(0.0, s.eccentricity_range[0]), s.eccentricity_range[1]),
            min(max(0.0, s.hook_height_range[0]), s.hook_height_range[1]))


#: The setup quantities both envs expose as attributes (rates, ranges, weight).
PUBLIC_ATTRIBUTES = ("eccentricity_rate", "hook_height_rate", "eccentricity_range",
                     "hook_height_range", "safety_eccentricity_range",
                     "safety_hook_height_range", "weight", "slope_range", "slip_range")


def expose(env: Any, setup: Setup) -> None:
    """Copy :data:`PUBLIC_ATTRIBUTES` of ``setup`` onto ``env``."""
    for name in PUBLIC_ATTRIBUTES:
        setattr(env, name, getattr(setup, name))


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
               soil_spread: dict[str, float] | None = None, model: Any = None,
               table_spacing: dict[str, float] | None = None,
               cache_dir: str | Path | None = None) -> Setup:
    """Validate the constructor keywords and load (or build) the response table(s)."""
    model = _default_model() if model is None else model
    vehicle = model.vehicle
    weight = float(vehicle.weight)
    for name, v in (("clinometer_noise", clinometer_noise), ("slip_noise", slip_noise),
                    ("safety_penalty", safety_penalty)):
        if not (math.isfinite(float(v)) and float(v) >= 0):
            raise ValueError(f"{name}={v!r}: needs a finite value >= 0")
    for name, v in (("eccentricity_rate", eccentricity_rate),
                    ("hook_height_rate", hook_height_rate)):
        if not (math.isfinite(float(v)) and float(v) > 0):
            raise ValueError(f"{name}={v!r}: needs a finite value > 0")
    if not math.isfinite(float(infeasible_reward)):
        raise ValueError(f"infeasible_reward={infeasible_reward!r}: must be finite")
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
    spacing = float(terrain_knot_spacing)
    if not (math.isfinite(spacing) and spacing > 0):
        raise ValueError(f"terrain_knot_spacing={terrain_knot_spacing!r}: needs > 0 (cm)")
    grid = TableGrid.covering(slope_range, slip_range, e_range, h_range, safety_e, safety_h,
                              spacing=table_spacing)
    directory = Path(cache_dir) if cache_dir is not None else None
    pool = None
    table = None
    if random_soil:
        spread = SOIL_SPREAD if soil_spread is None else dict(soil_spread)
        key = (model_identity(model), int(soil_pool_size), int(soil_pool_seed),
               tuple(sorted(spread.items())), tuple(map(tuple, grid.spec().values())))
        factory = _model_factory(model)

        def make_pool() -> SoilPool:
            soils = draw_soil_pool(model.front_soil, model.rear_soil, int(soil_pool_size),
                                   int(soil_pool_seed), spread)
            return SoilPool(soils, factory, grid, directory)

        pool = get_pool(key, make_pool)
    else:
        table = get_table(model, grid, directory)
    ou_std = OU_STD_FRACTION * (slip_range[1] - slip_range[0])
    ou_sigma = ou_std * math.sqrt(1.0 - (1.0 - OU_THETA) ** 2)
    margin = CLINOMETER_MARGIN
    low = np.array([slope_range[0] - margin, 0.0, e_range[0], h_range[0]], dtype=np.float32)
    high = np.array([slope_range[1] + margin, 1.0, e_range[1], h_range[1]], dtype=np.float32)
    return Setup(
        model=model, weight=weight, wheel_speed=float(vehicle.rear_peripheral_speed),
        exact=bool(exact), clinometer_noise=float(clinometer_noise),
        slip_noise=float(slip_noise), slope_range=slope_range, slip_range=slip_range,
        slip_mode=slip_mode, eccentricity_range=e_range, hook_height_range=h_range,
        safety_eccentricity_range=safety_e, safety_hook_height_range=safety_h,
        eccentricity_rate=float(eccentricity_rate), hook_height_rate=float(hook_height_rate),
        safety_penalty=float(safety_penalty),
        terminate_on_safety_violation=bool(terminate_on_safety_violation),
        infeasible_reward=float(infeasible_reward), initial_mechanism=initial_mechanism,
        terrain_knot_spacing=spacing, grid=grid, table=table, pool=pool,
        observation_space=spaces.Box(low, high, dtype=np.float32),
        action_space=spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32),
        ou_sigma=ou_sigma,
    )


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
            v = float(options[name])
            lo, hi = bounds[name]
            if not (math.isfinite(v) and lo - 1e-12 <= v <= hi + 1e-12):
                raise ValueError(f"options[{name!r}]={options[name]!r}: must lie in "
                                 f"[{lo:.6g}, {hi:.6g}]")
            out[name] = min(max(v, lo), hi)
    return out


def termination_reason(front_load: float, rear_load: float) -> str:
    """Which axle the model says cannot carry the vehicle."""
    return "front_axle_unloaded" if front_load <= rear_load else "rear_axle_unloaded"
