"""A run's ``config.yml`` as validated data: :class:`RunConfig`, :func:`read_run_config`
(strict ``yaml.safe_load``: a repeated key is refused; its hyperparameter expressions
parsed, never evaluated) and
:func:`find_run_config`."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from agents.config.algorithms import DEFAULT_ALGO
from agents.config.expressions import HyperparamsError
from agents.config.hyperparams import Hyperparams, parse_hyperparams
from agents.config.strict_yaml import YamlError, load_yaml
from agents.runs.files import CONFIG_FILE, ModelLoadError


@dataclass
class RunConfig:
    """What ``config.yml`` records about a run, validated (see :func:`read_run_config`)."""

    path: Path | None
    algo: str
    env_id: str
    hyperparams: Hyperparams
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    seed: int = 0
    raw: dict[str, Any] = field(default_factory=dict)

    @property
    def normalize(self) -> bool:
        return self.hyperparams.normalize


def find_run_config(model_path: Path) -> Path | None:
    """``config.yml`` of the run ``model_path`` belongs to (beside it, or above checkpoints/)."""
    for folder in (model_path.parent, model_path.parent.parent):
        if (folder / CONFIG_FILE).is_file():
            return folder / CONFIG_FILE
    return None


def read_run_config(path: Path, n_timesteps: int | None = None) -> RunConfig:
    """Parse and validate a run's ``config.yml`` (``yaml.safe_load``; expressions parsed safely).

    ``n_timesteps`` replaces the recorded budget (``train.py --resume --timesteps``).
    Any problem is a :class:`ModelLoadError` naming the file and the key.
    """
    path = Path(path)
    try:
        record = load_yaml(path.read_text(), str(path))
    except (OSError, UnicodeDecodeError) as exc:
        raise ModelLoadError(f"{path} cannot be read: {exc}") from exc
    except YamlError as exc:
        raise ModelLoadError(f"{exc} (damaged?)") from exc
    if not isinstance(record, dict):
        raise ModelLoadError(f"{path} is damaged: expected a mapping, got {type(record).__name__}")
    for key in ("env_id", "hyperparams"):
        if key not in record:
            raise ModelLoadError(f"{path} is damaged or foreign: no {key!r} key")
    algo = str(record.get("algo", DEFAULT_ALGO))
    env_id = record["env_id"]
    if not isinstance(env_id, str) or ":" in env_id:
        # "module:Env" would make gymnasium import a module named by the file
        raise ModelLoadError(f"{path}: env_id {env_id!r} is not a registered env id")
    entries = record["hyperparams"]
    if not isinstance(entries, dict) or not isinstance(entries.get(env_id), dict):
        raise ModelLoadError(f"{path}: 'hyperparams' has no mapping for {env_id!r}")
    raw = dict(entries[env_id])
    if n_timesteps is not None:
        raw["n_timesteps"] = int(n_timesteps)
    try:
        hp = parse_hyperparams(env_id, raw, algo=algo)
    except HyperparamsError as exc:
        raise ModelLoadError(f"{path}: {exc}") from exc
    env_kwargs = record.get("env_kwargs") or {}
    if not isinstance(env_kwargs, dict):
        raise ModelLoadError(f"{path}: env_kwargs must be a mapping, got {env_kwargs!r}")
    seed = record.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int):
        raise ModelLoadError(f"{path}: seed must be an integer, got {seed!r}")
    return RunConfig(path=path, algo=hp.algo, env_id=env_id, hyperparams=hp,
                     env_kwargs=dict(env_kwargs), seed=seed, raw=record)
