"""The anticipation ablation's tables (scripts/anticipation_ablation.sh): per variant, PPO's
IQM gain over the paper's rule on the suite (bound = 1; rliable's stratified bootstrap over
runs x suite blocks, 95 % CI), its mean cost per episode, and the baselines beside it; then,
for every two variants scored on the same suite, rliable's probability that a run of the
row's variant gains more than one of the column's (over the suite blocks, 95 % CI).

    python scripts/ablation_table.py runs/anticipation_ablation
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

from agents.evaluation.statistics import format_ci, probability_of_improvement


def main(folder: str) -> None:
    rows, gains = [], {}
    for report_file in sorted(Path(folder).glob("eval_*/report.json")):
        report = json.loads(report_file.read_text())
        name = report_file.parent.name.removeprefix("eval_")
        aggregate = report["aggregate"]["ppo"]
        gain = aggregate["gain_over_paper_rule"]
        agents = report["agents"]
        runs = aggregate["runs"]
        cost = sum(agents[r]["mean_cost"] for r in runs) / len(runs)
        per_run = ", ".join(f"{agents[r]['gain_over_paper_rule']:.3f}" for r in runs)
        rows.append((name, report["env_id"], gain["iqm"], gain["iqm_ci95"], per_run, cost,
                     agents["greedy_oracle"]["gain_over_paper_rule"],
                     agents["reachable_greedy"]["gain_over_paper_rule"],
                     agents["fitted_rule"]["gain_over_paper_rule"]))
        if "block_gains" in aggregate:  # reports written before it have no matrix
            suite = (*report["suite"]["seeds"], report["suite"]["n_blocks"])
            gains[name] = (suite, np.array(aggregate["block_gains"]))
    print("| variant | id | PPO IQM gain [95 % CI] | per seed | PPO mean cost / episode "
          "| greedy_oracle | reachable_greedy | fitted_rule |")
    print("|---|---|---:|---|---:|---:|---:|---:|")
    for name, env_id, iqm, (lo, hi), per_run, cost, oracle, reach, rule in rows:
        print(f"| {name} | `{env_id}` | {iqm:.3f} [{lo:.3f}, {hi:.3f}] | {per_run} | "
              f"{cost:.1f} | {oracle:.3f} | {reach:.3f} | {rule:.3f} |")
    names = list(gains)
    if len(names) < 2:
        return
    print("\nP(a run of the row's variant gains more than one of the column's), rliable's "
          "probability of improvement over the suite blocks [95 % CI]:\n")
    print("| | " + " | ".join(names) + " |")
    print("|---|" + "---:|" * len(names))
    for a in names:
        cells = []
        for b in names:
            if a == b or gains[a][0] != gains[b][0]:
                cells.append("")
                continue
            p = probability_of_improvement(gains[a][1], gains[b][1])
            cells.append(f"{p['probability']:.2f} {format_ci(p['ci95'], 2)}")
        print(f"| {a} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "runs/anticipation_ablation")
