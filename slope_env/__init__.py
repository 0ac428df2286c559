"""slope_env: Muro & Shigematsu traction model as a Gymnasium benchmark."""

from slope_env.envs.registration import register_envs as _register_envs

_register_envs()
