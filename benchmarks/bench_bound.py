"""The hindsight bound of the benchmark suite: its cost and its tightness, per id.

For each registered id, over the suite's episodes (seeds 1 000 000 + k, as
``evaluate.py`` scores them), measured in one run:

* wall seconds to bound them in ``--workers`` processes (default: the CPUs), and the CPU
  seconds of every process (record the trajectories, search, replay) with their ratio to
  the CPU seconds of running the same episodes once with a held mechanism in the env
  (the reference: the cost of scoring one controller, the mean of passes repeated to at
  least ``HOLD_LEAST_S`` seconds; target: the 100-episode suite's bound in <= 60 s on a
  2-core machine of this kind);
* the suite totals of ``lower`` (the replayed return) and ``upper``, their gap relative
  to the total, the largest per-episode gap relative to the episode's return, and the
  largest per-episode gap relative to the episode's score scale ``lower - R_held`` (the
  uncertainty of a normalised score; target: <= 1e-3).

Usage::

    python benchmarks/bench_bound.py                 # 100 episodes per id (minutes)
    python benchmarks/bench_bound.py --episodes 10 --ids SlopeTraction-v0
    python benchmarks/bench_bound.py --ids SlopeTractionStable-v1 \
        --env-kwargs '{"cost_limit": null, "front_load_penalty_slope": 1.0}'
"""

from __future__ import annotations

import argparse
import json
import os
import time

import gymnasium as gym
import numpy as np

import slope_env  # noqa: F401  (registers the ids)
from slope_env.envs.registration import ENV_IDS
from slope_env.hindsight import hindsight_bound
from slope_env.hindsight.bound import bound_workers

SUITE_SEED_BASE = 1_000_000


#: The reference's stepping is repeated until it has taken at least this many CPU seconds
#: (one pass over 100 episodes takes about 0.3 s, short enough for the machine's noise to
#: move it by half); its time per pass is the mean.
HOLD_LEAST_S = 3.0


def _hold(env_id: str, seeds, env_kwargs: dict) -> tuple[float, np.ndarray, int]:
    """CPU seconds of one pass of the held (untuned) mechanism over the episodes (the
    mean over passes repeated to :data:`HOLD_LEAST_S`; the env made outside the timing),
    the per-episode returns, and the number of passes."""
    env = gym.make(env_id, **env_kwargs)
    spent, passes, returns = 0.0, 0, []
    while spent < HOLD_LEAST_S:
        start = time.process_time()
        returns = []
        for seed in seeds:
            env.reset(seed=int(seed))
            done, total = False, 0.0
            while not done:
                _, r, terminated, truncated, _ = env.step(np.zeros(2))
                total += float(r)
                done = terminated or truncated
            returns.append(total)
        spent += time.process_time() - start
        passes += 1
    env.close()
    return spent / passes, np.array(returns), passes

def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--ids", nargs="*", default=sorted(ENV_IDS))
    parser.add_argument("--env-kwargs", default="{}",
                        help="keywords for every id, as a JSON object (e.g. "
                             "'{\"eccentricity_rate\": 0.001667}')")
    parser.add_argument("--workers", type=int, default=None,
                        help="processes sharing each id's episodes (default: "
                             "slope_env.hindsight.bound.bound_workers, the CPUs)")
    parser.add_argument("--json", help="also write the results to this file")
    args = parser.parse_args(argv)
    try:
        env_kwargs = json.loads(args.env_kwargs)
    except json.JSONDecodeError as exc:
        parser.exit(2, f"--env-kwargs {args.env_kwargs!r}: not JSON ({exc})\n")
    if not isinstance(env_kwargs, dict):
        parser.exit(2, f"--env-kwargs {args.env_kwargs!r}: expected a JSON object\n")
    seeds = [SUITE_SEED_BASE + k for k in range(args.episodes)]
    rows = []
    for env_id in args.ids:
        try:  # tables built and cached outside the timing
            hindsight_bound(env_id, seeds[:1], env_kwargs)
        except (ValueError, TypeError) as exc:
            parser.exit(2, f"{env_id} with --env-kwargs {args.env_kwargs}: {exc}\n")
        ref, untuned, passes = _hold(env_id, seeds, env_kwargs)
        start, wall, before = time.process_time(), time.perf_counter(), os.times()
        bounds = hindsight_bound(env_id, seeds, env_kwargs, workers=args.workers)
        after = os.times()  # the workers' CPU: reaped when their pool closed
        wall = time.perf_counter() - wall
        cpu = time.process_time() - start + (after.children_user - before.children_user
                                             + after.children_system - before.children_system)
        lo = np.array([b.lower for b in bounds])
        up = np.array([b.upper for b in bounds])
        rel = (up - lo) / np.maximum(np.abs(lo), 1e-12)
        # against the score's own scale: the normalised score (R - R_held) / (R_bound -
        # R_held) is uncertain by this much
        scale = (up - lo) / (lo - untuned)
        row = {"id": env_id, "env_kwargs": env_kwargs, "episodes": len(seeds),
               "bound_cpu_s": round(cpu, 2), "bound_wall_s": round(wall, 2),
               "workers": args.workers or bound_workers(len(seeds)),
               "hold_cpu_s": round(ref, 4), "hold_passes": passes,
               "ratio": round(cpu / ref, 1),
               "lower": float(lo.sum()), "upper": float(up.sum()),
               "gap": float((up - lo).sum()), "relative_gap_total": float(
                   (up - lo).sum() / abs(lo.sum())),
               "relative_gap_max_episode": float(rel.max()),
               "score_gap_max_episode": float(scale.max()),
               # per episode, the widest first: (seed, lower, upper, gap of the score scale)
               "widest_episodes": [
                   [int(seeds[k]), float(lo[k]), float(up[k]), float(scale[k])]
                   for k in np.argsort(-scale)[:10]]}
        rows.append(row)
        print(f"{env_id:28s} bound {wall:6.1f} s wall in {row['workers']} processes, "
              f"{cpu:7.1f} s CPU = {cpu / ref:6.1f} x one held run "
              f"({ref:.3f} s, mean of {passes}) | lower {lo.sum():10.4f} "
              f"upper {up.sum():10.4f} gap "
              f"{(up - lo).sum():.5f} (total {row['relative_gap_total']:.2e}, worst episode "
              f"{row['relative_gap_max_episode']:.2e}; of the score scale, worst "
              f"{row['score_gap_max_episode']:.2e})", flush=True)
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(rows, fh, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
