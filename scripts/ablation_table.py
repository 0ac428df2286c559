"""The anticipation ablation's table (scripts/anticipation_ablation.sh): per variant, PPO's
IQM gain over the paper's rule on the suite (bound = 1; rliable's stratified bootstrap over
runs x suite blocks, 95 % CI), its mean cost per episode, and the baselines beside it.

    python scripts/ablation_table.py runs/anticipation_ablation
"""

from __future__ import annotations

import json
import sys
from pathlib import Path


def main(folder: str) -> None:
    rows = []
    for report_file in sorted(Path(folder).glob("eval_*/report.json")):
        report = json.loads(report_file.read_text())
        gain = report["aggregate"]["ppo"]["gain_over_paper_rule"]
        agents = report["agents"]
        runs = report["aggregate"]["ppo"]["runs"]
        cost = sum(agents[r]["mean_cost"] for r in runs) / len(runs)
        per_run = ", ".join(f"{agents[r]['gain_over_paper_rule']:.3f}" for r in runs)
        rows.append((report_file.parent.name.removeprefix("eval_"), report["env_id"],
                     gain["iqm"], gain["iqm_ci95"], per_run, cost,
                     agents["greedy_oracle"]["gain_over_paper_rule"],
                     agents["reachable_greedy"]["gain_over_paper_rule"],
                     agents["fitted_rule"]["gain_over_paper_rule"]))
    print("| variant | id | PPO IQM gain [95 % CI] | per seed | PPO mean cost / episode "
          "| greedy_oracle | reachable_greedy | fitted_rule |")
    print("|---|---|---:|---|---:|---:|---:|---:|")
    for name, env_id, iqm, (lo, hi), per_run, cost, oracle, reach, rule in rows:
        print(f"| {name} | `{env_id}` | {iqm:.3f} [{lo:.3f}, {hi:.3f}] | {per_run} | "
              f"{cost:.1f} | {oracle:.3f} | {reach:.3f} | {rule:.3f} |")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "runs/anticipation_ablation")
