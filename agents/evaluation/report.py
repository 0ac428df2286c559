"""The benchmark: every agent on the same seeded suite and policy-map grid, written up.

:func:`run_benchmark` computes; :func:`write_report` writes ``report.json``, ``report.md``,
``policy_map_<agent>.png`` and ``episode_trace.png``; :func:`markdown_table` is what
``evaluate.py`` prints.
"""

from __future__ import annotations

import itertools
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from agents.config.algorithms import DEFAULT_ALGO
from agents.controllers.baselines import BASELINES, make_baseline
from agents.environments import SUITE_SEED_BASE, make_env, vehicle_weight
from agents.evaluation.plots import plot_episode_trace, plot_policy_map
from agents.evaluation.policy_map import Acceptance, PolicyMap, policy_map
from agents.evaluation.provenance import SMOKE_TEST_BANNER, provenance
from agents.evaluation.rollouts import Agent, EnvPool
from agents.evaluation.statistics import (
    aggregate_metrics,
    format_ci,
    gain_over_paper_rule,
    iqm,
    normalized_score,
    relative_score_ci,
)
from agents.evaluation.suite import (
    SuiteResult,
    block_scores,
    bound_result,
    evaluate_on_suite,
    suite_seeds,
)
from agents.runs.loading import load_trained_agent
from slope_env.atomic import atomic_write, atomic_write_text

ACCEPT_SCORE = 0.95
#: the policy-map acceptance (T_D within 0.1 % W where |T_D_opt| > 1 % W, 0.5 % W elsewhere;
#: e and H judged only where their range moves T_D by more than that; docs/agents.md)
ACCEPTANCE = Acceptance()


@dataclass
class Benchmark:
    """One task's benchmark: the suite's episodes and blocks, the policy-map grid, the env."""

    env_id: str
    n_episodes: int = 100
    n_blocks: int = 10  # the suite's fixed blocks of episodes: the "tasks" of the IQM
    n_slopes: int = 11
    n_slips: int = 15
    settle_steps: int = 100
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    pool_size: int = 50
    #: score against the hindsight bound (1 = the best any controller can reach on each
    #: episode; docs/bound.md); False: against the greedy per-step oracle
    bound: bool = True
    #: a quick run (``evaluate.py --quick``): the report says it is not for citation
    smoke_test: bool = False


def map_env_kwargs(env_id: str, env_kwargs: dict[str, Any]) -> dict[str, Any]:
    """The policy map reads the settled state without clinometer noise, when the env allows."""
    kwargs = {**env_kwargs, "clinometer_noise": 0.0}
    try:
        make_env(env_id, kwargs).close()
    except TypeError:
        kwargs = dict(env_kwargs)
    return kwargs


def load_models(paths: list[Path], env_id: str, env_kwargs: dict[str, Any],
                no_normalization: bool = False, algo: str = DEFAULT_ALGO) -> dict[str, Agent]:
    """Load every model (raising :class:`~agents.runs.files.ModelLoadError` before anything
    runs),
    each named by its algorithm: ``<algo>`` for one model, ``<algo>_<run folder>`` for
    several, with the folder above it (then a number) added until the names are unique —
    two models are never merged under one name."""
    env = make_env(env_id, env_kwargs)
    agents: dict[str, Agent] = {}
    try:
        for path in paths:
            agent = load_trained_agent(path, env, no_normalization=no_normalization, algo=algo)
            run = Path(path) if Path(path).is_dir() else Path(path).parent
            candidates = ([agent.algo] if len(paths) == 1 else []) + [
                f"{agent.algo}_{run.name}", f"{agent.algo}_{run.parent.name}_{run.name}"]
            numbered = (f"{candidates[-1]}_{k}" for k in itertools.count(2))
            name = next(c for c in itertools.chain(candidates, numbered) if c not in agents)
            agent.name = name
            agents[name] = agent
    finally:
        env.close()
    return agents


def agent_label(agent: Agent) -> str:
    """The algorithm a trained agent was trained with (``TrainedAgent.algo``, recorded in its
    run's config.yml); ``"model"`` for a plain ``predict`` object without one."""
    return str(getattr(agent, "algo", None) or "model")


def run_benchmark(bench: Benchmark, models: dict[str, Agent],
                  baselines: list[str] | None = None, seed: int = 0) -> dict[str, Any]:
    """Evaluate ``models`` and the named baselines; return the report and the figures' data."""
    baselines = list(BASELINES) if baselines is None else baselines
    for required in ("greedy_oracle", "untuned", "paper_rule"):  # the references of the scores
        if required not in baselines:
            baselines.append(required)
    seeds = suite_seeds(bench.n_episodes)
    pool = EnvPool(bench.env_id, min(bench.pool_size, bench.n_episodes), bench.env_kwargs)
    map_pool = EnvPool(bench.env_id, bench.pool_size, map_env_kwargs(bench.env_id,
                                                                       bench.env_kwargs))
    env0 = pool.envs[0]
    weight = vehicle_weight(env0)
    agents: dict[str, Agent] = {name: make_baseline(name, env0) for name in baselines}
    agents.update(models)

    results: dict[str, SuiteResult] = {}
    maps: dict[str, PolicyMap] = {}
    for name, agent in agents.items():
        results[name] = evaluate_on_suite(agent, name, pool, seeds, keep_episodes=True)
        if name != "random":
            maps[name] = policy_map(agent, map_pool, n_slopes=bench.n_slopes,
                                    n_slips=bench.n_slips, settle_steps=bench.settle_steps)
    oracle, untuned, paper = results["greedy_oracle"], results["untuned"], results["paper_rule"]
    bounds = _suite_bound(bench, seeds) if bench.bound else None
    top = oracle if bounds is None else bound_result(bounds)

    report: dict[str, Any] = {
        "env_id": bench.env_id,
        "vehicle_weight_N": weight,
        "suite": {"n_episodes": bench.n_episodes, "seeds": [int(seeds[0]), int(seeds[-1])],
                  "seed_base": SUITE_SEED_BASE, "env_kwargs": bench.env_kwargs,
                  "n_blocks": bench.n_blocks},
        "policy_map_grid": {"n_slopes": bench.n_slopes, "n_slips": bench.n_slips,
                            "settle_steps": bench.settle_steps,
                            "env_kwargs": map_pool.env_kwargs},
        "score_top": "greedy_oracle" if bounds is None else "hindsight_bound",
        "smoke_test": bench.smoke_test,
        "provenance": provenance(),
        "agents": {},
    }
    if bounds is not None:
        report["bound"] = _bound_summary(bounds, untuned)
    for name, res in results.items():
        entry = {"kind": agent_label(agents[name]) if name in models else "baseline",
                 **res.summary(seed=seed),
                 "total_return": res.total_return,
                 "normalized_score": normalized_score(res.total_return, top.total_return,
                                                      untuned.total_return),
                 "normalized_score_ci95": list(relative_score_ci(
                     res.returns, top.returns, untuned.returns, seed=seed)),
                 "gain_over_paper_rule": gain_over_paper_rule(
                     res.total_return, top.total_return, paper.total_return),
                 "gain_over_paper_rule_ci95": list(relative_score_ci(
                     res.returns, top.returns, paper.returns, seed=seed))}
        if bounds is not None:
            entry["episodes_above_bound"] = _above_bound(res, bounds, _cost_limit(env0))
        if name in maps:
            entry["policy_map"] = ACCEPTANCE.judge(maps[name])
        report["agents"][name] = entry

    ppo_names = [n for n in models]  # every trained model, aggregated per algorithm
    if ppo_names:
        report["aggregate"] = {}
        for algo in dict.fromkeys(agent_label(models[n]) for n in ppo_names):
            runs = [n for n in ppo_names if agent_label(models[n]) == algo]
            matrix = np.array([block_scores(results[n], top, untuned, bench.n_blocks)
                               for n in runs])
            gains = np.array([block_scores(results[n], top, paper, bench.n_blocks)
                              for n in runs])
            agg = _aggregate(matrix, seed)
            agg["gain_over_paper_rule"] = _aggregate(gains, seed)
            agg["runs"] = runs
            agg["per_run_score"] = [report["agents"][n]["normalized_score"] for n in runs]
            # the (runs x blocks) matrices the aggregates are computed from, so that runs
            # in different reports can be compared (rliable's probability of improvement)
            agg["block_scores"] = matrix.tolist()
            agg["block_gains"] = gains.tolist()
            report["aggregate"][algo] = agg
        report["acceptance"] = {
            n: {
                "normalized_score": report["agents"][n]["normalized_score"],
                "score_ok": report["agents"][n]["normalized_score"] >= ACCEPT_SCORE,
                "policy_map_ok": report["agents"][n]["policy_map"]["passes"],
            }
            for n in ppo_names
        }
    pool.close()
    map_pool.close()
    return {"report": report, "results": results, "maps": maps}


def _suite_bound(bench: Benchmark, seeds: np.ndarray) -> list[Any] | None:
    """The hindsight bound of the suite's episodes (cached), or None for an env it does not
    cover (not a SlopeTraction env, ``exact=True``)."""
    from slope_env.hindsight import BoundError, suite_bound

    try:
        return suite_bound(bench.env_id, [int(s) for s in seeds], bench.env_kwargs)
    except BoundError:
        return None


def _bound_summary(bounds: list[Any], untuned: SuiteResult) -> dict[str, Any]:
    """Suite totals of the bound and its gap: relative to the total, and per episode
    relative to the score's scale there (lower − the untuned vehicle's return)."""
    lower = np.array([b.lower for b in bounds])
    upper = np.array([b.upper for b in bounds])
    scale = lower - untuned.returns
    return {"lower": float(lower.sum()), "upper": float(upper.sum()),
            "relative_gap": float((upper - lower).sum() / (lower.sum() - untuned.total_return)),
            "relative_gap_worst_episode": float(np.max((upper - lower) / np.maximum(scale,
                                                                                    1e-12))),
            "per_episode": {"lower": lower.tolist(), "upper": upper.tolist()}}


def _cost_limit(env: Any) -> float | None:
    limit = getattr(env.unwrapped, "cost_limit", None)
    return None if limit is None else float(limit)


def _above_bound(res: SuiteResult, bounds: list[Any], cost_limit: float | None) -> int:
    """Episodes (within the cost limit) whose return exceeds the bound's upper value: a
    finding, never a score (the bound holds for every controller)."""
    upper = np.array([b.upper for b in bounds])
    ok = np.ones(len(upper), dtype=bool)
    if cost_limit is not None and res.has_cost:
        ok = ~(res.costs > cost_limit + 1e-9)
    return int(np.sum(ok & (res.returns > upper + 1e-9)))


def _aggregate(matrix: np.ndarray, seed: int) -> dict[str, Any]:
    """rliable's aggregates; without rliable installed, the point estimates and a note."""
    try:
        return aggregate_metrics(matrix, seed=seed)
    except ImportError as exc:
        m = np.atleast_2d(matrix)
        nan = [float("nan"), float("nan")]
        return {"n_runs": int(m.shape[0]), "n_tasks": int(m.shape[1]),
                "iqm": float(iqm(m)), "iqm_ci95": nan, "mean": float(m.mean()),
                "mean_ci95": nan, "median": float(np.median(m.mean(axis=0))),
                "median_ci95": nan,
                "optimality_gap": float(1.0 - np.minimum(m, 1.0).mean()),
                "optimality_gap_ci95": nan, "note": str(exc)}


# ---------------------------------------------------------------------------- writing
def _fmt_ci(lo: float, hi: float, digits: int = 1) -> str:
    return f"[{lo:.{digits}f}, {hi:.{digits}f}]"


def markdown_table(report: dict[str, Any]) -> str:
    w = report["vehicle_weight_N"]
    ramp = next((a["ramp_steps"] for a in report["agents"].values()
                 if a.get("ramp_steps") is not None), None)
    lines = [
        "| agent | mean return | mean cost | mean regret (N) [95 % CI] | steady-state regret "
        f"(N, steps ≥ {ramp}) [95 % CI] | normalised score [95 % CI] | gain over paper's rule "
        "[95 % CI] | safety violations (steps / episodes) | terminations | map: max T_D gap "
        "(% W) | map: max abs(e − e_opt) | map: max abs(H − H_opt) (cm) |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for name, a in report["agents"].items():
        pm = a.get("policy_map")
        map_cols = ("– | – | –" if pm is None else
                    f"{100 * pm['max_td_gap_frac_W']:.3f} | {pm['max_e_dev']:.4f} | "
                    f"{pm['max_H_dev_cm']:.2f}")
        cost = "–" if a.get("mean_cost") is None else f"{a['mean_cost']:.2f}"
        lines.append(
            f"| {name} | {a['mean_return']:.3f} | {cost} | {a['mean_regret_N']:.1f} "
            f"{_fmt_ci(*a['regret_ci95_N'])} | {a['steady_state_regret_N']:.1f} "
            f"{_fmt_ci(*a['steady_state_regret_ci95_N'])} | {a['normalized_score']:.4f} "
            f"{_fmt_ci(*a['normalized_score_ci95'], 4)} | {a['gain_over_paper_rule']:.3f} "
            f"{_fmt_ci(*a['gain_over_paper_rule_ci95'], 3)} | "
            f"{a['safety_violation_steps']} / {a['episodes_with_violation']} | "
            f"{a['terminations']} | {map_cols} |"
        )
    lines.append("")
    lines.append(f"W = {w:.0f} N; return = Σ T_D / W over the episode; cost = Σ info[\"cost\"] "
                 "over the episode; regret = T_D_opt − T_D per step, averaged over the episode; "
                 f"steady-state regret: the same from step {ramp} on, the step by which any "
                 "target in the mechanism's range is reached from the start at full rate. "
                 f"Normalised score: untuned = 0, {_top_words(report)} = 1; gain over the "
                 f"paper's rule: paper's rule = 0, {_top_words(report)} = 1 (suite totals; CIs: "
                 "percentile bootstrap over episodes, paired across agents).")
    bound = report.get("bound")
    if bound is not None:
        lines.append("")
        lines.append(f"Hindsight bound (docs/bound.md): lower {bound['lower']:.4f} (replayed), "
                     f"upper {bound['upper']:.4f}; gap {bound['relative_gap']:.1e} of the score "
                     f"scale (worst episode {bound['relative_gap_worst_episode']:.1e}).")
        above = [n for n, a in report["agents"].items() if a.get("episodes_above_bound")]
        if above:
            lines.append("ABOVE THE BOUND (a finding to chase, not a score): " + ", ".join(
                f"{n} on {report['agents'][n]['episodes_above_bound']} episodes"
                for n in above))
    for algo, agg in report.get("aggregate", {}).items():
        lines.append("")
        gain = agg["gain_over_paper_rule"]
        lines.append(
            f"{algo} over {agg['n_runs']} run(s) × {agg['n_tasks']} suite blocks: IQM normalised "
            f"score {agg['iqm']:.4f} {format_ci(agg['iqm_ci95'], 4)}, mean {agg['mean']:.4f} "
            f"{format_ci(agg['mean_ci95'], 4)}, optimality gap {agg['optimality_gap']:.4f} "
            f"{format_ci(agg['optimality_gap_ci95'], 4)}; IQM gain over the paper's rule "
            f"{gain['iqm']:.3f} {format_ci(gain['iqm_ci95'], 3)} (95 % stratified-bootstrap "
            "CIs over runs, rliable; none from fewer than 3 runs)."
        )
        if "note" in agg:
            lines.append(f"({agg['note']})")
    return "\n".join(lines)


def _top_words(report: dict[str, Any]) -> str:
    return ("the hindsight bound (the best return any controller can reach)"
            if report.get("score_top") == "hindsight_bound" else "greedy_oracle")


def acceptance_text(rule: Acceptance = ACCEPTANCE) -> str:
    """The acceptance in words, with its numbers."""
    return (f"Score ≥ {ACCEPT_SCORE}; policy map over slope [0, π/18] × the env's slip range: "
            f"T_D within {100 * rule.td_tol_far:g} % W of T_D_opt where |T_D_opt| > "
            f"{100 * rule.band:g} % W and within {100 * rule.td_tol_near:g} % W elsewhere; e "
            f"within {rule.e_tol} of e_opt where the whole e range (at H_opt) moves T_D by more "
            f"than that cell's T_D tolerance, H within {rule.h_tol} cm of H_opt where the whole "
            "H range (at e_opt) does; e and H never judged where the task's optimum is a line; "
            "no cost at the settled state.")


def acceptance_line(name: str, acc: dict[str, Any], pm: dict[str, Any]) -> str:
    """One agent's verdict: score, worst T_D gap (over its tolerance), e and H where judged."""
    verdict = "PASS" if acc["score_ok"] and acc["policy_map_ok"] else "FAIL"
    return (f"- {name}: score {acc['normalized_score']:.4f} "
            f"({'ok' if acc['score_ok'] else 'below'}); policy map "
            f"{'ok' if acc['policy_map_ok'] else 'outside tolerance'}: worst T_D gap "
            f"{100 * pm['max_td_gap_far_frac_W']:.3f} % W where |T_D_opt| > 1 % W, "
            f"{100 * pm['max_td_gap_near_frac_W']:.3f} % W elsewhere "
            f"({pm['max_td_gap_over_tolerance']:.2f} × its tolerance), max abs(e − e_opt) "
            f"{pm['max_e_dev']:.4f} on {pm['e_judged_points']} judged cells, max abs(H − H_opt) "
            f"{pm['max_H_dev_cm']:.2f} cm on {pm['H_judged_points']} → {verdict}")


def _markdown(report: dict[str, Any], figures: list[str]) -> str:
    s = report["suite"]
    banner = [SMOKE_TEST_BANNER, ""] if report.get("smoke_test") else []
    out = [
        f"# Benchmark report: {report['env_id']}",
        "",
        *banner,
        f"Suite: {s['n_episodes']} seeded episodes (seeds {s['seeds'][0]}–{s['seeds'][1]}, "
        "never used in training), deterministic actions. Normalised score from suite totals: "
        f"untuned vehicle (e = 0, H = 0) = 0, {_top_words(report)} = 1.",
        "",
        markdown_table(report),
        "",
    ]
    if "acceptance" in report:
        out += ["## Acceptance", "",
                acceptance_text(), ""]
        for name, acc in report["acceptance"].items():
            out.append(acceptance_line(name, acc, report["agents"][name]["policy_map"]))
        out.append("")
    out += ["## Figures", ""] + [f"![{f}]({f})" for f in figures]
    return "\n".join(out) + "\n"


def write_report(bench_out: dict[str, Any], out_dir: Path, trace_agents: list[str] | None = None,
                 map_agents: list[str] | None = None) -> list[Path]:
    """Write report.json, report.md and the figures into ``out_dir`` (each file atomically);
    return the paths. The policy maps: every trained model's and the oracle's."""
    report, results, maps = bench_out["report"], bench_out["results"], bench_out["maps"]
    out_dir = Path(out_dir)
    learners = [n for n, a in report["agents"].items() if a["kind"] != "baseline"]
    map_agents = map_agents or [*learners, "greedy_oracle"]
    trace_agents = trace_agents or (learners[:1] + ["greedy_oracle", "paper_rule", "untuned"])
    figures: list[Path] = []
    for name in map_agents:
        if name in maps:
            figures.append(atomic_write(out_dir / f"policy_map_{name}.png",
                                        lambda tmp, n=name: plot_policy_map(
                                            maps[n], Path(tmp),
                                            title=f"{n} on {report['env_id']}")))
    traces = {n: results[n].episodes[0] for n in trace_agents if n in results}
    if traces:
        figures.append(atomic_write(out_dir / "episode_trace.png", lambda tmp: plot_episode_trace(
            traces, Path(tmp), report["vehicle_weight_N"],
            title=f"{report['env_id']}: suite episode 0")))
    full = dict(report)
    full["policy_maps"] = {n: m.to_dict() for n, m in maps.items()}
    atomic_write_text(out_dir / "report.json", json.dumps(full, indent=1))
    atomic_write_text(out_dir / "report.md", _markdown(report, [f.name for f in figures]))
    return [out_dir / "report.json", out_dir / "report.md", *figures]
