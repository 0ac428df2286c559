"""The statistics of the benchmark, from the libraries that define them:

* :func:`bootstrap_ci`, :func:`paired_bootstrap_ci` - percentile bootstrap over episodes,
  ``scipy.stats.bootstrap`` (10 000 resamples, seeded);
* :func:`iqm` - interquartile mean, ``scipy.stats.trim_mean(x, 0.25)`` (Agarwal et al. 2021);
* :func:`stratified_bootstrap_ci`, :func:`aggregate_metrics`,
  :func:`probability_of_improvement` - the ``rliable`` package (the ``bench`` extra): runs
  resampled with replacement independently within each task (column) of a ``(runs, tasks)``
  score matrix; IQM, mean, median and optimality gap; P(X > Y);
* :func:`sample_efficiency` - rliable's sample-efficiency curve: the IQM at each of several
  env-step budgets with its stratified-bootstrap CI;
* :func:`normalized_score`, :func:`gain_over_paper_rule`, :func:`relative_score_ci` - scores
  from suite totals.

An interval over *runs* (training seeds) needs :data:`MIN_RUNS_FOR_CI` of them: from two
runs a percentile bootstrap gives their min-max, from one a point. Below that the interval
is None and the reports print :data:`NO_CI` (:func:`format_ci`).
"""

from __future__ import annotations

import contextlib
import warnings
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from scipy import stats

#: The fewest runs a confidence interval over runs is computed from.
MIN_RUNS_FOR_CI = 3
#: What a report prints in place of an interval from fewer runs.
NO_CI = f"n/a (n<{MIN_RUNS_FOR_CI})"


def format_ci(ci: Sequence[float] | None, digits: int) -> str:
    """``[lo, hi]``, or :data:`NO_CI` for an interval not computed (too few runs)."""
    if ci is None:
        return NO_CI
    return f"[{ci[0]:.{digits}f}, {ci[1]:.{digits}f}]"


def _to_interval(low: Any, high: Any) -> tuple[float, float]:
    return float(low), float(high)


def bootstrap_ci(
    values: np.ndarray,
    statistic: Callable[..., np.ndarray] = np.mean,
    confidence: float = 0.95,
    n_resamples: int = 10_000,
    seed: int = 0,
) -> tuple[float, float]:
    """Percentile-bootstrap confidence interval of ``statistic`` over the entries of ``values``.

    ``scipy.stats.bootstrap(..., method="percentile")``; ``statistic`` takes ``axis``.
    One value (or none) has no spread to resample: the interval is the point (or NaN).
    """
    values = np.asarray(values, dtype=np.float64).ravel()
    return paired_bootstrap_ci((values,), lambda v, axis=-1: statistic(v, axis=axis),
                               confidence, n_resamples, seed)


def paired_bootstrap_ci(
    samples: Sequence[np.ndarray],
    statistic: Callable[..., np.ndarray],
    confidence: float = 0.95,
    n_resamples: int = 10_000,
    seed: int = 0,
) -> tuple[float, float]:
    """Percentile-bootstrap CI of ``statistic(*samples, axis=-1)``, the samples resampled together.

    For a score that compares agents on the same episodes (the normalised score, the gain
    over the paper's rule): each resample draws one set of episode indices and applies it to
    every agent's array (``scipy.stats.bootstrap(..., paired=True)``).
    """
    arrays = [np.asarray(a, dtype=np.float64).ravel() for a in samples]
    sizes = {a.size for a in arrays}
    if len(sizes) != 1:
        raise ValueError(f"paired samples must have one length, got {sorted(sizes)}")
    n = sizes.pop()
    if n == 0:
        return float("nan"), float("nan")
    point = float(statistic(*arrays, axis=-1))
    if n == 1 or all(np.all(a == a[0]) for a in arrays):
        return point, point  # nothing to resample: the interval is the point
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", stats.DegenerateDataWarning)
        res = stats.bootstrap(tuple(arrays), statistic, n_resamples=n_resamples,
                              confidence_level=confidence, method="percentile",
                              paired=len(arrays) > 1, vectorized=True, rng=seed)
    return _to_interval(res.confidence_interval.low, res.confidence_interval.high)


def iqm(scores: np.ndarray, axis: int | None = None) -> np.ndarray | float:
    """Interquartile mean, ``scipy.stats.trim_mean(scores, 0.25, axis)`` (rliable's IQM).

    Drops ``int(0.25 n)`` values from each end and averages the rest.
    """
    out = stats.trim_mean(np.asarray(scores, dtype=np.float64), 0.25, axis=axis)
    return float(out) if np.ndim(out) == 0 else out


@contextlib.contextmanager
def _numpy_global_seed(seed: int):
    """rliable's stratified bootstrap draws from numpy's *global* generator
    (``np.random.choice`` in ``StratifiedBootstrap.update_indices``): seed it for the call
    and put the caller's state back afterwards."""
    state = np.random.get_state()  # noqa: NPY002 - rliable draws from the global generator
    np.random.seed(seed)  # noqa: NPY002
    try:
        yield
    finally:
        np.random.set_state(state)  # noqa: NPY002


def _rliable():
    try:
        from rliable import library, metrics
    except ImportError as exc:  # pragma: no cover - exercised only without the extra
        raise ImportError(
            "the stratified bootstrap and the aggregate metrics come from the rliable package: "
            "pip install -e '.[bench]' (or pip install rliable)"
        ) from exc
    return library, metrics


def interval_estimates(
    score_dict: dict[str, np.ndarray],
    func: Callable[[np.ndarray], np.ndarray],
    confidence: float = 0.95,
    n_resamples: int = 5_000,
    seed: int = 0,
) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    """``rliable.library.get_interval_estimates`` (stratified bootstrap, percentile), seeded.

    ``score_dict`` maps a name to a ``(runs, tasks)`` matrix (or a list of matrices, for
    statistics of several algorithms such as the probability of improvement). Returns the
    point estimates and ``(2, k)`` intervals (lower, upper rows), as rliable does.
    """
    library, _ = _rliable()
    with _numpy_global_seed(seed), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        return library.get_interval_estimates(score_dict, func, method="percentile",
                                              reps=n_resamples,
                                              confidence_interval_size=confidence)


def stratified_bootstrap_ci(
    scores: np.ndarray,
    statistic: Callable[[np.ndarray], float] = iqm,
    confidence: float = 0.95,
    n_resamples: int = 5_000,
    seed: int = 0,
) -> tuple[float, float]:
    """rliable's stratified bootstrap CI of ``statistic`` for a ``(runs, tasks)`` score matrix.

    Each resample draws, for every task independently, ``runs`` runs with replacement, then
    applies ``statistic`` to the resampled ``(runs, tasks)`` matrix
    (``rliable.library.StratifiedBootstrap``). One run: the interval is the point.
    """
    scores = np.asarray(scores, dtype=np.float64)
    if scores.ndim == 1:
        scores = scores[:, None]
    if scores.ndim != 2 or scores.size == 0:
        raise ValueError(f"scores must be a non-empty (runs, tasks) matrix, got {scores.shape}")
    point = float(statistic(scores))
    if scores.shape[0] == 1:
        return point, point
    _, ci = interval_estimates({"x": scores}, lambda m: np.array([statistic(m)]),
                               confidence, n_resamples, seed)
    return _to_interval(ci["x"][0, 0], ci["x"][1, 0])


def aggregate_metrics(scores: np.ndarray, confidence: float = 0.95, n_resamples: int = 5_000,
                      seed: int = 0) -> dict[str, Any]:
    """rliable's aggregate metrics of a ``(runs, tasks)`` matrix of normalised scores.

    IQM, mean, median and optimality gap (``rliable.metrics.aggregate_*``; the gap below 1 =
    the oracle's score), each with its stratified-bootstrap CI, in one bootstrap; the CIs
    are None for fewer than :data:`MIN_RUNS_FOR_CI` runs.
    """
    _, metrics = _rliable()
    m = np.atleast_2d(np.asarray(scores, dtype=np.float64))
    names = ("iqm", "mean", "median", "optimality_gap")

    def func(x):
        return np.array([metrics.aggregate_iqm(x), metrics.aggregate_mean(x),
                         metrics.aggregate_median(x), metrics.aggregate_optimality_gap(x, 1.0)])

    point = func(m)
    out: dict[str, Any] = {"n_runs": int(m.shape[0]), "n_tasks": int(m.shape[1])}
    lo = hi = None
    if m.shape[0] >= MIN_RUNS_FOR_CI:
        _, ci = interval_estimates({"x": m}, func, confidence, n_resamples, seed)
        lo, hi = ci["x"][0], ci["x"][1]
    for k, name in enumerate(names):
        out[name] = float(point[k])
        out[f"{name}_ci95"] = None if lo is None else [float(lo[k]), float(hi[k])]
    return out


def sample_efficiency(score_dict: dict[str, np.ndarray], confidence: float = 0.95,
                      n_resamples: int = 2_000, seed: int = 0
                      ) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    """IQM per budget of ``(runs, tasks, budgets)`` score arrays, with 95 % stratified-bootstrap
    CIs: rliable's sample-efficiency recipe (``get_interval_estimates`` with
    ``aggregate_iqm`` applied to each budget's ``(runs, tasks)`` slice), seeded.

    Returns the point estimates ``(budgets,)`` and the intervals ``(2, budgets)`` per name.
    One run: the intervals are the points.
    """
    _, metrics = _rliable()

    def func(scores):
        return np.array([metrics.aggregate_iqm(scores[..., k]) for k in range(scores.shape[-1])])

    arrays = {k: np.asarray(v, dtype=np.float64) for k, v in score_dict.items()}
    for name, a in arrays.items():
        if a.ndim != 3 or a.size == 0:
            raise ValueError(f"{name}: scores must be a non-empty (runs, tasks, budgets) array, "
                             f"got {a.shape}")
    single = {k: v for k, v in arrays.items() if v.shape[0] == 1}
    several = {k: v for k, v in arrays.items() if v.shape[0] > 1}
    points = {k: func(v) for k, v in single.items()}
    cis = {k: np.stack([points[k], points[k]]) for k in single}
    if several:
        p, ci = interval_estimates(several, func, confidence, n_resamples, seed)
        points.update(p)
        cis.update(ci)
    return ({k: points[k] for k in arrays}, {k: cis[k] for k in arrays})


def pairwise_improvement(x: np.ndarray, y: np.ndarray) -> float:
    """``rliable.metrics.probability_of_improvement`` without a Mann–Whitney call per task.

    The Mann–Whitney U of X over Y on task m, over ``n_x · n_y``, is the fraction of pairs
    with ``x > y`` plus half the ties; averaged over tasks. Equal to rliable's function (a
    test checks it, ties included); used inside the bootstrap, where rliable's own costs one
    ``scipy.stats.mannwhitneyu`` per task and resample.
    """
    x = np.asarray(x, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    d = x[:, None, :] - y[None, :, :]  # (runs_x, runs_y, tasks)
    return float(((d > 0).mean(axis=(0, 1)) + 0.5 * (d == 0).mean(axis=(0, 1))).mean())


def probability_of_improvement(x: np.ndarray, y: np.ndarray, confidence: float = 0.95,
                               n_resamples: int = 2_000, seed: int = 0) -> dict[str, Any]:
    """P(X > Y), ``rliable.metrics.probability_of_improvement``, with its CI from rliable's
    stratified independent bootstrap (runs of X and of Y resampled within each task).

    ``x`` and ``y`` are ``(runs, tasks)`` matrices over the same tasks (a baseline is one
    run: it is not resampled). The CI is None unless the resampled side(s) have at least
    :data:`MIN_RUNS_FOR_CI` runs each.
    """
    _, metrics = _rliable()
    x = np.atleast_2d(np.asarray(x, dtype=np.float64))
    y = np.atleast_2d(np.asarray(y, dtype=np.float64))
    if x.shape[1] != y.shape[1]:
        raise ValueError(f"x and y need the same tasks (columns): {x.shape} vs {y.shape}")
    point = float(metrics.probability_of_improvement(x, y))
    runs = (x.shape[0], y.shape[0])
    if max(runs) < MIN_RUNS_FOR_CI or any(1 < n < MIN_RUNS_FOR_CI for n in runs):
        return {"probability": point, "ci95": None}
    _, ci = interval_estimates({"p": [x, y]}, pairwise_improvement, confidence, n_resamples,
                               seed)
    lo, hi = np.ravel(ci["p"])[:2]
    return {"probability": point, "ci95": [float(lo), float(hi)]}


def performance_profiles(score_dict: dict[str, np.ndarray], taus: np.ndarray,
                         confidence: float = 0.95, n_resamples: int = 2_000, seed: int = 0
                         ) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    """``rliable.library.create_performance_profile``: the fraction of all (run, task) scores
    above each τ, with stratified-bootstrap bands (seeded). The profile function is
    rliable's ``score_distributions`` evaluated for all τ at once."""
    library, _ = _rliable()
    taus = np.asarray(taus, dtype=np.float64)

    def profile(scores, tau_list):
        return (np.asarray(scores).reshape(-1, 1) > np.asarray(tau_list)[None, :]).mean(axis=0)

    with _numpy_global_seed(seed), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        return library.create_performance_profile(
            score_dict, taus, custom_profile_func=profile, reps=n_resamples,
            confidence_interval_size=confidence)


def normalized_score(total: float, oracle_total: float, untuned_total: float) -> float:
    """``(total − untuned) / (oracle − untuned)``: untuned vehicle = 0, oracle = 1."""
    gap = oracle_total - untuned_total
    if abs(gap) < 1e-12:
        return float("nan")
    return float((total - untuned_total) / gap)


def gain_over_paper_rule(total: float, oracle_total: float, paper_total: float) -> float:
    """``(R − R_paper) / (R_oracle − R_paper)``: the paper's rule = 0, oracle = 1.

    The normalised score with the paper's constant (1/6, 35 cm) as the reference instead of
    the untuned vehicle: on the default task the paper's rule already scores ~0.95, so this
    is the scale on which learners differ.
    """
    return normalized_score(total, oracle_total, paper_total)


def _ratio_of_sums(r, top, bottom, axis=-1):
    gap = np.sum(top, axis=axis) - np.sum(bottom, axis=axis)
    with np.errstate(divide="ignore", invalid="ignore"):
        return (np.sum(r, axis=axis) - np.sum(bottom, axis=axis)) / gap


def relative_score_ci(returns: np.ndarray, top: np.ndarray, bottom: np.ndarray,
                      seed: int = 0, n_resamples: int = 10_000) -> tuple[float, float]:
    """95 % CI of ``(ΣR − ΣR_bottom) / (ΣR_top − ΣR_bottom)`` from suite totals, the episodes
    resampled jointly for all three agents (:func:`paired_bootstrap_ci`)."""
    return paired_bootstrap_ci((returns, top, bottom), _ratio_of_sums, n_resamples=n_resamples,
                               seed=seed)
