"""The policy map: where a policy settles on a (slope, slip) grid with both held constant,
against the optimum (:func:`policy_map`, :class:`PolicyMap`), and the acceptance that judges
it (:class:`Acceptance`, with :func:`td_ranges` and :func:`optimum_is_line`)."""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np

from agents.environments import slip_ratio_range, slope_range, vehicle_weight
from agents.evaluation.rollouts import Agent, EnvPool, reset_agent

POLICY_MAP_SEED_BASE = 2_000_000


@dataclass
class PolicyMap:
    """Where a policy settles on a (slope, slip) grid with both held constant, vs the optimum.

    Arrays have shape ``(len(slopes), len(slips))``; T_D in N; ``*_spread`` is the
    max − min over the last ``window`` steps (0 when the policy has settled).
    """

    slopes: np.ndarray
    slips: np.ndarray
    eccentricity: np.ndarray
    hook_height: np.ndarray
    tractive_effort: np.ndarray
    e_opt: np.ndarray
    H_opt: np.ndarray
    T_D_opt: np.ndarray
    eccentricity_spread: np.ndarray
    hook_height_spread: np.ndarray
    weight: float
    #: how much T_D changes [N] over the whole e range at H = H_opt, and over the whole H
    #: range at e = e_opt, per cell (:func:`td_ranges`); None: not known (e, H always judged)
    td_range_e: np.ndarray | None = None
    td_range_H: np.ndarray | None = None
    #: the task's optimum is a line, not a point (:func:`optimum_is_line`): e, H never judged
    optimum_is_line: bool = False
    #: the largest ``info["cost"]`` over the last ``window`` steps (None: the env has none)
    cost: np.ndarray | None = None

    def to_dict(self) -> dict[str, Any]:
        return {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in vars(self).items()}


@dataclass(frozen=True)
class Acceptance:
    """The policy-map acceptance, consistent with the objective.

    At each cell of the map the T_D tolerance is ``td_tol_far`` · W where |T_D_opt| >
    ``band`` · W and ``td_tol_near`` · W elsewhere (next to the T_D = 0 line). T_D is judged
    at every cell. e is judged only where the whole e range (at H = H_opt) changes T_D by
    more than that cell's T_D tolerance, H only where the whole H range (at e = e_opt) does
    (:func:`td_ranges`): where it does not, no e (or H) can fail the T_D tolerance, and the
    objective cannot tell a wrong one from the right one. On a task whose optimum is a line
    (:attr:`PolicyMap.optimum_is_line`) e and H are never judged. The settled state must
    cost nothing (``info["cost"]`` = 0 over the last steps) where the env has a cost.

    Why e and H are judged only where T_D can see them: near the T_D = 0 line the whole H
    range changes T_D by 11–23 N (0.19–0.39 % W), less than the T_D tolerance there
    (docs/agents.md).
    """

    td_tol_far: float = 0.001  # fraction of W, where |T_D_opt| > band · W
    td_tol_near: float = 0.005  # fraction of W, elsewhere
    band: float = 0.01  # fraction of W
    e_tol: float = 0.02  # -
    h_tol: float = 2.0  # cm

    def td_tolerance(self, pmap: PolicyMap) -> np.ndarray:
        """Per cell, the T_D tolerance in N."""
        far = np.abs(pmap.T_D_opt) > self.band * pmap.weight
        return np.where(far, self.td_tol_far, self.td_tol_near) * pmap.weight

    def judged(self, pmap: PolicyMap) -> tuple[np.ndarray, np.ndarray]:
        """Per cell, whether e and whether H is judged."""
        tol = self.td_tolerance(pmap)
        if pmap.optimum_is_line:
            none = np.zeros(tol.shape, dtype=bool)
            return none, none
        every = np.ones(tol.shape, dtype=bool)
        judge_e = every if pmap.td_range_e is None else np.asarray(pmap.td_range_e) > tol
        judge_h = every if pmap.td_range_H is None else np.asarray(pmap.td_range_H) > tol
        return judge_e, judge_h

    def judge(self, pmap: PolicyMap) -> dict[str, Any]:
        """The verdict and the numbers behind it (gaps in fractions of W, H in cm)."""
        w = pmap.weight
        tol = self.td_tolerance(pmap)
        gap = np.abs(pmap.T_D_opt - pmap.tractive_effort)
        far = np.abs(pmap.T_D_opt) > self.band * w
        judge_e, judge_h = self.judged(pmap)
        e_dev = np.where(judge_e, np.abs(pmap.eccentricity - pmap.e_opt), 0.0)
        h_dev = np.where(judge_h, np.abs(pmap.hook_height - pmap.H_opt), 0.0)
        cost = np.zeros(gap.shape) if pmap.cost is None else np.asarray(pmap.cost)

        def where(a):
            i, j = np.unravel_index(np.argmax(a), a.shape)
            return {"slope_rad": float(pmap.slopes[i]), "slip_ratio": float(pmap.slips[j])}

        def worst(a, mask):
            return float(np.max(np.where(mask, a, 0.0)))

        out = {
            "max_td_gap_frac_W": float(gap.max() / w),
            "max_td_gap_at": where(gap),
            "max_td_gap_far_frac_W": worst(gap, far) / w,
            "max_td_gap_near_frac_W": worst(gap, ~far) / w,
            "max_td_gap_over_tolerance": float((gap / tol).max()),
            "max_td_gap_over_tolerance_at": where(gap / tol),
            "max_e_dev": float(e_dev.max()),
            "max_e_dev_at": where(e_dev),
            "max_H_dev_cm": float(h_dev.max()),
            "max_H_dev_at": where(h_dev),
            "max_settled_cost": float(cost.max()),
            "max_unsettled_e": float(pmap.eccentricity_spread.max()),
            "max_unsettled_H_cm": float(pmap.hook_height_spread.max()),
            "e_judged_points": int(judge_e.sum()),
            "H_judged_points": int(judge_h.sum()),
            "far_points": int(far.sum()),
            "grid_points": int(gap.size),
            "optimum_is_line": bool(pmap.optimum_is_line),
            "rule": {"td_tol_far_frac_W": self.td_tol_far,
                     "td_tol_near_frac_W": self.td_tol_near, "band_frac_W": self.band,
                     "e_tol": self.e_tol, "h_tol_cm": self.h_tol},
        }
        out["td_ok"] = bool(out["max_td_gap_over_tolerance"] <= 1.0)
        out["e_ok"] = bool(out["max_e_dev"] <= self.e_tol)
        out["H_ok"] = bool(out["max_H_dev_cm"] <= self.h_tol)
        out["cost_ok"] = bool(out["max_settled_cost"] <= 0.0)
        out["passes"] = out["td_ok"] and out["e_ok"] and out["H_ok"] and out["cost_ok"]
        return out


def optimum_is_line(env: gym.Env) -> bool:
    """Whether the task's optimum is a line in (e, H) rather than a point: the env says so
    (an ``optimum_is_line`` attribute), or it is the front-load-constrained task
    (``front_load_fraction`` set, ``SlopeTractionStable-v0``), on which T_D depends on
    (e, H) only through the front-axle load W_f at the constraint."""
    base = env.unwrapped
    flag = getattr(base, "optimum_is_line", None)
    if flag is not None:
        return bool(flag)
    return getattr(base, "front_load_fraction", None) is not None


def td_ranges(env: gym.Env, slopes: np.ndarray, slips: np.ndarray, e_opt: np.ndarray,
              H_opt: np.ndarray, n_points: int = 36) -> tuple[np.ndarray, np.ndarray] | None:
    """How much T_D [N] changes over the env's whole e range at H = H_opt, and over its whole
    H range at e = e_opt, at each (slope, slip) of the map (max − min over ``n_points``
    values and the optimum's own coordinate, feasible points only), from the env's own
    table (``env.unwrapped.table.lookup``). ``None`` for an env without a table or ranges."""
    base = env.unwrapped
    table = getattr(base, "table", None)
    if table is None or not all(hasattr(base, n) for n in ("eccentricity_range",
                                                           "hook_height_range")):
        return None
    s = np.asarray(slopes, dtype=np.float64)[:, None, None]
    i = np.asarray(slips, dtype=np.float64)[None, :, None]
    e_opt = np.asarray(e_opt, dtype=np.float64)[..., None]
    h_opt = np.asarray(H_opt, dtype=np.float64)[..., None]
    shape = e_opt.shape[:2] + (n_points,)
    e_grid = np.concatenate([np.broadcast_to(np.linspace(*base.eccentricity_range, n_points),
                                             shape), e_opt], axis=-1)
    h_grid = np.concatenate([np.broadcast_to(np.linspace(*base.hook_height_range, n_points),
                                             shape), h_opt], axis=-1)

    def spread(e, h):
        out = table.lookup(s, i, e, h)
        td = np.where(out["feasible"] > 0.999, out["tractive_effort"], np.nan)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # a cell with no feasible point
            r = np.nanmax(td, axis=-1) - np.nanmin(td, axis=-1)
        return np.nan_to_num(r, nan=np.inf)  # nothing known: judged

    return spread(e_grid, h_opt), spread(e_opt, h_grid)


def policy_map(
    agent: Agent,
    pool: EnvPool,
    slopes: np.ndarray | None = None,
    slips: np.ndarray | None = None,
    n_slopes: int = 11,
    n_slips: int = 15,
    settle_steps: int = 100,
    window: int = 10,
    line: bool | None = None,
) -> PolicyMap:
    """Hold each (slope, slip) constant (``reset(options=...)``) for ``settle_steps`` steps and
    record where the policy settles (the last step) and how much it still moves (the last
    ``window`` steps). ``line``: whether the task's optimum is a line (default: what
    :func:`optimum_is_line` reads off the env)."""
    env = pool.envs[0]
    if slopes is None:
        slopes = np.linspace(*slope_range(env), n_slopes)
    if slips is None:
        slips = np.linspace(*slip_ratio_range(env), n_slips)
    grid = [(float(b), float(i)) for b in slopes for i in slips]
    options = [{"slope": b, "slip_ratio": i} for b, i in grid]
    seeds = POLICY_MAP_SEED_BASE + np.arange(len(grid))
    reset_agent(agent, int(seeds[0]))
    episodes = pool.run(agent, seeds, options, max_steps=settle_steps)
    shape = (len(slopes), len(slips))

    def last(key):
        return np.array([ep.info[key][-1] for ep in episodes]).reshape(shape)

    def spread(key):
        return np.array([np.ptp(ep.info[key][-window:]) for ep in episodes]).reshape(shape)

    slopes = np.asarray(slopes, dtype=np.float64)
    slips = np.asarray(slips, dtype=np.float64)
    e_opt, h_opt = last("e_opt"), last("H_opt")
    ranges = td_ranges(env, slopes, slips, e_opt, h_opt)
    cost = (np.array([ep.info["cost"][-window:].max() for ep in episodes]).reshape(shape)
            if all("cost" in ep.info for ep in episodes) else None)
    return PolicyMap(
        slopes=slopes, slips=slips,
        eccentricity=last("eccentricity"), hook_height=last("hook_height"),
        tractive_effort=last("tractive_effort"), e_opt=e_opt, H_opt=h_opt,
        T_D_opt=last("T_D_opt"), eccentricity_spread=spread("eccentricity"),
        hook_height_spread=spread("hook_height"), weight=vehicle_weight(env),
        td_range_e=None if ranges is None else ranges[0],
        td_range_H=None if ranges is None else ranges[1],
        optimum_is_line=optimum_is_line(env) if line is None else bool(line),
        cost=cost,
    )
