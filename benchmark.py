"""The benchmark matrix: algorithms × registered tasks × seeds, as Ray Tune trials.

    python benchmark.py --quick                     # ≤ 3 min: PPO, SlopeTraction-v0 and one
                                                    # experiment, 2 seeds
    python benchmark.py                             # PPO, A2C, SAC, TD3 × the default tasks and
                                                    # every experiment × 3 seeds (+ PPO-Lagrangian
                                                    # on the constrained task): ≤ 1 h on 2 CPUs
    python benchmark.py --address ray://head:10001  # on a running Ray cluster
    python benchmark.py --quick                     # after a kill: only unfinished trials run

One trial = train (agents.training.trainer.train) then score on the benchmark suite; one more
per task runs the baselines. Finished trials are kept in <output>/trials/ and never rerun. Writes
<output>/results.json, leaderboard.md, aggregates.png, performance_profiles.png,
probability_of_improvement.png, capability_profile.png (each algorithm's gain on each
experiment of slope_env.EXPERIMENTS) and sample_efficiency.png (every learner's gain at the
equal env-step budgets 1e4 … 1e6, scored on the suite during training). Logic: agents/sweep/.
"""

from __future__ import annotations

import argparse
import signal
import sys
import time
from pathlib import Path

from agents.environments import check_env_id
from agents.runs.files import ModelLoadError, check_output_folder
from agents.runs.lock import RunLockedError
from agents.sweep.leaderboard import write_results
from agents.sweep.ledger import check_sweep_folder, sweep_lock
from agents.sweep.matrix import (
    DEFAULT_ALGORITHMS,
    DEFAULT_SEEDS,
    QUICK_TASKS,
    Matrix,
    default_tasks,
    matrix_algorithms,
)
from agents.sweep.ray_tune import check_address, run_sweep


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--quick", action="store_true",
                   help="the quick matrix: 2 seeds, each algorithm's quick budget, 20 episodes,\n"
                        "tasks " + " ".join(QUICK_TASKS))
    p.add_argument("--algos", nargs="+", default=None, choices=sorted(matrix_algorithms()),
                   help="algorithms (default: " + " ".join(DEFAULT_ALGORITHMS) + ", those that\n"
                        "run on one of the tasks; --quick: ppo)")
    p.add_argument("--tasks", nargs="+", default=None,
                   help="env ids (default: " + " ".join(default_tasks()) + ")")
    p.add_argument("--seeds", type=int, nargs="+", default=None,
                   help="training seeds (default " + " ".join(map(str, DEFAULT_SEEDS))
                        + "; --quick 0 1)")
    p.add_argument("--timesteps", type=int, default=None,
                   help="env steps per trial for every algorithm (default: each one's budget)")
    p.add_argument("--episodes", type=int, default=None,
                   help="benchmark-suite episodes per trial (default 100; --quick 20)")
    p.add_argument("--output", type=Path, default=None,
                   help="sweep folder (default runs/benchmark/default or runs/benchmark/quick)")
    p.add_argument("--address", default=None,
                   help="a running Ray cluster (default: an embedded local Ray)")
    p.add_argument("--num-cpus", type=int, default=None,
                   help="CPUs of the embedded Ray (default: this machine's); one trial each")
    p.add_argument("--overwrite", action="store_true",
                   help="discard the folder's finished trials and start over")
    p.add_argument("--gather-only", action="store_true",
                   help="write the leaderboard from the finished trials; run nothing")
    p.add_argument("--trust-ledger", action="store_true",
                   help="show the learner records whose models are not in the folder (a "
                        "ledger kept without its runs) unchecked; by default a record "
                        "counts only if a replayed suite episode matches it")
    return p.parse_args(argv)


def _error(exc: BaseException | str) -> int:
    print(f"benchmark.py: error: {' '.join(str(exc).split())}", file=sys.stderr)
    return 2


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    start = time.perf_counter()
    out = args.output or Path("runs/benchmark") / ("quick" if args.quick else "default")
    try:  # every argument and every file of the folder checked before Ray starts
        if args.tasks:
            for task in args.tasks:
                check_env_id(task, flag="--tasks")
        if args.num_cpus is not None and args.num_cpus < 1:
            raise ValueError(f"--num-cpus {args.num_cpus}: needs at least 1 CPU")
        matrix = Matrix.build(args.algos, args.tasks, args.seeds, args.timesteps, args.episodes,
                              quick=args.quick)
        check_output_folder(out)
        if not args.overwrite:
            check_sweep_folder(matrix, out)
        if args.address and not args.gather_only:
            check_address(args.address)
    except (ValueError, ModelLoadError) as exc:
        return _error(exc)
    sweep = {"errors": []}
    # a SIGTERM unwinds like Ctrl-C: the sweep's exit path shuts its Ray down
    signal.signal(signal.SIGTERM, lambda signum, frame: sys.exit(128 + signum))
    try:
        with sweep_lock(out):
            if not args.gather_only:
                sweep = run_sweep(matrix, out, address=args.address, num_cpus=args.num_cpus,
                                  overwrite=args.overwrite)
            written = write_results(matrix, out, trust_ledger=args.trust_ledger)
    except (ValueError, ModelLoadError, RunLockedError) as exc:
        return _error(exc)
    except OSError as exc:  # a full disk or a folder that cannot be written: the finished
        # trials stay in the ledger
        return _error(f"--output {out}: {exc.strerror or exc}; the finished trials are kept "
                      "in the ledger (rerun once the problem is fixed)")
    print((out / "leaderboard.md").read_text())
    print(f"wrote {', '.join(str(p) for p in written)} ({time.perf_counter() - start:.0f} s)")
    if sweep["errors"]:
        print(f"benchmark.py: {len(sweep['errors'])} trial(s) failed; rerun to retry them:\n"
              + "\n".join(sweep["errors"]), file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
