"""Speed of the traction model: one operating point, a batch, against the scalar path.

    python benchmarks/bench_model.py [--batch 10000] [--repeats 30]

Prints absolute times and, because these machines are noisy, ratios against the scalar
reference implementation (nested scipy quad + MINPACK, ``slope_env.model.reference``)
measured in the same run. Targets (issue: the traction model): one point <= 5 ms
median, a batch of 10,000 points >= 20,000 points/s.
"""

from __future__ import annotations

import argparse
import statistics
import time
import warnings

import numpy as np

from slope_env.model import TractionModel
from slope_env.model.reference import reference_solve


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--batch", type=int, default=10_000)
    ap.add_argument("--repeats", type=int, default=30)
    ap.add_argument("--reference-points", type=int, default=5)
    args = ap.parse_args(argv)
    model = TractionModel()
    rng = np.random.default_rng(0)

    def points(n):
        return (rng.uniform(0, np.pi / 18, n), rng.uniform(-1 / 6, 1 / 6, n),
                rng.uniform(0, 35, n), rng.uniform(0.05, 0.4, n))

    model.solve(*[p[:10] for p in points(10)], on_infeasible="flag")  # warm caches

    ref_t = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for b, e, h, i in zip(*points(args.reference_points), strict=True):
            t = time.perf_counter()
            reference_solve(model, b, e, h, i)
            ref_t.append(time.perf_counter() - t)
    ref = statistics.median(ref_t)

    single_t = []
    for b, e, h, i in zip(*points(args.repeats), strict=True):
        t = time.perf_counter()
        model.solve(b, e, h, i)
        single_t.append(time.perf_counter() - t)
    single = statistics.median(single_t)

    pts = points(args.batch)
    t = time.perf_counter()
    st = model.solve(*pts, on_infeasible="flag")
    batch = time.perf_counter() - t
    rate = args.batch / batch

    print(f"scalar reference (scipy quad + fsolve): {ref * 1e3:9.1f} ms/point (median of "
          f"{len(ref_t)})")
    print(f"one operating point:                    {single * 1e3:9.2f} ms median   "
          f"speed-up x{ref / single:7.1f}   target <= 5 ms")
    print(f"batch of {args.batch}:                     {batch:9.3f} s  = {rate:9.0f} points/s"
          f"   speed-up x{ref * rate:7.0f} per point   target >= 20000 points/s")
    print(f"feasible {st.feasible.mean():.4f}, largest residual {np.nanmax(st.residual):.2e}")


if __name__ == "__main__":
    main()
