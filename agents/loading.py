"""Saving and loading trained agents, with errors that say what is wrong and what to do.

A trained agent is a run folder written by :func:`agents.training.train`::

    model.zip          the PPO model (stable-baselines3 format)
    vecnormalize.pkl   observation-normalisation statistics (when the run normalised)
    config.yml         env id, seed, timesteps and the Zoo-format hyperparameters used
"""

from __future__ import annotations

import json
import pickle
import zipfile
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3 import PPO
from stable_baselines3.common.policies import ActorCriticPolicy
from stable_baselines3.common.vec_env import VecNormalize

MODEL_FILE = "model.zip"
VECNORMALIZE_FILE = "vecnormalize.pkl"
CONFIG_FILE = "config.yml"


class ModelLoadError(RuntimeError):
    """A model file is missing, truncated, foreign, or does not fit the env."""


def vecnormalize_path_for(model_path: Path) -> Path:
    """``vecnormalize.pkl`` beside ``model.zip``; ``ckpt_N_vecnormalize.pkl`` by ``ckpt_N.zip``."""
    if model_path.name == MODEL_FILE:
        return model_path.with_name(VECNORMALIZE_FILE)
    return model_path.with_name(model_path.stem + "_vecnormalize.pkl")


def check_model_file(path: str | Path) -> Path:
    """Check that ``path`` is a complete stable-baselines3 zip; return it as a Path."""
    path = Path(path)
    hint = "train one with `python train.py` or pass the path of an existing model.zip"
    if not path.exists():
        raise ModelLoadError(f"model file not found: {path} ({hint})")
    if path.is_dir():
        if (path / MODEL_FILE).is_file():
            return check_model_file(path / MODEL_FILE)
        raise ModelLoadError(f"{path} is a folder without {MODEL_FILE} ({hint})")
    if not zipfile.is_zipfile(path):
        raise ModelLoadError(
            f"{path} is not a stable-baselines3 model: not a zip archive "
            "(truncated by an interrupted copy, or a different kind of file)"
        )
    try:
        with zipfile.ZipFile(path) as archive:
            names = set(archive.namelist())
            bad = archive.testzip()
            data = archive.read("data") if "data" in names else None
    except (zipfile.BadZipFile, OSError, EOFError) as exc:
        raise ModelLoadError(f"{path} is a damaged zip archive (truncated?): {exc}") from exc
    if bad is not None:
        raise ModelLoadError(f"{path} is damaged: member {bad!r} fails its CRC check (truncated?)")
    if data is None or "policy.pth" not in names:
        # a truncated SB3 zip can still parse: as the inner policy.pth archive it ends with
        raise ModelLoadError(
            f"{path} is not a complete stable-baselines3 model (truncated, or a different kind "
            f"of zip): no 'data'/'policy.pth' entries, found {sorted(names)[:4]}"
        )
    try:
        meta = json.loads(data)
    except ValueError as exc:
        raise ModelLoadError(f"{path}: its 'data' entry is not SB3 JSON: {exc}") from exc
    if not isinstance(meta, dict) or "policy_class" not in meta:
        raise ModelLoadError(f"{path}: its 'data' entry has no policy_class (not an SB3 model)")
    return path


def _check_spaces(path: Path, what: str, saved: gym.Space, expected: gym.Space) -> None:
    if not isinstance(saved, type(expected)) or getattr(saved, "shape", None) != getattr(
        expected, "shape", None
    ):
        raise ModelLoadError(
            f"{path} was trained on a different env: its {what} space is {saved}, "
            f"the env's is {expected}"
        )
    if isinstance(expected, gym.spaces.Box) and not (
        np.allclose(saved.low, expected.low) and np.allclose(saved.high, expected.high)
    ):
        raise ModelLoadError(
            f"{path} was trained on a different env: {what} bounds differ "
            f"({saved} vs {expected})"
        )


class TrainedAgent:
    """A PPO model plus the observation normalisation it was trained with.

    ``predict`` takes *raw* env observations (as the baselines do) and normalises them.
    """

    def __init__(self, model: PPO, obs_normalizer: VecNormalize | None = None, name: str = "ppo"):
        self.model = model
        self.obs_normalizer = obs_normalizer
        self.name = name

    def normalize(self, observation: np.ndarray) -> np.ndarray:
        if self.obs_normalizer is None:
            return np.asarray(observation, dtype=np.float32)
        return self.obs_normalizer.normalize_obs(np.asarray(observation, dtype=np.float32))

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        return self.model.predict(
            self.normalize(observation), state, episode_start, deterministic=deterministic
        )


def load_obs_normalizer(path: Path, observation_space: gym.Space | None = None) -> VecNormalize:
    """Unpickle a ``VecNormalize`` (statistics only, no venv) and check its shape."""
    if not path.is_file():
        raise ModelLoadError(f"normalisation statistics not found: {path}")
    try:
        with open(path, "rb") as fh:
            normalizer = pickle.load(fh)
    except Exception as exc:
        raise ModelLoadError(f"{path} is not a readable VecNormalize pickle: {exc}") from exc
    if not isinstance(normalizer, VecNormalize):
        raise ModelLoadError(f"{path} holds a {type(normalizer).__name__}, not a VecNormalize")
    if observation_space is not None and normalizer.obs_rms.mean.shape != observation_space.shape:
        raise ModelLoadError(
            f"{path}: statistics of shape {normalizer.obs_rms.mean.shape} do not fit the "
            f"observation space {observation_space}"
        )
    normalizer.training = False
    normalizer.norm_reward = False
    return normalizer


def load_trained_agent(
    path: str | Path, env: gym.Env | None = None, name: str = "ppo", device: str = "cpu"
) -> TrainedAgent:
    """Load ``model.zip`` (and ``vecnormalize.pkl`` beside it, if present) for ``env``.

    Raises :class:`ModelLoadError` for a missing, truncated or foreign file, or a model
    whose observation/action spaces do not match ``env``. Reads only; writes nothing.
    """
    path = check_model_file(path)
    try:
        model = PPO.load(path, device=device)
    except Exception as exc:
        raise ModelLoadError(f"{path} could not be loaded as a PPO model: {exc}") from exc
    if not isinstance(model.policy, ActorCriticPolicy):
        raise ModelLoadError(
            f"{path} holds a {type(model.policy).__name__}, not a PPO actor-critic policy"
        )
    if env is not None:
        _check_spaces(path, "observation", model.observation_space, env.observation_space)
        _check_spaces(path, "action", model.action_space, env.action_space)
    norm_path = vecnormalize_path_for(path)
    normalizer = None
    if norm_path.exists():
        normalizer = load_obs_normalizer(norm_path, model.observation_space)
    elif _config_says_normalize(path.with_name(CONFIG_FILE)):
        raise ModelLoadError(
            f"{path} was trained with VecNormalize but {norm_path.name} is missing beside it"
        )
    return TrainedAgent(model, normalizer, name=name)


def _config_says_normalize(config_path: Path) -> bool:
    if not config_path.is_file():
        return False
    import yaml

    try:
        config = yaml.safe_load(config_path.read_text()) or {}
    except yaml.YAMLError:
        return False
    return bool(config.get("normalize", False))
