"""Gymnasium environments on the traction model (see ``docs/envs.md``).

Public names (imported lazily, so ``import slope_env`` stays light):
``SlopeTractionEnv``, ``SlopeTractionVectorEnv``, ``ResponseTable``, ``TableGrid``,
``get_table``, ``SOIL_SPREAD``, ``INFO_KEYS``, ``ENV_IDS``, ``REWARD_THRESHOLDS``,
``register_envs``, ``action_toward`` (the action that steers the mechanism to a target in
an env's action mode); the stable-baselines3
adapter lives in :mod:`slope_env.envs.sb3`.
"""

from __future__ import annotations

import importlib
from typing import Any

from .registration import ENV_IDS, EXPERIMENTS, REWARD_THRESHOLDS, register_envs

__all__ = ["SlopeTractionEnv", "SlopeTractionVectorEnv", "ResponseTable", "TableGrid",
           "get_table", "SOIL_SPREAD", "INFO_KEYS", "ENV_IDS", "EXPERIMENTS", "REWARD_THRESHOLDS",
           "register_envs", "action_toward"]

_LAZY = {
    "SlopeTractionEnv": ".slope_traction",
    "SlopeTractionVectorEnv": ".vector",
    "ResponseTable": ".table",
    "TableGrid": ".table",
    "get_table": ".table",
    "SOIL_SPREAD": ".soil",
    "INFO_KEYS": "._core",
    "action_toward": "._core",
}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name], __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
