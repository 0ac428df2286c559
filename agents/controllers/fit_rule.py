"""Fit the ``fitted_rule`` baseline's constants on an env id's training distribution.

``python -m agents.controllers.fit_rule --all`` (or ``--env ID``) writes
``agents/controllers/fitted_rules.yml``. The samples are training episodes only: the env
built with :func:`agents.environments.training_env_kwargs` (20-step episodes from a random
mechanism, piecewise-constant log-uniform slips) on seeds below
:data:`agents.environments.MAX_TRAINING_SEED`, never the held-out or suite seeds. The fit
is deterministic: the same seeds give the same constants.

Each fit runs two rounds: it collects episodes under a first guess (the paper's design, or
the front-load target of rigid-body statics), fits, collects again under the rule it fitted
(so the clinometer readings carry the body pitch the rule itself produces) and refits. The
model enters only through the env's response table, to score the samples offline; the rule
it produces reads the observation alone (:mod:`agents.controllers.fitted_rule`).
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from agents.controllers.fitted_rule import (
    FITTED_RULES_FILE,
    FrontLoadLineRule,
    HookSwitchRule,
    Rule,
    rule_to_data,
    write_rules_file,
)
from agents.environments import MAX_TRAINING_SEED, register_envs, training_env_kwargs
from slope_env.envs import action_toward

#: training episodes per collection round (seeds ``round * N + k``)
N_EPISODES = 4096
#: the degree of the switching curve m0(slip) (5 coefficients)
SWITCH_DEGREE = 4
#: slip bins in which the best switching slope is found before the curve is fitted
SWITCH_BINS = 48
#: the hook heights [cm] tried for the front-load line (above 27.5 cm the line needs e
#: beyond the range on flat ground; measured: docs/agents.md)
LINE_HOOK_HEIGHTS = tuple(2.5 * k for k in range(13))
#: the degrees of P and Q in the front-load line e = P(slip) + Q(slip) m
LINE_OFFSET_DEGREE, LINE_SLOPE_DEGREE = 4, 1
#: the shares of training samples allowed below f W at the line's targets (its margin)
LINE_QUANTILES = (1e-3, 3e-4, 1e-4)
#: the share of the cost limit (per step: ``env.cost_limit_for(1)``) that the kept line may
#: spend below f W on its settled training steps (0.2 of 2 per 200 steps: 0.002)
LINE_COST_SHARE = 0.2


@dataclass
class Samples:
    """One collection round: what the controller read, and the true state it acted in."""

    measured_slope: np.ndarray  # clinometer [rad]
    measured_slip: np.ndarray  # slip meter [-]
    slope: np.ndarray  # terrain slope [rad]
    slip: np.ndarray  # slip ratio [-]
    soil: np.ndarray  # soil index (0 without a random soil)
    front_load: np.ndarray  # W_f at the mechanism the controller set [N]
    settled: np.ndarray  # the mechanism has reached its target at least once this episode
    reward: np.ndarray  # the env's reward of the step


def admissible_box(setup: Any) -> tuple[tuple[float, float], tuple[float, float]]:
    """((e_lo, e_hi), (H_lo, H_hi)) a rule may use: the safety box where leaving it is
    penalised (the wide task), else the mechanism's range."""
    e_range, h_range = tuple(setup.eccentricity_range), tuple(setup.hook_height_range)
    if setup.can_leave_box:
        (e0, e1), (h0, h1) = setup.safety_eccentricity_range, setup.safety_hook_height_range
        e_range = (max(e_range[0], e0), min(e_range[1], e1))
        h_range = (max(h_range[0], h0), min(h_range[1], h1))
    return e_range, h_range


def make_training_vector_env(env_id: str, n: int) -> gym.vector.VectorEnv:
    register_envs()
    return gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point",
                        **training_env_kwargs(env_id))


def collect(env_id: str, targets: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]],
            seed: int, n_episodes: int = N_EPISODES) -> Samples:
    """``n_episodes`` training episodes (seeds ``seed … seed + n_episodes − 1``) under the
    set-point controller steering to ``targets(obs)``."""
    if not 0 <= seed or seed + n_episodes > MAX_TRAINING_SEED:
        raise ValueError(f"seeds {seed}..{seed + n_episodes - 1} leave the training range "
                         f"[0, {MAX_TRAINING_SEED})")
    venv = make_training_vector_env(env_id, n_episodes)
    try:
        s = venv.unwrapped.setup
        obs, _ = venv.reset(seed=seed)
        rows: dict[str, list[np.ndarray]] = {k: [] for k in Samples.__dataclass_fields__}
        settled = np.zeros(n_episodes, dtype=bool)
        for _ in range(int(training_env_kwargs(env_id).get("max_episode_steps", 200))):
            # a rule reads the slip where the slip meter would be: without one (slip_sensor
            # "speeds"), the slip the two speed readings give
            obs = obs.astype(np.float64)
            obs[:, 1] = venv.unwrapped.measured_slip(obs)
            e_t, h_t = targets(obs)
            e_t = np.clip(e_t, *s.eccentricity_range)
            h_t = np.clip(h_t, *s.hook_height_range)
            settled |= ((np.abs(e_t - obs[:, 2]) <= s.eccentricity_rate)
                        & (np.abs(h_t - obs[:, 3]) <= s.hook_height_rate))
            action = action_toward(s, obs[:, 2], obs[:, 3], e_t, h_t)
            new_obs, reward, _, _, info = venv.step(action.astype(np.float32))
            rows["measured_slope"].append(obs[:, 0].copy())
            rows["measured_slip"].append(obs[:, 1].copy())
            rows["slope"].append(np.asarray(info["slope"], dtype=np.float64))
            rows["slip"].append(np.asarray(info["slip_ratio"], dtype=np.float64))
            rows["soil"].append(np.asarray(info.get("soil_index", np.zeros(len(obs))),
                                           dtype=np.int64))
            rows["front_load"].append(np.asarray(info["front_load"], dtype=np.float64))
            rows["settled"].append(settled.copy())
            rows["reward"].append(np.asarray(reward, dtype=np.float64))
            obs = new_obs
    finally:
        venv.close()
    return Samples(**{k: np.concatenate(v) for k, v in rows.items()})


def lookup(setup: Any, samples: Samples, channel: str, e: np.ndarray, h: np.ndarray
           ) -> np.ndarray:
    """``channel`` of the table of each sample's soil at its true state and (e, H)."""
    e = np.broadcast_to(e, samples.slope.shape)
    h = np.broadcast_to(h, samples.slope.shape)
    if setup.pool is None:
        return setup.table.lookup(samples.slope, samples.slip, e, h)[channel]
    out = np.empty(samples.slope.shape)
    for soil in np.unique(samples.soil):
        rows = samples.soil == soil
        out[rows] = setup.pool.table(int(soil)).lookup(
            samples.slope[rows], samples.slip[rows], e[rows], h[rows])[channel]
    return out


# ---------------------------------------------------------------------------- hook switch
def fit_switch_curve(samples: Samples, gain: np.ndarray, degree: int = SWITCH_DEGREE,
                     bins: int = SWITCH_BINS) -> tuple[float, ...]:
    """The coefficients c_0..c_degree of m0(slip): in each slip bin (equal counts) the
    clinometer reading below which raising the hook gains the most in total (``gain`` = T_D
    high − T_D low per sample), then a least-squares polynomial through the bins' values
    weighted by what the choice is worth there."""
    slip, m = samples.measured_slip, samples.measured_slope
    edges = np.quantile(slip, np.linspace(0.0, 1.0, bins + 1))
    centres, thresholds, weights = [], [], []
    for lo, hi in zip(edges[:-1], edges[1:], strict=True):
        rows = (slip >= lo) & (slip <= hi)
        order = np.argsort(m[rows], kind="stable")
        ms, total = m[rows][order], np.concatenate([[0.0], np.cumsum(gain[rows][order])])
        k = int(np.argmax(total))  # hook high for the k lowest readings
        below = ms[k - 1] if k > 0 else ms[0] - 1e-3
        above = ms[k] if k < len(ms) else ms[-1] + 1e-3
        centres.append(float(np.median(slip[rows])))
        thresholds.append(0.5 * (below + above))
        weights.append(float(np.sum(np.abs(gain[rows]))) + 1e-9)
    fit = np.polynomial.polynomial.Polynomial.fit(
        centres, thresholds, degree, w=np.sqrt(weights))
    return tuple(float(c) for c in fit.convert().coef)


def fit_hook_switch(env_id: str, n_episodes: int = N_EPISODES) -> tuple[Rule, dict[str, Any]]:
    venv = make_training_vector_env(env_id, 1)
    setup = venv.unwrapped.setup
    venv.close()
    (_, e_hi), (h_lo, h_hi) = admissible_box(setup)
    rule = HookSwitchRule(e_hi, h_hi, h_lo, (np.inf,))  # round 1: the paper's design
    for round_ in range(2):
        samples = collect(env_id, lambda obs, r=rule: r.targets(obs[:, 0], obs[:, 1]),
                          seed=round_ * n_episodes, n_episodes=n_episodes)
        gain = (lookup(setup, samples, "tractive_effort", e_hi, h_hi)
                - lookup(setup, samples, "tractive_effort", e_hi, h_lo))
        rule = HookSwitchRule(e_hi, h_hi, h_lo, fit_switch_curve(samples, np.nan_to_num(gain)))
    return rule, {"seeds": [0, 2 * n_episodes - 1], "samples_per_round": samples.slope.size}


# ---------------------------------------------------------------------------- front-load line
def eccentricity_at_front_load(setup: Any, samples: Samples, h: float, front_load: float,
                               iterations: int = 6) -> np.ndarray:
    """The e [-] at which the table's W_f equals ``front_load`` [N] at each sample's true
    state, clipped to the mechanism's range: Newton steps from rigid-body statics (W_f
    falls with e and is piecewise linear in it on the table, so a few steps land on it)."""
    cg_ratio = float(setup.model.vehicle.cg_height) / float(setup.model.vehicle.wheelbase)
    share = front_load / setup.weight
    e = 0.5 - (share + cg_ratio * np.sin(samples.slope)) / np.cos(samples.slope)
    lo, hi = setup.eccentricity_range
    de = 1e-4
    for _ in range(iterations):
        e = np.clip(e, lo + de, hi)
        w0 = lookup(setup, samples, "front_load", e, h)
        w1 = lookup(setup, samples, "front_load", e - de, h)
        e = e + (w0 - front_load) / np.maximum((w1 - w0) / de, 1e-9)
    return np.clip(e, lo, hi)


def fit_line(setup: Any, samples: Samples, h: float, quantile: float) -> FrontLoadLineRule:
    """e = P(slip) + Q(slip) m (degrees :data:`LINE_OFFSET_DEGREE`, :data:`LINE_SLOPE_DEGREE`)
    through the e at which W_f = f W (least squares), lowered until ``quantile`` of the
    samples lie above that e."""
    f_w = setup.front_load_fraction * setup.weight
    e_star = eccentricity_at_front_load(setup, samples, h, f_w)
    m, slip = samples.measured_slope, samples.measured_slip
    x = np.stack([slip**k for k in range(LINE_OFFSET_DEGREE + 1)]
                 + [m * slip**k for k in range(LINE_SLOPE_DEGREE + 1)], axis=1)
    coef, *_ = np.linalg.lstsq(x, e_star, rcond=None)
    coef[0] += float(np.quantile(e_star - x @ coef, quantile))
    n = LINE_OFFSET_DEGREE + 1
    return FrontLoadLineRule(h, tuple(float(c) for c in coef[:n]),
                             tuple(float(c) for c in coef[n:]))


def mean_tractive_effort_at_targets(setup: Any, rule: Rule, samples: Samples,
                                    hinged: bool = False) -> float:
    """The table's mean T_D [N] at the samples' true states with (e, H) on the rule's
    targets: seeded episodes share their slopes and slips whatever the controller, so
    this compares rules on the same states (the T_D of a rollout also carries the ramps).
    ``hinged``: T_D minus the hinge on the front-load deficit, the task's reward [N]."""
    e, h = rule.targets(samples.measured_slope, samples.measured_slip)
    e = np.clip(e, *setup.eccentricity_range)
    h = np.clip(h, *setup.hook_height_range)
    td = lookup(setup, samples, "tractive_effort", e, h)
    if hinged:
        deficit = setup.front_load_threshold - lookup(setup, samples, "front_load", e, h)
        td = td - setup.front_load_penalty_slope * np.maximum(deficit, 0.0)
    return float(np.nanmean(td))


def fit_front_load_line(env_id: str, n_episodes: int = N_EPISODES
                        ) -> tuple[Rule, dict[str, Any]]:
    """For each hook height of :data:`LINE_HOOK_HEIGHTS` and margin quantile of
    :data:`LINE_QUANTILES`: the line fitted under statics' targets, then refitted under its
    own; kept: the one with the most T_D at its targets on a third set of training
    episodes run under it (:func:`mean_tractive_effort_at_targets`) among those whose
    steps there, once the mechanism has first reached its target, are below f W at most
    :data:`LINE_COST_SHARE` of the cost limit's share of steps (after a jump of the slip
    the rate limit holds e above its new target for a step or two, so the margin at the
    targets alone does not bound it). Where moves cost energy (a ``mechanism_drive``) the
    one kept is the one with the most reward per step on those episodes' rollouts instead:
    the reward carries the moves' energy, which the targets alone do not."""
    venv = make_training_vector_env(env_id, 1)
    setup = venv.unwrapped.setup
    # a limit priced by a hinge (no cost limit): the line with the most reward at its
    # targets, T_D − k max(0, f W − W_f), whatever its share below f W
    hinged = setup.cost_limit is None and setup.front_load_penalty_slope is not None
    max_below = np.inf if hinged else LINE_COST_SHARE * venv.unwrapped.cost_limit_for(1)
    priced_moves = setup.mechanism_drive is not None
    venv.close()
    f_w = setup.front_load_fraction * setup.weight

    def statics(obs: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
        cg_ratio = float(setup.model.vehicle.cg_height) / float(setup.model.vehicle.wheelbase)
        m = obs[:, 0]
        e = 0.5 - (setup.front_load_fraction + cg_ratio * np.sin(m)) / np.cos(m)
        return e, np.full(len(m), h)

    best: tuple[float, Rule] | None = None
    trials = []
    for h in LINE_HOOK_HEIGHTS:
        first = collect(env_id, lambda obs, h=h: statics(obs, h), seed=0, n_episodes=n_episodes)
        for q in LINE_QUANTILES:
            rule = fit_line(setup, first, h, q)
            own = collect(env_id, lambda obs, r=rule: r.targets(obs[:, 0], obs[:, 1]),
                          seed=n_episodes, n_episodes=n_episodes)
            rule = fit_line(setup, own, h, q)
            check = collect(env_id, lambda obs, r=rule: r.targets(obs[:, 0], obs[:, 1]),
                            seed=2 * n_episodes, n_episodes=n_episodes)
            mean_td = mean_tractive_effort_at_targets(setup, rule, check, hinged)
            below = (float((check.front_load[check.settled] < f_w).mean())
                     if check.settled.any() else 1.0)
            trials.append({"hook_height": h, "quantile": q, "mean_T_D_N": round(mean_td, 3),
                           "mean_reward": round(float(check.reward.mean()), 6),
                           "share_below_f_W": round(below, 6),
                           "settled_steps": int(check.settled.sum())})
            score = float(check.reward.mean()) if priced_moves else mean_td
            if below <= max_below and (best is None or score > best[0]):
                best = (score, rule)
    if best is None:
        raise RuntimeError(f"{env_id}: no front-load line keeps W_f >= f W on all but "
                           f"{max_below} of its training steps")
    return best[1], {"seeds": [0, 3 * n_episodes - 1],
                     "max_share_below_f_W": None if hinged else max_below,
                     "trials": trials}


def fit_rule(env_id: str, n_episodes: int = N_EPISODES) -> tuple[Rule, dict[str, Any]]:
    """The fitted rule of ``env_id`` and its fit record: the front-load line on a
    front-load-constrained id, the hook switch on every other."""
    venv = make_training_vector_env(env_id, 1)
    constrained = venv.unwrapped.setup.front_load_fraction is not None
    venv.close()
    fit = fit_front_load_line if constrained else fit_hook_switch
    rule, record = fit(env_id, n_episodes)
    return rule, {**record, "episodes_per_round": n_episodes,
                  "env_kwargs": training_env_kwargs(env_id)}


def main(argv: list[str] | None = None) -> int:
    from slope_env.envs.registration import ENV_IDS

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    which = parser.add_mutually_exclusive_group(required=True)
    which.add_argument("--env", nargs="+", choices=sorted(ENV_IDS), help="env ids to fit")
    which.add_argument("--all", action="store_true", help="every registered SlopeTraction id")
    parser.add_argument("--episodes", type=int, default=N_EPISODES,
                        help="training episodes per collection round")
    parser.add_argument("--output", type=Path, default=FITTED_RULES_FILE)
    args = parser.parse_args(argv)
    entries = {}
    for env_id in (sorted(ENV_IDS) if args.all else args.env):
        rule, record = fit_rule(env_id, args.episodes)
        entries[env_id] = {**rule_to_data(rule), "fit": record}
        print(f"{env_id}: {rule}")
    write_rules_file(entries, args.output)
    print(f"wrote {args.output}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
