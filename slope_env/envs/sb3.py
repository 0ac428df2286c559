"""stable-baselines3 adapter for the native vector environment.

>>> from slope_env.envs.sb3 import make_sb3_vec_env
>>> venv = make_sb3_vec_env("SlopeTraction-v0", num_envs=16, seed=0)   # doctest: +SKIP
>>> model = stable_baselines3.PPO("MlpPolicy", VecMonitor(venv))      # doctest: +SKIP

SB3's ``VecEnv`` resets a finished copy in the same step, returns the reset observation
and puts the last one in ``infos[i]["terminal_observation"]`` (with
``infos[i]["TimeLimit.truncated"]`` for truncations). :class:`SB3VecEnv` runs the native
:class:`~slope_env.envs.SlopeTractionVectorEnv` with ``autoreset_mode=SAME_STEP``, which
does exactly that, and converts the dict-of-arrays ``info`` into SB3's list of dicts.
``info_keys`` limits the per-copy dicts to the keys you need (building 1024 dicts of 15
floats per step costs a few ms; SB3's own ``VecMonitor`` needs none).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode
from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvIndices

from ._core import CONSTRAINED_INFO_KEYS, INFO_KEYS
from .threads import AUTO, TorchThreads, limit_torch_threads
from .vector import SlopeTractionVectorEnv

__all__ = ["SB3VecEnv", "make_sb3_vec_env"]


class SB3VecEnv(VecEnv):
    """A :class:`SlopeTractionVectorEnv` (``SAME_STEP`` autoreset) as an SB3 ``VecEnv``."""

    def __init__(self, venv: SlopeTractionVectorEnv,
                 info_keys: Sequence[str] | None = None) -> None:
        base = venv.unwrapped
        if not isinstance(base, SlopeTractionVectorEnv):
            raise TypeError(f"expected a SlopeTractionVectorEnv, got {type(base).__name__}")
        if base.autoreset_mode != AutoresetMode.SAME_STEP:
            raise ValueError("SB3VecEnv needs the vector env made with "
                             "autoreset_mode=AutoresetMode.SAME_STEP (see make_sb3_vec_env)")
        self.venv = venv
        self.base = base
        # a front-load-constrained task (SlopeTractionStable-v0) has four keys more
        known = INFO_KEYS + (CONSTRAINED_INFO_KEYS if base.front_load_fraction is not None
                             else ())
        keys = list(known) if info_keys is None else list(info_keys)
        unknown = set(keys) - set(known) - {"soil_index"}
        if unknown:
            raise ValueError(f"unknown info keys {sorted(unknown)}; known: {known}")
        self.info_keys = keys
        self._actions: np.ndarray | None = None
        super().__init__(base.num_envs, base.single_observation_space,
                         base.single_action_space)

    # -- VecEnv API ---------------------------------------------------------------
    def reset(self):
        seeds = self._seeds
        seed = None if all(s is None for s in seeds) else list(seeds)
        options = self._options
        if any(o != options[0] for o in options):
            raise ValueError("SB3VecEnv: per-copy reset options must all be the same")
        obs, info = self.venv.reset(seed=seed, options=dict(options[0]) or None)
        self._reset_seeds()
        self._reset_options()
        self.reset_infos = self._dicts(info)
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = actions

    def step_wait(self):
        obs, reward, terminated, truncated, info = self.venv.step(self._actions)
        dones = terminated | truncated
        infos = self._dicts(info)
        if dones.any():
            final = info["final_info"]
            last = self._dicts(final)
            for i in np.flatnonzero(dones):
                d = last[i]
                if "termination_reason" in final and final["_termination_reason"][i]:
                    d["termination_reason"] = final["termination_reason"][i]
                d["terminal_observation"] = info["final_obs"][i]
                d["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
                infos[i] = d
        return obs, reward.astype(np.float32), dones, infos

    def close(self) -> None:
        self.venv.close()

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        value = getattr(self.base, attr_name)
        return [value for _ in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        setattr(self.base, attr_name, value)

    def env_method(self, method_name: str, *method_args, indices: VecEnvIndices = None,
                   **method_kwargs) -> list[Any]:
        result = getattr(self.base, method_name)(*method_args, **method_kwargs)
        return [result for _ in self._get_indices(indices)]

    def env_is_wrapped(self, wrapper_class: type[gym.Wrapper],
                       indices: VecEnvIndices = None) -> list[bool]:
        return [False for _ in self._get_indices(indices)]

    def get_images(self) -> Sequence[np.ndarray | None]:
        frames = self.base.render()
        return list(frames) if frames is not None else [None] * self.num_envs

    # -- helpers ------------------------------------------------------------------
    def _dicts(self, info: dict[str, Any]) -> list[dict[str, Any]]:
        keys = [k for k in self.info_keys if k in info]
        if not keys:
            return [{} for _ in range(self.num_envs)]
        cols = [np.asarray(info[k]).tolist() for k in keys]
        return [dict(zip(keys, vals, strict=True)) for vals in zip(*cols, strict=True)]


def make_sb3_vec_env(env_id: str = "SlopeTraction-v0", num_envs: int = 8,
                     seed: int | None = None, info_keys: Sequence[str] | None = None,
                     torch_threads: TorchThreads = AUTO, **kwargs: Any) -> SB3VecEnv:
    """An SB3 ``VecEnv`` of ``num_envs`` copies of a registered SlopeTraction id.

    ``kwargs`` go to the environment (e.g. ``clinometer_noise``); ``seed`` seeds the
    first reset (copy k gets ``seed + k``). ``torch_threads`` sets torch's intra-op
    threads for the process (:func:`~slope_env.envs.threads.limit_torch_threads`: by
    default one, with a warning when that lowers the count; ``None`` leaves torch alone).
    """
    limit_torch_threads(torch_threads, "make_sb3_vec_env")
    venv = gym.make_vec(env_id, num_envs=num_envs, vectorization_mode="vector_entry_point",
                        autoreset_mode=AutoresetMode.SAME_STEP, **kwargs)
    out = SB3VecEnv(venv, info_keys=info_keys)
    if seed is not None:
        out.seed(seed)
    return out
