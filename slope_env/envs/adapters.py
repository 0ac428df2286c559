"""Adapters of the native vector env for research suites that need another interface.

Nothing here imports a suite at module level; each adapter uses only Gymnasium and numpy,
and the ``make_*`` helpers import their library when called. See docs/integrations.md
for what each suite takes as it is and what needs an adapter (and why), tested in
``tests/integrations``.

* :class:`NumericInfo` (a Gymnasium ``VectorWrapper``): ``info["termination_reason"]``
  (a str per copy) becomes ``info["termination_code"]`` (an int, the index in
  :data:`TERMINATION_REASONS`), in ``final_info`` too. TorchRL's info reader builds
  tensors of every info key and cannot carry the str key; with this wrapper
  ``torchrl.envs.GymWrapper`` takes the native vector env (:func:`make_torchrl_env`).
* :class:`TianshouVectorEnv`: the native vector env behind Tianshou's ``BaseVectorEnv``
  calls (``step(action, id)`` on a subset of copies, ``reset(env_id=...)`` of the copies
  that ended, an array of per-copy info dicts), with no autoreset.

The ``make_*`` helpers also set torch's intra-op threads for the process (their
``torch_threads`` keyword, default ``"auto"``: one thread, announced in a warning when
that lowers the count; ``None`` leaves torch alone): see :mod:`slope_env.envs.threads`.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv, VectorWrapper

from .threads import AUTO, TorchThreads, limit_torch_threads

__all__ = ["TERMINATION_REASONS", "NumericInfo", "TianshouVectorEnv", "make_torchrl_env",
           "make_tianshou_env"]

#: ``info["termination_code"]`` k means ``info["termination_reason"] ==
#: TERMINATION_REASONS[k]`` (0: the step did not terminate).
TERMINATION_REASONS = ("", "front_axle_unloaded", "rear_axle_unloaded", "safety_limit")
_CODE = {reason: code for code, reason in enumerate(TERMINATION_REASONS)}


def termination_codes(reasons: np.ndarray) -> np.ndarray:
    """``termination_reason`` strings -> int64 codes (index in :data:`TERMINATION_REASONS`)."""
    try:
        return np.array([_CODE[str(r)] for r in np.ravel(reasons)], dtype=np.int64)
    except KeyError as exc:  # pragma: no cover - a new reason must be added above
        raise ValueError(f"unknown termination_reason {exc}; add it to "
                         "slope_env.envs.adapters.TERMINATION_REASONS") from exc


class NumericInfo(VectorWrapper):
    """Every ``info`` value numeric: ``termination_reason`` -> ``termination_code`` (int).

    The mask ``_termination_code`` is the wrapped env's ``_termination_reason``; ``final_info``
    (``SAME_STEP`` autoreset) is converted the same way. ``autoreset_mode`` is the wrapped
    env's (TorchRL reads it to check the mode).
    """

    @property
    def autoreset_mode(self) -> AutoresetMode:
        return self.env.unwrapped.metadata["autoreset_mode"]

    def _numeric(self, info: dict[str, Any]) -> dict[str, Any]:
        info = dict(info)
        if "termination_reason" in info:
            info["termination_code"] = termination_codes(info.pop("termination_reason"))
            info["_termination_code"] = info.pop("_termination_reason")
        if isinstance(info.get("final_info"), dict):
            info["final_info"] = self._numeric(info["final_info"])
        return info

    def reset(self, *, seed=None, options=None):
        obs, info = self.env.reset(seed=seed, options=options)
        return obs, self._numeric(info)

    def step(self, actions):
        obs, reward, terminated, truncated, info = self.env.step(actions)
        return obs, reward, terminated, truncated, self._numeric(info)


def make_torchrl_env(env_id: str = "SlopeTraction-v0", num_envs: int = 8,
                     torch_threads: TorchThreads = AUTO, **kwargs: Any):
    """A TorchRL env of ``num_envs`` copies of the native vector env (``SAME_STEP``).

    ``torchrl.envs.GymWrapper(NumericInfo(gym.make_vec(env_id, num_envs,
    vectorization_mode="vector_entry_point", autoreset_mode=SAME_STEP, **kwargs)))``;
    batch size ``[num_envs]``, every info key a tensor in the rollout's ``"next"``.
    ``torch_threads``: :func:`~slope_env.envs.threads.limit_torch_threads`.
    """
    from torchrl.envs import GymWrapper

    import slope_env  # noqa: F401 - registers the ids

    limit_torch_threads(torch_threads, "make_torchrl_env")

    venv = gym.make_vec(env_id, num_envs=num_envs, vectorization_mode="vector_entry_point",
                        autoreset_mode=AutoresetMode.SAME_STEP, **kwargs)
    return GymWrapper(NumericInfo(venv))


class TianshouVectorEnv:
    """The native vector env with Tianshou's ``BaseVectorEnv`` interface (synchronous).

    Tianshou's ``Collector`` steps the copies that are still collecting
    (``step(action, id)``), resets those whose episode ended (``reset(env_id=ids)``) and
    reads ``info`` as an array of per-copy dicts (with ``env_id``). The native env steps
    all copies at once, so the copies outside ``id`` are stepped with a zero action and
    their results dropped (a copy of theirs that ends is reset at once): Tianshou leaves
    copies out only near the end of an ``n_episode`` collection, after which it resets
    them all. ``reset(seed=s)`` seeds copy k with s + k, as Tianshou's ``seed`` does.
    Info values are numeric (:class:`NumericInfo`'s ``termination_code``).
    """

    is_async = False

    def __init__(self, venv: VectorEnv):
        base = venv.unwrapped
        if base.metadata.get("autoreset_mode") != AutoresetMode.DISABLED:
            raise ValueError(
                "TianshouVectorEnv needs a vector env made with "
                "autoreset_mode=AutoresetMode.DISABLED (Tianshou resets ended copies itself): "
                "use make_tianshou_env(env_id, num_envs)"
            )
        self.venv = venv
        self.env_num = int(venv.num_envs)
        self.observation_space = venv.single_observation_space
        self.action_space = venv.single_action_space
        self.waiting_id: list[int] = []
        self.ready_id = list(range(self.env_num))
        self._zero_action = np.zeros(venv.action_space.shape, venv.action_space.dtype)
        self._started = False
        self._seed: int | list[int | None] | None = None
        self.is_closed = False

    def __len__(self) -> int:
        return self.env_num

    def __getattr__(self, name: str) -> Any:
        # attributes of the native env (table, rates, ranges...) for agents that read them
        if name.startswith("_") or name == "venv":
            raise AttributeError(name)
        return getattr(self.venv.unwrapped, name)

    def _ids(self, ids: Any) -> np.ndarray:
        if ids is None:
            return np.arange(self.env_num)
        return np.atleast_1d(np.asarray(ids, dtype=np.int64))

    def _info_array(self, info: dict[str, Any], ids: np.ndarray) -> np.ndarray:
        keys = [k for k in info if not k.startswith("_") and k not in ("final_obs",
                                                                        "final_info")]
        codes = (termination_codes(info["termination_reason"])
                 if "termination_reason" in info else None)
        out = np.empty(len(ids), dtype=object)
        for j, k in enumerate(ids):
            row = {key: info[key][k] for key in keys if key != "termination_reason"}
            if codes is not None:
                row["termination_code"] = codes[k]
            row["env_id"] = int(k)
            out[j] = row
        return out

    def seed(self, seed: int | list[int] | None = None) -> list[list[int] | None]:
        """Seeds for the next reset (copy k: ``seed + k``)."""
        self._seed = seed
        if seed is None:
            return [None] * self.env_num
        if isinstance(seed, int | np.integer):
            return [[int(seed) + k] for k in range(self.env_num)]
        return [[int(s)] if s is not None else None for s in seed]

    def reset(self, env_id: Any = None, **kwargs: Any) -> tuple[np.ndarray, np.ndarray]:
        ids = self._ids(env_id)
        seed = kwargs.pop("seed", None)
        if seed is None and self._seed is not None:
            seed, self._seed = self._seed, None
        options = dict(kwargs.pop("options", None) or {})
        if kwargs:
            raise TypeError(f"reset() got unexpected keywords {sorted(kwargs)}")
        if self._started:  # (the native env's first reset resets every copy)
            mask = np.zeros(self.env_num, dtype=bool)
            mask[ids] = True
            options["reset_mask"] = mask
        if isinstance(seed, list | tuple | np.ndarray):
            if len(seed) != len(ids):
                raise ValueError(f"reset(seed=list) needs one seed per id ({len(ids)})")
            full: list[int | None] = [None] * self.env_num
            for k, s in zip(ids, seed, strict=True):
                full[int(k)] = None if s is None else int(s)
            seed = full
        obs, info = self.venv.reset(seed=seed, options=options or None)
        self._started = True
        return obs[ids], self._info_array(info, ids)

    def step(self, action: Any, id: Any = None):  # noqa: A002 - Tianshou's keyword
        if action is None:
            raise ValueError("action must not be None (TianshouVectorEnv is synchronous)")
        ids = self._ids(id)
        action = np.asarray(action, dtype=self._zero_action.dtype)
        if len(action) != len(ids):
            raise ValueError(f"{len(action)} actions for {len(ids)} ids")
        full = self._zero_action.copy()
        full[ids] = action
        obs, reward, terminated, truncated, info = self.venv.step(full)
        idle = np.ones(self.env_num, dtype=bool)
        idle[ids] = False
        ended_idle = idle & (terminated | truncated)
        if ended_idle.any():  # keep the left-out copies steppable
            self.venv.reset(options={"reset_mask": ended_idle})
        return (obs[ids], reward[ids], terminated[ids], truncated[ids],
                self._info_array(info, ids))

    def render(self, **kwargs: Any) -> list[Any]:
        return [self.venv.render()]

    def close(self) -> None:
        if not self.is_closed:
            self.venv.close()
            self.is_closed = True


def make_tianshou_env(env_id: str = "SlopeTraction-v0", num_envs: int = 8,
                      torch_threads: TorchThreads = AUTO, **kwargs: Any) -> TianshouVectorEnv:
    """``num_envs`` copies of the native vector env for a Tianshou ``Collector``.

    ``kwargs`` go to the env; ``torch_threads``:
    :func:`~slope_env.envs.threads.limit_torch_threads`.
    """
    import slope_env  # noqa: F401 - registers the ids

    limit_torch_threads(torch_threads, "make_tianshou_env")

    venv = gym.make_vec(env_id, num_envs=num_envs, vectorization_mode="vector_entry_point",
                        autoreset_mode=AutoresetMode.DISABLED, **kwargs)
    return TianshouVectorEnv(venv)
