"""The leaderboard's gain at equal env-step budgets, from a planted ledger: the table, the
rliable sample-efficiency curves and the trial result's per-budget gains."""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy import stats

from agents.sweep.leaderboard import gather, leaderboard_markdown, score_top, write_results
from agents.sweep.ledger import ledger_path, write_json
from agents.sweep.matrix import BUDGET_STEPS, Matrix
from agents.sweep.trials import budget_gains, run_trial

TASK = "SlopeTraction-v0"
#: the planted gain of (algo, seed) at budget b: rises with the budget, differs by seed
GAIN = {"ppo": lambda s, b: 0.2 * np.log10(b) - 0.6 + 0.05 * s,
        "sac": lambda s, b: 0.4 * np.log10(b) - 1.45 - 0.02 * s}
N_ENVS = {"ppo": 64, "sac": 1}


def _past(algo: str, b: int) -> int:
    """The first multiple of the algorithm's n_envs at or past b (where training evaluates)."""
    return -(-b // N_ENVS[algo]) * N_ENVS[algo]


@pytest.fixture(scope="module")
def planted(tmp_path_factory):
    out = tmp_path_factory.mktemp("sweep")
    m = Matrix(algorithms=["ppo", "sac"], tasks=[TASK], seeds=[0, 1, 2],
               timesteps={"ppo": 300_000, "sac": 100_000}, n_episodes=5, n_blocks=5)
    base = run_trial(m.trials()[0], m, out)
    top = np.asarray(score_top(TASK, base["agents"]["greedy_oracle"])["returns"])
    paper = np.asarray(base["agents"]["paper_rule"]["returns"])
    for algo in m.algorithms:
        for seed in m.seeds:
            key = f"{algo}/{TASK}/seed_{seed}"
            evaluations = [{"budget": b, "timesteps": _past(algo, b),
                            "returns": (paper + GAIN[algo](seed, b) * (top - paper)).tolist(),
                            "costs": [0.0] * top.size}
                           for b in m.budgets_of(algo)]
            if (algo, seed) == ("sac", 2):
                evaluations = evaluations[:-1]  # a run that lacks its last budget
            write_json(ledger_path(out, key), {
                "key": key, "status": "done", "kind": "learner", "algo": algo, "task": TASK,
                "seed": seed, "n_episodes": m.n_episodes, "timesteps": m.timesteps[algo],
                "train_wall_time_s": 1.0,
                "agents": {algo: base["agents"]["paper_rule"]},
                "budgets": {"evaluations": evaluations}})
    return {"out": out, "matrix": m}


def test_the_equal_budget_table_holds_each_learners_gain_at_each_budget(planted):
    m = planted["matrix"]
    res = gather(m, planted["out"], n_resamples=200, replay=False)  # planted records
    table = res["equal_budgets"][TASK]
    assert m.budgets == list(BUDGET_STEPS)
    assert table["budgets"] == [10_000, 30_000, 100_000, 300_000]  # 1e6: above both budgets
    ppo, sac = table["rows"]["ppo"], table["rows"]["sac"]
    assert ppo["budgets"] == [10_000, 30_000, 100_000, 300_000]
    assert sac["budgets"] == [10_000, 30_000, 100_000]
    assert sac["n_runs"] == 2 and table["incomplete"] == [f"sac/{TASK}/seed_2"]
    assert ppo["timesteps"][0] == [10_048, 30_016, 100_032, 300_032]
    for algo, row in (("ppo", ppo), ("sac", sac)):
        for j, b in enumerate(row["budgets"]):
            planted_gains = [GAIN[algo](s, b) for s in row["seeds"]]
            assert row["gain_over_paper_rule"][j] == pytest.approx(np.mean(planted_gains),
                                                                   abs=1e-9)
            # IQM over runs × blocks: every block of a run has the run's gain
            expected = stats.trim_mean(np.repeat(planted_gains, m.n_blocks), 0.25)
            assert row["iqm"][j] == pytest.approx(expected, abs=1e-9)
            lo, hi = row["iqm_ci95"][j]
            assert min(planted_gains) - 1e-9 <= lo <= row["iqm"][j] <= hi <= max(
                planted_gains) + 1e-9
    assert table["baselines"]["greedy_oracle"] < 1.0
    # at equal budgets SAC is ahead at 1e5 steps while PPO, at 1e4, is ahead
    assert sac["iqm"][2] > ppo["iqm"][2] and sac["iqm"][0] < ppo["iqm"][0]


def test_the_leaderboard_writes_the_table_and_rliables_sample_efficiency_curves(
        planted, monkeypatch):
    from rliable import library, plot_utils

    calls = {"curve": 0, "intervals": 0}
    curve, intervals = plot_utils.plot_sample_efficiency_curve, library.get_interval_estimates

    def spy_curve(*args, **kwargs):
        calls["curve"] += 1
        return curve(*args, **kwargs)

    def spy_intervals(*args, **kwargs):
        calls["intervals"] += 1
        return intervals(*args, **kwargs)

    monkeypatch.setattr(plot_utils, "plot_sample_efficiency_curve", spy_curve)
    monkeypatch.setattr(library, "get_interval_estimates", spy_intervals)
    out = planted["out"]
    written = write_results(planted["matrix"], out, trust_ledger=True)  # no models
    assert out / "sample_efficiency.png" in written
    assert (out / "sample_efficiency.png").stat().st_size > 10_000
    assert calls["curve"] == 2 and calls["intervals"] >= 1  # one curve per learner
    board = (out / "leaderboard.md").read_text()
    assert "## Gain over the paper's rule at equal env-step budgets" in board
    assert f"### {TASK}" in board
    section = board.split("## Gain over the paper's rule at equal env-step budgets")[1]
    line = next(x for x in section.splitlines() if x.startswith("| **sac** |"))
    cells = [c.strip() for c in line.strip("|").split("|")]
    assert cells[1] == "2" and cells[-2] == "–"  # SAC never reached 3e5
    assert cells[-1] == "0"  # one env: every budget evaluated at its own count
    assert "](sample_efficiency.png)" in board
    results = json.loads((out / "results.json").read_text())
    assert results["equal_budgets"][TASK]["rows"]["ppo"]["budgets"][-1] == 300_000


def test_a_trial_result_carries_its_per_budget_gains():
    record = {"budgets": {"evaluations": [
        {"budget": 10_000, "timesteps": 10_048, "gain_over_paper_rule": 0.25},
        {"budget": 30_000, "timesteps": 30_016, "gain_over_paper_rule": 0.5}]}}
    assert budget_gains(record) == {"gain_at_10000": 0.25, "gain_at_30000": 0.5}
    assert budget_gains({}) == {}


def test_no_budget_records_no_table(planted, tmp_path):
    m = planted["matrix"]
    res = gather(Matrix(**{**m.to_dict(), "budgets": [10**6]}), planted["out"], n_resamples=50,
                 replay=False)
    assert res["equal_budgets"] == {}
    assert "equal env-step budgets" not in leaderboard_markdown(res, [])
