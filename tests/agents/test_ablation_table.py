"""scripts/ablation_table.py: the ablation's table from its reports, and rliable's probability
of improvement between variants scored on the same suite (from the reports' block matrices)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np


def _report(folder: Path, name: str, block_gains, seeds=(1_000_000, 1_000_099)) -> None:
    runs = [f"seed_{i}" for i in range(len(block_gains))]
    gains = np.asarray(block_gains, dtype=float)
    agents = {r: {"gain_over_paper_rule": float(g.mean()), "mean_cost": 1.0}
              for r, g in zip(runs, gains, strict=True)}
    agents.update({b: {"gain_over_paper_rule": 0.5}
                   for b in ("greedy_oracle", "reachable_greedy", "fitted_rule")})
    report = {"env_id": "SlopeTractionAnticipation-v3",
              "suite": {"seeds": list(seeds), "n_blocks": gains.shape[1]},
              "agents": agents,
              "aggregate": {"ppo": {"runs": runs, "block_gains": gains.tolist(),
                                    "gain_over_paper_rule": {"iqm": float(gains.mean()),
                                                             "iqm_ci95": [0.0, 1.0]}}}}
    (folder / f"eval_{name}").mkdir()
    (folder / f"eval_{name}" / "report.json").write_text(json.dumps(report))


def test_a_variant_better_on_every_block_improves_with_probability_one(tmp_path, capsys,
                                                                      project_script):
    rng = np.random.default_rng(0)
    low = rng.uniform(0.5, 0.6, (4, 10))
    _report(tmp_path, "gamma_0", low)
    _report(tmp_path, "gamma_0.9", low + 0.2)
    _report(tmp_path, "other_suite", low, seeds=(2_000_000, 2_000_099))
    project_script("ablation_table").main(str(tmp_path))
    lines = capsys.readouterr().out.splitlines()
    table = {line.split(" | ")[0].strip("| "): line.split(" | ")[1:] for line in lines
             if line.startswith("| gamma") and "`" not in line}
    # columns: gamma_0, gamma_0.9, other_suite
    assert table["gamma_0.9"][0].startswith("1.00 [1.00, 1.00]")
    assert table["gamma_0"][1].startswith("0.00 [0.00, 0.00]")
    assert table["gamma_0"][2].strip(" |") == ""  # another suite: not compared
