"""A plain predict function is scored like the equivalent built-in agent (issue 11)."""

from __future__ import annotations

import numpy as np
import pytest

from agents.controllers.custom import FunctionAgent
from agents.evaluation.report import Benchmark, run_benchmark


def hold_paper_design(obs):
    e, h = obs[:, 2].astype(np.float64), obs[:, 3].astype(np.float64)
    return np.stack([(1 / 6 - e) / (1 / 60), (35.0 - h) / 3.5], axis=1)


def test_a_function_agent_scores_as_the_paper_rule_it_reimplements():
    bench = Benchmark("SlopeTraction-v0", n_episodes=4, n_blocks=2, n_slopes=2, n_slips=2,
                      settle_steps=20, pool_size=4)
    out = run_benchmark(bench, {"mine": FunctionAgent(hold_paper_design, "mine")},
                        baselines=["greedy_oracle", "untuned", "paper_rule"])
    agents = out["report"]["agents"]
    mine, paper = agents["mine"], agents["paper_rule"]
    assert mine["mean_return"] == pytest.approx(paper["mean_return"], abs=1e-9)
    assert mine["mean_return"] < agents["greedy_oracle"]["mean_return"]


def test_a_policy_returning_the_wrong_shape_or_nan_is_named():
    bad = FunctionAgent(lambda obs: np.full((obs.shape[0] + 1, 2), 0.0), "broken")
    with pytest.raises(ValueError, match="broken"):
        bad.predict(np.zeros((3, 4), np.float32))
    with pytest.raises(ValueError, match="finite"):
        FunctionAgent(lambda obs: np.full((obs.shape[0], 2), np.nan)).predict(np.zeros((2, 4)))
    with pytest.raises(TypeError):
        FunctionAgent(3)
