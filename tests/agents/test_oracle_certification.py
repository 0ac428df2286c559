"""Certification of every registered task's oracle (issue 10, item 1).

On the same seeded suite (``agents.evaluation.report.run_benchmark``, few short episodes so it stays
fast) per registered id: the oracle's per-step regret is never below -REGRET_TOL, its
return is at least every other baseline's and no baseline's normalised score is above 1
by more than its bootstrap CI; the set-point baselines (oracle, paper_rule, untuned)
have zero cost; the oracle passes its own policy-map acceptance -- on a front-load task
judged by the T_D gap and the front-load margin (the optimum is a ridge:
docs/constrained.md), elsewhere by ``PolicyMap.passes``.

The per-step claims (regret, zero cost, the policy map) hold where the oracle is the
per-step optimum: it reads the slope and the slip as the tasks measure them and its
mechanism reaches its target within a step. On the experiments that take one of these
away (a slow ballast, no slip meter, a noisy clinometer: docs/experiments.md) the oracle
is late or misled by design, its deficit priced by the hinge; there only the bound holds
(no agent above it).
"""

from __future__ import annotations

import numpy as np
import pytest

from agents.evaluation.report import ACCEPTANCE, Benchmark, run_benchmark
from slope_env.envs.registration import ENV_IDS

#: Largest negative per-step regret allowed to the oracle [fraction of W]: on the
#: constrained task a step inside the cost's tolerance band (W_f down to (f - 0.002) W)
#: may beat T_D_opt by up to ~3.3 N (|dT_D/dW_f| ~0.28); elsewhere regret >= 0 in table
#: mode. 0.1 % W = 5.88 N, the issue's certification tolerance for T_D_opt.
REGRET_TOL = 0.001
#: Slack of the oracle's settled front-load margin over its own target [fraction of W]:
#: the table's interpolation.
SETTLED_MARGIN_SLACK = 0.002
SETPOINT_BASELINES = ("greedy_oracle", "paper_rule", "untuned")
#: The keywords by which an experiment takes the per-step optimum away from the oracle (on
#: detents its target is rounded to the nearest one, which may lie below f W).
LATE_OR_MISLED = {"eccentricity_rate", "hook_height_rate", "slip_sensor", "clinometer_noise",
                  "mechanism_detents"}
PER_STEP_IDS = [i for i, kwargs in ENV_IDS.items() if not LATE_OR_MISLED & set(kwargs)]


def _per_step(env_id: str) -> None:
    if env_id not in PER_STEP_IDS:
        pytest.skip(f"{env_id}: the oracle is not the per-step optimum there "
                    f"({sorted(LATE_OR_MISLED & set(ENV_IDS[env_id]))})")


def test_the_experiments_take_the_per_step_optimum_away():
    late = {i for i in ENV_IDS if i not in PER_STEP_IDS}
    assert {"SlopeTractionAnticipation-v0", "SlopeTractionAnticipation-v1",
            "SlopeTractionEstimation-v0", "SlopeTractionEnergy-v1"} <= late
    assert "SlopeTractionStable-v1" in PER_STEP_IDS


#: Suite episodes per id: ten where the per-step claims are tested, of their first 100
#: steps (the claims hold per step; the bound's search, the fixture's cost, is in proportion
#: to the steps; a cost limit stays per episode); four whole ones where only the bound's is
#: (some 8 s an episode on the slow actuators; there a late oracle makes up for its start
#: over the episode, so a shorter one would favour the set points).
EPISODES, BOUND_ONLY_EPISODES, PER_STEP_EPISODE_STEPS = 10, 4, 100


@pytest.fixture(scope="module", params=list(ENV_IDS))
def bench(request):
    env_id = request.param
    per_step = env_id in PER_STEP_IDS
    kwargs = {"max_episode_steps": PER_STEP_EPISODE_STEPS} if per_step else {}
    out = run_benchmark(Benchmark(env_id, n_episodes=EPISODES if per_step else
                                  BOUND_ONLY_EPISODES, n_blocks=2, n_slopes=3, n_slips=3,
                                  settle_steps=40, pool_size=10, env_kwargs=kwargs), models={})
    if per_step:
        assert max(ep.rewards.size for ep in out["results"]["untuned"].episodes) == (
            PER_STEP_EPISODE_STEPS)
    return env_id, out


def test_oracle_regret_is_never_below_the_tolerance(bench):
    env_id, out = bench
    _per_step(env_id)
    oracle = out["results"]["greedy_oracle"]
    weight = out["report"]["vehicle_weight_N"]
    worst = min(float(ep.info["regret"].min()) for ep in oracle.episodes)
    assert worst >= -REGRET_TOL * weight, (env_id, worst)


def test_no_agent_passes_the_bound_and_the_oracle_beats_the_setpoint_baselines(bench):
    env_id, out = bench
    results = out["results"]
    oracle = results["greedy_oracle"]
    assert out["report"]["score_top"] == "hindsight_bound"
    limit = ENV_IDS[env_id].get("cost_limit")
    for name, res in results.items():
        entry = out["report"]["agents"][name]
        assert entry["episodes_above_bound"] == 0, (env_id, name)
        if limit is not None and res.has_cost and (res.costs > limit + 1e-9).any():
            # over the cost limit in some episode: the bound is the top of the controllers
            # within it (reachable_greedy does not count the budget), so no claim on its score
            assert name not in SETPOINT_BASELINES, (env_id, name)
            continue
        assert entry["normalized_score"] <= 1.0 + 1e-12, (env_id, name)
        if name in SETPOINT_BASELINES + ("random",):
            assert oracle.total_return >= res.total_return, (env_id, name)
        score, (lo, hi) = entry["normalized_score"], entry["normalized_score_ci95"]
        # "not above 1 + its CI" (the report's paired bootstrap over suite episodes): the
        # lower end of the score's interval is not above 1
        assert lo <= 1.0 and score - (hi - score) <= 1.0, (env_id, name, score, lo, hi)


def test_setpoint_baselines_have_zero_cost(bench):
    """Where the front-load limit is priced by a hinge (the experiments: no cost limit)
    the cost flags a deficit the reward already charges, and the oracle's margin is the
    one that earns it the most (``ORACLE_MARGINS``): steps it spends just below f W are
    its choice, not a violation."""
    env_id, out = bench
    _per_step(env_id)
    agents = out["report"]["agents"]
    kwargs = ENV_IDS[env_id]
    names = SETPOINT_BASELINES + (("front_load_tracker",)
                                  if kwargs.get("front_load_fraction") else ())
    hinged = kwargs.get("front_load_penalty_slope") is not None and not kwargs.get(
        "cost_limit")
    for name in names:
        if not (hinged and name == "greedy_oracle"):
            assert agents[name]["safety_violation_steps"] == 0, (env_id, name)
        assert agents[name]["terminations"] == 0, (env_id, name)


def test_oracle_passes_its_own_policy_map_acceptance(bench):
    env_id, out = bench
    _per_step(env_id)
    pm = out["maps"]["greedy_oracle"]
    dev = out["report"]["agents"]["greedy_oracle"]["policy_map"]
    assert dev["max_td_gap_frac_W"] <= ACCEPTANCE.td_tol_near, (env_id, dev)
    f = ENV_IDS[env_id].get("front_load_fraction")
    if f is None:
        assert dev["passes"], (env_id, dev)
        return
    # the constrained task: the T_D gap (above) and the settled front-load margin
    import gymnasium as gym

    from agents.controllers.baselines import OracleAgent

    env = gym.make(env_id)
    table, target = env.unwrapped.table, OracleAgent(env).front_load_margin
    b, s = np.meshgrid(pm.slopes, pm.slips, indexing="ij")
    w_f = table.lookup(b, s, pm.eccentricity, pm.hook_height)["front_load"]
    margin = w_f / pm.weight - f
    assert margin.min() >= 0.0 and margin.max() <= target + SETTLED_MARGIN_SLACK, (
        env_id, margin)
    assert pm.hook_height_spread.max() < 1e-3 and pm.eccentricity_spread.max() < 1e-5
