"""The training config: :class:`TrainConfig`, one field per ``train.py`` flag, and the
parser built from its fields (:func:`config_argument_parser`)."""

from __future__ import annotations

import argparse
import dataclasses
import types
import typing
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from agents.config.algorithms import ALGORITHMS, DEFAULT_ALGO
from agents.environments import (
    DEFAULT_ENV_ID,
    check_env_id,
    check_env_kwargs,
    make_env,
    training_env_kwargs,
)
from agents.runs.files import check_output_folder, run_folder


def _flag(name: str, help: str, **argparse_kwargs: Any) -> dict[str, Any]:
    return {"flag": name, "help": help, **argparse_kwargs}


@dataclass
class TrainConfig:
    """Everything one training run depends on. Each field is one ``train.py`` flag,
    declared here once (:func:`config_argument_parser` builds the parser from the fields)."""

    algo: str = field(default=DEFAULT_ALGO, metadata=_flag(
        "--algo", "algorithm: " + ", ".join(ALGORITHMS) + " (sb3-contrib's need the contrib "
        "extra)", choices=sorted(ALGORITHMS)))
    env_id: str = field(default=DEFAULT_ENV_ID, metadata=_flag("--env", "env id"))
    seed: int = field(default=0, metadata=_flag(
        "--seed", "training seed; several (--seed 0 1 2): one run each", nargs="+"))
    total_timesteps: int | None = field(default=None, metadata=_flag(
        "--timesteps", "total env steps (default: n_timesteps in the hyperparameter file)"))
    n_envs: int | None = field(default=None, metadata=_flag(
        "--n-envs", "parallel envs (default: n_envs in the hyperparameter file)"))
    output_dir: Path = field(default=Path("runs"), metadata=_flag(
        "--output", "output folder; a run goes to <output>/<algo>/<env>/seed_<s>/"))
    hyperparams_file: Path | None = field(default=None, metadata=_flag(
        "--hyperparams", "RL-Zoo-format YAML keyed by env id (default "
        "agents/config/zoo/<algo>.yml)"))
    # keyword arguments of the *training* env only (its training distribution); None: the
    # env id's default (agents.environments.TRAINING_ENV_KWARGS), {}: the env as registered.
    # Held-out evaluation and the benchmark suite always run the env as registered.
    env_kwargs: dict[str, Any] | None = field(default=None, metadata=_flag(
        "--env-kwargs", "keywords of the training envs, KEY=VALUE (values parsed as YAML);\n"
        "default: the env id's training distribution (agents.environments.TRAINING_ENV_KWARGS);\n"
        "--env-kwargs with nothing after it: the env as registered",
        nargs="*", metavar="KEY=VALUE"))
    eval_freq: int = field(default=20_000, metadata=_flag(
        "--eval-freq", "env steps between held-out evaluations, >= 1 (above --timesteps:\n"
        "only the final evaluation)"))
    n_eval_episodes: int = field(default=16, metadata=_flag(
        "--eval-episodes", "held-out episodes per evaluation, >= 1 (seeds 500 000 + k)"))
    budgets: list[int] | None = field(default=None, metadata=_flag(
        "--budgets", "env-step budgets at which the current policy is scored on the benchmark\n"
        "suite (budget_evaluations.json; those above --timesteps are skipped); default none",
        nargs="+", type=int, metavar="STEPS"))
    budget_episodes: int = field(default=100, metadata=_flag(
        "--budget-episodes",
        "benchmark-suite episodes per budget evaluation (seeds 1 000 000 + k)"))
    checkpoint_freq: int = field(default=50_000, metadata=_flag(
        "--checkpoint-freq", "env steps between checkpoints, >= 1 (one is also taken at the\n"
        "start and at the end)"))
    keep_checkpoints: int = field(default=2, metadata=_flag(
        "--keep-checkpoints", "checkpoints kept, >= 1 (older ones are deleted)"))
    torch_threads: int = field(default=1, metadata=_flag(
        "--threads", "torch threads: 1 is fastest for small MLPs on a shared 2-core CPU"))
    progress_bar: bool = field(default=True, metadata=_flag("--no-progress", "no progress bar"))
    tensorboard: bool = field(default=True, metadata=_flag(
        "--no-tensorboard", "no TensorBoard logs"))
    resume: bool = field(default=False, metadata=_flag(
        "--resume", "continue from the last checkpoint (a finished run: nothing to do)"))
    overwrite: bool = field(default=False, metadata=_flag(
        "--overwrite", "replace an existing run (never while another train.py writes it)"))
    device: str = field(default="cpu", metadata=_flag("--device", "torch device"))

    def run_dir(self) -> Path:
        return run_folder(self.output_dir, self.algo, self.env_id, self.seed)


class ConfigError(ValueError):
    """A :class:`TrainConfig` value that cannot run; the message starts with its flag."""


def _flag_of(name: str) -> str:
    return next(f.metadata["flag"] for f in dataclasses.fields(TrainConfig) if f.name == name)


def check_config(cfg: TrainConfig) -> None:
    """Refuse, before anything is written, every value of ``cfg`` that cannot run: counts
    below 1, a negative seed, an unknown device, an env id that is not registered (or would
    import a module), env keywords the env refuses, an action space that is not a ``Box``,
    an output folder that is a file or cannot be written. Raises :class:`ConfigError`, one
    line starting with the flag. (Hyperparameter files are checked when they are read.)"""
    if cfg.algo not in ALGORITHMS:
        raise ConfigError(f"--algo {cfg.algo}: not one of {', '.join(ALGORITHMS)}")
    minimum = {"seed": 0, "total_timesteps": 1, "n_envs": 1, "eval_freq": 1,
               "n_eval_episodes": 1, "checkpoint_freq": 1, "keep_checkpoints": 1,
               "torch_threads": 1}
    for name, low in minimum.items():
        value = getattr(cfg, name)
        if value is None and name in ("total_timesteps", "n_envs"):
            continue
        if isinstance(value, bool) or not isinstance(value, int) or value < low:
            raise ConfigError(f"{_flag_of(name)} {value}: must be an integer >= {low}")
    import torch

    try:
        torch.device(cfg.device)
    except (RuntimeError, TypeError) as exc:
        raise ConfigError(f"--device {cfg.device}: not a torch device (cpu, cuda, cuda:0, "
                          "mps, ...)") from exc
    try:
        check_env_id(cfg.env_id)
        kwargs = (cfg.env_kwargs if cfg.env_kwargs is not None
                  else training_env_kwargs(cfg.env_id))
        check_env_kwargs(cfg.env_id, kwargs)
        check_output_folder(cfg.output_dir)
    except ValueError as exc:
        raise ConfigError(str(exc)) from exc
    env = make_env(cfg.env_id, kwargs)
    try:
        import gymnasium as gym

        if not isinstance(env.action_space, gym.spaces.Box):
            raise ConfigError(f"--env {cfg.env_id}: its action space {env.action_space} is "
                              "not a Box; the algorithms here act on continuous actions")
        if kwargs:
            _same_spaces_as_registered(cfg.env_id, kwargs, env)
    finally:
        env.close()


def _same_spaces_as_registered(env_id: str, kwargs: dict[str, Any], env: Any) -> None:
    """Training keywords that change the observation or action space make another task:
    held-out evaluation and the budget suite run the env as registered, so the policy
    could not act there. A ``ConfigError`` naming the keywords and both spaces."""
    registered = make_env(env_id, {})
    try:
        for what in ("observation_space", "action_space"):
            mine, theirs = getattr(env, what), getattr(registered, what)
            if mine != theirs:
                given = " ".join(f"{k}={v!r}" for k, v in kwargs.items())
                raise ConfigError(
                    f"--env-kwargs {given}: the {what.replace('_', ' ')} becomes {mine}, "
                    f"{env_id}'s is {theirs}; held-out evaluation and the benchmark suite "
                    "run the env as registered, so a task with other spaces is its own id "
                    "(slope_env/envs/registration.py)")
    finally:
        registered.close()


def _field_type(f: dataclasses.Field) -> type:
    hint = typing.get_type_hints(TrainConfig)[f.name]
    args = [a for a in typing.get_args(hint) if a is not type(None)]
    if isinstance(hint, types.UnionType) or typing.get_origin(hint) is typing.Union:
        hint = args[0]
    return hint


def config_argument_parser(description: str | None = None) -> argparse.ArgumentParser:
    """An argparse parser with one flag per :class:`TrainConfig` field (from its metadata)."""
    p = argparse.ArgumentParser(description=description,
                                formatter_class=argparse.RawTextHelpFormatter)
    for f in dataclasses.fields(TrainConfig):
        meta = dict(f.metadata)
        flag, help_text = meta.pop("flag"), meta.pop("help")
        kind = _field_type(f)
        if kind is bool:
            # a flag that turns a default on or off ("--resume", "--no-progress")
            p.add_argument(flag, dest=f.name, action="store_false" if f.default else
                           "store_true", help=help_text)
            continue
        if f.default is not None and f.name != "env_kwargs":
            help_text += " (default %(default)s)"
        kwargs: dict[str, Any] = {"dest": f.name, "default": f.default, "help": help_text}
        if f.name == "env_kwargs":
            kwargs.pop("default")
            kwargs["default"] = None  # parsed by agents.environments.parse_env_kwargs
        elif kind in (int, str, Path):
            kwargs["type"] = kind
        if f.name == "seed":
            kwargs["default"] = [f.default]
        kwargs.update(meta)
        p.add_argument(flag, **kwargs)
    return p
