"""The fitted rule: a closed-form controller of the observation alone, one per env id, its
constants fitted offline (:mod:`agents.controllers.fit_rule`) and read from
:data:`FITTED_RULES_FILE` as data.

Two forms, one per task family (what each scored, and what else was tried: docs/agents.md):

``hook_switch`` (the safety box, the wide range, random soil)
    e = ``eccentricity`` (the top of the admissible range) and H = ``hook_height_high``
    where the clinometer m reads below the switching curve m0(slip) = Σ_k c_k slip^k, else
    ``hook_height_low``: raising the hook transfers load to the driven rear axle, which
    pays off at low slopes and high slips and costs where the rear wheels already sink.
``front_load_line`` (the front-load constraint W_f >= f W)
    H = ``hook_height`` (about the height of the centre of gravity, where the drawbar pull
    hardly moves W_f) and e = a + b m + c slip: the e at which W_f sits a fitted margin
    above f W.

The file is ``{"format": FORMAT, "rules": {env_id: {"form": ..., constants..., "fit":
{...}}}}``; ``fit`` records how the constants were fitted (seeds, samples) and is not read
by the rule.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

FITTED_RULES_FILE = Path(__file__).with_name("fitted_rules.yml")
FORMAT = "slope_env.fitted_rules/1"


class FittedRuleError(ValueError):
    """A missing or damaged entry of the fitted-rules file (the message names file and id)."""


@dataclass(frozen=True)
class HookSwitchRule:
    """e fixed; H high where the clinometer reads below m0(slip), else low."""

    eccentricity: float  # e [-]
    hook_height_high: float  # H [cm] below the curve
    hook_height_low: float  # H [cm] above it
    switch_slope: tuple[float, ...]  # c_0 .. c_n of m0(slip) = Σ c_k slip^k [rad]

    form = "hook_switch"

    def targets(self, slope: np.ndarray, slip: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(e [-], H [cm]) for clinometer readings ``slope`` [rad] and slips ``slip`` [-]."""
        m0 = np.polynomial.polynomial.polyval(slip, self.switch_slope)
        h = np.where(slope < m0, self.hook_height_high, self.hook_height_low)
        return np.full(np.shape(slope), self.eccentricity), h


@dataclass(frozen=True)
class FrontLoadLineRule:
    """H fixed; e linear in the clinometer reading, its coefficients polynomials of the
    slip: e = P(slip) + Q(slip) m."""

    hook_height: float  # H [cm]
    eccentricity_offset: tuple[float, ...]  # p_0 .. p_n of P(slip) = Σ p_k slip^k [-]
    eccentricity_slope: tuple[float, ...]  # q_0 .. q_n of Q(slip) = Σ q_k slip^k [1/rad]

    form = "front_load_line"

    def targets(self, slope: np.ndarray, slip: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(e [-], H [cm]) for clinometer readings ``slope`` [rad] and slips ``slip`` [-]."""
        polyval = np.polynomial.polynomial.polyval
        e = polyval(slip, self.eccentricity_offset) + polyval(slip, self.eccentricity_slope) * slope
        return e, np.full(np.shape(slope), self.hook_height)


Rule = HookSwitchRule | FrontLoadLineRule
FORMS: dict[str, type[HookSwitchRule] | type[FrontLoadLineRule]] = {
    "hook_switch": HookSwitchRule, "front_load_line": FrontLoadLineRule}
#: the constants that are polynomial coefficients (a list of at least one number)
_COEFFICIENTS = {"switch_slope", "eccentricity_offset", "eccentricity_slope"}


def rule_to_data(rule: Rule) -> dict[str, Any]:
    """The file entry of ``rule`` (without its ``fit`` record)."""
    data = {k: (list(v) if isinstance(v, tuple) else v) for k, v in asdict(rule).items()}
    return {"form": rule.form, **data}


def rule_from_data(entry: Any, where: str) -> Rule:
    """The rule of a file entry, checked: every constant present, finite, of its length."""
    if not isinstance(entry, dict) or entry.get("form") not in FORMS:
        raise FittedRuleError(f"{where}: needs a mapping with 'form' one of {sorted(FORMS)}")
    cls = FORMS[entry["form"]]
    values: dict[str, Any] = {}
    for name in cls.__dataclass_fields__:
        value = entry.get(name)
        if name in _COEFFICIENTS:
            ok = (isinstance(value, list) and len(value) >= 1
                  and all(_is_number(v) for v in value))
            values[name] = tuple(float(v) for v in value) if ok else None
        else:
            ok = _is_number(value)
            values[name] = float(value) if ok else None
        if not ok:
            raise FittedRuleError(f"{where}: {name}={value!r} is missing or not finite numbers")
    return cls(**values)


def _is_number(value: Any) -> bool:
    return (isinstance(value, int | float) and not isinstance(value, bool)
            and bool(np.isfinite(value)))


def read_rules_file(path: Path = FITTED_RULES_FILE) -> dict[str, Any]:
    """The file's ``rules`` mapping (env id -> entry), read with ``yaml.safe_load``."""
    import yaml

    try:
        data = yaml.safe_load(Path(path).read_text(encoding="utf-8"))
    except (OSError, yaml.YAMLError) as exc:
        raise FittedRuleError(f"{path}: cannot be read as YAML ({type(exc).__name__})") from exc
    if not isinstance(data, dict) or data.get("format") != FORMAT or not isinstance(
            data.get("rules"), dict):
        raise FittedRuleError(f"{path}: not a fitted-rules file (format {FORMAT!r} with a "
                              "'rules' mapping)")
    return data["rules"]


def load_rule(env_id: str, path: Path = FITTED_RULES_FILE) -> Rule:
    """The fitted rule of ``env_id``; a missing or damaged entry raises
    :class:`FittedRuleError` naming the file, the id and the command that fits it."""
    rules = read_rules_file(path)
    if env_id not in rules:
        raise FittedRuleError(f"{path}: no fitted rule for {env_id!r}; fit one with "
                              f"`python -m agents.controllers.fit_rule --env {env_id}`")
    return rule_from_data(rules[env_id], f"{path}: {env_id}")


def write_rules_file(entries: dict[str, dict[str, Any]], path: Path = FITTED_RULES_FILE,
                     ) -> None:
    """Write ``entries`` (env id -> ``rule_to_data(rule) | {"fit": {...}}``), merged over
    the entries already in ``path``, atomically."""
    import yaml

    from slope_env.atomic import atomic_write_text

    rules = read_rules_file(path) if Path(path).exists() else {}
    rules.update(entries)
    text = ("# Constants of the fitted_rule baseline, keyed by env id; written by\n"
            "# `python -m agents.controllers.fit_rule --all` (docs/agents.md).\n"
            + yaml.safe_dump({"format": FORMAT, "rules": dict(sorted(rules.items()))},
                             sort_keys=False, default_flow_style=None, width=100))
    atomic_write_text(path, text)
