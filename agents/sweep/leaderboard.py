"""The leaderboard: the ledger of a benchmark sweep gathered into per-task rows (normalised
score, gain over the paper's rule, steady-state regret, cost, steps and wall time, each
with its 95 % CI), rliable's aggregates, performance profiles and probabilities of
improvement (:func:`gather`), written as ``results.json``, ``leaderboard.md`` and the
rliable figures (:func:`write_results`)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from agents.environments import register_envs
from agents.evaluation.plots import plot_aggregates, plot_performance_profiles, plot_poi
from agents.evaluation.statistics import (
    aggregate_metrics,
    bootstrap_ci,
    gain_over_paper_rule,
    normalized_score,
    performance_profiles,
    probability_of_improvement,
    relative_score_ci,
)
from agents.evaluation.suite import suite_seeds
from agents.sweep.ledger import (
    LEADERBOARD_FILE,
    RESULTS_FILE,
    SWEEPS_FILE,
    read_ledger,
    write_json,
)
from agents.sweep.matrix import BASELINE_NAMES, Matrix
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


def task_cost_limit(task: str) -> float | None:
    """The registered ``cost_limit`` of ``task`` (per episode of its registered length, the
    suite's episodes), or None: not a constrained task (or not a registered id)."""
    import gymnasium as gym

    register_envs()
    try:
        limit = gym.spec(task).kwargs.get("cost_limit")
    except gym.error.Error:
        return None
    return None if limit is None else float(limit)


def _row(name: str, kind: str, runs: list[dict[str, Any]], extras: list[dict[str, Any]],
         refs: dict[str, dict[str, Any]] | None, n_blocks: int, seed: int,
         cost_limit: float | None = None) -> dict[str, Any]:
    """One leaderboard row: the mean over runs of each per-run suite metric and its 95 % CI
    (percentile bootstrap over runs; one run: over the suite's episodes). On a constrained
    task (``cost_limit`` not None) a run is *feasible* when its mean cost per suite episode
    is within the limit; the row says how many of its runs are."""
    row: dict[str, Any] = {"agent": name, "kind": kind, "n_runs": len(runs),
                           "ci_over": "runs" if len(runs) > 1 else "episodes"}
    per_run: dict[str, list[float]] = {}

    def put(key: str, values: list[float], one_run_ci: list[float] | None) -> None:
        per_run[key] = values
        finite = [v for v in values if v is not None and np.isfinite(v)]
        row[key] = float(np.mean(finite)) if finite else None
        if not finite:
            row[key + "_ci95"] = None
        elif len(runs) > 1:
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
    for task in matrix.tasks:
        limit = limits[task]
        base = records.get(f"baselines/{task}")
        refs = None
        if base and {"greedy_oracle", "untuned", "paper_rule"} <= set(base["agents"]):
            refs = dict(base["agents"], top=score_top(task, base["agents"]["greedy_oracle"]))
            normalised_tasks.append(task)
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

    # The top of a score is the hindsight bound: a feasible agent above it beyond its CI is a
    # finding (a broken bound or a broken env), listed and kept out of the aggregates. On a
    # constrained task a row over the cost limit is infeasible: it buys T_D by breaking the
    # constraint, so scoring above the bound (over feasible controllers) is expected of it.
    # Constrained tasks are ranked on their own table and kept out of the cross-task
    # aggregates: a return there means nothing without its cost.
    beaten: dict[str, list[str]] = {}
    for task in normalised_tasks:
        above = [r["agent"] for r in tasks[task] if r.get("feasible", True)
                 and r.get("normalized_score_ci95") and r["normalized_score_ci95"][0] > 1 + 1e-9]
        if above:
            beaten[task] = above
    constrained = [t for t in matrix.tasks if limits[t] is not None]
    infeasible = {t: [r["agent"] for r in tasks[t] if not r.get("feasible", True)]
                  for t in constrained}
    aggregated_tasks = [t for t in normalised_tasks if t not in beaten and t not in constrained]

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
    pairs: dict[str, dict[str, Any]] = {}
    learners = [a for a in matrix.algorithms if a in score_dict]
    for x in learners:
        if "paper_rule" in score_dict:
            pairs[f"{x},paper_rule"] = probability_of_improvement(
                score_dict[x], score_dict["paper_rule"], n_resamples=n_resamples, seed=seed)
    if "ppo" in score_dict:
        for x in [n for n in score_dict if n not in ("ppo", "untuned", "random")]:
            pairs[f"{x},ppo"] = probability_of_improvement(
                score_dict[x], score_dict["ppo"], n_resamples=n_resamples, seed=seed)
    profiles: dict[str, Any] = {}
    if score_dict:
        taus = np.linspace(-0.2, 1.05, 251)
        prof, prof_ci = performance_profiles(score_dict, taus, n_resamples=n_resamples,
                                             seed=seed)
        profiles = {"tau": taus, "profiles": prof, "cis": prof_ci}
    missing = [t["key"] for t in matrix.trials() if t["key"] not in records]
    return {"matrix": matrix.to_dict(), "tasks": tasks, "normalised_tasks": normalised_tasks,
            "above_bound": beaten, "aggregated_tasks": aggregated_tasks,
            "constrained_tasks": {t: limits[t] for t in constrained},
            "infeasible": infeasible,
            "aggregates": aggregates, "probability_of_improvement": pairs,
            "performance_profiles": profiles, "missing_trials": missing,
            "rejected_trials": rejected, "unchecked_trials": unchecked,
            "score_matrices": {"normalized_score": score_dict, "gain_over_paper_rule": gain_dict}}


# ---------------------------------------------------------------------------- writing
def _ci(row: dict[str, Any], key: str, digits: int) -> str:
    v = row.get(key)
    if v is None:
        return "–"
    ci = row.get(key + "_ci95")
    text = f"{v:.{digits}f}"
    if ci and ci[1] > ci[0]:
        text += f" [{ci[0]:.{digits}f}, {ci[1]:.{digits}f}]"
    return text


def leaderboard_markdown(results: dict[str, Any], sweeps: list[dict[str, Any]]) -> str:
    m = results["matrix"]
    quick = " (--quick)" if m["quick"] else ""
    lines = [
        "# Benchmark leaderboard", "",
        f"Matrix: {', '.join(m['algorithms'])} × {len(m['tasks'])} task(s) × seeds "
        f"{m['seeds']}; budgets {m['timesteps']} env steps; suite of {m['n_episodes']} seeded "
        f"episodes per trial (seeds 1 000 000+, never trained on){quick}.",
        "",
        "Each cell: the mean over runs (training seeds) and its 95 % CI, a percentile bootstrap "
        "over runs; a baseline is one deterministic run, so its CI is over the suite's episodes "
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
                      f"beyond its CI: {', '.join(results['above_bound'][task])}): no "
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
            "(runs resampled within each block).", "",
            "| agent | runs | IQM score | mean score | median score | optimality gap | IQM gain "
            "over paper's rule |",
            "|---|---:|---:|---:|---:|---:|---:|",
        ]
        for name, a in agg.items():
            def fmt(d, k, digits=4):
                lo, hi = d[f"{k}_ci95"]
                return f"{d[k]:.{digits}f}" + (f" [{lo:.{digits}f}, {hi:.{digits}f}]"
                                               if hi > lo else "")
            lines.append(f"| {name} | {a['n_runs']} | {fmt(a, 'iqm')} | {fmt(a, 'mean')} | "
                         f"{fmt(a, 'median')} | {fmt(a, 'optimality_gap')} | "
                         f"{fmt(gains[name], 'iqm', 3)} |")
        lines.append("")
    poi = results["probability_of_improvement"]
    if poi:
        lines += ["Probability of improvement P(X > Y) (rliable, 95 % CI):", ""]
        for pair, p in poi.items():
            x, y = pair.split(",")
            lines.append(f"- P({x} > {y}) = {p['probability']:.3f} "
                         f"[{p['ci95'][0]:.3f}, {p['ci95'][1]:.3f}]")
        lines.append("")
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
    """Gather the ledger into ``results.json``, ``leaderboard.md`` and the rliable figures
    (``trust_ledger``: see :func:`gather`)."""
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
    results["figures"] = [f.name for f in figures]
    sweeps_path = out / SWEEPS_FILE
    sweeps = json.loads(sweeps_path.read_text()) if sweeps_path.is_file() else []
    results["sweeps"] = sweeps
    write_json(out / RESULTS_FILE, results)
    atomic_write_text(out / LEADERBOARD_FILE, leaderboard_markdown(results, sweeps))
    return [out / RESULTS_FILE, out / LEADERBOARD_FILE, *figures]
