"""The hindsight search's window maximum against scipy's filter, on the searches' arrays.

``slope_env.hindsight.moves.axis_window_max`` takes the maximum over each position's reach
window along one axis by 2 r shifted maxima in place up to ``SHIFT_REACH_E`` along e
(axis 1) and ``SHIFT_REACH_H`` along H (axis 2), by ``scipy.ndimage.maximum_filter1d``
beyond. For arrays of the sizes the searches step through (one step's reachable box, the
cost budget's layers last) and the reaches they use, this prints the CPU time of both and
their ratio (filter / shifts, measured in the same run, best of ``--repeats``): where the
ratio falls below 1 the threshold is too high. The two give the same values (checked here
and in ``tests/envs/test_hindsight_kernels.py``).

Usage::

    python benchmarks/bench_kernels.py
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from scipy.ndimage import maximum_filter1d

from slope_env.hindsight.moves import axis_window_max

#: (array shape, reach along e, reach along H, what it is)
CASES = (
    ((1, 36, 114, 3), 1, 7, "constrained task, first search (cells one rate wide in e)"),
    ((1, 145, 115, 3), 4, 7, "constrained task, lower node search"),
    ((1, 120, 130, 3), 8, 14, "constrained task, second search"),
    ((1, 180, 115, 1), 1, 1, "anticipation v1, first search"),
    ((1, 180, 180, 1), 8, 8, "anticipation v1, second search"),
    ((1, 120, 130, 3), 16, 28, "second search at 16 steps per rate (tightening)"),
)


def _best(fn, repeats: int, number: int) -> float:
    """The least CPU seconds of one call over ``repeats`` runs of ``number`` calls."""
    best = np.inf
    for _ in range(repeats):
        start = time.process_time()
        for _ in range(number):
            fn()
        best = min(best, (time.process_time() - start) / number)
    return best


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--number", type=int, default=50)
    args = parser.parse_args(argv)
    rng = np.random.default_rng(0)
    print(f"{'case':58s} axis reach  filter µs  ours µs  filter/ours")
    for shape, reach_e, reach_h, what in CASES:
        q = rng.normal(size=shape)
        q[q > 1.2] = -np.inf
        for axis, reach in ((1, reach_e), (2, reach_h)):
            def scipy_filter(q=q, axis=axis, reach=reach):
                return maximum_filter1d(q, 2 * reach + 1, axis=axis, mode="constant",
                                        cval=-np.inf)

            def ours(q=q, axis=axis, reach=reach):
                return axis_window_max(q, reach, axis)

            if not np.array_equal(scipy_filter(), ours()):
                raise SystemExit(f"{what}, axis {axis}: the values differ")
            t_filter = _best(scipy_filter, args.repeats, args.number)
            t_ours = _best(ours, args.repeats, args.number)
            print(f"{what:58s} {axis:4d} {reach:5d} {t_filter * 1e6:10.1f} {t_ours * 1e6:8.1f}"
                  f" {t_filter / t_ours:12.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
