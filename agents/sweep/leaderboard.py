"""The leaderboard: the ledger of a benchmark sweep gathered into per-task rows (normalised
score, gain over the paper's rule, steady-state regret, cost, steps and wall time, each
with its 95 % CI), rliable's aggregates, performance profiles and probabilities of
improvement, each learner's gain at equal env-step budgets with rliable's
sample-efficiency curves, and the capability profile: each algorithm's gain on each
experiment of ``slope_env.EXPERIMENTS`` (:func:`gather`), written as ``results.json``,
``leaderboard.md`` and the figures (:func:`write_results`)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from agents.evaluation.plots import (
    plot_aggregates,
    plot_capability_profile,
    plot_performance_profiles,
    plot_poi,
    plot_sample_efficiency,
)
from agents.evaluation.provenance import SMOKE_TEST_BANNER, provenance
from agents.evaluation.statistics import (
    MIN_RUNS_FOR_CI,
    NO_CI,
    aggregate_metrics,
    bootstrap_ci,
    format_ci,
    gain_over_paper_rule,
    normalized_score,
    performance_profiles,
    probability_of_improvement,
    relative_score_ci,
    sample_efficiency,
)
from agents.evaluation.suite import suite_seeds
from agents.sweep.ledger import (
    LEADERBOARD_FILE,
    RESULTS_FILE,
    read_ledger,
    read_sweeps,
    write_json,
)
from agents.sweep.matrix import (
    BASELINE_NAMES,
    CONTROL_TASKS,
    EXPERIMENT_CONTROLS,
    Matrix,
    task_cost_limit,
)
from slope_env.atomic import atomic_write_text


# ---------------------------------------------------------------------------- gathering
def _records(matrix: Matrix, out: Path, replay: bool = True, trust_ledger: bool = False
             ) -> tuple[dict[str, dict[str, Any]], dict[str, str], list[str]]:
    """The ledger's records that check (:func:`~agents.sweep.trials.replay_problem`: one
    suite episode of each agent replayed; ``replay=False``: their form only), why the
    others do not, and (``trust_ledger``) the learner records taken unchecked because their
    models are not in the folder."""
    from agents.sweep.trials import learner_model, replay_problem

    rng = np.random.default_rng()  # the episode replayed is not known in advance
    records, rejected, unchecked = {}, {}, []
    for trial in matrix.trials():
        record = read_ledger(out, trial["key"], matrix)
        if record is None:
            continue
        if (trust_ledger and trial["kind"] == "learner"
                and not learner_model(matrix, trial, out).is_file()):
            records[trial["key"]] = record
            unchecked.append(trial["key"])
            continue
        problem = replay_problem(record, matrix, out, rng) if replay else None
        if problem is None:
            records[trial["key"]] = record
        else:
            rejected[trial["key"]] = problem
    return records, rejected, unchecked


def _arr(run: dict[str, Any], key: str) -> np.ndarray:
    return np.asarray(run[key], dtype=np.float64)


def _blocks(n: int, n_blocks: int) -> list[np.ndarray]:
    return np.array_split(np.arange(n), n_blocks)


def _interval(values: list[float], seed: int) -> list[float]:
    return list(bootstrap_ci(np.asarray(values, dtype=np.float64), seed=seed))


def _row(name: str, kind: str, runs: list[dict[str, Any]], extras: list[dict[str, Any]],
         refs: dict[str, dict[str, Any]] | None, n_blocks: int, seed: int,
         cost_limit: float | None = None) -> dict[str, Any]:
    """One leaderboard row: the mean over runs of each per-run suite metric and its 95 % CI
    (a learner's: percentile bootstrap over runs, None below MIN_RUNS_FOR_CI runs; a
    baseline's, one deterministic run: over the suite's episodes). On a constrained
    task (``cost_limit`` not None) a run is *feasible* when its mean cost per suite episode
    is within the limit; the row says how many of its runs are."""
    # a learner's interval is over its runs, from MIN_RUNS_FOR_CI of them; a baseline is one
    # deterministic run: its interval is over the suite's episodes
    over = ("episodes" if kind == "baseline" else
            "runs" if len(runs) >= MIN_RUNS_FOR_CI else NO_CI)
    row: dict[str, Any] = {"agent": name, "kind": kind, "n_runs": len(runs), "ci_over": over}
    per_run: dict[str, list[float]] = {}

    def put(key: str, values: list[float], one_run_ci: list[float] | None) -> None:
        per_run[key] = values
        finite = [v for v in values if v is not None and np.isfinite(v)]
        row[key] = float(np.mean(finite)) if finite else None
        if not finite or over == NO_CI:
            row[key + "_ci95"] = None
        elif over == "runs":
            row[key + "_ci95"] = _interval(finite, seed)
        else:
            row[key + "_ci95"] = one_run_ci

    put("mean_return", [float(_arr(r, "returns").mean()) for r in runs],
        list(bootstrap_ci(_arr(runs[0], "returns"), seed=seed)))
    if refs is not None:
        o, u, p = (_arr(refs[k], "returns") for k in ("top", "untuned", "paper_rule"))
        put("normalized_score",
            [normalized_score(_arr(r, "returns").sum(), o.sum(), u.sum()) for r in runs],
            list(relative_score_ci(_arr(runs[0], "returns"), o, u, seed=seed)))
        put("gain_over_paper_rule",
            [gain_over_paper_rule(_arr(r, "returns").sum(), o.sum(), p.sum()) for r in runs],
            list(relative_score_ci(_arr(runs[0], "returns"), o, p, seed=seed)))
        n = o.size
        row["block_scores"] = [[normalized_score(_arr(r, "returns")[b].sum(), o[b].sum(),
                                                 u[b].sum()) for b in _blocks(n, n_blocks)]
                               for r in runs]
        row["block_gains"] = [[gain_over_paper_rule(_arr(r, "returns")[b].sum(), o[b].sum(),
                                                    p[b].sum()) for b in _blocks(n, n_blocks)]
                              for r in runs]
    steady = [float(np.nanmean(_arr(r, "steady_regret"))) if np.isfinite(
        _arr(r, "steady_regret")).any() else float("nan") for r in runs]
    first = _arr(runs[0], "steady_regret")
    put("steady_state_regret_N", steady, list(bootstrap_ci(first[np.isfinite(first)],
                                                           seed=seed)))
    ramps = [int(np.max(r["ramp_steps"])) for r in runs if len(r["ramp_steps"])]
    row["ramp_steps"] = max(ramps) if ramps and max(ramps) >= 0 else None
    costs = [float(_arr(r, "costs").mean()) for r in runs]
    put("mean_cost", costs, list(bootstrap_ci(_arr(runs[0], "costs"), seed=seed))
        if np.isfinite(costs[0]) else None)
    if cost_limit is not None:
        # feasible: every suite episode within the limit (a mean within it can hide
        # episodes far over it)
        within = [_arr(r, "costs") <= cost_limit + 1e-9 for r in runs]
        ok = [bool(w.all()) for w in within]
        row.update(cost_limit=cost_limit, feasible_runs=int(sum(ok)), feasible=all(ok),
                   feasible_episodes=float(np.mean([w.mean() for w in within])))
        per_run["feasible"] = ok
    if refs is not None and "upper" in refs["top"]:
        # an episode (within the cost limit) above the bound's upper value: no controller
        # can do that, however few its runs
        upper = _arr(refs["top"], "upper")
        row["episodes_above_bound"] = int(sum(
            np.sum((_arr(r, "returns") > upper + 1e-9)
                   & (True if cost_limit is None else _arr(r, "costs") <= cost_limit + 1e-9))
            for r in runs))
    if extras and "timesteps" in extras[0]:
        put("timesteps", [float(e["timesteps"]) for e in extras], [extras[0]["timesteps"]] * 2)
        put("train_wall_time_s", [float(e["train_wall_time_s"]) for e in extras],
            [extras[0]["train_wall_time_s"]] * 2)
    row["per_run"] = per_run
    if extras and "seed" in extras[0]:
        row["seeds"] = [int(e["seed"]) for e in extras]
    return row


def score_top(task: str, oracle_run: dict[str, Any]) -> dict[str, Any]:
    """The top of the task's scores: the hindsight bound's replayed returns on the suite's
    episodes (``slope_env.hindsight.suite_bound``, cached), or the oracle's where the bound
    does not cover the env."""
    from slope_env.hindsight import BoundError, suite_bound

    n = len(oracle_run["returns"])
    try:
        bounds = suite_bound(task, [int(s) for s in suite_seeds(n)])
    except BoundError:
        return oracle_run
    return {"returns": [b.lower for b in bounds], "upper": [b.upper for b in bounds]}


def _run_gains(evaluations: dict[int, dict[str, Any]], budgets: list[int], top: np.ndarray,
               paper: np.ndarray, blocks: list[np.ndarray]) -> tuple[list[float], np.ndarray]:
    """One run's gain over the paper's rule at each budget from suite totals, and per block
    ``(blocks, budgets)``, from its per-episode returns at the budgets."""
    totals, per_block = [], []
    for b in budgets:
        r = np.asarray(evaluations[b]["returns"], dtype=np.float64)
        totals.append(gain_over_paper_rule(r.sum(), top.sum(), paper.sum()))
        per_block.append([gain_over_paper_rule(r[k].sum(), top[k].sum(), paper[k].sum())
                          for k in blocks])
    return totals, np.array(per_block).T


def equal_budgets(matrix: Matrix, task: str, records: dict[str, dict[str, Any]],
                  refs: dict[str, Any], cost_limit: float | None, seed: int = 0,
                  n_resamples: int = 2_000) -> dict[str, Any]:
    """Each learner's gain over the paper's rule at the matrix's budgets on ``task``.

    From the per-episode returns each trial's training wrote at each budget
    (``budget_evaluations.json``, carried in its ledger record), scored against the same
    references as the task's table (the hindsight bound and the baselines trial's
    paper's rule): per budget the mean over runs of the run's suite-total gain with its
    95 % CI over runs, and rliable's IQM over runs × suite blocks with its 95 %
    stratified-bootstrap CI (:func:`~agents.evaluation.statistics.sample_efficiency`); the
    step counts the budgets were evaluated at; on a constrained task how many runs kept
    every suite episode within the cost limit at that budget. A run without every budget
    it should have reached is left out (listed in ``incomplete``)."""
    top, paper = _arr(refs["top"], "returns"), _arr(refs["paper_rule"], "returns")
    blocks = _blocks(top.size, matrix.n_blocks)
    rows: dict[str, dict[str, Any]] = {}
    arrays: dict[str, np.ndarray] = {}
    incomplete: list[str] = []
    for algo in matrix.algorithms:
        budgets = matrix.budgets_of(algo)
        keys = [k for s in matrix.seeds if (k := f"{algo}/{task}/seed_{s}") in records]
        if not budgets or not keys:
            continue
        runs, seeds = [], []
        for key in keys:
            evaluations = {e["budget"]: e for e in
                           (records[key].get("budgets") or {}).get("evaluations", [])}
            if all(b in evaluations and len(evaluations[b]["returns"]) == top.size
                   for b in budgets):
                runs.append(evaluations)
                seeds.append(int(records[key]["seed"]))
            else:
                incomplete.append(key)
        if not runs:
            continue
        gains = [_run_gains(run, budgets, top, paper, blocks) for run in runs]
        totals = np.array([g[0] for g in gains])  # (runs, budgets)
        arrays[algo] = np.stack([g[1] for g in gains])  # (runs, blocks, budgets)
        row: dict[str, Any] = {
            "budgets": budgets, "n_runs": len(runs), "seeds": seeds,
            "timesteps": [[int(run[b]["timesteps"]) for b in budgets] for run in runs],
            "per_run_gain": totals.tolist(),
            "gain_over_paper_rule": totals.mean(axis=0).tolist(),
            "gain_over_paper_rule_ci95": [_interval(list(totals[:, j]), seed) if len(runs) > 1
                                          else None for j in range(len(budgets))],
            "block_gains": arrays[algo].tolist(),
        }
        if cost_limit is not None:
            row["feasible_runs"] = [
                sum(all(c is not None and c <= cost_limit + 1e-9 for c in run[b]["costs"])
                    for run in runs) for b in budgets]
        rows[algo] = row
    if arrays:
        points, cis = sample_efficiency(arrays, n_resamples=n_resamples, seed=seed)
        for algo, row in rows.items():
            row["iqm"] = points[algo].tolist()
            row["iqm_ci95"] = np.asarray(cis[algo]).T.tolist()
    baselines = {name: gain_over_paper_rule(_arr(refs[name], "returns").sum(), top.sum(),
                                            paper.sum())
                 for name in ("greedy_oracle", "fitted_rule") if name in refs}
    return {"budgets": sorted({b for r in rows.values() for b in r["budgets"]}),
            "rows": rows, "baselines": baselines, "incomplete": incomplete}


#: The baselines the capability profile shows beside the learners.
PROFILE_BASELINES = ("greedy_oracle", "fitted_rule")


def capability_profile(matrix: Matrix, tasks: dict[str, list[dict[str, Any]]],
                       normalised_tasks: list[str], above_bound: dict[str, list[str]],
                       seed: int = 0, n_resamples: int = 2_000) -> dict[str, Any]:
    """Each algorithm's gain over the paper's rule (paper's rule 0, the hindsight bound 1) on
    each experiment of ``slope_env.EXPERIMENTS`` in the matrix, and on an experiment's
    control (:data:`EXPERIMENT_CONTROLS`) where the matrix has it.

    A learner's entry: rliable's IQM over its runs × the suite's blocks, each block scored
    from its own totals (the rows' ``block_gains``, as the aggregates and the equal-budget
    tables take them), with its 95 % stratified-bootstrap CI (None below
    ``MIN_RUNS_FOR_CI`` runs), and the mean over runs of the suite-total gain with its CI
    (the task table's cell). A baseline's (:data:`PROFILE_BASELINES`, one deterministic
    run): its suite-total gain with its CI over the suite's episodes. The experiments the
    matrix lacks are listed in ``missing``, those it has without a baselines record yet
    (nothing to score against) in ``unscored``; an experiment where an agent passed the
    bound names it in ``above_bound``."""
    from slope_env import EXPERIMENTS

    groups = []
    for capability, env_id in EXPERIMENTS.items():
        groups.append({"capability": capability, "label": capability, "task": env_id,
                       "control_of": None})
        if capability in EXPERIMENT_CONTROLS:
            label, control = EXPERIMENT_CONTROLS[capability]
            groups.append({"capability": capability, "label": label, "task": control,
                           "control_of": capability})
    missing = {g["capability"]: g["task"] for g in groups
               if g["control_of"] is None and g["task"] not in matrix.tasks}
    unscored = {g["label"]: g["task"] for g in groups
                if g["task"] in matrix.tasks and g["task"] not in normalised_tasks}
    experiments = []
    for group in groups:
        if group["task"] not in normalised_tasks:
            continue
        rows = {r["agent"]: r for r in tasks[group["task"]]}
        learners: dict[str, dict[str, Any]] = {}
        for algo in matrix.algorithms:
            row = rows.get(algo)
            if row is None or not row.get("block_gains"):
                continue
            agg = aggregate_metrics(np.asarray(row["block_gains"], dtype=np.float64),
                                    n_resamples=n_resamples, seed=seed)
            learners[algo] = {"iqm": agg["iqm"], "iqm_ci95": agg["iqm_ci95"],
                              "mean": row["gain_over_paper_rule"],
                              "mean_ci95": row["gain_over_paper_rule_ci95"],
                              "n_runs": row["n_runs"], "n_blocks": agg["n_tasks"],
                              "feasible": row.get("feasible", True)}
        baselines = {name: {"gain": rows[name]["gain_over_paper_rule"],
                            "ci95": rows[name]["gain_over_paper_rule_ci95"]}
                     for name in PROFILE_BASELINES if name in rows}
        experiments.append({**group, "learners": learners, "baselines": baselines,
                            "above_bound": above_bound.get(group["task"], [])})
    algorithms = [a for a in matrix.algorithms
                  if any(a in e["learners"] for e in experiments)]
    return {"experiments": experiments, "algorithms": algorithms, "missing": missing,
            "unscored": unscored}


def gather(matrix: Matrix, out: Path, seed: int = 0, n_resamples: int = 2_000,
           replay: bool = True, trust_ledger: bool = False) -> dict[str, Any]:
    """Leaderboard rows per task, rliable aggregates, profiles and probabilities of
    improvement, from the ledger (missing trials are listed, not guessed; a record that
    does not check is listed in ``rejected_trials`` and left out). ``replay=False`` skips
    replaying a suite episode of each record (records written by hand, in tests);
    ``trust_ledger`` takes the learner records whose models are not in the folder (a
    ledger kept without its run folders) unchecked, listed in ``unchecked_trials``."""
    out = Path(out)
    records, rejected, unchecked = _records(matrix, out, replay, trust_ledger)
    tasks: dict[str, list[dict[str, Any]]] = {}
    normalised_tasks: list[str] = []
    limits = {task: task_cost_limit(task) for task in matrix.tasks}
    budget_tables: dict[str, dict[str, Any]] = {}
    for task in matrix.tasks:
        limit = limits[task]
        base = records.get(f"baselines/{task}")
        refs = None
        if base and {"greedy_oracle", "untuned", "paper_rule"} <= set(base["agents"]):
            refs = dict(base["agents"], top=score_top(task, base["agents"]["greedy_oracle"]))
            normalised_tasks.append(task)
            table = equal_budgets(matrix, task, records, refs, limit, seed, n_resamples)
            if table["rows"]:
                budget_tables[task] = table
        rows = []
        if base:
            for name, run in base["agents"].items():
                rows.append(_row(name, "baseline", [run], [], refs, matrix.n_blocks, seed,
                                 limit))
        for algo in matrix.algorithms:
            recs = [records[k] for s in matrix.seeds
                    if (k := f"{algo}/{task}/seed_{s}") in records]
            if recs:
                rows.append(_row(algo, "learner", [r["agents"][algo] for r in recs], recs,
                                 refs, matrix.n_blocks, seed, limit))
        tasks[task] = rows

    # The top of a score is the hindsight bound: a feasible agent above it beyond its CI, or
    # with an episode above the bound's upper value, is a finding (a broken bound or a
    # broken env), listed and kept out of the aggregates. On a
    # constrained task a row over the cost limit is infeasible: it buys T_D by breaking the
    # constraint, so scoring above the bound (over feasible controllers) is expected of it.
    # Constrained tasks are ranked on their own table and kept out of the cross-task
    # aggregates: a return there means nothing without its cost.
    beaten: dict[str, list[str]] = {}
    for task in normalised_tasks:
        above = [r["agent"] for r in tasks[task] if r.get("feasible", True)
                 and ((r.get("normalized_score_ci95") and r["normalized_score_ci95"][0] > 1 + 1e-9)
                      or r.get("episodes_above_bound", 0) > 0)]
        if above:
            beaten[task] = above
    constrained = [t for t in matrix.tasks if limits[t] is not None]
    infeasible = {t: [r["agent"] for r in tasks[t] if not r.get("feasible", True)]
                  for t in constrained}
    # an experiment's control is that experiment with its help taken away: an ablation,
    # not a task of its own (the default matrix runs it with one learner)
    aggregated_tasks = [t for t in normalised_tasks
                        if t not in beaten and t not in constrained and t not in CONTROL_TASKS]

    # rliable over the (run × (task, block)) matrix of normalised scores of every row that
    # has all the normalised tasks with the same runs
    score_dict: dict[str, np.ndarray] = {}
    gain_dict: dict[str, np.ndarray] = {}
    names = list(BASELINE_NAMES) + list(matrix.algorithms)
    for name in names:
        per_task = [next((r for r in tasks[t] if r["agent"] == name), None)
                    for t in aggregated_tasks]
        if not per_task or any(r is None for r in per_task):
            continue
        n_runs = min(len(r["block_scores"]) for r in per_task)
        score_dict[name] = np.hstack([np.asarray(r["block_scores"][:n_runs]) for r in per_task])
        gain_dict[name] = np.hstack([np.asarray(r["block_gains"][:n_runs]) for r in per_task])
    aggregates = {
        "normalized_score": {k: aggregate_metrics(v, n_resamples=n_resamples, seed=seed)
                             for k, v in score_dict.items()},
        "gain_over_paper_rule": {k: aggregate_metrics(v, n_resamples=n_resamples, seed=seed)
                                 for k, v in gain_dict.items()},
    }
    # each learner against the paper's rule, then everything but the far-off rows against
    # PPO; a pair is compared once (P(Y > X) is 1 − P(X > Y))
    wanted: list[tuple[str, str]] = []
    learners = [a for a in matrix.algorithms if a in score_dict]
    if "paper_rule" in score_dict:
        wanted += [(x, "paper_rule") for x in learners]
    if "ppo" in score_dict:
        wanted += [(x, "ppo") for x in score_dict if x not in ("ppo", "untuned", "random")]
    pairs: dict[str, dict[str, Any]] = {}
    for x, y in wanted:
        if f"{x},{y}" not in pairs and f"{y},{x}" not in pairs:
            pairs[f"{x},{y}"] = probability_of_improvement(
                score_dict[x], score_dict[y], n_resamples=n_resamples, seed=seed)
    profiles: dict[str, Any] = {}
    if score_dict:
        taus = np.linspace(-0.2, 1.05, 251)
        prof, prof_ci = performance_profiles(score_dict, taus, n_resamples=n_resamples,
                                             seed=seed)
        profiles = {"tau": taus, "profiles": prof, "cis": prof_ci}
    missing = [t["key"] for t in matrix.trials() if t["key"] not in records]
    profile = capability_profile(matrix, tasks, normalised_tasks, beaten, seed, n_resamples)
    return {"matrix": matrix.to_dict(), "smoke_test": matrix.quick,
            "provenance": provenance(), "tasks": tasks, "normalised_tasks": normalised_tasks,
            "above_bound": beaten, "aggregated_tasks": aggregated_tasks,
            "constrained_tasks": {t: limits[t] for t in constrained},
            "infeasible": infeasible,
            "aggregates": aggregates, "probability_of_improvement": pairs,
            "performance_profiles": profiles, "equal_budgets": budget_tables,
            "capability_profile": profile, "missing_trials": missing,
            "rejected_trials": rejected, "unchecked_trials": unchecked,
            "score_matrices": {"normalized_score": score_dict, "gain_over_paper_rule": gain_dict}}


# ---------------------------------------------------------------------------- writing
def _ci(row: dict[str, Any], key: str, digits: int) -> str:
    v = row.get(key)
    if v is None:
        return "–"
    ci = row.get(key + "_ci95")
    text = f"{v:.{digits}f}"
    if _has_width(ci, digits):
        text += f" {format_ci(ci, digits)}"
    elif ci is None and row.get("ci_over") == NO_CI:
        text += f" {NO_CI}"
    return text


def _has_width(ci: list[float] | None, digits: int) -> bool:
    """Whether an interval's ends differ as printed (one value on every episode gives ends
    a rounding error apart: no interval to show)."""
    return bool(ci) and f"{ci[0]:.{digits}f}" != f"{ci[1]:.{digits}f}"


def _fmt_interval(value: float, ci: list[float] | None, digits: int = 3) -> str:
    text = f"{value:.{digits}f}"
    if _has_width(ci, digits):
        text += f" {format_ci(ci, digits)}"
    return text


def _equal_budget_lines(results: dict[str, Any]) -> list[str]:
    """The "gain at equal budgets" tables: one per task, a column per budget."""
    tables = results.get("equal_budgets") or {}
    if not tables:
        return []
    lines = [
        "## Gain over the paper's rule at equal env-step budgets", "",
        "Each learner's current policy scored on the task's suite during training, at the "
        "first step count at or past each budget (steps come in chunks of n_envs; "
        "`budget_evaluations.json` in each run folder), against the same references as the "
        "tables above (paper's rule 0, the hindsight bound 1). Cell: rliable's IQM over runs "
        "× suite blocks with its 95 % stratified-bootstrap CI; then the mean over runs of "
        "the suite-total gain. A budget above an algorithm's own is left blank. "
        "Curves: `sample_efficiency.png`.", ""]
    for task, table in tables.items():
        budgets = table["budgets"]
        lines += [f"### {task}", "",
                  "| agent | runs | " + " | ".join(f"{b:,} steps".replace(",", " ")
                                                  for b in budgets) + " | steps past the "
                  "budget (max) |",
                  "|---|---:|" + "---:|" * len(budgets) + "---:|"]
        for name, row in table["rows"].items():
            cells = []
            for b in budgets:
                if b not in row["budgets"]:
                    cells.append("–")
                    continue
                j = row["budgets"].index(b)
                cell = (f"{_fmt_interval(row['iqm'][j], row['iqm_ci95'][j])}; mean "
                        f"{row['gain_over_paper_rule'][j]:.3f}")
                if "feasible_runs" in row:
                    cell += f" ({row['feasible_runs'][j]}/{row['n_runs']} feasible)"
                cells.append(cell)
            past = max(t - b for ts in row["timesteps"] for t, b in zip(ts, row["budgets"],
                                                                         strict=True))
            lines.append(f"| **{name}** | {row['n_runs']} | " + " | ".join(cells)
                         + f" | {past} |")
        base = table.get("baselines") or {}
        if base:
            lines += ["", "Without training (the same at every budget): "
                      + ", ".join(f"{k} {v:.3f}" for k, v in base.items()) + "."]
        if table.get("incomplete"):
            lines += ["", "Runs without every budget evaluation (left out): "
                      + ", ".join(table["incomplete"]) + "."]
        lines.append("")
    return lines


def _capability_lines(results: dict[str, Any]) -> list[str]:
    """The capability profile's table: a row per experiment, a column per algorithm and
    per profile baseline."""
    profile = results.get("capability_profile") or {}
    experiments = profile.get("experiments") or []
    missing = profile.get("missing") or {}
    unscored = profile.get("unscored") or {}
    if not experiments and not missing and not unscored:
        return []
    lines = ["## Capability profile", ""]
    if experiments:
        algos = profile["algorithms"]
        base = [b for b in PROFILE_BASELINES if any(b in e["baselines"] for e in experiments)]
        lines += [
            "Each algorithm's gain over the paper's rule (paper's rule 0, the hindsight bound 1) "
            "on each experiment of `slope_env.EXPERIMENTS` (docs/experiments.md), each "
            "isolating one capability. Learner cell: rliable's IQM over runs × suite blocks "
            f"with its 95 % stratified-bootstrap CI ({NO_CI}: fewer than {MIN_RUNS_FOR_CI} "
            "runs); then the mean over runs of the suite-total gain. Baselines: their "
            "suite-total gain, CI over the suite's episodes. Figure: "
            "`capability_profile.png`.", "",
            "| capability | task | " + " | ".join(f"**{a}**" for a in algos)
            + "".join(f" | {b}" for b in base) + " |",
            "|---|---|" + "---:|" * (len(algos) + len(base))]
        for e in experiments:
            cells = []
            for a in algos:
                g = e["learners"].get(a)
                if g is None:
                    cells.append("–")
                    continue
                iqm = _fmt_interval(g["iqm"], g["iqm_ci95"])
                if g["iqm_ci95"] is None:
                    iqm += f" {NO_CI}"
                cells.append(f"{iqm}; mean {g['mean']:.3f} ({g['n_runs']} runs)"
                             + ("" if g["feasible"] else " (infeasible)"))
            for b in base:
                g = e["baselines"].get(b)
                cells.append("–" if g is None or g["gain"] is None
                             else _fmt_interval(g["gain"], g["ci95"]))
            lines.append(f"| {e['label']} | `{e['task']}` | " + " | ".join(cells) + " |")
        flagged = [e for e in experiments if e["above_bound"]]
        for e in flagged:
            lines += ["", f"**{e['task']}: above the hindsight bound** "
                      f"({', '.join(e['above_bound'])}): a finding, see its table."]
        lines.append("")
    if missing:
        lines += ["Experiments not in this matrix (left out of the profile): "
                  + ", ".join(f"{c} (`{t}`)" for c, t in missing.items()) + ".", ""]
    if unscored:
        lines += ["Experiments without a finished baselines trial (nothing to score "
                  "against yet): " + ", ".join(f"{c} (`{t}`)" for c, t in unscored.items())
                  + ".", ""]
    return lines


def leaderboard_markdown(results: dict[str, Any], sweeps: list[dict[str, Any]]) -> str:
    m = results["matrix"]
    quick = " (--quick)" if m["quick"] else ""
    lines = [
        "# Benchmark leaderboard", "",
        *([SMOKE_TEST_BANNER, ""] if m["quick"] else []),
        f"Matrix: {', '.join(m['algorithms'])} × {len(m['tasks'])} task(s) × seeds "
        f"{m['seeds']}; budgets {m['timesteps']} env steps; suite of {m['n_episodes']} seeded "
        f"episodes per trial (seeds 1 000 000+, never trained on){quick}.",
        "",
        "Each cell: the mean over runs (training seeds) and its 95 % CI, a percentile bootstrap "
        f"over runs ({NO_CI}: fewer than {MIN_RUNS_FOR_CI} runs, no interval); a baseline is "
        "one deterministic run, so its CI is over the suite's episodes "
        "(paired across agents for the scores). Normalised score: untuned = 0, the hindsight "
        "bound (the best return any controller can reach on each episode, docs/bound.md) = 1; "
        "gain over the paper's rule: paper's rule (1/6, 35 cm) = 0, the bound = 1 (both from "
        "suite totals); steady-state regret: T_D_opt − T_D (N) averaged over the steps after the "
        "ramp any target needs from the start at full rate; cost: Σ info[\"cost\"] per episode.",
        "",
    ]
    for task, rows in results["tasks"].items():
        normalised = task in results["normalised_tasks"]
        ramp = next((r["ramp_steps"] for r in rows if r.get("ramp_steps")), None)
        lines += [f"## {task}", ""]
        if not normalised:
            lines += ["Not a SlopeTraction env: no optimum, so raw return only.", ""]
        limit = results.get("constrained_tasks", {}).get(task)
        if limit is not None:
            bad = results.get("infeasible", {}).get(task, [])
            lines += [f"Constrained task: cost limit {limit:g} per suite episode (Σ "
                      "info[\"cost\"]). A run over it is **infeasible**: it buys T_D by "
                      "breaking the constraint, so its score is not comparable with the "
                      "feasible rows'. A run is feasible when every suite episode is within "
                      "the limit. Ranked on this table only, not in the aggregates."
                      + (f" Infeasible here: {', '.join(bad)}." if bad else ""), ""]
        if task in results.get("above_bound", {}):
            lines += [f"**Above the hindsight bound on this task** (normalised score above 1 "
                      "beyond its CI, or an episode above the bound's upper value: "
                      f"{', '.join(results['above_bound'][task])}): no "
                      "controller can do that, so the bound or the env is wrong here -- a "
                      "finding to chase. Left out of the aggregates.", ""]
        feas_head, feas_rule = (" feasible runs |", "---:|") if limit is not None else ("", "")
        lines += [
            "| agent | runs | normalised score | gain over paper's rule | steady-state regret "
            f"(N{f', steps ≥ {ramp}' if ramp else ''}) | mean cost |{feas_head} mean return | "
            "env steps | train wall time (s) |",
            f"|---|---:|---:|---:|---:|---:|{feas_rule}---:|---:|---:|",
        ]
        for r in rows:
            label = f"**{r['agent']}**" if r["kind"] == "learner" else r["agent"]
            if not r.get("feasible", True):
                label += " (infeasible)"
            feas = f" {r['feasible_runs']}/{r['n_runs']} |" if limit is not None else ""
            lines.append(
                f"| {label} | {r['n_runs']} | {_ci(r, 'normalized_score', 4)} | "
                f"{_ci(r, 'gain_over_paper_rule', 3)} | {_ci(r, 'steady_state_regret_N', 1)} | "
                f"{_ci(r, 'mean_cost', 2)} |{feas} {_ci(r, 'mean_return', 3)} | "
                f"{_ci(r, 'timesteps', 0)} | {_ci(r, 'train_wall_time_s', 1)} |")
        lines.append("")
    agg = results["aggregates"]["normalized_score"]
    if agg:
        gains = results["aggregates"]["gain_over_paper_rule"]
        lines += [
            "## Aggregates (rliable)", "",
            f"Over runs × ({len(results['aggregated_tasks'])} tasks "
            f"({', '.join(results['aggregated_tasks'])}) × {m['n_blocks']} suite "
            "blocks), each block normalised from its own totals; 95 % stratified-bootstrap CIs "
            f"(runs resampled within each block; {NO_CI}: fewer than {MIN_RUNS_FOR_CI} runs).",
            "",
            "| agent | runs | IQM score | mean score | median score | optimality gap | IQM gain "
            "over paper's rule |",
            "|---|---:|---:|---:|---:|---:|---:|",
        ]
        for name, a in agg.items():
            def fmt(d, k, digits=4):
                ci = d[f"{k}_ci95"]
                return f"{d[k]:.{digits}f}" + ("" if ci is not None
                                               and not _has_width(ci, digits)
                                               else f" {format_ci(ci, digits)}")
            lines.append(f"| {name} | {a['n_runs']} | {fmt(a, 'iqm')} | {fmt(a, 'mean')} | "
                         f"{fmt(a, 'median')} | {fmt(a, 'optimality_gap')} | "
                         f"{fmt(gains[name], 'iqm', 3)} |")
        lines.append("")
    poi = results["probability_of_improvement"]
    if poi:
        lines += ["Probability of improvement P(X > Y) (rliable, 95 % CI; each pair once: "
                  "P(Y > X) = 1 − P(X > Y)):", ""]
        for pair, p in poi.items():
            x, y = pair.split(",")
            lines.append(f"- P({x} > {y}) = {p['probability']:.3f} "
                         f"{format_ci(p['ci95'], 3)}")
        lines.append("")
    lines += _capability_lines(results)
    lines += _equal_budget_lines(results)
    rejected = results.get("rejected_trials", {})
    missing = [k for k in results["missing_trials"] if k not in rejected]
    if missing:
        lines += ["Trials not finished (not in the ledger): " + ", ".join(missing), ""]
    if results.get("unchecked_trials"):
        lines += ["Taken from the ledger unchecked (their models are not in the folder; "
                  "--trust-ledger): " + ", ".join(results["unchecked_trials"]), ""]
    if rejected:
        lines += ["Trials whose ledger record does not check (a suite episode replayed gives "
                  "another result; left out; delete the record to run the trial again): "
                  + "; ".join(f"{k}: {why}" for k, why in rejected.items()), ""]
    if sweeps:
        total = sum(s.get("wall_time_s") or 0.0 for s in sweeps)
        lines += ["## Sweeps", "",
                  "| started | trials to run | already in the ledger | wall time (s) |",
                  "|---|---:|---:|---:|"]
        lines += [f"| {s['started']} | {len(s['ran'])} | {s['already_done']} | "
                  + (f"{s['wall_time_s']:.0f} |" if s.get("finished") else "stopped before "
                     "the end |") for s in sweeps]
        lines += ["", f"Total wall time of the finished sweeps: {total:.0f} s.", ""]
    figures = results.get("figures", [])
    if figures:
        lines += ["## Figures", ""] + [f"![{f}]({f})" for f in figures] + [""]
    return "\n".join(lines)


def write_results(matrix: Matrix, out: Path, seed: int = 0, trust_ledger: bool = False
                  ) -> list[Path]:
    """Gather the ledger into ``results.json``, ``leaderboard.md``, the rliable figures and
    the capability profile (``trust_ledger``: see :func:`gather`)."""
    out = Path(out)
    results = gather(matrix, out, seed=seed, trust_ledger=trust_ledger)
    figures: list[Path] = []
    if results["aggregates"]["normalized_score"]:
        figures += plot_aggregates(results["aggregates"], out)
        figures.append(plot_performance_profiles(results["performance_profiles"],
                                                 out / "performance_profiles.png"))
    if results["probability_of_improvement"]:
        figures.append(plot_poi(results["probability_of_improvement"],
                                out / "probability_of_improvement.png"))
    if results["capability_profile"]["experiments"]:
        figures.append(plot_capability_profile(results["capability_profile"],
                                               out / "capability_profile.png"))
    if results["equal_budgets"]:
        figures.append(plot_sample_efficiency(results["equal_budgets"],
                                              out / "sample_efficiency.png"))
    results["figures"] = [f.name for f in figures]
    sweeps = read_sweeps(out)
    results["sweeps"] = sweeps
    write_json(out / RESULTS_FILE, results)
    atomic_write_text(out / LEADERBOARD_FILE, leaderboard_markdown(results, sweeps))
    return [out / RESULTS_FILE, out / LEADERBOARD_FILE, *figures]
