"""Hyperparameters in RL Baselines3 Zoo's YAML format, parsed without ever evaluating code.

One YAML file per algorithm (``agents/config/zoo/<algo>.yml``), keyed by env id, exactly as
in ``rl-baselines3-zoo/hyperparams`` (so the same file can be dropped into the Zoo
unchanged)::

    SlopeTraction-v0:
      n_envs: 16
      n_timesteps: !!float 2e5
      policy: 'MlpPolicy'
      normalize: "dict(norm_obs=True, norm_reward=False)"
      learning_rate: lin_1e-3
      policy_kwargs: "dict(log_std_init=-1.0, net_arch=dict(pi=[64, 64], vf=[64, 64]))"

Keys understood here:

* ``n_envs``, ``n_timesteps``, ``policy`` - run-level settings, not passed to the algorithm;
* ``normalize`` - ``true``/``false``, a YAML mapping, or a ``dict(...)`` / ``{...}`` string of
  ``VecNormalize`` keywords (its ``gamma`` is set to the algorithm's, as the Zoo does);
* ``policy_kwargs`` and every other ``*_kwargs`` key - a mapping or a ``dict(...)`` string;
* ``learning_rate``, ``clip_range``, ``clip_range_vf`` - a number or ``lin_<x>`` (linear
  decay from x to 0);
* ``noise_type`` (``normal`` / ``ornstein-uhlenbeck``) and ``noise_std`` - the Zoo's action
  noise of off-policy algorithms, built per action space by :func:`algorithm_kwargs`;
* every other key is passed to the algorithm's class as a keyword.

**Strings are parsed, never evaluated** (:mod:`agents.config.expressions`): literals,
``dict(...)`` with keyword arguments, lists, tuples, ``{...}``, unary minus, and the dotted
names of its ``ALLOWED_NAMES`` (activation functions, optimiser classes). Anything else - a
call, an attribute chain such as ``nn.functional.torch.os.system``, a comprehension, an
operator - is a :class:`HyperparamsError` naming the key. Python's ``eval`` with empty
``__builtins__`` is no sandbox: attribute access reaches ``os`` from ``nn``.

Zoo keys that need machinery not implemented here (``env_wrapper``, ``frame_stack``,
``callback``, ``vec_env_wrapper``) raise :class:`HyperparamsError` instead of being
silently ignored.
"""

from __future__ import annotations

import copy
import inspect
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from agents.config.algorithms import DEFAULT_ALGO, algorithm, default_hyperparams_file
from agents.config.expressions import HyperparamsError, parse_mapping
from agents.config.strict_yaml import YamlError, load_yaml

_UNSUPPORTED_KEYS = {"env_wrapper", "frame_stack", "callback", "vec_env_wrapper"}
_SCHEDULE_KEYS = ("learning_rate", "clip_range", "clip_range_vf")


def linear_schedule(initial_value: float) -> Callable[[float], float]:
    """Linear decay from ``initial_value`` (progress_remaining = 1) to 0 (the Zoo's ``lin_``)."""

    def schedule(progress_remaining: float) -> float:
        return progress_remaining * initial_value

    schedule.initial_value = initial_value  # type: ignore[attr-defined]
    return schedule


def _schedule(value: Any, key: str) -> float | Callable[[float], float]:
    if isinstance(value, str):
        if not value.startswith("lin_"):
            raise HyperparamsError(f"{key}: expected a number or 'lin_<x>', got {value!r}")
        try:
            return linear_schedule(float(value[len("lin_") :]))
        except ValueError as exc:
            raise HyperparamsError(f"{key}: cannot parse {value!r}") from exc
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise HyperparamsError(f"{key}: expected a number or 'lin_<x>', got {value!r}")
    return float(value)


def _check_classes(values: dict[str, Any], prefix: str) -> None:
    """A ``*_class`` or ``activation_fn`` value must be a class (a name of
    ``ALLOWED_NAMES``, written without quotes), not a string or a number: SB3 would call it."""
    for key, value in values.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            _check_classes(value, f"{name}.")
        elif (key.endswith("_class") or key == "activation_fn") and not isinstance(value, type):
            raise HyperparamsError(
                f"{name}: {value!r} is not a class; write one of the allowed names without "
                "quotes, e.g. activation_fn=nn.ReLU, optimizer_class=th.optim.Adam "
                "(agents.config.expressions.ALLOWED_NAMES)")


@dataclass
class Hyperparams:
    """The hyperparameters of one env id, split into run settings and algorithm keywords.

    ``raw`` keeps the YAML entry as written (it is what ``config.yml`` records);
    ``algo_kwargs`` holds ready-to-use Python objects (schedules, ``policy_kwargs`` dict).
    """

    env_id: str
    n_envs: int
    n_timesteps: int
    policy: str
    normalize: bool
    normalize_kwargs: dict[str, Any]
    algo_kwargs: dict[str, Any]
    raw: dict[str, Any] = field(default_factory=dict)
    algo: str = DEFAULT_ALGO
    noise_type: str | None = None
    noise_std: float = 0.1
    #: the entry's algorithm-specific keys (:attr:`Algorithm.extra_keys
    #: <agents.config.algorithms.Algorithm.extra_keys>`), as written
    extra: dict[str, Any] = field(default_factory=dict)


_NOISE_TYPES = ("normal", "ornstein-uhlenbeck")


def algorithm_kwargs(hp: Hyperparams, action_space: Any) -> dict[str, Any]:
    """The algorithm's keywords for an env with ``action_space`` (adds the action noise)."""
    kwargs = copy.deepcopy(hp.algo_kwargs)
    if hp.noise_type is not None:
        import numpy as np
        from stable_baselines3.common.noise import (
            NormalActionNoise,
            OrnsteinUhlenbeckActionNoise,
        )

        n = int(np.prod(action_space.shape))
        cls = NormalActionNoise if hp.noise_type == "normal" else OrnsteinUhlenbeckActionNoise
        kwargs["action_noise"] = cls(mean=np.zeros(n), sigma=hp.noise_std * np.ones(n))
    return kwargs


def load_hyperparams(env_id: str, path: str | Path | None = None,
                     algo: str = DEFAULT_ALGO) -> Hyperparams:
    """Read the ``env_id`` entry of a Zoo-format YAML (default: the algorithm's own file,
    :attr:`Algorithm.hyperparams_file <agents.config.algorithms.Algorithm.hyperparams_file>`)."""
    path = Path(path) if path is not None else default_hyperparams_file(algo)
    if not path.is_file():
        raise HyperparamsError(f"hyperparameter file not found: {path}")
    try:
        data = load_yaml(path.read_text(), str(path)) or {}
    except (OSError, UnicodeDecodeError) as exc:
        raise HyperparamsError(f"{path} cannot be read: {exc}") from exc
    except YamlError as exc:
        raise HyperparamsError(str(exc)) from exc
    if not isinstance(data, dict) or env_id not in data:
        known = ", ".join(sorted(map(str, data))) if isinstance(data, dict) else "none"
        raise HyperparamsError(f"{path} has no entry for {env_id!r} (entries: {known})")
    raw = copy.deepcopy(data[env_id]) or {}
    if not isinstance(raw, dict):
        raise HyperparamsError(f"{path}: the entry for {env_id!r} is not a mapping")
    return parse_hyperparams(env_id, raw, algo=algo)


def parse_hyperparams(env_id: str, raw: dict[str, Any], algo: str = DEFAULT_ALGO) -> Hyperparams:
    """Turn one Zoo-format entry (a dict) into :class:`Hyperparams` for ``algo``."""
    if not isinstance(raw, dict):
        raise HyperparamsError(f"{env_id}: the hyperparameter entry is not a mapping: {raw!r}")
    spec = algorithm(algo)
    cls = spec.load_class()
    entry = dict(raw)
    bad = _UNSUPPORTED_KEYS & set(entry)
    if bad:
        raise HyperparamsError(f"{env_id}: Zoo keys {sorted(bad)} are not supported by agents/")
    extra = {k: entry.pop(k) for k in sorted(spec.extra_keys) if k in entry}
    if spec.check_extra is not None:  # checked now (parsed as data, never evaluated)
        try:
            spec.check_extra(extra)
        except (ValueError, TypeError) as exc:
            raise HyperparamsError(f"{env_id}: {exc}") from exc

    normalize = entry.pop("normalize", False)
    normalize_kwargs: dict[str, Any] = {}
    if isinstance(normalize, (str, dict)):  # the Zoo: a mapping means "normalise, with these"
        normalize_kwargs = parse_mapping(normalize, "normalize")
        normalize = True
    if not isinstance(normalize, bool):
        raise HyperparamsError(f"normalize: expected true/false or a mapping, got {normalize!r}")
    if normalize and "gamma" in entry:  # as the Zoo does: discount rewards with the algo's gamma
        normalize_kwargs["gamma"] = entry["gamma"]

    try:
        n_envs = int(entry.pop("n_envs", 1))
        n_timesteps = int(float(entry.pop("n_timesteps", 1e6)))
    except (TypeError, ValueError) as exc:
        raise HyperparamsError(f"{env_id}: n_envs / n_timesteps must be numbers: {exc}") from exc
    policy = entry.pop("policy", "MlpPolicy")
    if not isinstance(policy, str):
        raise HyperparamsError(f"policy: expected a name such as 'MlpPolicy', got {policy!r}")

    noise_type = entry.pop("noise_type", None)
    noise_std = entry.pop("noise_std", 0.1)
    if noise_type is not None and noise_type not in _NOISE_TYPES:
        raise HyperparamsError(f"noise_type: {noise_type!r} is not one of {_NOISE_TYPES}")
    if isinstance(noise_std, bool) or not isinstance(noise_std, (int, float)) or noise_std < 0:
        raise HyperparamsError(f"noise_std: expected a number >= 0, got {noise_std!r}")

    kwargs: dict[str, Any] = {}
    for key, value in entry.items():
        if key.endswith("_kwargs"):
            kwargs[key] = parse_mapping(value, key)
        elif key in _SCHEDULE_KEYS:
            kwargs[key] = _schedule(value, key)
        elif isinstance(value, str) and "(" in value:
            # the Zoo evaluates some strings; here only *_kwargs and normalize are expressions
            raise HyperparamsError(
                f"{key}: {value!r} looks like an expression; only normalize and *_kwargs keys "
                "are parsed as expressions"
            )
        else:
            kwargs[key] = value
    _check_classes(kwargs, "")
    accepted = set(inspect.signature(cls.__init__).parameters) - {"self", "policy", "env"}
    unknown = set(kwargs) - accepted
    if unknown:
        raise HyperparamsError(f"{env_id}: unknown {algo.upper()} keywords {sorted(unknown)}")
    if n_envs < 1 or n_timesteps < 1:
        raise HyperparamsError(f"{env_id}: n_envs and n_timesteps must be positive")
    return Hyperparams(
        env_id=env_id,
        n_envs=n_envs,
        n_timesteps=n_timesteps,
        policy=policy,
        normalize=normalize,
        normalize_kwargs=normalize_kwargs,
        algo_kwargs=kwargs,
        raw=copy.deepcopy(raw),
        algo=str(algo).lower(),
        noise_type=noise_type,
        noise_std=float(noise_std),
        extra=copy.deepcopy(extra),
    )
