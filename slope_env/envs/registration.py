"""Gymnasium registration of the SlopeTraction ids (run by ``import slope_env``).

Imports nothing but Gymnasium (and skips silently if Gymnasium is missing, so that
``slope_env.model`` stays usable without it).
"""

from __future__ import annotations

__all__ = ["ENV_IDS", "register_envs"]

_ENTRY = "slope_env.envs.slope_traction:SlopeTractionEnv"
_VECTOR_ENTRY = "slope_env.envs.vector:SlopeTractionVectorEnv"

#: id -> constructor keywords.
ENV_IDS: dict[str, dict] = {
    "SlopeTraction-v0": {},
    # Table 2's mechanism range; leaving the safety box is penalised (0.1 per step) and
    # flagged by info["cost"], not terminated.
    "SlopeTractionWide-v0": {"eccentricity_range": (-0.30, 0.30),
                             "hook_height_range": (0.0, 60.0), "safety_penalty": 0.1},
    "SlopeTractionRandomSoil-v0": {"random_soil": True},
}


def register_envs() -> None:
    """Register every id of :data:`ENV_IDS` (idempotent)."""
    try:
        import gymnasium
    except ImportError:  # pragma: no cover - the model is usable without Gymnasium
        return
    for env_id, kwargs in ENV_IDS.items():
        if env_id in gymnasium.registry:
            continue
        gymnasium.register(id=env_id, entry_point=_ENTRY, vector_entry_point=_VECTOR_ENTRY,
                           max_episode_steps=200, kwargs=dict(kwargs))
