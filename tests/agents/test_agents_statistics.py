"""The statistics come from scipy and rliable; where the definition is the one the project's
hand-written code had, the numbers agree with that code (kept here as the reference)."""

import numpy as np
import pytest
from scipy import stats

from agents.evaluation.statistics import (
    aggregate_metrics,
    bootstrap_ci,
    iqm,
    normalized_score,
    paired_bootstrap_ci,
    probability_of_improvement,
    stratified_bootstrap_ci,
)


# ------------------------------------------------ the hand-written versions these replaced
def _old_bootstrap_ci(values, statistic=np.mean, confidence=0.95, n_resamples=10_000, seed=0):
    values = np.asarray(values, dtype=np.float64).ravel()
    rng = np.random.default_rng(seed)
    idx = rng.integers(0, values.size, size=(n_resamples, values.size))
    s = statistic(values[idx], axis=1)
    alpha = (1.0 - confidence) / 2.0
    return tuple(np.quantile(s, [alpha, 1.0 - alpha]))


def _old_iqm(scores, axis=None):
    scores = np.asarray(scores, dtype=np.float64)
    if axis is None:
        scores, axis = scores.ravel(), 0
    s = np.sort(scores, axis=axis)
    n = s.shape[axis]
    k = int(0.25 * n)
    return np.take(s, np.arange(k, n - k), axis=axis).mean(axis=axis)


def _old_stratified_ci(scores, statistic, confidence=0.95, n_resamples=5_000, seed=0):
    n_runs, n_tasks = scores.shape
    rng = np.random.default_rng(seed)
    idx = rng.integers(0, n_runs, size=(n_resamples, n_runs, n_tasks))
    res = np.take_along_axis(np.broadcast_to(scores, idx.shape), idx, axis=1)
    s = np.array([statistic(row) for row in res.reshape(n_resamples, -1)])
    alpha = (1.0 - confidence) / 2.0
    return tuple(np.quantile(s, [alpha, 1.0 - alpha]))


@pytest.fixture(scope="module")
def scores():
    """A fixed (runs, tasks) matrix with one bad run, as training seeds give."""
    m = np.random.default_rng(42).normal(0.99, 0.01, (8, 10))
    m[3] -= 0.2
    return m


@pytest.mark.parametrize("n", [1, 3, 4, 7, 10, 101])
def test_iqm_is_scipy_trim_mean_and_equals_the_old_iqm(n):
    x = np.random.default_rng(n).normal(size=n)
    assert iqm(x) == stats.trim_mean(x, 0.25)
    assert iqm(x) == pytest.approx(_old_iqm(x), abs=1e-12)
    m = np.random.default_rng(n).normal(size=(n, 3))
    np.testing.assert_allclose(iqm(m, axis=0), _old_iqm(m, axis=0), atol=1e-12)


def test_iqm_ignores_outliers():
    x = np.array([1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, -100.0])
    assert iqm(x) == pytest.approx(1.0)


@pytest.mark.parametrize("statistic", [np.mean, np.median])
def test_bootstrap_ci_equals_the_old_percentile_bootstrap(statistic):
    x = np.random.default_rng(7).gamma(2.0, 3.0, 100)  # skewed, as regrets are
    new, old = bootstrap_ci(x, statistic), _old_bootstrap_ci(x, statistic)
    width = old[1] - old[0]
    # same definition, other random draws: equal to within the Monte-Carlo error
    assert new == pytest.approx(old, abs=0.05 * width)
    assert bootstrap_ci(x, statistic, seed=3) == bootstrap_ci(x, statistic, seed=3)


def test_bootstrap_ci_covers_mean_and_shrinks_with_n():
    rng = np.random.default_rng(0)
    small, large = rng.normal(5, 1, 20), rng.normal(5, 1, 2000)
    lo_s, hi_s = bootstrap_ci(small)
    lo_l, hi_l = bootstrap_ci(large)
    assert lo_s < small.mean() < hi_s and lo_l < large.mean() < hi_l
    assert hi_l - lo_l < hi_s - lo_s


def test_bootstrap_ci_degenerate_inputs():
    assert bootstrap_ci([2.5]) == (2.5, 2.5)
    assert bootstrap_ci(np.full(10, 3.0)) == (3.0, 3.0)
    assert all(np.isnan(bootstrap_ci([])))


def test_paired_bootstrap_resamples_episodes_jointly():
    rng = np.random.default_rng(1)
    base = rng.normal(0, 5, 200)  # episode difficulty shared by both agents
    a, b = base + 1.0, base.copy()

    def diff(x, y, axis=-1):
        return np.mean(x - y, axis=axis)

    # paired, the shared difficulty cancels: the difference is exactly 1 in every resample
    assert paired_bootstrap_ci((a, b), diff) == pytest.approx((1.0, 1.0))
    with pytest.raises(ValueError, match="one length"):
        paired_bootstrap_ci((a, b[:-1]), diff)


def test_stratified_bootstrap_equals_the_old_one(scores):
    for statistic in (iqm, np.mean):
        new = stratified_bootstrap_ci(scores, statistic)
        old = _old_stratified_ci(scores, statistic)
        width = old[1] - old[0]
        assert new == pytest.approx(old, abs=0.06 * width), statistic


def test_stratified_bootstrap_resamples_runs_within_tasks():
    # one run: no run-to-run variation, so the interval collapses onto the point estimate
    one = np.array([[0.9, 1.0, 1.1, 0.95]])
    assert stratified_bootstrap_ci(one) == pytest.approx((iqm(one), iqm(one)))
    # a task column never mixes with another: constant columns keep the statistic fixed
    cols = np.tile([0.0, 1.0, 2.0, 3.0], (5, 1))
    assert stratified_bootstrap_ci(cols, np.mean) == pytest.approx((1.5, 1.5))
    many = np.random.default_rng(0).normal(1, 0.1, (10, 4))
    lo, hi = stratified_bootstrap_ci(many)
    assert lo < iqm(many) < hi
    with pytest.raises(ValueError, match="runs, tasks"):
        stratified_bootstrap_ci(np.zeros((2, 2, 2)))


def test_seeded_bootstraps_leave_numpy_global_state_alone(scores):
    # rliable draws from numpy's legacy global generator; the caller's stream is untouched
    np.random.seed(123)  # noqa: NPY002
    before = np.random.random()  # noqa: NPY002
    np.random.seed(123)  # noqa: NPY002
    stratified_bootstrap_ci(scores, seed=5)
    assert np.random.random() == before  # noqa: NPY002
    assert stratified_bootstrap_ci(scores, seed=5) == stratified_bootstrap_ci(scores, seed=5)


def test_aggregate_metrics_are_rliables(scores):
    agg = aggregate_metrics(scores)
    assert agg["n_runs"] == 8 and agg["n_tasks"] == 10
    assert agg["iqm"] == pytest.approx(stats.trim_mean(scores, 0.25, axis=None))
    assert agg["mean"] == pytest.approx(scores.mean())
    assert agg["median"] == pytest.approx(np.median(scores.mean(axis=0)))
    assert agg["optimality_gap"] == pytest.approx(1.0 - np.minimum(scores, 1.0).mean())
    for name in ("iqm", "mean", "median", "optimality_gap"):
        lo, hi = agg[f"{name}_ci95"]
        assert lo <= agg[name] <= hi and hi > lo, name
    # the IQM shrugs off the bad run; the mean does not
    assert agg["iqm"] > agg["mean"]
    # the same intervals as the one-statistic path (one bootstrap, same seed)
    assert agg["iqm_ci95"] == pytest.approx(list(stratified_bootstrap_ci(scores, iqm)), rel=1e-3)
    # no interval from fewer than 3 runs (from 2 a bootstrap gives their min-max)
    for n in (1, 2):
        few = aggregate_metrics(scores[:n])
        assert few["n_runs"] == n and few["iqm"] == pytest.approx(iqm(scores[:n]))
        assert all(few[f"{name}_ci95"] is None for name in ("iqm", "mean", "median",
                                                             "optimality_gap"))
    assert aggregate_metrics(scores[:3])["iqm_ci95"] is not None


def test_probability_of_improvement():
    rng = np.random.default_rng(0)
    x = rng.normal(1.0, 0.01, (6, 5))
    baseline = np.full((1, 5), 0.9)  # a deterministic baseline: one run
    better = probability_of_improvement(x, baseline)
    assert better["probability"] == 1.0 and better["ci95"] == [1.0, 1.0]
    assert probability_of_improvement(baseline, x)["probability"] == 0.0
    same = probability_of_improvement(x, x)
    assert same["probability"] == pytest.approx(0.5)
    assert same["ci95"][0] < 0.5 < same["ci95"][1]
    with pytest.raises(ValueError, match="same tasks"):
        probability_of_improvement(x, x[:, :3])
    # no interval unless every resampled side has at least 3 runs
    assert probability_of_improvement(x[:2], baseline)["ci95"] is None
    assert probability_of_improvement(x, x[:2])["ci95"] is None
    assert probability_of_improvement(baseline, baseline)["ci95"] is None
    assert probability_of_improvement(x[:3], baseline)["ci95"] is not None


def test_normalized_score_from_totals():
    assert normalized_score(10.0, 10.0, 4.0) == 1.0
    assert normalized_score(4.0, 10.0, 4.0) == 0.0
    assert normalized_score(7.0, 10.0, 4.0) == 0.5
    assert np.isnan(normalized_score(3.0, 4.0, 4.0))


def test_pairwise_improvement_equals_rliables_mann_whitney():
    from rliable import metrics

    from agents.evaluation.statistics import pairwise_improvement

    rng = np.random.default_rng(3)
    for shape_x, shape_y in [((5, 4), (3, 4)), ((1, 6), (7, 6)), ((4, 3), (4, 3))]:
        x = np.round(rng.normal(size=shape_x), 1)  # rounding makes ties
        y = np.round(rng.normal(size=shape_y), 1)
        assert pairwise_improvement(x, y) == pytest.approx(
            metrics.probability_of_improvement(x, y), abs=1e-12)
    assert pairwise_improvement(x, x) == pytest.approx(0.5)


def test_performance_profiles_equal_rliables_score_distributions(scores):
    from rliable import library

    from agents.evaluation.statistics import performance_profiles

    taus = np.linspace(0.5, 1.05, 12)
    prof, cis = performance_profiles({"a": scores}, taus, n_resamples=200)
    np.testing.assert_allclose(prof["a"], library.score_distributions(scores, taus))
    assert cis["a"].shape == (2, taus.size)
    assert np.all(cis["a"][0] <= prof["a"] + 1e-12) and np.all(prof["a"] <= cis["a"][1] + 1e-12)
    assert np.all(np.diff(prof["a"]) <= 0)  # a profile falls as τ rises
