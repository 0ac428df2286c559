"""The search behind the experiments' parameters: how much headroom each candidate leaves.

For each candidate task (an id and keywords), on the first ``n`` seeded suite episodes:
the hindsight search's lower value (the return of a replayed action sequence: a controller
that knows the route reaches it), and the returns of ``greedy_oracle``, ``reachable_greedy``
(the best next step the rates reach), ``fitted_rule``, ``paper_rule`` and ``untuned``. The
gain of a controller is (R − R_paper) / (R_lower − R_paper): 1 at the lower value, 0 at the
paper's rule. A candidate discriminates when the per-step baselines' gains are well below 1
(a learner has room to beat them) and the lower value well above the paper's rule (there
is something to learn).

    python -m agents.evaluation.experiment_search --episodes 20 \
        --output docs/experiments/search.json

The candidates are listed in :data:`CANDIDATES`; docs/experiments.md records what each
gave.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from agents.controllers.baselines import DeadBandAgent, make_baseline
from agents.evaluation.rollouts import EnvPool
from agents.evaluation.suite import suite_seeds
from slope_env.envs.registration import ENV_IDS

#: The constrained task with its front-load limit priced by a hinge (no episode budget).
HINGE_BASE = {"cost_limit": None, "front_load_penalty_slope": 1.0}
BASE_ID = "SlopeTractionStable-v1"
ANTICIPATION_V0 = "SlopeTractionAnticipation-v0"
ANTICIPATION_V2 = "SlopeTractionAnticipation-v2"
#: the terrain map's distances of anticipation v3: every 25 cm to 400 cm ahead [cm]
MAP_EVERY_25_CM = list(ENV_IDS["SlopeTractionAnticipation-v3"]["preview_distances"])

#: name -> (env id, keywords over the id's, lattice steps per rate of the lower search).
CANDIDATES: dict[str, tuple[str, dict[str, Any], tuple[int, int]]] = {
    "hinge": (BASE_ID, dict(HINGE_BASE), (4, 7)),
    "slow3_knot250": (BASE_ID, dict(HINGE_BASE, eccentricity_rate=1 / 180), (2, 7)),
    "slow10_knot250": (BASE_ID, dict(HINGE_BASE, eccentricity_rate=1 / 600), (1, 7)),
    "slow10_knot100": (BASE_ID, dict(HINGE_BASE, eccentricity_rate=1 / 600,
                                     terrain_knot_spacing=100.0), (1, 7)),
    "slow3_knot100": (BASE_ID, dict(HINGE_BASE, eccentricity_rate=1 / 180,
                                    terrain_knot_spacing=100.0), (2, 7)),
    "anticipation": ("SlopeTractionAnticipation-v0", {}, (1, 7)),
    "noise_0.02": (BASE_ID, dict(HINGE_BASE, clinometer_noise=0.02, slip_sensor="speeds",
                                 wheel_speed_noise=0.2, ground_speed_noise=0.5), (4, 7)),
    "estimation": ("SlopeTractionEstimation-v0", {}, (4, 7)),
    # energy: moves of the mechanism cost energy (slope_env.model.mechanism_drive); the
    # drive's defaults (greased rolling guides, a ball screw), then less efficient drives
    # and sliding guides (docs/experiments.md, "Energy")
    "drive_default": (BASE_ID, dict(HINGE_BASE, mechanism_drive={}), (4, 7)),
    "drive_eta0.4": (BASE_ID, dict(HINGE_BASE, mechanism_drive={"efficiency": 0.4}), (4, 7)),
    "drive_mu0.15_eta0.4": (BASE_ID, dict(HINGE_BASE, mechanism_drive={
        "ballast_friction": 0.15, "efficiency": 0.4}), (4, 7)),
    "drive_mu0.15_eta0.3": (BASE_ID, dict(HINGE_BASE, mechanism_drive={
        "ballast_friction": 0.15, "efficiency": 0.3}), (4, 7)),
    "energy": ("SlopeTractionEnergy-v0", {}, (4, 7)),
    # v1: the same drive, the mechanism on detents (the bound exact: docs/bound.md)
    "energy_detents": ("SlopeTractionEnergy-v1", {}, (2, 7)),
    "drive_mu0.15_eta0.25": (BASE_ID, dict(HINGE_BASE, mechanism_drive={
        "ballast_friction": 0.15, "efficiency": 0.25}), (4, 7)),
    # anticipation v1: on v0 (the slow ballast, the map) the hook slowed too (a rate that
    # is a whole number of lattice steps: 0.5 cm = 1/10 of the table's 5 cm, 1.25 = 3 steps
    # of 5/12 cm), the hinge steepened (k N of reward per N of W_f short) and the knots
    # closer (docs/experiments.md, "Anticipation")
    "hook0.5_k1": (ANTICIPATION_V0, dict(hook_height_rate=0.5), (1, 1)),
    "hook0.5_k3": (ANTICIPATION_V0, dict(hook_height_rate=0.5,
                                         front_load_penalty_slope=3.0), (1, 1)),
    "hook0.5_k5": (ANTICIPATION_V0, dict(hook_height_rate=0.5,
                                         front_load_penalty_slope=5.0), (1, 1)),
    "hook3.5_k3": (ANTICIPATION_V0, dict(front_load_penalty_slope=3.0), (1, 7)),
    "hook1.25_k3": (ANTICIPATION_V0, dict(hook_height_rate=1.25,
                                          front_load_penalty_slope=3.0), (1, 3)),
    "hook0.5_k3_knot150": (ANTICIPATION_V0, dict(hook_height_rate=0.5,
                                                 front_load_penalty_slope=3.0,
                                                 terrain_knot_spacing=150.0), (1, 1)),
    "anticipation_v1": ("SlopeTractionAnticipation-v1", {}, (1, 1)),
    # anticipation v3 (docs/experiments.md, "What the map carries, and anticipation v3"):
    # v2 with the slip constant through an episode (the future then the terrain's alone),
    # then the map every 25 cm, then closer knots
    "v2_slip_constant": (ANTICIPATION_V2, dict(slip_mode="constant"), (1, 1)),
    "v2_slip_constant_map25": (ANTICIPATION_V2, dict(slip_mode="constant",
                                                     preview_distances=MAP_EVERY_25_CM), (1, 1)),
    "v2_slip_constant_map25_knot150": (ANTICIPATION_V2, dict(
        slip_mode="constant", preview_distances=MAP_EVERY_25_CM, terrain_knot_spacing=150.0),
        (1, 1)),
    "v2_slip_constant_map25_knot100": (ANTICIPATION_V2, dict(
        slip_mode="constant", preview_distances=MAP_EVERY_25_CM, terrain_knot_spacing=100.0),
        (1, 1)),
    "anticipation_v3": ("SlopeTractionAnticipation-v3", {}, (1, 1)),
}

#: the margins (fractions of W) the oracle's own margin is chosen from
MARGINS = (0.0, 0.0005, 0.001, 0.002, 0.004, 0.008, 0.012, 0.016)
#: training seeds of the margin fit (below the suite's, never the suite)
MARGIN_SEEDS = tuple(range(100, 132))


def fit_margin(env_id: str, agent: str = "greedy_oracle") -> tuple[float, dict[str, float]]:
    """The front-load margin of :data:`MARGINS` that gives ``agent`` (``greedy_oracle`` or
    ``reachable_greedy``) the highest return on :data:`MARGIN_SEEDS` (and every margin's
    total)."""
    from agents.controllers.baselines import BASELINES

    cls = BASELINES[agent]
    pool = EnvPool(env_id, len(MARGIN_SEEDS))
    try:
        totals = {m: float(sum(e.rewards.sum() for e in pool.run(
            cls(pool.envs[0], front_load_margin=m), MARGIN_SEEDS))) for m in MARGINS}
    finally:
        pool.close()
    return max(totals, key=totals.get), {str(m): round(v, 4) for m, v in totals.items()}


BASELINE_NAMES = ("greedy_oracle", "reachable_greedy", "fitted_rule", "paper_rule",
                  "untuned")

#: the dead bands the greedy oracle's is chosen from where moves cost energy, as fractions
#: of each axis's rate (per step)
DEAD_BANDS = (0.0, 0.0625, 0.125, 0.25, 0.5, 1.0)


def dead_band_oracle(env: Any, band: float) -> DeadBandAgent:
    """The greedy oracle holding each axis while its target is within ``band`` of the
    axis's rate of the current setting (:class:`~agents.controllers.baselines.
    DeadBandAgent`)."""
    oracle = make_baseline("greedy_oracle", env)
    return DeadBandAgent(oracle, band * oracle.eccentricity_rate,
                         band * oracle.hook_height_rate)


def fit_dead_band(env_id: str, kwargs: dict[str, Any]) -> tuple[float, dict[str, float]]:
    """The band of :data:`DEAD_BANDS` that gives :func:`dead_band_oracle` the highest
    return on :data:`MARGIN_SEEDS` (and every band's total)."""
    pool = EnvPool(env_id, len(MARGIN_SEEDS), kwargs)
    try:
        totals = {b: float(sum(e.rewards.sum() for e in pool.run(
            dead_band_oracle(pool.envs[0], b), MARGIN_SEEDS))) for b in DEAD_BANDS}
    finally:
        pool.close()
    return max(totals, key=totals.get), {str(b): round(v, 4) for b, v in totals.items()}


def lower_returns(env_id: str, kwargs: dict[str, Any], seeds: np.ndarray,
                  per_rate: tuple[int, int]) -> np.ndarray:
    """The hindsight bound's ``lower`` on each seed: the replayed return of its best path
    (the node path, or that path refined off the lattice; :func:`slope_env.hindsight.
    hindsight_bound`)."""
    from slope_env.hindsight import hindsight_bound

    bounds = hindsight_bound(env_id, seeds, kwargs, per_rate, tightened=False)
    return np.array([b.lower for b in bounds])


def _energies(agent_name: str, episodes: list[Any]) -> dict[str, float]:
    """Where moves cost energy: the mean per episode of the moves' energy and of the
    drawbar work [N·cm] (``info["mechanism_energy"]``, ``info["drawbar_work"]``)."""
    if not episodes or "mechanism_energy" not in episodes[0].info:
        return {}
    return {f"{agent_name}_{key}_Ncm": float(np.mean([e.info[key].sum() for e in episodes]))
            for key in ("mechanism_energy", "drawbar_work")}


def measure(name: str, n_episodes: int) -> dict[str, Any]:
    env_id, kwargs, per_rate = CANDIDATES[name]
    seeds = suite_seeds(n_episodes)
    pool = EnvPool(env_id, min(n_episodes, 20), kwargs)
    out: dict[str, Any] = {"env_id": env_id, "env_kwargs": kwargs, "episodes": n_episodes}
    try:
        returns = {}
        for agent_name in BASELINE_NAMES:
            agent = make_baseline(agent_name, pool.envs[0])
            eps = pool.run(agent, seeds)
            returns[agent_name] = np.array([e.rewards.sum() for e in eps])
            out[f"{agent_name}_cost"] = float(np.mean([e.info["cost"].sum() for e in eps]))
            out.update(_energies(agent_name, eps))
        if pool.envs[0].unwrapped.mechanism_drive is not None:
            # where moves cost energy: the greedy oracle with the dead band it does best
            # with on training seeds (what holding still is worth)
            band, out["dead_band_totals"] = fit_dead_band(env_id, kwargs)
            out["dead_band"] = band
            eps = pool.run(dead_band_oracle(pool.envs[0], band), seeds)
            returns["greedy_oracle_dead_band"] = np.array([e.rewards.sum() for e in eps])
            out.update(_energies("greedy_oracle_dead_band", eps))
    finally:
        pool.close()
    t0 = time.process_time()
    returns["lower"] = lower_returns(env_id, kwargs, seeds, per_rate)
    out["bound_cpu_s"] = time.process_time() - t0
    paper, top = returns["paper_rule"].sum(), returns["lower"].sum()
    out["totals"] = {k: float(v.sum()) for k, v in returns.items()}
    out["gain"] = {k: float((v.sum() - paper) / (top - paper)) for k, v in returns.items()}
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m agents.evaluation.experiment_search",
                                     description=__doc__.split("\n\n")[0])
    parser.add_argument("--episodes", type=int, default=20)
    parser.add_argument("--candidates", nargs="+", default=list(CANDIDATES),
                        choices=list(CANDIDATES))
    parser.add_argument("--fit-margins", nargs="*", metavar="ID", default=None,
                        help="print the greedy oracle's and reachable_greedy's best margins "
                             "on these ids (none named: every experiment id)")
    parser.add_argument("--output", type=Path, default=None,
                        help="JSON file to write (merged with its existing entries)")
    args = parser.parse_args(argv)
    if args.fit_margins is not None:
        from slope_env.envs.registration import EXPERIMENTS

        for env_id in args.fit_margins or EXPERIMENTS.values():
            for agent in ("greedy_oracle", "reachable_greedy"):
                best, totals = fit_margin(env_id, agent)
                print(f"{env_id} {agent}: margin {best}  (returns {totals})", flush=True)
        return 0
    results = {}
    if args.output is not None and args.output.exists():
        results = json.loads(args.output.read_text())
    for name in args.candidates:
        r = measure(name, args.episodes)
        results[name] = r
        gains = " ".join(f"{k} {v:+.3f}" for k, v in r["gain"].items())
        print(f"{name:16s} {gains}  (bound {r['bound_cpu_s']:.0f} s)", flush=True)
        if args.output is not None:
            args.output.parent.mkdir(parents=True, exist_ok=True)
            args.output.write_text(json.dumps(results, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
