"""``benchmark.py --quick`` run straight through, and SIGKILLed while a PPO trial of its
random-soil experiment trains (once that trial has a checkpoint past step 0) and run again:
do the two leaderboards agree? Prints each sweep's random-soil rows and whether every
task's rows and the aggregates are equal (wall times aside). Takes two --quick sweeps' time.

    python scripts/quick_resume_check.py [OUTPUT]      # default /tmp/quick_resume_check
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TASK = "SlopeTractionHeldOutSoil-v0"  # the --quick matrix's random-soil task
FIELDS = ("normalized_score", "normalized_score_ci95", "gain_over_paper_rule", "mean_return",
          "steady_state_regret_N", "mean_cost")


def sweep(out: Path, **popen) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "benchmark.py", "--quick", "--output", str(out)],
                            cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            **popen)


def kill_mid_training(out: Path) -> str:
    """Start a sweep in ``out``; SIGKILL its session once the random-soil trial has a
    checkpoint past step 0 and no final model; return that checkpoint."""
    proc = sweep(out, start_new_session=True)
    runs = out / "runs" / "ppo" / TASK
    while proc.poll() is None:
        for latest in runs.glob("seed_*/checkpoints/latest.json"):
            state = json.loads(latest.read_text())
            if state["timesteps"] > 0 and not (latest.parents[1] / "model.zip").exists():
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait()
                return f"{latest.parents[1].name} at step {state['timesteps']}"
        time.sleep(0.05)
    raise SystemExit(f"the sweep ended (exit {proc.returncode}) before it could be killed")


def rows(out: Path) -> tuple[dict, str]:
    results = json.loads((out / "results.json").read_text())
    table = {task: {r["agent"]: [r.get(k) for k in FIELDS] for r in task_rows}
             for task, task_rows in results["tasks"].items()}
    return table, json.dumps(results["aggregates"], sort_keys=True)


def main() -> int:
    base = Path(sys.argv[1] if len(sys.argv) > 1 else "/tmp/quick_resume_check")
    straight, killed = base / "straight", base / "killed"
    if sweep(straight).wait() != 0:
        raise SystemExit("the straight sweep failed")
    print(f"killed {kill_mid_training(killed)}")
    time.sleep(20)  # Ray's processes of the killed sweep end
    if sweep(killed).wait() != 0:
        raise SystemExit("the rerun failed")
    (a_rows, a_agg), (b_rows, b_agg) = rows(straight), rows(killed)
    print(f"{TASK} ({', '.join(FIELDS)}):")
    for name in a_rows[TASK]:
        print(f"  {name}: straight {a_rows[TASK][name]}\n  {' ' * len(name)}  rerun    "
              f"{b_rows[TASK].get(name)}")
    print(f"rows equal: {a_rows == b_rows}; aggregates equal: {a_agg == b_agg}")
    return 0 if a_rows == b_rows and a_agg == b_agg else 1


if __name__ == "__main__":
    raise SystemExit(main())
