import numpy as np
import pytest
from scipy import stats

from agents.evaluation import (
    aggregate_runs,
    bootstrap_ci,
    iqm,
    normalized_score,
    stratified_bootstrap_ci,
)


@pytest.mark.parametrize("n", [1, 3, 4, 7, 10, 101])
def test_iqm_matches_scipy_trim_mean(n):
    x = np.random.default_rng(n).normal(size=n)
    assert iqm(x) == pytest.approx(stats.trim_mean(x, 0.25))


def test_iqm_ignores_outliers():
    x = np.array([1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, -100.0])
    assert iqm(x) == pytest.approx(1.0)


def test_bootstrap_ci_covers_mean_and_shrinks_with_n():
    rng = np.random.default_rng(0)
    small, large = rng.normal(5, 1, 20), rng.normal(5, 1, 2000)
    lo_s, hi_s = bootstrap_ci(small)
    lo_l, hi_l = bootstrap_ci(large)
    assert lo_s < small.mean() < hi_s and lo_l < large.mean() < hi_l
    assert hi_l - lo_l < hi_s - lo_s
    assert bootstrap_ci(small, seed=1) == bootstrap_ci(small, seed=1)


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
    agg = aggregate_runs(many)
    assert agg["n_runs"] == 10 and agg["n_tasks"] == 4


def test_normalized_score_from_totals():
    assert normalized_score(10.0, 10.0, 4.0) == 1.0
    assert normalized_score(4.0, 10.0, 4.0) == 0.0
    assert normalized_score(7.0, 10.0, 4.0) == 0.5
    assert np.isnan(normalized_score(3.0, 4.0, 4.0))
