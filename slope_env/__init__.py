"""slope_env: Muro & Shigematsu traction model as a Gymnasium benchmark.

``import slope_env`` registers the ids (``slope_env.envs.registration``);
``slope_env.EXPERIMENTS`` maps a capability (anticipation, estimation, ...) to the id of
the experiment that isolates it (docs/experiments.md).
"""

from slope_env.envs.registration import EXPERIMENTS
from slope_env.envs.registration import register_envs as _register_envs

__all__ = ["EXPERIMENTS"]

_register_envs()
