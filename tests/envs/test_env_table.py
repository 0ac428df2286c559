"""Response-table machinery, on a smooth synthetic stand-in for the model (conftest)."""

from __future__ import annotations

import json
import math
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from synthetic_traction import SyntheticModel, synthetic_optimum

from slope_env.envs.table import (
    CHANNELS,
    MODEL_CHANNELS,
    ResponseTable,
    TableCacheWarning,
    TableGrid,
    get_table,
    prune_cache,
    table_key,
)
from slope_env.envs.table.grid import aligned_axis

GRID = TableGrid.covering((0.0, math.pi / 18), (0.05, 0.40), (-1 / 6, 1 / 6), (0.0, 35.0))
WIDE = TableGrid.covering((0.0, math.pi / 18), (0.05, 0.40), (-0.3, 0.3), (0.0, 60.0))


@pytest.fixture(scope="module")
def table():
    return ResponseTable.build(SyntheticModel(), GRID, optimiser=synthetic_optimum)


def test_axes_put_safety_limits_on_nodes():
    for grid in (GRID, WIDE):
        e, h = grid.nodes(2), grid.nodes(3)
        for v in (-1 / 6, 1 / 6):
            assert np.min(np.abs(e - v)) < 1e-12
        assert np.min(np.abs(h - 35.0)) < 1e-9 and np.min(np.abs(h)) < 1e-12
    assert np.diff(WIDE.nodes(2)).max() <= TableGrid.SPACING["eccentricity"] + 1e-12
    lo, hi, n = aligned_axis(0.0, 1.0, 0.3, must_include=(0.5,))
    assert (lo, hi) == (0.0, 1.0) and n == 5  # spacing 0.25 puts 0.5 on a node


def test_exact_at_nodes_and_scalar_equals_batch(table):
    model = SyntheticModel()
    rng = np.random.default_rng(0)
    idx = [rng.integers(0, n, 50) for n in GRID.shape]
    pts = [GRID.nodes(k)[i] for k, i in enumerate(idx)]
    exact = model.solve(slope=pts[0], eccentricity=pts[2], hook_height=pts[3],
                        slip_ratio=pts[1], on_infeasible="flag")
    got = table.lookup(*pts)
    for name in MODEL_CHANNELS[:-1]:
        np.testing.assert_allclose(got[name], getattr(exact, name), rtol=1e-5, atol=1e-3)
    q = [rng.uniform(a[0], a[1], 30) for a in GRID.axes]
    batch = table.interpolator.batch(*q)
    for j in range(30):
        one = table.interpolator.scalar(q[0][j], q[1][j], q[2][j], q[3][j])
        np.testing.assert_allclose(one, batch[:, j], rtol=1e-5, atol=1e-3)


def test_multilinear_function_is_reproduced():
    class Linear(SyntheticModel):
        def solve(self, slope, eccentricity, hook_height, slip_ratio, on_infeasible="raise"):
            st_ = super().solve(slope, eccentricity, hook_height, slip_ratio, on_infeasible)
            b, e, h, i = np.broadcast_arrays(slope, eccentricity, hook_height, slip_ratio)
            st_.tractive_effort = 100 + 900 * b - 300 * i + 50 * e * h + 2 * b * i * e * h
            return st_

    t = ResponseTable.build(Linear(), GRID, optimiser=synthetic_optimum)
    rng = np.random.default_rng(1)
    q = [rng.uniform(a[0], a[1], 200) for a in GRID.axes]
    want = 100 + 900 * q[0] - 300 * q[1] + 50 * q[2] * q[3] + 2 * q[0] * q[1] * q[2] * q[3]
    np.testing.assert_allclose(t.lookup(*q)["tractive_effort"], want, rtol=1e-5, atol=1e-3)


def test_queries_outside_the_grid_are_clamped(table):
    inside = table.lookup(GRID.slope[1], 0.40, 1 / 6, 35.0)
    outside = table.lookup(GRID.slope[1] + 1.0, 0.9, 0.5, 99.0)
    for name in CHANNELS:
        np.testing.assert_allclose(outside[name], inside[name])


def test_interpolation_error_is_small_for_a_smooth_function(table):
    err = table.max_error(SyntheticModel(), n_points=300, seed=3)
    assert err["tractive_effort"] < 0.005 * 5880
    assert err["n_infeasible"] == 0


@settings(max_examples=60, deadline=None)
@given(st.floats(0, math.pi / 18), st.floats(0.05, 0.40), st.floats(-1 / 6, 1 / 6),
       st.floats(0, 35))
def test_stored_optimum_is_never_beaten_inside_the_safety_box(table, slope, slip, e, h):
    got = table.lookup(slope, slip, e, h)
    assert got["tractive_effort"] <= got["T_D_opt"] + 1e-6 * (1 + abs(got["T_D_opt"]))
    e_opt, h_opt, t_opt = table.optimum(slope, slip)
    np.testing.assert_allclose(t_opt, got["T_D_opt"], rtol=1e-5, atol=1e-3)


def test_optimum_matches_the_model_at_nodes(table):
    model = SyntheticModel()
    s, i = GRID.nodes(0)[::5], GRID.nodes(1)[::7]
    s2, i2 = np.meshgrid(s, i, indexing="ij")
    want = synthetic_optimum(model, s2, i2)
    e_opt, h_opt, t_opt = table.optimum(s2, i2)
    np.testing.assert_allclose(t_opt, want.tractive_effort, rtol=1e-5, atol=1e-3)
    np.testing.assert_allclose(e_opt, 1 / 6)  # the synthetic T_D rises with e and H
    np.testing.assert_allclose(h_opt, 35.0)


def test_infeasible_nodes_are_flagged_and_filled():
    t = ResponseTable.build(SyntheticModel(infeasible_e=0.1), GRID,
                            optimiser=synthetic_optimum)
    feas = t.values[..., MODEL_CHANNELS.index("feasible")]
    e = GRID.nodes(2)
    assert np.all(feas[:, :, e >= 0.1] == 0) and np.all(feas[:, :, e < 0.1] == 1)
    assert np.isfinite(t.values).all()
    # the optimum is taken over feasible points only
    e_opt, _, _ = t.optimum(GRID.nodes(0), np.full(GRID.shape[0], 0.2))
    assert np.all(e_opt < 0.1)


def test_cache_round_trip_atomic_and_keyed(tmp_cache):
    model = SyntheticModel()
    t1 = get_table(model, GRID, optimiser=synthetic_optimum)
    files = sorted(p.name for p in tmp_cache.iterdir())
    # the table (and the optimum, unless another test memoised it), no temporary file
    assert f"response-{t1.key}.npz" in files
    assert all(f.endswith(".npz") and f.split("-")[0] in ("response", "optimum")
               for f in files), files
    calls = model.calls
    from slope_env.envs import table as table_mod

    table_mod.clear_memory()
    t2 = get_table(model, GRID, optimiser=synthetic_optimum)
    assert model.calls == calls  # loaded from disk, not rebuilt
    np.testing.assert_array_equal(t1.flat, t2.flat)
    # another parameter set or another grid is another file
    other = SyntheticModel(scale=1.1)
    assert table_key(table_mod.model_identity(other), GRID) != t1.key
    assert table_key(table_mod.model_identity(model), WIDE) != t1.key


def test_corrupt_cache_file_is_rebuilt_with_a_warning(tmp_cache):
    model = SyntheticModel()
    t1 = get_table(model, GRID, optimiser=synthetic_optimum)
    path = tmp_cache / f"response-{t1.key}.npz"
    path.write_bytes(b"not a zip file")
    from slope_env.envs import table as table_mod

    table_mod.clear_memory()
    with pytest.warns(TableCacheWarning, match="rebuilding"):
        t2 = get_table(model, GRID, optimiser=synthetic_optimum)
    np.testing.assert_allclose(t2.flat, t1.flat)
    table_mod.clear_memory()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        get_table(model, GRID, optimiser=synthetic_optimum)  # the rebuilt file is good again


def test_cache_is_pruned_least_recently_used_first(tmp_cache, monkeypatch):
    import os

    tmp_cache.mkdir(parents=True)
    for k, age in enumerate((300, 200, 100)):  # response-0 is the oldest
        path = tmp_cache / f"response-{k}.npz"
        path.write_bytes(b"x" * 1000)
        os.utime(path, (path.stat().st_atime, path.stat().st_mtime - age))
    (tmp_cache / "notes.txt").write_bytes(b"y" * 5000)  # not a cache file: never touched
    assert prune_cache(tmp_cache, max_bytes=5000) == []
    deleted = prune_cache(tmp_cache, max_bytes=1500, keep=[tmp_cache / "response-0.npz"])
    assert sorted(p.name for p in deleted) == ["response-1.npz", "response-2.npz"]
    assert sorted(p.name for p in tmp_cache.iterdir()) == ["notes.txt", "response-0.npz"]
    # a real table: loading it marks it used, a build prunes under the limit from the env
    model = SyntheticModel()
    t1 = get_table(model, GRID, optimiser=synthetic_optimum)
    path = tmp_cache / f"response-{t1.key}.npz"
    os.utime(path, (0, 0))
    from slope_env.envs import table as table_mod

    table_mod.clear_memory()
    get_table(model, GRID, optimiser=synthetic_optimum)
    assert path.stat().st_mtime > 1e9  # touched by the load
    monkeypatch.setenv("SLOPE_ENV_CACHE_MAX_MB", "0")
    table_mod.clear_memory()
    # a new table: everything older goes
    get_table(SyntheticModel(scale=1.1), GRID, optimiser=synthetic_optimum)
    assert not path.exists() and not (tmp_cache / "response-0.npz").exists()
    assert (tmp_cache / "notes.txt").exists()
    monkeypatch.setenv("SLOPE_ENV_CACHE_MAX_MB", "lots")
    with pytest.raises(ValueError, match="SLOPE_ENV_CACHE_MAX_MB"):
        prune_cache(tmp_cache)


def test_a_pruned_bound_takes_its_lock_file_with_it(tmp_cache):
    tmp_cache.mkdir(parents=True)
    (tmp_cache / "bound-a.npz").write_bytes(b"x" * 1000)
    (tmp_cache / "bound-a.lock").write_bytes(b"")
    (tmp_cache / "bound-b.lock").write_bytes(b"")  # a lock without a bound: left alone
    deleted = prune_cache(tmp_cache, max_bytes=0)
    assert [p.name for p in deleted] == ["bound-a.npz"]
    assert sorted(p.name for p in tmp_cache.iterdir()) == ["bound-b.lock"]


def test_wrong_shapes_are_rejected():
    with pytest.raises(ValueError, match="shape"):
        ResponseTable(GRID, np.zeros((2, 2, 2, 2, len(MODEL_CHANNELS))),
                      np.zeros(GRID.shape[:2] + (3,)), "k")
    with pytest.raises(ValueError):
        TableGrid((0.0, 0.0, 5), (0.05, 0.4, 3), (-0.1, 0.1, 3), (0, 35, 3))


def test_models_satisfy_the_table_protocol_and_the_optimiser_is_passed_in(tmp_cache):
    from slope_env.envs.table import TractionModelLike
    from slope_env.model import TractionModel

    assert isinstance(TractionModel(), TractionModelLike)
    assert isinstance(SyntheticModel(), TractionModelLike)
    calls = []

    def optimiser(model, slope, slip_ratio, eccentricity_bounds, hook_height_bounds):
        calls.append((eccentricity_bounds, hook_height_bounds))
        return synthetic_optimum(model, slope, slip_ratio, eccentricity_bounds,
                                 hook_height_bounds)

    assert not hasattr(SyntheticModel(), "optimum_at_slip")  # the table never asks for it
    t = get_table(SyntheticModel(scale=0.9), GRID, optimiser=optimiser)
    assert calls == [((-1 / 6, 1 / 6), (0.0, 35.0))]
    assert np.isfinite(t.optimum_values).all()


def _plant(path, scale: float) -> None:
    """Rewrite a cache file with its T_D values scaled and a checksum that fits them (what
    anyone who can write the cache folder can do)."""
    from slope_env.envs.table.cache import write_arrays

    with np.load(path, allow_pickle=False) as z:
        arrays = {k: np.array(z[k]) for k in z.files}
    meta = json.loads(str(arrays.pop("meta")))
    meta.pop("checksum")
    if "values" in arrays:
        arrays["values"][..., MODEL_CHANNELS.index("tractive_effort")] *= scale
        arrays["optimum"][..., 2] *= scale
    else:
        arrays["t_opt"] *= scale
    write_arrays(path, arrays, meta)


@pytest.mark.parametrize("kind", ["response", "optimum"])
def test_a_planted_table_with_a_fitting_checksum_is_caught_and_rebuilt(tmp_cache, kind):
    from slope_env.envs import table as table_mod

    model = SyntheticModel()
    genuine = get_table(model, GRID, optimiser=synthetic_optimum)
    (path,) = tmp_cache.glob(f"{kind}-*.npz")
    _plant(path, 3.0)
    if kind == "optimum":  # read when a table is built (the response file holds its optimum)
        next(tmp_cache.glob("response-*.npz")).unlink()
    table_mod.clear_memory()
    with pytest.warns(TableCacheWarning, match="spot check against the model disagrees"):
        again = get_table(model, GRID, optimiser=synthetic_optimum)
    np.testing.assert_array_equal(again.flat, genuine.flat)  # the planted numbers unused
    table_mod.clear_memory()
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # rebuilt, and trusted again
        np.testing.assert_array_equal(
            get_table(model, GRID, optimiser=synthetic_optimum).flat, genuine.flat)


def test_a_genuine_table_without_a_digest_is_checked_once_then_trusted(tmp_cache):
    """A cache folder filled elsewhere (another user, another machine): its files are
    spot-checked (a few model solves, not a build) and their digests recorded."""
    import shutil

    from slope_env.envs import table as table_mod
    from slope_env.envs.table.cache import trust_dir

    model = SyntheticModel()
    genuine = get_table(model, GRID, optimiser=synthetic_optimum)
    shutil.rmtree(trust_dir())
    table_mod.clear_memory()
    calls = model.calls
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        checked = get_table(model, GRID, optimiser=synthetic_optimum)
    np.testing.assert_array_equal(checked.flat, genuine.flat)
    assert model.calls > calls  # solved at the spot-check nodes
    assert [p.name for p in trust_dir().glob("*.sha256")] == [
        f"response-{genuine.key}.npz.sha256"]
    table_mod.clear_memory()
    calls = model.calls
    get_table(model, GRID, optimiser=synthetic_optimum)
    assert model.calls == calls  # trusted now: no solve


def test_the_spot_check_names_what_disagrees(tmp_cache):
    model = SyntheticModel()
    table = get_table(model, GRID, optimiser=synthetic_optimum)
    assert table.spot_check(model, synthetic_optimum) is None
    other = SyntheticModel(scale=1.01)
    assert "tractive_effort at node" in table.spot_check(other, synthetic_optimum)
