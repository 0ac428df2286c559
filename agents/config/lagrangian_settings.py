"""The PPO-Lagrangian settings (the ``lagrangian`` key of a Zoo entry) as validated data.

Plain data, without SB3: the registry (:mod:`agents.config.algorithms`) checks a
``ppo_lagrangian`` entry with :func:`check_lagrangian_entry` when its hyperparameters are
parsed; :mod:`agents.training.lagrangian` trains with the :class:`LagrangianConfig`.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass
from typing import Any

from agents.config.expressions import parse_expression


@dataclass(frozen=True)
class LagrangianConfig:
    """Settings of the Lagrange multiplier.

    Attributes
    ----------
    cost_limit : float
        Limit on the mean cost per episode (Safety-Gymnasium's ``cost_limit``).
    ki : float
        Integral gain: the dual learning rate of plain dual ascent (λ per unit of cost
        excess per update).
    kp, kd : float
        Proportional and derivative gains of the PID Lagrangian (0: plain dual ascent).
    lambda_init : float
        λ at the start, >= 0.
    lambda_max : float
        Upper clip of λ (inf: none).
    normalize_by_lambda : bool
        Divide the penalised reward by (1 + λ).
    cost_key : str
        The ``info`` key of the per-step cost.
    """

    cost_limit: float = 2.0
    ki: float = 1e-3
    kp: float = 0.0
    kd: float = 0.0
    lambda_init: float = 0.0
    lambda_max: float = float("inf")
    normalize_by_lambda: bool = False
    cost_key: str = "cost"

    def __post_init__(self) -> None:
        for name in ("cost_limit", "ki", "kp", "kd", "lambda_init"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"LagrangianConfig.{name}={v!r}: must be finite and >= 0")
        if not self.lambda_max >= self.lambda_init:
            raise ValueError(f"LagrangianConfig.lambda_max={self.lambda_max!r}: must be >= "
                             f"lambda_init={self.lambda_init!r}")


def split_lagrangian_hyperparams(raw: dict[str, Any]) -> tuple[dict[str, Any], LagrangianConfig]:
    """Split one Zoo-format entry into (the PPO entry, :class:`LagrangianConfig`).

    The Lagrangian settings are the entry's ``lagrangian`` key: a mapping or a
    ``"dict(...)"`` string (the Zoo's form for dict values).
    """
    entry = copy.deepcopy(dict(raw))
    lag = entry.pop("lagrangian", {}) or {}
    if isinstance(lag, str):  # parsed as data, never evaluated (docs/security.md)
        lag = parse_expression(lag, "lagrangian")
    if not isinstance(lag, dict):
        raise ValueError(f"lagrangian: expected a mapping or a dict(...) string, got {lag!r}")
    known = set(LagrangianConfig.__dataclass_fields__)
    unknown = set(lag) - known
    if unknown:
        raise ValueError(f"lagrangian: unknown keys {sorted(unknown)} (known: {sorted(known)})")
    return entry, LagrangianConfig(**lag)


def check_lagrangian_entry(extra: dict[str, Any]) -> None:
    """Check the ``lagrangian`` key of a ``ppo_lagrangian`` entry (parsed as data, never
    evaluated); a ``ValueError`` or ``TypeError`` names what is wrong."""
    if "lagrangian" in extra:
        split_lagrangian_hyperparams({"lagrangian": extra["lagrangian"]})
