"""The policy-map acceptance is consistent with the objective: T_D judged
everywhere (0.1 % W where |T_D_opt| > 1 % W, 0.5 % W elsewhere), e and H only where their
range moves T_D by more than that; on a task whose optimum is a line, never."""

from __future__ import annotations

import dataclasses
from types import SimpleNamespace

import numpy as np
import pytest

from agents.controllers.baselines import make_baseline
from agents.evaluation.policy_map import Acceptance, optimum_is_line, policy_map
from agents.evaluation.report import map_env_kwargs
from agents.evaluation.rollouts import EnvPool

ENV_ID = "SlopeTraction-v0"
RULE = Acceptance()


@pytest.fixture(scope="module")
def maps():
    pool = EnvPool(ENV_ID, 50, map_env_kwargs(ENV_ID, {}))
    env = pool.envs[0]
    out = {name: policy_map(make_baseline(name, env), pool, settle_steps=30)
           for name in ("greedy_oracle", "paper_rule")}
    out["table"] = env.unwrapped.table
    yield out
    pool.close()


def _cell(pm, slope_deg: float, slip: float) -> tuple[int, int]:
    return (int(np.argmin(np.abs(np.degrees(pm.slopes) - slope_deg))),
            int(np.argmin(np.abs(pm.slips - slip))))


def _plant_h(pm, table, cell, hook_height: float):
    """The map with H set at ``cell`` and T_D there what the env's table gives for it."""
    h, td = pm.hook_height.copy(), pm.tractive_effort.copy()
    i, j = cell
    h[i, j] = hook_height
    td[i, j] = float(table.lookup(pm.slopes[i], pm.slips[j], pm.eccentricity[i, j],
                                  hook_height)["tractive_effort"])
    return dataclasses.replace(pm, hook_height=h, tractive_effort=td)


def test_h_range_near_the_zero_line_is_as_measured(maps):
    pm = maps["greedy_oracle"]
    # at e = 1/6: 22.8 N at (2°, 0.05), 12.8 N at (6°, 0.40), 11.0 N at (3°, 0.10)
    for (deg, slip), newtons in {(2, 0.05): 22.8, (6, 0.40): 12.8, (3, 0.10): 11.0}.items():
        assert pm.td_range_H[_cell(pm, deg, slip)] == pytest.approx(newtons, abs=0.2)
    assert (pm.td_range_e > 0.01 * pm.weight).all()  # e matters at every cell


def test_the_oracle_passes_and_the_paper_rule_fails(maps):
    oracle, paper = RULE.judge(maps["greedy_oracle"]), RULE.judge(maps["paper_rule"])
    assert oracle["passes"] and oracle["max_td_gap_frac_W"] < 1e-6
    assert not paper["passes"] and not paper["td_ok"] and not paper["H_ok"]
    assert paper["max_td_gap_frac_W"] == pytest.approx(0.0276, abs=5e-4)


def test_a_wrong_h_where_it_matters_fails(maps):
    pm, table = maps["greedy_oracle"], maps["table"]
    _, judge_h = RULE.judged(pm)
    cell = _cell(pm, 2, 0.05)  # next to the T_D = 0 line, |T_D_opt| > 1 % W, H range 22.8 N
    assert judge_h[cell]
    wrong = 35.0 - pm.H_opt[cell]
    verdict = RULE.judge(_plant_h(pm, table, cell, wrong))
    assert not verdict["passes"] and not verdict["H_ok"] and not verdict["td_ok"]
    assert verdict["max_H_dev_cm"] == pytest.approx(35.0)


def test_a_wrong_h_where_it_does_not_matter_passes(maps):
    pm, table = maps["greedy_oracle"], maps["table"]
    _, judge_h = RULE.judged(pm)
    unjudged = np.argwhere(~judge_h)
    assert 0 < len(unjudged) < judge_h.size // 4  # the cells along the T_D = 0 line
    for i, j in unjudged:  # every one of them, H at the far end of its range
        wrong = 35.0 - pm.H_opt[i, j]
        verdict = RULE.judge(_plant_h(pm, table, (i, j), wrong))
        assert verdict["passes"], (np.degrees(pm.slopes[i]), pm.slips[j], verdict)
        assert verdict["max_td_gap_over_tolerance"] <= 1.0
    # (3°, 0.10): the whole H range moves T_D by 11 N < 0.5 % W = 29 N
    assert tuple(_cell(pm, 3, 0.10)) in {tuple(c) for c in unjudged}


def test_t_d_tolerances_leave_no_room_for_a_wrong_h(maps):
    """Where H is not judged the whole H range stays inside the T_D tolerance; where it is,
    a wrong H costs more than that tolerance (taking H to the other end of its range)."""
    pm, table = maps["greedy_oracle"], maps["table"]
    tol = RULE.td_tolerance(pm)
    _, judge_h = RULE.judged(pm)
    assert (pm.td_range_H[~judge_h] <= tol[~judge_h]).all()
    far = np.abs(pm.T_D_opt) > 0.01 * pm.weight
    assert set(np.unique(tol[far] / pm.weight)) == {0.001}
    assert set(np.unique(tol[~far] / pm.weight)) == {0.005}
    for i, j in np.argwhere(judge_h):
        other = 35.0 - pm.H_opt[i, j]
        lost = pm.T_D_opt[i, j] - float(table.lookup(pm.slopes[i], pm.slips[j], pm.e_opt[i, j],
                                                     other)["tractive_effort"])
        assert lost > tol[i, j] * 0.99, (np.degrees(pm.slopes[i]), pm.slips[j], lost)


def test_on_a_line_optimum_e_and_h_are_never_judged(maps):
    pm = maps["greedy_oracle"]
    h = pm.hook_height.copy()
    h[_cell(pm, 2, 0.05)] = 17.0  # T_D left at T_D_opt: on a line, another point of it
    on_line = dataclasses.replace(pm, hook_height=h, optimum_is_line=True)
    verdict = RULE.judge(on_line)
    assert verdict["passes"] and verdict["e_judged_points"] == verdict["H_judged_points"] == 0
    assert not RULE.judge(dataclasses.replace(on_line, optimum_is_line=False))["passes"]
    # the T_D gap is still judged
    td = pm.tractive_effort.copy()
    td[_cell(pm, 2, 0.05)] -= 0.002 * pm.weight
    assert not RULE.judge(dataclasses.replace(on_line, tractive_effort=td))["passes"]


def test_a_settled_state_with_a_cost_fails(maps):
    pm = maps["greedy_oracle"]
    assert pm.cost is not None and RULE.judge(pm)["cost_ok"]
    cost = pm.cost.copy()
    cost[0, 0] = 1.0
    verdict = RULE.judge(dataclasses.replace(pm, cost=cost))
    assert not verdict["passes"] and not verdict["cost_ok"]


def test_the_map_reads_a_line_optimum_off_the_env():
    def env(**attrs):
        return SimpleNamespace(unwrapped=SimpleNamespace(**attrs))

    assert not optimum_is_line(env())
    assert not optimum_is_line(env(front_load_fraction=None))
    assert optimum_is_line(env(front_load_fraction=0.2))  # SlopeTractionStable-v0
    assert optimum_is_line(env(optimum_is_line=True, front_load_fraction=None))
    assert not optimum_is_line(env(optimum_is_line=False, front_load_fraction=0.2))
