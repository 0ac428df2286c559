"""The scores that discriminate: gain over the paper's rule, steady-state regret, cost."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from agents.environments import make_env
from agents.evaluation.report import Benchmark, markdown_table, run_benchmark
from agents.evaluation.rollouts import EnvPool, Episode
from agents.evaluation.statistics import gain_over_paper_rule, relative_score_ci
from agents.evaluation.suite import evaluate_on_suite, ramp_steps, steady_state_regret, suite_seeds

ENV_ID = "SlopeTraction-v0"
CI_KEYS = {"normalized_score": "normalized_score_ci95",
           "gain_over_paper_rule": "gain_over_paper_rule_ci95",
           "steady_state_regret_N": "steady_state_regret_ci95_N"}


def test_ramp_steps_come_from_the_env_range_and_rates():
    env = make_env(ENV_ID)
    u = env.unwrapped
    e_lo, e_hi = u.eccentricity_range
    h_lo, h_hi = u.hook_height_range
    expected = max(int(np.ceil(round(max(e_hi, -e_lo) / u.eccentricity_rate, 9))),
                   int(np.ceil(round(h_hi / u.hook_height_rate, 9))))
    assert ramp_steps(env, 0.0, 0.0) == expected
    # from one corner, the far corner is twice as far in e
    assert ramp_steps(env, e_hi, h_hi) == int(np.ceil(round((e_hi - e_lo) / u.eccentricity_rate,
                                                            9)))
    fast = make_env(ENV_ID, {"eccentricity_rate": 2 * u.eccentricity_rate,
                             "hook_height_rate": 2 * u.hook_height_rate})
    assert ramp_steps(fast, 0.0, 0.0) == int(np.ceil(expected / 2))
    wide = make_env("SlopeTractionWide-v0")
    assert ramp_steps(wide, 0.0, 0.0) > ramp_steps(env, 0.0, 0.0)  # a longer travel
    stuck = SimpleNamespace(eccentricity_range=(0, 1), hook_height_range=(0, 1),
                            eccentricity_rate=0.0, hook_height_rate=1.0)
    with pytest.raises(ValueError, match="rate limit"):
        ramp_steps(SimpleNamespace(unwrapped=stuck), 0.0, 0.0)


def test_ramp_steps_is_none_without_a_mechanism():
    import gymnasium as gym

    assert ramp_steps(gym.make("Pendulum-v1"), 0.0, 0.0) is None


def _episode(regret):
    regret = np.asarray(regret, dtype=float)
    n = regret.size
    return Episode(seed=0, observations=np.zeros((n, 4)), actions=np.zeros((n, 2)),
                   rewards=np.zeros(n), info={"regret": regret}, terminated=False,
                   truncated=True)


def test_steady_state_regret_skips_the_ramp():
    ep = _episode([100.0, 50.0, 0.0, 2.0, 4.0])
    assert steady_state_regret(ep, 3) == pytest.approx(2.0)  # steps 3, 4, 5
    assert steady_state_regret(ep, 1) == pytest.approx(31.2)  # every step
    assert np.isnan(steady_state_regret(ep, 6))  # the episode ends inside the ramp
    assert np.isnan(steady_state_regret(ep, None))


def test_oracle_steady_state_regret_is_far_below_its_mean_regret():
    pool = EnvPool(ENV_ID, 4)
    from agents.controllers.baselines import make_baseline

    res = evaluate_on_suite(make_baseline("greedy_oracle", pool.envs[0]), "greedy_oracle", pool,
                            suite_seeds(4))
    pool.close()
    n = ramp_steps(pool.envs[0], 0.0, 0.0)
    assert (res.ramp_steps == n).all()  # every suite episode starts at (0, 0)
    # the ramp from (0, 0) is most of the oracle's regret
    assert (res.steady_regret < 0.5 * res.mean_regret).all()
    s = res.summary()
    assert s["ramp_steps"] == n
    lo, hi = s["steady_state_regret_ci95_N"]
    assert lo <= s["steady_state_regret_N"] <= hi
    assert s["mean_cost"] == 0.0 and s["cost_ci95"] == [0.0, 0.0]


def test_relative_score_ci_is_paired():
    rng = np.random.default_rng(0)
    difficulty = rng.normal(0, 3, 50)  # shared by all agents: cancels when paired
    oracle, paper = difficulty + 3.0, difficulty + 2.0
    agent = difficulty + 2.5
    lo, hi = relative_score_ci(agent, oracle, paper)
    assert lo == pytest.approx(0.5) and hi == pytest.approx(0.5)
    assert gain_over_paper_rule(agent.sum(), oracle.sum(), paper.sum()) == pytest.approx(0.5)


@pytest.fixture(scope="module")
def small_report():
    out = run_benchmark(Benchmark(ENV_ID, n_episodes=8, n_blocks=2, n_slopes=2, n_slips=2,
                                  settle_steps=15, pool_size=8), {}, ["random"])
    return out["report"]


def test_report_has_the_new_scores_with_cis(small_report):
    agents = small_report["agents"]
    assert set(agents) == {"random", "greedy_oracle", "untuned", "paper_rule"}
    # the hindsight bound is 1: the greedy oracle closes most of the paper-to-top gap
    assert 0.9 < agents["greedy_oracle"]["gain_over_paper_rule"] <= 1.0
    assert agents["paper_rule"]["gain_over_paper_rule"] == pytest.approx(0.0)
    bound = small_report["bound"]
    assert bound["lower"] <= bound["upper"] and bound["relative_gap_worst_episode"] <= 1e-3
    assert agents["untuned"]["gain_over_paper_rule"] < 0.0
    for name, a in agents.items():
        for key in ("normalized_score", "gain_over_paper_rule", "steady_state_regret_N"):
            ci = a[CI_KEYS[key]]
            assert ci[0] - 1e-9 <= a[key] <= ci[1] + 1e-9, (name, key, ci)
        assert a["mean_cost"] is not None
    # the random agent is the only one with spread between runs of the suite's episodes
    lo, hi = agents["random"]["gain_over_paper_rule_ci95"]
    assert hi > lo
    # on the default task the paper's rule is near the oracle on the untuned scale ...
    assert agents["paper_rule"]["normalized_score"] > 0.8


def test_markdown_table_shows_the_new_columns(small_report):
    table = markdown_table(small_report)
    header = table.splitlines()[0]
    for column in ("mean cost", "steady-state regret", "gain over paper's rule",
                   "normalised score"):
        assert column in header
    n = small_report["agents"]["greedy_oracle"]["ramp_steps"]
    assert f"steps ≥ {n}" in header
    assert len(table.splitlines()[2].split("|")) == len(header.split("|"))


def test_report_aggregates_without_rliable_say_how_to_install_it(monkeypatch):
    import agents.evaluation.statistics as statistics
    from agents.evaluation import report

    def missing():
        raise ImportError("the stratified bootstrap ... pip install -e '.[bench]'")

    monkeypatch.setattr(statistics, "_rliable", missing)
    m = np.array([[0.9, 1.0, 0.95], [0.97, 0.99, 0.93]])
    agg = report._aggregate(m, seed=0)
    assert agg["iqm"] == pytest.approx(statistics.iqm(m))
    assert agg["mean"] == pytest.approx(m.mean())
    assert all(np.isnan(agg["iqm_ci95"])) and ".[bench]" in agg["note"]


def test_a_return_above_the_bound_is_flagged_never_scored(monkeypatch):
    """A planted bound whose upper values sit below what the oracle returns: every report
    says so, agent by agent, as a finding."""
    import dataclasses

    from slope_env import hindsight

    real = hindsight.suite_bound

    def planted(*args, **kwargs):
        return [dataclasses.replace(b, upper=b.lower - 0.5) for b in real(*args, **kwargs)]

    monkeypatch.setattr(hindsight, "suite_bound", planted)
    out = run_benchmark(Benchmark("SlopeTraction-v0", n_episodes=4, n_blocks=2, n_slopes=3,
                                  n_slips=3, settle_steps=10), models={})
    report = out["report"]
    assert report["agents"]["greedy_oracle"]["episodes_above_bound"] == 4
    assert "ABOVE THE BOUND" in markdown_table(report)
