"""The observation/reward normalisation statistics as plain numbers (``vecnormalize.json``):
:class:`NormalizationStats`, :func:`save_normalization`, :func:`load_normalization`.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from agents.runs.files import ModelLoadError
from slope_env.atomic import atomic_write_text

STATS_FORMAT = "slope_env.vecnormalize/1"


@dataclass
class NormalizationStats:
    """``VecNormalize``'s statistics as plain numbers: what ``vecnormalize.json`` holds.

    :meth:`normalize_obs` is exactly ``VecNormalize.normalize_obs`` for a Box space.
    ``returns`` (the per-copy discounted return the reward scaling tracks) is kept for an
    exact resume.
    """

    obs_mean: np.ndarray
    obs_var: np.ndarray
    obs_count: float
    ret_mean: float
    ret_var: float
    ret_count: float
    clip_obs: float
    clip_reward: float
    gamma: float
    epsilon: float
    norm_obs: bool
    norm_reward: bool
    returns: np.ndarray | None = None
    timesteps: int | None = None  # the model's step count they belong to

    @classmethod
    def from_vec_normalize(cls, venv: Any, timesteps: int | None = None) -> NormalizationStats:
        if isinstance(venv.obs_rms, dict):
            raise ModelLoadError("Dict observation spaces are not supported by the statistics file")
        return cls(
            obs_mean=np.array(venv.obs_rms.mean, dtype=np.float64),
            obs_var=np.array(venv.obs_rms.var, dtype=np.float64),
            obs_count=float(venv.obs_rms.count),
            ret_mean=float(np.asarray(venv.ret_rms.mean)),
            ret_var=float(np.asarray(venv.ret_rms.var)),
            ret_count=float(venv.ret_rms.count),
            clip_obs=float(venv.clip_obs), clip_reward=float(venv.clip_reward),
            gamma=float(venv.gamma), epsilon=float(venv.epsilon),
            norm_obs=bool(venv.norm_obs), norm_reward=bool(venv.norm_reward),
            returns=np.array(venv.returns, dtype=np.float64),
            timesteps=None if timesteps is None else int(timesteps),
        )

    def apply_to(self, venv: Any) -> None:
        """Put these statistics into a training ``VecNormalize`` (resume)."""
        if venv.obs_rms.mean.shape != self.obs_mean.shape:
            raise ModelLoadError(f"statistics of shape {self.obs_mean.shape} do not fit the "
                                 f"env's observations {venv.obs_rms.mean.shape}")
        venv.obs_rms.mean = self.obs_mean.copy()
        venv.obs_rms.var = self.obs_var.copy()
        venv.obs_rms.count = self.obs_count
        venv.ret_rms.mean = np.float64(self.ret_mean)
        venv.ret_rms.var = np.float64(self.ret_var)
        venv.ret_rms.count = self.ret_count
        venv.clip_obs, venv.clip_reward = self.clip_obs, self.clip_reward
        venv.gamma, venv.epsilon = self.gamma, self.epsilon
        venv.norm_obs, venv.norm_reward = self.norm_obs, self.norm_reward
        if self.returns is not None and self.returns.shape == venv.returns.shape:
            venv.returns = self.returns.copy()

    def normalize_obs(self, obs: np.ndarray) -> np.ndarray:
        obs = np.asarray(obs)
        if not self.norm_obs:
            return obs.astype(np.float32)
        out = np.clip((obs - self.obs_mean) / np.sqrt(self.obs_var + self.epsilon),
                      -self.clip_obs, self.clip_obs)
        return out.astype(np.float32)

    def to_json(self) -> str:
        record = {
            "format": STATS_FORMAT,
            "obs_rms": {"mean": self.obs_mean.tolist(), "var": self.obs_var.tolist(),
                        "count": self.obs_count},
            "ret_rms": {"mean": self.ret_mean, "var": self.ret_var, "count": self.ret_count},
            "clip_obs": self.clip_obs, "clip_reward": self.clip_reward, "gamma": self.gamma,
            "epsilon": self.epsilon, "norm_obs": self.norm_obs, "norm_reward": self.norm_reward,
            "returns": None if self.returns is None else self.returns.tolist(),
            "timesteps": self.timesteps,
        }
        return json.dumps(record, indent=1)  # floats as repr: they round-trip bit for bit

    @classmethod
    def from_json(cls, text: str, source: str) -> NormalizationStats:
        def bad(why: str) -> ModelLoadError:
            return ModelLoadError(f"{source} is damaged or not a statistics file: {why}")

        try:
            record = json.loads(text)
        except ValueError as exc:
            raise bad(f"not JSON ({exc})") from exc
        if not isinstance(record, dict) or record.get("format") != STATS_FORMAT:
            raise bad(f"no 'format': {STATS_FORMAT!r}")

        def number(value: Any, name: str) -> float:
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise bad(f"{name} is not a number")
            if not math.isfinite(value):
                raise bad(f"{name} is not finite")
            return float(value)

        def vector(value: Any, name: str) -> np.ndarray:
            if not isinstance(value, list):
                raise bad(f"{name} is not a list of numbers")
            arr = np.array([number(v, name) for v in value], dtype=np.float64)
            return arr

        try:
            obs, ret = record["obs_rms"], record["ret_rms"]
            stats = cls(
                obs_mean=vector(obs["mean"], "obs_rms.mean"),
                obs_var=vector(obs["var"], "obs_rms.var"),
                obs_count=number(obs["count"], "obs_rms.count"),
                ret_mean=number(ret["mean"], "ret_rms.mean"),
                ret_var=number(ret["var"], "ret_rms.var"),
                ret_count=number(ret["count"], "ret_rms.count"),
                clip_obs=number(record["clip_obs"], "clip_obs"),
                clip_reward=number(record["clip_reward"], "clip_reward"),
                gamma=number(record["gamma"], "gamma"),
                epsilon=number(record["epsilon"], "epsilon"),
                norm_obs=bool(record["norm_obs"]), norm_reward=bool(record["norm_reward"]),
                returns=(None if record.get("returns") is None
                         else vector(record["returns"], "returns")),
                timesteps=(None if record.get("timesteps") is None
                           else int(number(record["timesteps"], "timesteps"))),
            )
        except (KeyError, TypeError) as exc:
            raise bad(f"missing or malformed entry {exc}") from exc
        if stats.obs_mean.shape != stats.obs_var.shape or (stats.obs_var < 0).any():
            raise bad("obs_rms mean/var do not match or a variance is negative")
        return stats


def save_normalization(venv: Any, path: Path, timesteps: int | None = None) -> Path:
    """Write ``venv``'s (a ``VecNormalize``) statistics to ``path`` atomically, as JSON,
    stamped with the model's step count ``timesteps`` (checked when they are loaded)."""
    stats = NormalizationStats.from_vec_normalize(venv, timesteps)
    return atomic_write_text(path, stats.to_json())


def load_normalization(path: Path, observation_space: gym.Space | None = None
                       ) -> NormalizationStats:
    """Read a ``vecnormalize.json`` (plain numbers) and check it fits ``observation_space``."""
    path = Path(path)
    if not path.is_file():
        raise ModelLoadError(f"normalisation statistics not found: {path}")
    try:
        text = path.read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise ModelLoadError(f"{path} is damaged: {exc}") from exc
    stats = NormalizationStats.from_json(text, str(path))
    shape = getattr(observation_space, "shape", None)
    if shape is not None and stats.obs_mean.shape != tuple(shape):
        raise ModelLoadError(f"{path}: statistics of shape {stats.obs_mean.shape} do not fit "
                             f"the observation space {observation_space}")
    return stats
