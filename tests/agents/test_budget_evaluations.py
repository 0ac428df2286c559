"""The benchmark suite at equal env-step budgets during training: the callback fires at the
first step count at or past each budget (steps come in chunks of n_envs), its file
round-trips, a resumed run writes the same file, and the scores are the suite's."""

from __future__ import annotations

import json

import numpy as np
import pytest
from agent_helpers import StopAt, max_difference, pendulum_config, policy_parameters

from agents.controllers.baselines import make_baseline
from agents.environments import make_env
from agents.evaluation.rollouts import EnvPool
from agents.evaluation.statistics import gain_over_paper_rule, normalized_score
from agents.evaluation.suite import VectorSuite, bound_returns, evaluate_on_suite, suite_seeds
from agents.runs.files import (
    BUDGET_EVALUATIONS_FILE,
    ModelLoadError,
    read_budget_evaluations,
    write_budget_evaluations,
)
from agents.training.checkpoints import latest_checkpoint
from agents.training.trainer import train

TASK = "SlopeTraction-v0"
N_ENVS = 3  # odd: the step count moves in chunks of 3, so most budgets fall inside a chunk
YAML = f"""\
{TASK}:
  n_envs: {N_ENVS}
  n_timesteps: 1536
  policy: 'MlpPolicy'
  normalize: "dict(norm_obs=True, norm_reward=True)"
  n_steps: 64
  batch_size: 96
  n_epochs: 2
  gamma: 0.0
  learning_rate: lin_1e-3
  policy_kwargs: "dict(log_std_init=-0.5, net_arch=dict(pi=[16], vf=[16]))"
"""


def _config(tmp_path, out, **kw):
    hp = tmp_path / "ppo.yml"
    hp.write_text(YAML)
    defaults = dict(env_id=TASK, eval_freq=10**9, n_eval_episodes=1, checkpoint_freq=576,
                    budget_episodes=4)
    defaults.update(kw)
    return pendulum_config(out, hp, **defaults)


def _strip_times(data):
    """The file without its wall-clock entries (the only ones a rerun may change)."""
    out = {k: v for k, v in data.items() if not k.endswith("wall_time_s")}
    out["evaluations"] = [{k: v for k, v in e.items() if not k.endswith("wall_time_s")}
                          for e in data["evaluations"]]
    return out


def test_each_budget_is_evaluated_at_the_first_step_count_at_or_past_it(tmp_path):
    budgets = [100, 250, 251, 255, 1000, 10**6]  # 250 and 251 fall in one 3-step chunk
    run = train(_config(tmp_path, tmp_path / "a", budgets=budgets))
    data = read_budget_evaluations(run)
    evals = data["evaluations"]
    # the first multiple of n_envs at or past each budget; 10**6 > the run's 1536 steps
    assert [(e["budget"], e["timesteps"]) for e in evals] == [
        (100, 102), (250, 252), (251, 252), (255, 255), (1000, 1002)]
    # one evaluation served both budgets of the chunk
    assert evals[1]["returns"] == evals[2]["returns"]
    assert evals[1]["eval_wall_time_s"] == evals[2]["eval_wall_time_s"]
    # scored as the suite scores: suite totals against the bound and the paper's rule
    refs = data["references"]
    assert data["suite"]["top"] == "hindsight_bound"
    assert data["suite"]["seeds"] == [int(s) for s in suite_seeds(4)[[0, -1]]]
    top = bound_returns(TASK, suite_seeds(4))
    assert refs["top"] == pytest.approx(float(top.sum()), abs=1e-12)
    for e in evals:
        assert len(e["returns"]) == 4
        total = sum(e["returns"])
        assert e["gain_over_paper_rule"] == pytest.approx(
            gain_over_paper_rule(total, refs["top"], refs["paper_rule"]), abs=1e-12)
        assert e["normalized_score"] == pytest.approx(
            normalized_score(total, refs["top"], refs["untuned"]), abs=1e-12)
    # the policy learns between budgets: the returns are not all one policy's
    assert len({tuple(e["returns"]) for e in evals}) > 2


def test_budget_evaluations_do_not_change_training_and_resume_keeps_them(tmp_path):
    budgets = [100, 700, 1000]
    plain = train(_config(tmp_path, tmp_path / "plain"))
    assert not (plain / BUDGET_EVALUATIONS_FILE).exists()
    straight = train(_config(tmp_path, tmp_path / "a", budgets=budgets))
    # the evaluations read the policy and the live statistics, and draw nothing
    assert max_difference(policy_parameters(plain), policy_parameters(straight)) == 0.0

    cfg = _config(tmp_path, tmp_path / "b", budgets=budgets)
    resumed = train(cfg, callbacks=[StopAt(800)])
    assert latest_checkpoint(resumed)["timesteps"] == 576
    before = read_budget_evaluations(resumed)["evaluations"]
    # the interrupted run had evaluated budget 700 after its last checkpoint
    assert [(e["budget"], e["timesteps"]) for e in before] == [(100, 102), (700, 702)]
    cfg.resume = True
    train(cfg)
    a, b = (json.loads((r / BUDGET_EVALUATIONS_FILE).read_text()) for r in (straight, resumed))
    assert [e["budget"] for e in b["evaluations"]] == budgets
    assert _strip_times(a) == _strip_times(b)
    assert max_difference(policy_parameters(straight), policy_parameters(resumed)) == 0.0


def test_the_budget_file_round_trips_and_a_damaged_one_is_refused(tmp_path):
    record = {"env_id": TASK, "suite": {"n_episodes": 2}, "references": {"top": 1.0},
              "evaluations": [{"budget": 10, "timesteps": 12, "returns": [0.5, 0.25],
                               "costs": [None, 0.0], "gain_over_paper_rule": float("nan")}]}
    write_budget_evaluations(tmp_path, record)
    back = read_budget_evaluations(tmp_path)
    assert back["format"] == "slope_env.budget_evaluations/1"
    assert back["evaluations"][0]["returns"] == [0.5, 0.25]
    assert np.isnan(back["evaluations"][0]["gain_over_paper_rule"])
    assert {k: v for k, v in back.items() if k != "format"}.keys() == record.keys()
    assert read_budget_evaluations(tmp_path / "nothing") is None
    path = tmp_path / BUDGET_EVALUATIONS_FILE
    early = {"format": "slope_env.budget_evaluations/1",
             "evaluations": [{"budget": 10, "timesteps": 9}]}  # evaluated before its budget
    for text in ('{"format": "slope_env.budget_evaluations/1", "evaluations": [{"budg',
                 json.dumps({"evaluations": []}),  # no format tag: foreign
                 json.dumps(early)):
        path.write_text(text)
        with pytest.raises(ModelLoadError, match=BUDGET_EVALUATIONS_FILE):
            read_budget_evaluations(tmp_path)


def test_bad_budgets_are_refused_before_anything_is_written(tmp_path):
    for bad in ([0], [-5], [1.5], [True]):
        with pytest.raises(ValueError, match="budget"):
            train(_config(tmp_path, tmp_path / "x", budgets=bad))
    assert not (tmp_path / "x").exists()


def test_the_vectorised_suite_scores_as_the_suite_does():
    """VectorSuite (one native vector env) against evaluate_on_suite (single envs): the same
    episodes, returns within the vector env's float32 interpolation."""
    n = 10
    seeds = suite_seeds(n)
    suite = VectorSuite(TASK, n)
    pool = EnvPool(TASK, n)
    try:
        env = make_env(TASK)
        rule = make_baseline("fitted_rule", env)
        vec = suite.score(rule)
        single = evaluate_on_suite(rule, "fitted_rule", pool, seeds)
        np.testing.assert_allclose(vec["returns"], single.returns, rtol=0, atol=1e-5)
        paper = evaluate_on_suite(make_baseline("paper_rule", env), "paper_rule", pool, seeds)
        top = bound_returns(TASK, seeds)
        assert vec["gain_over_paper_rule"] == pytest.approx(gain_over_paper_rule(
            single.total_return, top.sum(), paper.total_return), abs=1e-4)
        assert 0.0 < vec["gain_over_paper_rule"] < 1.0
    finally:
        suite.close()
        pool.close()
