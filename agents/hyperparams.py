"""Hyperparameters in RL Baselines3 Zoo's YAML format.

One YAML file per algorithm, keyed by env id, exactly as in ``rl-baselines3-zoo/hyperparams``
(so the same file can be dropped into the Zoo unchanged)::

    SlopeTraction-v0:
      n_envs: 16
      n_timesteps: !!float 2e5
      policy: 'MlpPolicy'
      normalize: "dict(norm_obs=True, norm_reward=False)"
      learning_rate: lin_1e-3
      policy_kwargs: "dict(log_std_init=-1.0, net_arch=dict(pi=[64, 64], vf=[64, 64]))"

Keys understood here (the subset of the Zoo's keys that matter for PPO on Box envs):

* ``n_envs``, ``n_timesteps``, ``policy`` - run-level settings, not passed to PPO;
* ``normalize`` - ``true``/``false`` or a ``dict(...)`` string of ``VecNormalize`` keywords
  (its ``gamma`` is set to PPO's, as the Zoo does);
* ``policy_kwargs`` - a ``dict(...)`` string, evaluated with ``nn`` (``torch.nn``) in scope;
* ``learning_rate``, ``clip_range`` - a number or ``lin_<x>`` (linear decay from x to 0);
* every other key is passed to :class:`stable_baselines3.PPO` as a keyword.

Zoo keys that need machinery not implemented here (``env_wrapper``, ``frame_stack``,
``callback``, ``vec_env_wrapper``) raise :class:`HyperparamsError` instead of being
silently ignored.
"""

from __future__ import annotations

import copy
import inspect
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import yaml

DEFAULT_HYPERPARAMS_FILE = Path(str(resources.files("agents") / "hyperparams" / "ppo.yml"))

_UNSUPPORTED_KEYS = {"env_wrapper", "frame_stack", "callback", "vec_env_wrapper"}


class HyperparamsError(ValueError):
    """A hyperparameter file is missing, malformed, or lacks the requested env id."""


def linear_schedule(initial_value: float):
    """Linear decay from ``initial_value`` (progress_remaining = 1) to 0 (the Zoo's ``lin_``)."""

    def schedule(progress_remaining: float) -> float:
        return progress_remaining * initial_value

    schedule.initial_value = initial_value  # type: ignore[attr-defined]
    return schedule


@dataclass
class Hyperparams:
    """The hyperparameters of one env id, split into run settings and PPO keywords.

    ``raw`` keeps the YAML entry as written (it is what ``config.yml`` records);
    ``ppo_kwargs`` holds ready-to-use Python objects (schedules, ``policy_kwargs`` dict).
    """

    env_id: str
    n_envs: int
    n_timesteps: int
    policy: str
    normalize: bool
    normalize_kwargs: dict[str, Any]
    ppo_kwargs: dict[str, Any]
    raw: dict[str, Any] = field(default_factory=dict)


def _eval_dict_string(text: str, key: str) -> dict[str, Any]:
    import torch.nn as nn  # the Zoo evaluates policy_kwargs with `nn` in scope

    try:
        value = eval(text, {"__builtins__": {}}, {"dict": dict, "nn": nn})  # noqa: S307
    except Exception as exc:  # pragma: no cover - message is what matters
        raise HyperparamsError(f"{key}: cannot evaluate {text!r}: {exc}") from exc
    if not isinstance(value, dict):
        raise HyperparamsError(f"{key}: expected a dict(...) string, got {text!r}")
    return value


def _schedule(value: Any, key: str):
    if isinstance(value, str):
        if not value.startswith("lin_"):
            raise HyperparamsError(f"{key}: expected a number or 'lin_<x>', got {value!r}")
        try:
            return linear_schedule(float(value[len("lin_") :]))
        except ValueError as exc:
            raise HyperparamsError(f"{key}: cannot parse {value!r}") from exc
    return float(value)


def load_hyperparams(env_id: str, path: str | Path | None = None) -> Hyperparams:
    """Read the ``env_id`` entry of a Zoo-format YAML (default ``agents/hyperparams/ppo.yml``)."""
    path = Path(path) if path is not None else DEFAULT_HYPERPARAMS_FILE
    if not path.is_file():
        raise HyperparamsError(f"hyperparameter file not found: {path}")
    try:
        data = yaml.safe_load(path.read_text()) or {}
    except yaml.YAMLError as exc:
        raise HyperparamsError(f"{path}: not valid YAML: {exc}") from exc
    if not isinstance(data, dict) or env_id not in data:
        known = ", ".join(sorted(data)) if isinstance(data, dict) else "none"
        raise HyperparamsError(f"{path} has no entry for {env_id!r} (entries: {known})")
    raw = copy.deepcopy(data[env_id]) or {}
    return parse_hyperparams(env_id, raw)


def parse_hyperparams(env_id: str, raw: dict[str, Any]) -> Hyperparams:
    """Turn one Zoo-format entry (a dict) into :class:`Hyperparams`."""
    from stable_baselines3 import PPO

    entry = dict(raw)
    bad = _UNSUPPORTED_KEYS & set(entry)
    if bad:
        raise HyperparamsError(f"{env_id}: Zoo keys {sorted(bad)} are not supported by agents/")

    normalize = entry.pop("normalize", False)
    normalize_kwargs: dict[str, Any] = {}
    if isinstance(normalize, str):
        normalize_kwargs = _eval_dict_string(normalize, "normalize")
        normalize = True
    normalize = bool(normalize)
    if normalize and "gamma" in entry:  # as the Zoo does: discount rewards with PPO's gamma
        normalize_kwargs["gamma"] = entry["gamma"]

    n_envs = int(entry.pop("n_envs", 1))
    n_timesteps = int(float(entry.pop("n_timesteps", 1e6)))
    policy = str(entry.pop("policy", "MlpPolicy"))

    kwargs: dict[str, Any] = {}
    for key, value in entry.items():
        if key == "policy_kwargs":
            kwargs[key] = _eval_dict_string(value, key) if isinstance(value, str) else dict(value)
        elif key in ("learning_rate", "clip_range", "clip_range_vf"):
            kwargs[key] = _schedule(value, key)
        else:
            kwargs[key] = value
    accepted = set(inspect.signature(PPO.__init__).parameters) - {"self", "policy", "env"}
    unknown = set(kwargs) - accepted
    if unknown:
        raise HyperparamsError(f"{env_id}: unknown PPO keywords {sorted(unknown)}")
    if n_envs < 1 or n_timesteps < 1:
        raise HyperparamsError(f"{env_id}: n_envs and n_timesteps must be positive")
    return Hyperparams(
        env_id=env_id,
        n_envs=n_envs,
        n_timesteps=n_timesteps,
        policy=policy,
        normalize=normalize,
        normalize_kwargs=normalize_kwargs,
        ppo_kwargs=kwargs,
        raw=copy.deepcopy(raw),
    )
