"""The capability profile: each algorithm's gain on each experiment of slope_env.EXPERIMENTS,
from a planted ledger (the table in leaderboard.md, "capability_profile" in results.json,
capability_profile.png)."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest
from scipy import stats

import agents.sweep.leaderboard as leaderboard
from agents.sweep.leaderboard import (
    gather,
    leaderboard_markdown,
    write_results,
)
from agents.sweep.ledger import EPISODE_FIELDS, ledger_path, write_json
from agents.sweep.matrix import BASELINE_NAMES, EXPERIMENT_CONTROLS, Matrix
from slope_env import EXPERIMENTS

N_EPISODES, N_BLOCKS = 10, 5
CAPABILITIES = list(EXPERIMENTS)
#: the matrix holds every experiment but the last one, and the anticipation control
LEFT_OUT = CAPABILITIES[-1]
CONTROL = EXPERIMENT_CONTROLS["anticipation"][1]
TASKS = [EXPERIMENTS[c] for c in CAPABILITIES[:-1]] + [CONTROL]
#: planted gain of (algo, task index, seed): PPO ahead of SAC everywhere, by task
GAIN = {"ppo": lambda t, s: 0.6 - 0.1 * t + 0.03 * s,
        "sac": lambda t, s: 0.1 - 0.2 * t - 0.02 * s}
BASELINE_GAIN = {"greedy_oracle": 0.8, "fitted_rule": 0.5, "paper_rule": 0.0,
                 "untuned": -4.0, "random": -6.0}


def _paper(task_index: int) -> np.ndarray:
    return 2.0 + 0.1 * task_index + 0.05 * np.arange(N_EPISODES)


def _run(returns: np.ndarray) -> dict:
    run = {f: [0.0] * N_EPISODES for f in EPISODE_FIELDS}
    run.update(returns=returns.tolist(), ramp_steps=[10] * N_EPISODES)
    return run


@pytest.fixture(scope="module")
def planted(tmp_path_factory):
    """Complete ledger records: the top (the hindsight bound) one above the paper's rule on
    every episode, each agent at its planted gain on every episode."""
    out = tmp_path_factory.mktemp("sweep")
    m = Matrix(algorithms=["ppo", "sac"], tasks=TASKS, seeds=[0, 1, 2],
               timesteps={"ppo": 10_000, "sac": 10_000}, n_episodes=N_EPISODES,
               n_blocks=N_BLOCKS)
    for t, task in enumerate(TASKS):
        paper = _paper(t)
        key = f"baselines/{task}"
        write_json(ledger_path(out, key), {
            "key": key, "kind": "baselines", "task": task, "n_episodes": N_EPISODES,
            "status": "done",
            "agents": {name: _run(paper + BASELINE_GAIN[name]) for name in BASELINE_NAMES}})
        for algo in m.algorithms:
            for seed in m.seeds:
                key = f"{algo}/{task}/seed_{seed}"
                write_json(ledger_path(out, key), {
                    "key": key, "status": "done", "kind": "learner", "algo": algo,
                    "task": task, "seed": seed, "n_episodes": N_EPISODES,
                    "timesteps": 10_000, "train_wall_time_s": 1.0,
                    "agents": {algo: _run(paper + GAIN[algo](t, seed))}})
    return {"out": out, "matrix": m}


@pytest.fixture
def planted_top(monkeypatch):
    """The bound of each planted task: the paper's rule + 1 on every episode."""
    def top(task, oracle_run):
        t = TASKS.index(task)
        return {"returns": (_paper(t) + 1.0).tolist()}

    monkeypatch.setattr(leaderboard, "score_top", top)


def test_the_profile_holds_each_algorithms_gain_on_each_experiment(planted, planted_top):
    m = planted["matrix"]
    res = gather(m, planted["out"], n_resamples=300, replay=False)  # planted records
    profile = res["capability_profile"]
    # each experiment in EXPERIMENTS' order, the anticipation control after its experiment
    assert [e["task"] for e in profile["experiments"]] == [
        t for c in CAPABILITIES[:-1]
        for t in [EXPERIMENTS[c], *([CONTROL] if c == "anticipation" else [])]]
    assert profile["missing"] == {LEFT_OUT: EXPERIMENTS[LEFT_OUT]}
    assert profile["unscored"] == {}
    assert profile["algorithms"] == ["ppo", "sac"]
    control = next(e for e in profile["experiments"] if e["task"] == CONTROL)
    assert control["control_of"] == "anticipation" and control["capability"] == "anticipation"
    for e in profile["experiments"]:
        t = TASKS.index(e["task"])
        for algo, g in e["learners"].items():
            gains = [GAIN[algo](t, s) for s in m.seeds]
            # every block of a run has the run's gain: the IQM of runs × blocks
            assert g["iqm"] == pytest.approx(stats.trim_mean(np.repeat(gains, N_BLOCKS), 0.25),
                                             abs=1e-9)
            assert g["mean"] == pytest.approx(np.mean(gains), abs=1e-9)
            lo, hi = g["iqm_ci95"]
            assert min(gains) - 1e-9 <= lo <= g["iqm"] <= hi <= max(gains) + 1e-9
            assert g["n_runs"] == 3 and g["n_blocks"] == N_BLOCKS
        assert e["baselines"]["greedy_oracle"]["gain"] == pytest.approx(0.8)
        assert e["baselines"]["fitted_rule"]["gain"] == pytest.approx(0.5)
        assert set(e["baselines"]) == {"greedy_oracle", "fitted_rule"}
        # the planted ordering is the profile's: PPO's whole CI above SAC's
        assert e["learners"]["ppo"]["iqm_ci95"][0] > e["learners"]["sac"]["iqm_ci95"][1]


def test_a_learner_with_fewer_than_three_runs_has_no_interval(planted, planted_top):
    m = planted["matrix"]
    two = Matrix(**{**m.to_dict(), "seeds": [0, 1]})
    res = gather(two, planted["out"], n_resamples=100, replay=False)
    for e in res["capability_profile"]["experiments"]:
        assert e["learners"]["ppo"]["iqm_ci95"] is None and e["learners"]["ppo"]["n_runs"] == 2
    assert "n/a (n<3)" in "\n".join(leaderboard._capability_lines(res))


def test_an_experiment_without_its_baselines_record_is_listed_not_scored(planted, planted_top):
    m = planted["matrix"]
    wider = Matrix(**{**m.to_dict(), "tasks": [*TASKS, EXPERIMENTS[LEFT_OUT]]})
    res = gather(wider, planted["out"], n_resamples=50, replay=False)
    profile = res["capability_profile"]
    assert profile["missing"] == {} and profile["unscored"] == {LEFT_OUT: EXPERIMENTS[LEFT_OUT]}
    assert EXPERIMENTS[LEFT_OUT] not in [e["task"] for e in profile["experiments"]]
    section = "\n".join(leaderboard._capability_lines(res))
    assert f"Experiments without a finished baselines trial (nothing to score against yet): " \
           f"{LEFT_OUT} (`{EXPERIMENTS[LEFT_OUT]}`)" in section
    assert "Experiments not in this matrix" not in section


def test_the_figure_takes_any_number_of_experiments_and_cuts_what_lies_far_below(tmp_path):
    """Seven experiments, five algorithms, gains far below the paper's rule: one PNG."""
    from agents.evaluation.plots import plot_capability_profile

    algos = ["ppo", "a2c", "sac", "td3", "recurrent_ppo"]
    experiments = [
        {"capability": f"c{k}", "label": f"capability {k}", "task": f"SlopeTractionX{k}-v0",
         "control_of": None, "above_bound": [],
         "learners": {a: {"iqm": 0.9 - 0.8 * j - k, "iqm_ci95": None if j == 1 else
                          [0.8 - 0.8 * j - k, 0.95 - 0.8 * j - k], "mean": 0.0,
                          "mean_ci95": None, "n_runs": 5, "n_blocks": 10, "feasible": True}
                      for j, a in enumerate(algos)},
         "baselines": {"greedy_oracle": {"gain": 0.8, "ci95": [0.7, 0.9]},
                       "fitted_rule": {"gain": -5.0, "ci95": [-5.5, -4.5]}}}
        for k in range(7)]
    path = plot_capability_profile({"experiments": experiments, "algorithms": algos,
                                    "missing": {"energy": "SlopeTractionEnergy-v0"},
                                    "unscored": {}}, tmp_path / "profile.png")
    assert path.stat().st_size > 10_000


def test_the_figures_axis_takes_in_every_interval_down_to_minus_one():
    from agents.evaluation.plots import profile_floor

    def experiment(iqm, ci, gain=0.8, gain_ci=(0.7, 0.9)):
        return {"learners": {"ppo": {"iqm": iqm, "iqm_ci95": ci}},
                "baselines": {"fitted_rule": {"gain": gain, "ci95": list(gain_ci)}}}

    # the 2026-12-25 matrix's energy bar: IQM -0.647, its CI down to -0.965
    assert profile_floor([experiment(-0.647, [-0.965, -0.471])]) == -1.0
    assert profile_floor([experiment(-0.2, [-0.5, -0.1])]) == pytest.approx(-0.6)
    assert profile_floor([experiment(0.5, None)]) == pytest.approx(-0.1)
    assert profile_floor([experiment(0.5, [0.4, 0.6], gain=0.1, gain_ci=(-0.3, 0.4))]) == \
        pytest.approx(-0.4)
    assert profile_floor([experiment(-3.0, [-3.5, -2.5])]) == -1.0  # cut at -1


def test_without_the_experiments_there_is_no_profile(planted, planted_top, tmp_path):
    m = Matrix(algorithms=["ppo"], tasks=["SlopeTraction-v0"], seeds=[0],
               timesteps={"ppo": 10}, n_episodes=N_EPISODES, n_blocks=N_BLOCKS)
    res = gather(m, tmp_path, n_resamples=50, replay=False)  # an empty ledger
    assert res["capability_profile"]["experiments"] == []
    assert set(res["capability_profile"]["missing"]) == set(EXPERIMENTS)
    board = leaderboard_markdown(res, [])
    assert "Experiments not in this matrix" in board and "| capability |" not in board


def test_the_leaderboard_writes_the_profiles_table_and_figure(planted, planted_top,
                                                              monkeypatch):
    import agents.sweep.trials as trials

    out, m = planted["out"], planted["matrix"]
    # planted baselines' records do not replay in the env; the learners' have no models
    monkeypatch.setattr(trials, "replay_problem", lambda *args, **kwargs: None)
    written = write_results(m, out, trust_ledger=True)
    assert out / "capability_profile.png" in written
    assert (out / "capability_profile.png").stat().st_size > 10_000
    board = (out / "leaderboard.md").read_text()
    section = board.split("## Capability profile")[1].split("\n## ")[0]
    assert "](capability_profile.png)" in board
    assert f"Experiments not in this matrix (left out of the profile): {LEFT_OUT}" in section
    rows = {line.split("|")[2].strip(" `"): [c.strip() for c in line.strip("|").split("|")]
            for line in section.splitlines() if line.startswith("| ") and "`" in line}
    assert set(rows) == set(TASKS)
    header = next(x for x in section.splitlines() if x.startswith("| capability"))
    assert [c.strip() for c in header.strip("|").split("|")] == [
        "capability", "task", "**ppo**", "**sac**", "greedy_oracle", "fitted_rule"]
    first = rows[TASKS[0]]
    gains = [GAIN["ppo"](0, s) for s in m.seeds]
    assert first[2].startswith(f"{stats.trim_mean(np.repeat(gains, N_BLOCKS), 0.25):.3f} [")
    assert first[2].endswith(f"mean {np.mean(gains):.3f} (3 runs)")
    assert first[4] == "0.800" and first[5] == "0.500"  # one value on every episode: no CI
    assert rows[CONTROL][0] == EXPERIMENT_CONTROLS["anticipation"][0]
    results = json.loads((out / "results.json").read_text())
    assert [e["task"] for e in results["capability_profile"]["experiments"]] == [
        e["task"] for e in gather(m, out, n_resamples=50, replay=False)[
            "capability_profile"]["experiments"]]


def test_a_control_run_by_one_learner_leaves_the_others_aggregates_whole(planted, planted_top):
    # the default matrix runs an experiment's control with PPO only (CONTROL_ALGORITHMS):
    # the control is an ablation, not a task of the aggregates, so SAC's stay over the rest
    m = dataclasses.replace(planted["matrix"], task_algorithms={CONTROL: ["ppo"]})
    res = gather(m, planted["out"], n_resamples=300, replay=False)  # planted records
    assert res["aggregated_tasks"] == [t for t in TASKS if t != CONTROL]
    for metric in ("normalized_score", "gain_over_paper_rule"):
        assert {"ppo", "sac"} <= set(res["aggregates"][metric])
        assert res["aggregates"][metric]["sac"]["n_tasks"] == (len(TASKS) - 1) * N_BLOCKS
    control = next(e for e in res["capability_profile"]["experiments"] if e["task"] == CONTROL)
    assert set(control["learners"]) == {"ppo"}
    assert {r["agent"] for r in res["tasks"][CONTROL]} >= {"ppo", "paper_rule"}
    assert "sac" not in {r["agent"] for r in res["tasks"][CONTROL]}
