"""Environment construction for training and evaluation, and the seed ranges that keep them apart.

Seeds
-----
=========================  ==============================  =================================
use                        seeds                           where
=========================  ==============================  =================================
training envs              ``seed + i``, ``i < n_envs``    ``train.py --seed`` (< 100 000)
held-out eval in training  ``500 000 + k``                 :data:`HELDOUT_SEED_BASE`
benchmark suite            ``1 000 000 + k``               :data:`SUITE_SEED_BASE`
=========================  ==============================  =================================

Every episode of a seeded env is drawn from the env's ``np_random`` stream started by that
seed, so training (seeds below :data:`MAX_TRAINING_SEED`) never replays a suite episode.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import gymnasium as gym
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.vec_env import DummyVecEnv, VecEnv, VecMonitor, VecNormalize

from slope_env.envs.registration import ENV_IDS, EXPERIMENTS

HELDOUT_SEED_BASE = 500_000
SUITE_SEED_BASE = 1_000_000
MAX_TRAINING_SEED = 100_000

DEFAULT_ENV_ID = "SlopeTraction-v0"

#: Keywords of the *training* copies of each env id (``train.py`` without ``--env-kwargs``).
#: The same task - dynamics, reward, spaces - visited more evenly than the benchmark's
#: 200-step traverses visit it: 20-step episodes from a random (e, H) in the safety box
#: (so the policy sees H = 35 cm where T_D < 0 and H = 0 where T_D > 0, not only where
#: it put the mechanism itself), and piecewise-constant slip with log-uniform levels over a
#: range a little wider than the benchmark's [0.05, 0.40] (where T_D changes sign at low
#: slip, it changes by ~60 N per 0.01 of slip). Why, measured: docs/agents.md. Held-out
#: evaluation and the benchmark suite always run the env as registered.
_TRAINING_DISTRIBUTION = {"initial_mechanism": "random", "max_episode_steps": 20,
                          "slip_mode": "log_steps", "slip_range": [0.035, 0.55]}
TRAINING_ENV_KWARGS: dict[str, dict[str, Any]] = {
    env_id: dict(_TRAINING_DISTRIBUTION) for env_id in ENV_IDS
}
# The sequential experiments (what is done now pays later): a learner trains on the
# task's own 200-step episodes.
TRAINING_ENV_KWARGS.update({env_id: {} for env_id in EXPERIMENTS.values()})
TRAINING_ENV_KWARGS.update({env_id: {} for env_id in ENV_IDS
                           if env_id.startswith("SlopeTractionAnticipation")})
# Generalisation: the random-soil task's training distribution on its training soils (pool
# seed 0, SlopeTractionRandomSoil-v0's); the id as registered draws the held-out pool.
TRAINING_ENV_KWARGS[EXPERIMENTS["generalisation"]] = dict(_TRAINING_DISTRIBUTION,
                                                          soil_pool_seed=0)


def training_env_kwargs(env_id: str) -> dict[str, Any]:
    """The default training keywords of ``env_id`` (a copy; ``{}`` for other envs)."""
    return {k: (list(v) if isinstance(v, list) else v)
            for k, v in TRAINING_ENV_KWARGS.get(env_id, {}).items()}


def parse_env_kwargs(items: list[str] | None, flag: str = "--env-kwargs") -> dict[str, Any]:
    """``["slip_mode=steps", "clinometer_noise=0"]`` -> dict; values are parsed as YAML.

    Raises ``ValueError`` (one line, naming ``flag`` and the item) for an item that is not
    KEY=VALUE, a value that is not YAML, or a key given twice.
    """
    from agents.config.strict_yaml import YamlError, load_yaml

    out: dict[str, Any] = {}
    for item in items or []:
        key, sep, value = item.partition("=")
        if not sep or not key:
            raise ValueError(f"{flag} {item}: expected KEY=VALUE")
        if key in out:
            raise ValueError(f"{flag} {item}: {key} is given twice")
        try:
            out[key] = load_yaml(value, f"the value of {key}")
        except YamlError as exc:
            raise ValueError(f"{flag} {item}: {exc}") from exc
    return out


#: Keywords a text source (a flag, config.yml) cannot set: objects, or the vector env's own.
NOT_FROM_TEXT = {"model": "takes a TractionModel object, not text",
                 "num_envs": "is set by the number of envs (--n-envs)",
                 "seed": "is set by --seed", "info_keys": "is set by the algorithm",
                 "vectorization_mode": "is the vector env's own",
                 "autoreset_mode": "is the vector env's own"}


def check_env_id(env_id: Any, flag: str = "--env") -> str:
    """A registered Gymnasium id, not a ``module:Env`` form (which would import the module);
    raises ``ValueError`` naming ``flag``."""
    register_envs()
    if not isinstance(env_id, str) or not env_id:
        raise ValueError(f"{flag} {env_id!r}: expected a registered env id")
    if ":" in env_id:
        raise ValueError(f"{flag} {env_id}: a 'module:Env' id would import the module "
                         f"{env_id.partition(':')[0]!r}; pass the registered id (slope_env's "
                         "are registered already: " + ", ".join(sorted(ENV_IDS)) + ")")
    if env_id not in gym.registry:
        raise ValueError(f"{flag} {env_id}: no such env id; slope_env registers "
                         + ", ".join(sorted(ENV_IDS)))
    return env_id


def check_env_kwargs(env_id: str, env_kwargs: dict[str, Any] | None,
                     flag: str = "--env-kwargs") -> None:
    """Make ``env_id`` with ``env_kwargs`` once (then close it): a keyword the env does not
    take, or a value it refuses, is a one-line ``ValueError`` naming ``flag``."""
    for key in env_kwargs or {}:
        if key in NOT_FROM_TEXT:
            raise ValueError(f"{flag}: {key} {NOT_FROM_TEXT[key]}; it cannot be an env keyword "
                             "here")
    try:
        make_env(env_id, env_kwargs).close()
    except Exception as exc:  # gymnasium and the envs raise TypeError, ValueError, their own
        given = " ".join(f"{k}={v!r}" for k, v in (env_kwargs or {}).items())
        raise ValueError(f"{flag} {given}: {env_id} refuses it: {one_line(exc)}") from exc


def one_line(exc: BaseException) -> str:
    """An exception as one line: its type when the message does not say it, the message's
    lines joined."""
    text = " ".join(str(exc).split())
    if isinstance(exc, (TypeError, ValueError)) and text:
        return text
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


def register_envs() -> None:
    """Import ``slope_env`` so its ids are registered (a no-op for other packages' envs)."""
    try:
        import slope_env  # noqa: F401
    except ImportError:  # pragma: no cover - the package is part of this repo
        pass


def check_training_seed(seed: int, n_envs: int) -> None:
    """Refuse training seeds that would overlap the held-out or benchmark seeds."""
    if not 0 <= seed or seed + n_envs > MAX_TRAINING_SEED:
        raise ValueError(
            f"training seed {seed} (with {n_envs} envs) must lie in [0, {MAX_TRAINING_SEED}) so "
            f"that it never overlaps the held-out ({HELDOUT_SEED_BASE}+) or benchmark "
            f"({SUITE_SEED_BASE}+) seeds"
        )


def is_slope_env(env_id: str) -> bool:
    """Whether ``env_id`` is one of ``slope_env``'s (they have a native vector env)."""
    register_envs()
    spec = gym.spec(env_id)
    return str(spec.entry_point).startswith("slope_env") and spec.vector_entry_point is not None


def make_env(env_id: str, env_kwargs: dict[str, Any] | None = None) -> gym.Env:
    """``gymnasium.make(env_id, **env_kwargs)`` after registering ``slope_env``."""
    register_envs()
    return gym.make(env_id, **(env_kwargs or {}))


def make_training_env(
    env_id: str,
    n_envs: int,
    seed: int,
    env_kwargs: dict[str, Any] | None = None,
    normalize: bool = False,
    normalize_kwargs: dict[str, Any] | None = None,
    info_keys: Sequence[str] = (),
    wrap: Callable[[VecEnv], VecEnv] | None = None,
) -> VecEnv:
    """The SB3 VecEnv PPO trains on: ``n_envs`` monitored copies, optionally VecNormalize'd.

    For a SlopeTraction id: the env package's native batched-numpy vector env through its
    SB3 adapter (``slope_env.envs.sb3``), with ``VecMonitor``. Any other id: SB3's
    ``DummyVecEnv`` of ``gymnasium.make`` envs. Both seed copy ``i`` with ``seed + i``.
    ``info_keys``: the per-copy ``info`` entries a SlopeTraction adapter builds (none by
    default: PPO needs none; PPO-Lagrangian needs ``["cost"]``). ``wrap`` is applied
    before ``VecNormalize`` (e.g. ``agents.training.lagrangian.LagrangianRewardWrapper``,
    which must see the raw reward and cost).
    """
    register_envs()
    venv: VecEnv
    if is_slope_env(env_id):
        from slope_env.envs.sb3 import make_sb3_vec_env

        # info_keys=(): PPO needs no per-copy info dicts (building them costs ms per step);
        # torch_threads=None: train.py (--threads) and the sweep set torch's threads
        venv = VecMonitor(make_sb3_vec_env(env_id, num_envs=n_envs, seed=seed,
                                           info_keys=list(info_keys), torch_threads=None,
                                           **(env_kwargs or {})))
    else:
        venv = make_vec_env(env_id, n_envs=n_envs, seed=seed, env_kwargs=env_kwargs or {},
                            vec_env_cls=DummyVecEnv)
    if wrap is not None:
        venv = wrap(venv)
    if normalize:
        venv = VecNormalize(venv, **(normalize_kwargs or {}))
    return venv


def slip_ratio_range(env: gym.Env) -> tuple[float, float]:
    """The env's operating slip range (its ``slip_range`` setting, else the default)."""
    base = env.unwrapped
    for holder in (base, getattr(base, "setup", None)):
        for name in ("slip_ratio_range", "slip_range"):
            if holder is not None and hasattr(holder, name):
                lo, hi = getattr(holder, name)
                return float(lo), float(hi)
    return 0.05, 0.40


def slope_range(env: gym.Env) -> tuple[float, float]:
    """The env's terrain slope range [rad] (the policy-map grid and the acceptance range).

    Raises ``TypeError`` for an env that does not declare one (not a SlopeTraction env).
    """
    base = env.unwrapped
    for holder in (base, getattr(base, "setup", None)):
        if holder is not None and hasattr(holder, "slope_range"):
            lo, hi = holder.slope_range
            return float(lo), float(hi)
    raise TypeError(f"{type(base).__name__} declares no slope_range (not a SlopeTraction env)")


def vehicle_weight(env: gym.Env) -> float:
    """Vehicle weight W in N (the reward is T_D / W), as the env's model declares it.

    Raises ``TypeError`` for an env that declares none (no silent fallback to the paper's
    5880 N: a different vehicle would be scored against the wrong weight).
    """
    base = env.unwrapped
    for holder in (base, getattr(base, "setup", None)):
        for name in ("vehicle_weight", "weight"):
            if holder is not None and hasattr(holder, name):
                return float(getattr(holder, name))
    vehicle = getattr(getattr(base, "model", None), "vehicle", None)
    if vehicle is not None and hasattr(vehicle, "weight"):
        return float(vehicle.weight)
    raise TypeError(f"{type(base).__name__} declares no vehicle weight (not a SlopeTraction env)")
