"""What a benchmark matrix costs: each trial measured at a sample of its budget, and the
matrix's wall time on N CPUs estimated from the measurements.

Measured in this process, CPU seconds (``time.process_time`` plus finished children: what
the machine's other load does not inflate; a trial runs torch on one thread, so on a free
core its wall time is its CPU time):

* per task, the **baselines trial** (``agents.sweep.trials.run_trial``: greedy_oracle,
  paper_rule, fitted_rule, untuned, random on the suite) and the suite's **hindsight
  bound** computed from scratch in a fresh cache folder (``slope_env.hindsight.suite_bound``;
  a sweep computes it once per task and machine, later ones read it from the cache). The
  bound file is then put into this machine's table cache where it is missing, so that the
  sample trials below read it, as a sweep's trials do once it is there;
* per (algorithm, task) of the matrix, a **learner trial** run as the matrix runs it (its
  Zoo entry, n_envs, held-out evaluation and checkpoint frequencies, in a fresh Python
  process: its imports counted, once per trial, where Ray reuses a worker per trial slot:
  an over-estimate) twice, at ``--sample-steps`` env steps and at ``--long-steps`` (at
  most the trial's budget; at its budget the second run is a whole trial). The difference
  of the two, per env step trained (an algorithm trains in whole rollouts, so past the
  steps asked for), is the trial's CPU per env step, and the rest its fixed part
  (imports, set-up, the held-out evaluations of a short run, the final suite run): at
  its budget a trial costs ``fixed + per_step · budget``, plus the held-out evaluations
  its budget adds (each ``n_eval_episodes`` episodes at the final suite run's wall time
  per episode; those of the long run are in the fit) and its equal-budget evaluations
  (each as measured in the two runs, wall time; the runs' own are taken out of the fit).
  The checkpoints the budget adds (a run of fewer steps than ``checkpoint_freq`` writes
  none) are not counted. Then one suite episode replayed, as the leaderboard checks every
  record.

Each (algorithm, task) is measured on its own: the recipes differ by task (PPO's
experiments' entry: 16 envs × 200 steps, 10 epochs; the default task's: 64 × 128, 30
epochs), and so do the fixed parts (the final suite run, the bound replayed at the
budget evaluations' set-up).

The estimate of the wall time on ``--cpus`` CPUs, one trial per CPU, the trials in the
matrix's order on the first free CPU (how Ray Tune hands them out): the simulated
makespan, plus every bound (computed before the learners of its task need it: counted as
serial time, an over-estimate) and the leaderboard's replays. Not in it: Ray's start and
the leaderboard's statistics. ``per_step_unresolved`` names the (algorithm, task) pairs
whose long run cost no more CPU than the short one (the difference is under the
measurement's noise; costed at the short run's CPU): a larger ``--long-steps`` resolves
them. The fixed part of a short run varies by a few CPU seconds from run to run on a
loaded machine, so a second run far from the budget extrapolates that noise; at the
budget it is measured, not extrapolated.

With ``--json``, the measurements are written to that file after each one, and a run
given an existing file measures only what it lacks (a run is kept where its steps are
the ones asked for): a stopped run goes on where it stopped, another matrix's run adds
its tasks, another ``--long-steps`` re-measures only the second runs.

Usage::

    python benchmarks/bench_matrix.py                        # the default matrix
    python benchmarks/bench_matrix.py --algos ppo sac --tasks SlopeTraction-v0
    python benchmarks/bench_matrix.py --measured costs.json --seeds 0 1 2 3 4   # re-estimate
    python benchmarks/bench_matrix.py --json costs.json      # keep (and resume) the measurements
    python benchmarks/bench_matrix.py --json costs.json --long-steps 600000  # whole trials
"""

from __future__ import annotations

import argparse
import heapq
import json
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np


def _cpu() -> float:
    children = resource.getrusage(resource.RUSAGE_CHILDREN)
    return time.process_time() + children.ru_utime + children.ru_stime


def _timed(fn):
    cpu, wall = _cpu(), time.perf_counter()
    out = fn()
    return out, _cpu() - cpu, time.perf_counter() - wall


def _warm_cache(folder: Path) -> None:
    """Put the bound files of ``folder`` into the table cache where they are missing (each
    is verified there on reading: its checksum, and its actions replayed)."""
    import shutil

    from slope_env.envs.table.cache import cache_dir

    cache = cache_dir()
    cache.mkdir(parents=True, exist_ok=True)
    for path in folder.glob("bound-*.npz"):
        if not (cache / path.name).is_file():
            part = cache / f".{path.name}.part"
            shutil.copyfile(path, part)
            part.replace(cache / path.name)


def _sample_matrix(matrix, algo: str, task: str, steps: int):
    """The one-trial matrix of ``algo`` on ``task`` at ``steps`` env steps, otherwise the
    matrix's (its held-out evaluation and checkpoint frequencies included)."""
    from agents.sweep.matrix import Matrix

    return Matrix(algorithms=[algo], tasks=[task], seeds=[0], timesteps={algo: steps},
                  n_envs={algo: matrix.n_envs.get(algo)}, n_episodes=matrix.n_episodes,
                  n_blocks=matrix.n_blocks, eval_freq=matrix.eval_freq,
                  checkpoint_freq=matrix.checkpoint_freq,
                  n_eval_episodes=matrix.n_eval_episodes, budgets=matrix.budgets)


def _worker(spec: dict) -> dict:
    """One sample trial in this (fresh) process, as a Ray worker runs it."""
    import torch

    from agents.sweep.matrix import Matrix
    from agents.sweep.trials import replay_problem, run_trial

    torch.set_num_threads(1)
    m = _sample_matrix(Matrix.build(spec["algos"], spec["tasks"], [0]), spec["algo"],
                       spec["task"], spec["steps"])
    folder = Path(spec["folder"])
    trial = next(t for t in m.trials() if t["kind"] == "learner")
    record = run_trial(trial, m, folder)
    evaluations = (record.get("budgets") or {}).get("evaluations", [])
    eval_s = [float(e.get("eval_wall_time_s") or 0.0) for e in evaluations]
    cpu = time.process_time()
    problem = replay_problem(record, m, folder)
    if problem is not None:
        raise RuntimeError(f"{trial['key']}: its record does not replay: {problem}")
    return {"trained_steps": int(record["timesteps"]),
            "budget_evals": len(eval_s), "budget_eval_s": sum(eval_s),
            "suite_eval_wall_s": float(record["eval_wall_time_s"]),
            "replay_cpu_s": time.process_time() - cpu}


def _learner(matrix, algo: str, task: str, steps: int, folder: Path) -> dict:
    """A sample trial in a fresh Python process: its CPU (imports included) and wall."""
    spec = {"algos": matrix.algorithms, "tasks": matrix.tasks, "algo": algo, "task": task,
            "steps": steps, "folder": str(folder)}
    proc, cpu, wall = _timed(lambda: subprocess.run(
        [sys.executable, __file__, "--worker", json.dumps(spec)], check=True,
        capture_output=True, text=True))
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    out["cpu_s"] = cpu - out["replay_cpu_s"]
    return {"steps": steps, "wall_s": wall, **out}


def measure(matrix, sample_steps: int, long_steps: int, folder: Path,
            keep: Path | None = None) -> dict:
    """The measurements of every task's baselines and bound and every (algo, task), written
    to ``keep`` after each one; those already in ``keep`` (a run at the steps asked for)
    are not measured again."""
    from agents.evaluation.suite import suite_seeds
    from agents.sweep.matrix import is_slope_task
    from agents.sweep.trials import run_trial
    from slope_env.hindsight import BoundError, suite_bound

    costs: dict = {"n_episodes": matrix.n_episodes, "tasks": {}, "learners": {}}
    if keep is not None and keep.is_file():
        kept = json.loads(keep.read_text())
        if kept.get("n_episodes") == matrix.n_episodes:
            costs = kept
    seeds = [int(s) for s in suite_seeds(matrix.n_episodes)]
    for task in matrix.tasks:
        if task in costs["tasks"]:
            continue
        entry: dict = {}
        trial = {"key": f"baselines/{task}", "kind": "baselines", "task": task}
        _, entry["baselines_cpu_s"], entry["baselines_wall_s"] = _timed(
            lambda trial=trial: run_trial(trial, matrix, folder))
        if is_slope_task(task):
            fresh = Path(tempfile.mkdtemp(dir=folder))
            try:
                _, entry["bound_cpu_s"], entry["bound_wall_s"] = _timed(
                    lambda task=task, fresh=fresh: suite_bound(task, seeds, directory=fresh))
            except BoundError:
                entry["bound_cpu_s"] = entry["bound_wall_s"] = 0.0
            _warm_cache(fresh)
        costs["tasks"][task] = entry
        _keep(costs, keep)
        print(json.dumps({task: entry}), flush=True)
    for algo in matrix.algorithms:
        runs = costs["learners"].setdefault(algo, {})
        for task in (t for t in matrix.tasks if matrix.runs_on(algo, t)):
            pair = runs.setdefault(task, {})
            long = min(long_steps, matrix.timesteps[algo])
            for name, steps in (("sample", sample_steps), ("long", long)):
                if pair.get(name, {}).get("steps") != steps:
                    pair[name] = _learner(matrix, algo, task, steps,
                                          folder / f"{algo}-{task}-{name}")
                    _keep(costs, keep)
            print(json.dumps({f"{algo}/{task}": pair}), flush=True)
    return costs


def _keep(costs: dict, path: Path | None) -> None:
    if path is not None:
        path.write_text(json.dumps(costs, indent=1))


def _net(run: dict) -> float:
    """A sample run's CPU without its equal-budget evaluations."""
    return run["cpu_s"] - run["budget_eval_s"]


def _held_out_evals(matrix, steps: int) -> int:
    """How many held-out evaluations a run of ``steps`` makes (at the first rollout, every
    ``eval_freq`` steps, at the end)."""
    return -(-steps // matrix.eval_freq) + 1


def _pair(pair: dict) -> tuple[float, float]:
    """A pair of runs' fixed CPU and CPU per env step (0 where the long run cost no more
    than the short one)."""
    short, long = pair["sample"], pair["long"]
    per_step = max(0.0, (_net(long) - _net(short))
                   / (long["trained_steps"] - short["trained_steps"]))
    return max(0.0, _net(short) - per_step * short["trained_steps"]), per_step


def trial_costs(matrix, costs: dict) -> dict[str, float]:
    """The estimated CPU seconds of every trial of ``matrix`` at its budget (the module
    docstring has the model)."""
    out: dict[str, float] = {}
    for trial in matrix.trials():
        task = trial["task"]
        if trial["kind"] == "baselines":
            out[trial["key"]] = costs["tasks"][task]["baselines_cpu_s"]
            continue
        algo = trial["algo"]
        pair = costs["learners"][algo][task]
        fixed, per_step = _pair(pair)
        runs = (pair["sample"], pair["long"])
        per_eval = (sum(r["budget_eval_s"] for r in runs)
                    / max(1, sum(r["budget_evals"] for r in runs)))
        per_episode = pair["long"]["suite_eval_wall_s"] / costs["n_episodes"]
        # the held-out evaluations the fit of the two runs does not already hold (it holds
        # those the long run makes beyond the short one's, in its per-step CPU)
        s, n = pair["sample"]["trained_steps"], pair["long"]["trained_steps"]
        budget = matrix.timesteps[algo]
        fitted = _held_out_evals(matrix, s) + ((_held_out_evals(matrix, n)
                                                - _held_out_evals(matrix, s))
                                               * (budget - s) / max(n - s, 1))
        held_out = ((_held_out_evals(matrix, budget) - fitted)
                    * matrix.n_eval_episodes * per_episode)
        out[trial["key"]] = (fixed + per_step * matrix.timesteps[algo] + max(0.0, held_out)
                             + per_eval * len(matrix.budgets_of(algo)))
    return out


def makespan(durations: list[float], cpus: int) -> float:
    """The trials in order, each on the first free CPU."""
    free = [0.0] * cpus
    for d in durations:
        heapq.heappush(free, heapq.heappop(free) + d)
    return max(free)


def estimate(matrix, costs: dict, cpus: int) -> dict:
    per_trial = trial_costs(matrix, costs)
    bounds = sum(costs["tasks"][t].get("bound_cpu_s", 0.0) for t in matrix.tasks)
    replays = sum(costs["learners"][t["algo"]][t["task"]]["sample"]["replay_cpu_s"]
                  for t in matrix.trials() if t["kind"] == "learner")
    # a pair whose long run cost no more than its short one: too short to see the per-step
    # CPU under the measurement's noise
    unresolved = sorted({f"{t['algo']}/{t['task']}" for t in matrix.trials()
                         if t["kind"] == "learner"
                         and _pair(costs["learners"][t["algo"]][t["task"]])[1] == 0.0})
    span = makespan([per_trial[t["key"]] for t in matrix.trials()], cpus)
    by_algo = {a: sum(v for k, v in per_trial.items() if k.startswith(f"{a}/"))
               for a in matrix.algorithms}
    return {"trials": len(per_trial), "cpus": cpus, "trial_cpu_s": sum(per_trial.values()),
            "trial_cpu_s_by_algorithm": by_algo, "bounds_cpu_s": bounds,
            "replays_cpu_s": replays, "makespan_s": span,
            "wall_time_s": span + bounds + replays,
            "longest_trial": max(per_trial.items(), key=lambda kv: kv[1]),
            "per_step_unresolved": unresolved}


def main(argv: list[str] | None = None) -> int:
    from agents.sweep.matrix import Matrix

    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--algos", nargs="+", default=None)
    p.add_argument("--tasks", nargs="+", default=None)
    p.add_argument("--seeds", type=int, nargs="+", default=None)
    p.add_argument("--sample-steps", type=int, default=20_000)
    p.add_argument("--long-steps", type=int, default=100_000,
                   help="the second run's env steps (at most the trial's budget)")
    p.add_argument("--cpus", type=int, default=2)
    p.add_argument("--measured", type=Path, default=None,
                   help="the costs a previous run kept with --json: estimate only")
    p.add_argument("--json", type=Path, default=None, help="keep the measurements here")
    p.add_argument("--worker", default=None, help=argparse.SUPPRESS)
    args = p.parse_args(argv)
    if args.worker:
        print(json.dumps(_worker(json.loads(args.worker))))
        return 0
    matrix = Matrix.build(args.algos, args.tasks, args.seeds)
    if args.measured:
        costs = json.loads(args.measured.read_text())
    else:
        import torch

        torch.set_num_threads(1)  # as a trial does
        with tempfile.TemporaryDirectory() as tmp:
            costs = measure(matrix, args.sample_steps, args.long_steps, Path(tmp),
                            keep=args.json)
    est = estimate(matrix, costs, args.cpus)
    per_trial = trial_costs(matrix, costs)
    first_seed = {t["key"].rpartition("/seed_")[0]: round(per_trial[t["key"]], 1)
                  for t in matrix.trials() if t["kind"] == "learner"
                  and t["seed"] == matrix.seeds[0]}
    print(json.dumps({"matrix": {"algorithms": matrix.algorithms, "tasks": matrix.tasks,
                                 "seeds": matrix.seeds, "timesteps": matrix.timesteps},
                      "learner_trial_cpu_s": first_seed,
                      "tasks": costs["tasks"], "estimate": est},
                     indent=1, default=lambda x: float(x) if isinstance(x, np.floating)
                     else str(x)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
