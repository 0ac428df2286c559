"""benchmark.py: the matrix, the ledger, and the --quick sweep on Ray killed halfway and
restarted (the restart is the end-to-end run whose outputs the last tests read)."""

from __future__ import annotations

import dataclasses
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from agent_helpers import kill_session

from agents.config.algorithms import ALGORITHMS
from agents.environments import MAX_TRAINING_SEED, SUITE_SEED_BASE, check_training_seed
from agents.evaluation.suite import suite_seeds
from agents.sweep.leaderboard import gather
from agents.sweep.ledger import check_matrix, ledger_path, pending_trials, read_ledger
from agents.sweep.matrix import (
    CONSTRAINED_ALGORITHMS,
    CONTROL_ALGORITHMS,
    EXPERIMENT_CONTROLS,
    Matrix,
    default_tasks,
    experiment_tasks,
    task_cost_limit,
)
from agents.sweep.trials import run_trial, train_config
from slope_env import EXPERIMENTS

ROOT = Path(__file__).resolve().parents[2]
TASK = "SlopeTraction-v0"


def _tiny(**kw) -> Matrix:
    base = dict(algorithms=["ppo"], tasks=[TASK], seeds=[0], timesteps={"ppo": 2048},
                n_episodes=5, n_blocks=5)
    base.update(kw)
    return Matrix(**base)


def test_the_sweep_takes_each_tasks_bound_before_its_trials(monkeypatch):
    """``suite_bounds``: the bound of every pending trial's task (once per task, a task the
    bound does not cover left out), then read from the cache, never computed again."""
    from agents.sweep import ray_tune
    from slope_env.hindsight import store

    matrix = _tiny(tasks=[TASK, "Pendulum-v1"], seeds=[0, 1], n_episodes=10)
    first = ray_tune.suite_bounds(matrix, matrix.trials(), workers=1)
    assert set(first) == {TASK} and first[TASK] >= 0.0

    def computed(*args, **kwargs):
        raise AssertionError("the bound was computed again")

    monkeypatch.setattr(store, "hindsight_bound", computed)
    again = ray_tune.suite_bounds(matrix, matrix.trials(), workers=1)
    assert set(again) == {TASK}


def test_matrix_rejects_bad_input():
    with pytest.raises(ValueError, match="unknown algorithm"):
        Matrix.build(["no_such_algo"])
    with pytest.raises(ValueError, match="seeds repeat"):
        _tiny(seeds=[1, 1])
    with pytest.raises(ValueError, match="blocks"):
        _tiny(n_episodes=3)
    with pytest.raises(ValueError, match="at least one"):
        _tiny(tasks=[])


def test_the_default_matrix_is_three_learners_on_the_default_tasks_and_every_experiment():
    m = Matrix.build()
    assert m.algorithms == ["ppo", "sac", "td3", "ppo_lagrangian"]
    assert m.seeds == [0, 1, 2]  # the fewest with an interval over runs
    assert m.tasks == default_tasks() and m.tasks[:2] == [TASK, "SlopeTractionStable-v1"]
    # every experiment, each followed by its control
    assert set(EXPERIMENTS.values()) <= set(m.tasks)
    assert m.tasks[2:] == experiment_tasks()
    anticipation = m.tasks.index(EXPERIMENTS["anticipation"])
    assert m.tasks[anticipation + 1] == EXPERIMENT_CONTROLS["anticipation"][1]
    assert m.timesteps == {a: ALGORITHMS[a].budget.timesteps for a in m.algorithms}
    trials = m.trials()
    everywhere = [a for a in m.algorithms if ALGORITHMS[a].tasks is None]
    assert len(everywhere) >= 3
    # an experiment's control runs the main learner only; the constrained task the
    # constrained learner and its unconstrained counterpart
    controls = [c for _, c in EXPERIMENT_CONTROLS.values()]
    constrained = "SlopeTractionStable-v1"
    assert task_cost_limit(constrained) == 2.0
    assert [t for t in m.tasks if task_cost_limit(t) is not None] == [constrained]
    assert m.task_algorithms == {**{c: list(CONTROL_ALGORITHMS) for c in controls},
                                 constrained: ["ppo", "ppo_lagrangian"]}
    assert CONSTRAINED_ALGORITHMS == ("ppo_lagrangian", "ppo")
    for algo in everywhere:
        on = {t["task"] for t in trials if t.get("algo") == algo}
        assert on == set(m.tasks) - (set() if algo in CONTROL_ALGORITHMS else set(controls)) - (
            set() if algo in CONSTRAINED_ALGORITHMS else {constrained})
    # PPO-Lagrangian prices a cost: it runs on the constrained task only
    assert {t["task"] for t in trials if t.get("algo") == "ppo_lagrangian"} == {constrained}
    assert len(trials) == (len(m.tasks) + len(m.seeds) * (
        (len(m.tasks) - len(controls) - 1) * len(everywhere) + len(controls) + 2))
    # the control every learner runs where --tasks names it
    named = Matrix.build(tasks=list(m.tasks))
    assert named.task_algorithms == {}
    assert {t["task"] for t in named.trials() if t.get("algo") == "sac"} == set(m.tasks)
    assert task_cost_limit("SlopeTraction-v0") is None and task_cost_limit("NoSuch-v0") is None
    with pytest.raises(ValueError, match="task_algorithms"):
        dataclasses.replace(m, task_algorithms={controls[0]: ["recurrent_ppo"]})
    assert len({t["key"] for t in trials}) == len(trials)
    quick = Matrix.build(quick=True)
    assert quick.algorithms == ["ppo"] and quick.seeds == [0, 1]
    # a fixed short list: the default task and one experiment
    assert quick.tasks == [TASK, EXPERIMENTS["generalisation"]]
    with pytest.raises(ValueError, match="run on none of the tasks"):
        Matrix.build(["ppo_lagrangian"], tasks=[TASK])


def test_trials_keep_training_and_suite_seeds_apart(tmp_path):
    m = Matrix.build(quick=True, tasks=[TASK])
    for trial in (t for t in m.trials() if t["kind"] == "learner"):
        cfg = train_config(m, trial, tmp_path)
        assert cfg.seed == trial["seed"] and cfg.env_id == TASK
        assert cfg.total_timesteps == m.timesteps["ppo"]
        check_training_seed(cfg.seed, cfg.n_envs)  # raises if it could reach the suite's
        assert cfg.seed + cfg.n_envs < MAX_TRAINING_SEED <= SUITE_SEED_BASE
        assert Path(cfg.output_dir).is_relative_to(tmp_path)
        # the equal budgets within its own budget, on the trial's suite
        assert cfg.budgets == [1_000, 3_000, 10_000] and cfg.budget_episodes == m.n_episodes
    assert suite_seeds(m.n_episodes).min() >= SUITE_SEED_BASE


def test_the_off_policy_learners_train_at_one_budget(tmp_path):
    import yaml

    m = Matrix.build(["sac", "td3"], tasks=[TASK])
    assert m.timesteps["sac"] == m.timesteps["td3"]
    ratios = {}
    for trial in (t for t in m.trials() if t["kind"] == "learner" and t["seed"] == 0):
        cfg = train_config(m, trial, tmp_path)
        entry = yaml.safe_load(Path(cfg.hyperparams_file).read_text())[TASK]
        ratios[trial["algo"]] = (entry["gradient_steps"], entry["train_freq"], entry["n_envs"])
        assert entry["n_timesteps"] == m.timesteps[trial["algo"]]
    # their Zoo files' update ratios: SAC 2 gradient steps per vector step of 16 envs (1
    # cost it most of its score, docs/benchmark.md), TD3 1
    assert ratios == {"sac": (2, 1, 16), "td3": (1, 1, 16)}


def test_train_config_names_the_trials_algorithm(tmp_path):
    m = _tiny(algorithms=["a2c"], timesteps={"a2c": 10})
    assert train_config(m, m.trials()[-1], tmp_path).algo == "a2c"
    assert train_config(_tiny(), _tiny().trials()[-1], tmp_path).algo == "ppo"


def test_a_folder_refuses_another_matrix(tmp_path):
    check_matrix(_tiny(), tmp_path)
    check_matrix(_tiny(), tmp_path)  # the same matrix: a resume
    with pytest.raises(ValueError, match="another matrix"):
        check_matrix(_tiny(seeds=[0, 1]), tmp_path)
    (tmp_path / "sweeps.json").write_text('[{"started": "then", "finished": true}]')
    check_matrix(_tiny(seeds=[0, 1]), tmp_path, overwrite=True)
    assert not (tmp_path / "sweeps.json").exists()  # the old matrix's sweeps are gone


def test_a_finished_trial_is_read_back_not_rerun(tmp_path):
    m = _tiny()
    trial = m.trials()[0]
    assert trial["kind"] == "baselines"
    first = run_trial(trial, m, tmp_path)
    assert set(first["agents"]) == {"greedy_oracle", "paper_rule", "fitted_rule", "untuned",
                                    "random"}
    assert read_ledger(tmp_path, trial["key"]) == first
    again = run_trial(trial, m, tmp_path)
    assert again == read_ledger(tmp_path, trial["key"])
    attempts = ledger_path(tmp_path, trial["key"]).with_suffix(".attempts")
    assert len(attempts.read_text().splitlines()) == 1
    assert [t["key"] for t in pending_trials(m, tmp_path)] == ["ppo/SlopeTraction-v0/seed_0"]
    # a half-written ledger file is not a finished trial
    ledger_path(tmp_path, trial["key"]).write_text('{"key": "baselines/Slope')
    assert read_ledger(tmp_path, trial["key"]) is None
    # the baselines alone already give rows (and no learner rows)
    run_trial(trial, m, tmp_path)
    res = gather(m, tmp_path, n_resamples=100)
    rows = {r["agent"]: r for r in res["tasks"][TASK]}
    assert 0.99 < rows["greedy_oracle"]["normalized_score"] <= 1.0  # the bound is 1
    assert rows["paper_rule"]["gain_over_paper_rule"] == pytest.approx(0.0)
    assert res["missing_trials"] == ["ppo/SlopeTraction-v0/seed_0"]


# ---------------------------------------------------------------------------- on Ray
def _kill_session(proc: subprocess.Popen) -> None:
    """SIGKILL the sweep's process group (the driver, Ray's head processes); Ray's workers,
    in groups of their own in the same session, exit when their raylet dies. Anything of
    that session still alive after 30 s is killed by its pid."""
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait(timeout=30)
    kill_session(proc.pid)


@pytest.fixture(scope="module")
def quick_sweep(tmp_path_factory):
    """``benchmark.py --quick`` killed once some learner trials have finished, then restarted."""
    out = tmp_path_factory.mktemp("bench") / "quick"
    cmd = [sys.executable, str(ROOT / "benchmark.py"), "--quick", "--output", str(out)]
    matrix = Matrix.build(quick=True)
    n_trials = len(matrix.trials())
    log = (out.parent / "first.log").open("w")
    proc = subprocess.Popen(cmd, cwd=ROOT, stdout=log, stderr=subprocess.STDOUT,
                            start_new_session=True)
    done_before: list[str] = []
    try:
        deadline = time.monotonic() + 240
        while time.monotonic() < deadline and proc.poll() is None:
            done_before = [t["key"] for t in matrix.trials() if read_ledger(out, t["key"])]
            if any(k.startswith("ppo/") for k in done_before):
                break
            time.sleep(0.5)
    finally:
        if proc.poll() is None:
            _kill_session(proc)
        log.close()
    first_log = (out.parent / "first.log").read_text()
    assert proc.returncode == -signal.SIGKILL, f"the sweep ended before the kill:\n{first_log}"
    done_before = [t["key"] for t in matrix.trials() if read_ledger(out, t["key"])]
    start = time.perf_counter()
    second = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=600)
    return {"out": out, "matrix": matrix, "n_trials": n_trials, "done_before": done_before,
            "second": second, "restart_wall_time_s": time.perf_counter() - start}


def test_a_killed_sweep_restarts_where_it_stopped(quick_sweep):
    out, matrix = quick_sweep["out"], quick_sweep["matrix"]
    second = quick_sweep["second"]
    assert second.returncode == 0, second.stdout[-3000:] + second.stderr[-3000:]
    done_before = quick_sweep["done_before"]
    assert 0 < len(done_before) < quick_sweep["n_trials"]  # killed halfway
    assert (f"{quick_sweep['n_trials']} trials, {len(done_before)} already in the ledger, "
            f"{quick_sweep['n_trials'] - len(done_before)} to run") in second.stdout
    for trial in matrix.trials():
        record = read_ledger(out, trial["key"])
        assert record is not None, trial["key"]
        runs = ledger_path(out, trial["key"]).with_suffix(".attempts").read_text().splitlines()
        if trial["key"] in done_before:
            assert len(runs) == 1, trial["key"]  # finished before the kill: not rerun
    sweeps = json.loads((out / "sweeps.json").read_text())
    assert [s["finished"] for s in sweeps] == [False, True]
    # each pending trial's task's suite bound, before the first trial (then cached)
    pending = [{t["task"] for t in matrix.trials()},
               {t["task"] for t in matrix.trials() if t["key"] not in done_before}]
    for sweep, tasks in zip(sweeps, pending, strict=True):
        assert set(sweep["bounds"]) == tasks
        assert all(isinstance(s, float) and s >= 0 for s in sweep["bounds"].values())
    for task in pending[1]:
        assert f"hindsight bound of {task}'s 20 suite episodes" in second.stdout
    assert sweeps[1]["already_done"] == len(done_before)
    assert sorted(sweeps[1]["ran"]) == sorted(t["key"] for t in matrix.trials()
                                              if t["key"] not in done_before)
    # a trial's process runs the next trial too (REUSE_ACTORS): no more processes than
    # trials at once (one per CPU)
    pids = {ledger_path(out, k).with_suffix(".attempts").read_text().split()[-1]
            for k in sweeps[1]["ran"]}
    assert len(pids) <= min(len(sweeps[1]["ran"]), os.cpu_count() or 1), pids


def test_the_quick_sweep_writes_the_leaderboard_and_rliable_figures(quick_sweep):
    out, matrix = quick_sweep["out"], quick_sweep["matrix"]
    assert quick_sweep["second"].returncode == 0
    results = json.loads((out / "results.json").read_text())
    assert results["missing_trials"] == []
    assert set(results["tasks"]) == set(matrix.tasks)
    for task, rows in results["tasks"].items():
        by = {r["agent"]: r for r in rows}
        assert set(by) == {"greedy_oracle", "paper_rule", "fitted_rule", "untuned", "random",
                           "ppo"}, task
        ppo = by["ppo"]
        # the quick matrix's 2 seeds are too few for an interval over runs
        assert ppo["n_runs"] == len(matrix.seeds) == 2 and ppo["ci_over"] == "n/a (n<3)"
        assert ppo["timesteps"] == matrix.timesteps["ppo"]
        for key in ("normalized_score", "gain_over_paper_rule", "steady_state_regret_N",
                    "mean_cost", "train_wall_time_s"):
            assert ppo[key] is not None and ppo[key + "_ci95"] is None, (task, key)
        lo, hi = by["paper_rule"]["normalized_score_ci95"]  # a baseline's: over episodes
        assert lo <= by["paper_rule"]["normalized_score"] <= hi
        assert by["untuned"]["normalized_score"] == pytest.approx(0.0)
        assert by["paper_rule"]["gain_over_paper_rule"] == pytest.approx(0.0)
    agg = results["aggregates"]["normalized_score"]
    assert agg["ppo"]["n_runs"] == len(matrix.seeds)
    assert TASK in results["aggregated_tasks"]  # the default task's oracle is never beaten
    assert (set(results["aggregated_tasks"]) | set(results["above_bound"])
            | set(results["constrained_tasks"])) == set(matrix.tasks)
    assert results["constrained_tasks"] == {}
    assert agg["ppo"]["n_tasks"] == len(results["aggregated_tasks"]) * matrix.n_blocks
    pairs = set(results["probability_of_improvement"])
    assert {"ppo,paper_rule", "greedy_oracle,ppo"} <= pairs
    assert not {f"{y},{x}" for x, y in (p.split(",") for p in pairs)} & pairs  # each pair once
    assert results["smoke_test"] is True
    assert set(results["provenance"]["versions"]) >= {"slope_env", "gymnasium", "torch",
                                                      "stable-baselines3", "numpy"}
    board = (out / "leaderboard.md").read_text()
    assert "Smoke test — not for citation" in board and "n/a (n<3)" in board
    for task in matrix.tasks:
        assert f"## {task}" in board
    assert "IQM score" in board and "P(ppo > paper_rule)" in board
    # every learner trial was scored at the equal budgets during training
    assert set(results["equal_budgets"]) == set(results["normalised_tasks"])
    for table in results["equal_budgets"].values():
        ppo = table["rows"]["ppo"]
        assert ppo["budgets"] == [1_000, 3_000, 10_000] and ppo["n_runs"] == len(matrix.seeds)
        assert all(b <= t < b + 16 for ts in ppo["timesteps"]  # 16 envs: chunks of 16
                   for t, b in zip(ts, ppo["budgets"], strict=True))
    assert "## Gain over the paper's rule at equal env-step budgets" in board
    # the capability profile: the one experiment of the quick matrix, the others listed
    profile = results["capability_profile"]
    assert [e["task"] for e in profile["experiments"]] == [EXPERIMENTS["generalisation"]]
    assert set(profile["experiments"][0]["learners"]) == {"ppo"}
    assert set(profile["missing"]) == set(EXPERIMENTS) - {"generalisation"}
    assert "## Capability profile" in board
    for name in ("aggregates_normalized_score.png", "aggregates_gain_over_paper_rule.png",
                 "performance_profiles.png", "probability_of_improvement.png",
                 "sample_efficiency.png", "capability_profile.png"):
        assert (out / name).stat().st_size > 10_000, name
        assert f"]({name})" in board


def test_a_task_whose_bound_is_passed_is_flagged_and_left_out_of_the_aggregates(tmp_path):
    m = _tiny()
    trial = m.trials()[0]
    record = run_trial(trial, m, tmp_path)
    res = gather(m, tmp_path, n_resamples=100)
    assert res["above_bound"] == {} and res["aggregated_tasks"] == [TASK]
    assert set(res["aggregates"]["normalized_score"]) >= {"greedy_oracle", "paper_rule"}
    # make the paper's rule pass the hindsight bound on every episode (a broken env would)
    agents = record["agents"]
    agents["paper_rule"]["returns"] = [r + 1.0 for r in agents["greedy_oracle"]["returns"]]
    ledger_path(tmp_path, trial["key"]).write_text(json.dumps(record))
    res = gather(m, tmp_path, n_resamples=100, replay=False)  # a record edited by hand
    assert res["above_bound"] == {TASK: ["paper_rule"]}
    assert res["aggregated_tasks"] == [] and res["aggregates"]["normalized_score"] == {}
    from agents.sweep.leaderboard import leaderboard_markdown

    assert "Above the hindsight bound on this task" in leaderboard_markdown(res, [])


def test_on_a_constrained_task_a_row_over_the_cost_limit_is_infeasible_not_above_the_bound(
        tmp_path):
    """SlopeTractionStable-v1 (cost limit 2 per episode): a learner above the bound that
    pays for it in cost is marked infeasible; one above it at zero cost is a finding; one
    within the limit on average but over it on one episode is infeasible too."""
    task = "SlopeTractionStable-v1"
    m = _tiny(tasks=[task], algorithms=["ppo"])
    record = run_trial(m.trials()[0], m, tmp_path)
    oracle = record["agents"]["greedy_oracle"]
    assert max(oracle["costs"]) == 0.0

    def learner(cost: float) -> None:
        run = dict(oracle, returns=[r + 1.0 for r in oracle["returns"]],
                   costs=[cost] * len(oracle["costs"]))
        key = f"ppo/{task}/seed_0"
        ledger_path(tmp_path, key).write_text(json.dumps(
            {"key": key, "status": "done", "kind": "learner", "algo": "ppo", "task": task,
             "seed": 0, "n_episodes": m.n_episodes, "timesteps": 10, "train_wall_time_s": 1.0,
             "agents": {"ppo": run}}))

    learner(cost=150.0)  # what reward-only PPO pays on this task
    res = gather(m, tmp_path, n_resamples=100, replay=False)
    rows = {r["agent"]: r for r in res["tasks"][task]}
    assert res["constrained_tasks"] == {task: 2.0}
    assert rows["ppo"]["normalized_score"] > 1 and rows["ppo"]["feasible"] is False
    assert rows["ppo"]["feasible_runs"] == 0 and rows["greedy_oracle"]["feasible"] is True
    assert res["infeasible"] == {task: ["ppo"]} and res["above_bound"] == {}
    assert task not in res["aggregated_tasks"]
    from agents.sweep.leaderboard import leaderboard_markdown

    board = leaderboard_markdown(res, [])
    assert "**ppo** (infeasible)" in board and "Above the hindsight bound" not in board
    assert "cost limit 2 per suite episode" in board

    learner(cost=0.0)  # the same returns at no cost: no controller can do that
    res = gather(m, tmp_path, n_resamples=100, replay=False)
    assert res["above_bound"] == {task: ["ppo"]} and res["infeasible"] == {task: []}
    assert "Above the hindsight bound on this task" in leaderboard_markdown(res, [])

    run = dict(oracle, costs=[0.0] * (len(oracle["costs"]) - 1) + [3.0])  # mean 3/n <= 2
    key = f"ppo/{task}/seed_0"
    ledger_path(tmp_path, key).write_text(json.dumps(
        {"key": key, "status": "done", "kind": "learner", "algo": "ppo", "task": task,
         "seed": 0, "n_episodes": m.n_episodes, "timesteps": 10, "train_wall_time_s": 1.0,
         "agents": {"ppo": run}}))
    res = gather(m, tmp_path, n_resamples=100, replay=False)  # records written by hand
    rows = {r["agent"]: r for r in res["tasks"][task]}
    assert rows["ppo"]["mean_cost"] <= 2.0 and rows["ppo"]["feasible"] is False
    assert rows["ppo"]["feasible_episodes"] == pytest.approx(1 - 1 / len(oracle["costs"]))


def test_a_task_without_an_optimum_gets_raw_return_rows(tmp_path, monkeypatch):
    """Pendulum-v1: no baselines, no normalised score; the learner's row is its raw return."""
    small = {"n_steps": 256, "batch_size": 256, "n_epochs": 1, "n_envs": 4}
    ppo = ALGORITHMS["ppo"]
    monkeypatch.setitem(ALGORITHMS, "ppo", dataclasses.replace(
        ppo, budget=dataclasses.replace(ppo.budget, hyperparams=small)))
    m = Matrix(algorithms=["ppo"], tasks=["Pendulum-v1"], seeds=[0], timesteps={"ppo": 1024},
               n_envs={"ppo": 4}, n_episodes=2, n_blocks=1, eval_freq=10**9,
               n_eval_episodes=1, checkpoint_freq=10**9)
    for trial in m.trials():
        run_trial(trial, m, tmp_path)
    res = gather(m, tmp_path, n_resamples=100)
    assert res["normalised_tasks"] == [] and res["missing_trials"] == []
    (row,) = res["tasks"]["Pendulum-v1"]
    assert row["agent"] == "ppo" and row["mean_return"] < 0  # Pendulum's reward is ≤ 0
    assert "normalized_score" not in row and row["steady_state_regret_N"] is None
    assert row["timesteps"] == 1024
    from agents.sweep.leaderboard import leaderboard_markdown

    board = leaderboard_markdown(res, [])
    assert "raw return only" in board and "## Aggregates" not in board
