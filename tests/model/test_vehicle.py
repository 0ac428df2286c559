"""The vehicle solve: residuals, limits and symmetries, batch = single, reference."""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from slope_env.model import LITERAL, InfeasibleStateError, TractionModel
from slope_env.model.axles import resultant_angle
from slope_env.model.reference import reference_solve

MODELS = {"calibrated": TractionModel(), "literal": TractionModel(options=LITERAL)}
PI36 = np.pi / 36


@pytest.fixture(scope="module", params=list(MODELS))
def model(request):
    return MODELS[request.param]


def grid():
    b, e, h, i = np.meshgrid(np.linspace(0, 0.25, 4), np.linspace(-0.3, 0.3, 5),
                             np.linspace(0, 60, 3), np.array([0.01, 0.1, 0.3, 0.6, 0.9]),
                             indexing="ij")
    return b, e, h, i


def test_residuals_small_everywhere_feasible(model):
    st_ = model.solve(*grid(), on_infeasible="flag")
    ok = st_.feasible
    assert ok.mean() > 0.7
    assert np.all(st_.residual[ok] <= 1e-6)
    for name, r in st_.residuals.items():
        assert np.all(np.abs(r[ok]) <= 1e-6), name
    # never a silent NaN: every NaN is flagged, every flagged point is all NaN
    assert np.all(np.isfinite(st_.tractive_effort[ok]))
    assert np.all(np.isnan(st_.tractive_effort[~ok]))
    assert np.all((st_.front_load[ok] > 0) & (st_.rear_load[ok] > 0))


def test_front_wheel_torque_vanishes_at_the_skid(model):
    """At the solved skid i_f0 the towed wheel's torque (eq 16) is zero, i_f0 is a sign
    change of it, and the contact is in the three-state regime of eqs (12)–(14): loading
    from the entry to θ_p = arccos(1 + i_f0) (τ > 0), unloading after it (τ falling),
    reverse loading at the exit (τ < 0), cos θ_ff − 1 < i_f0 < 0."""
    from scipy.integrate import quad

    from slope_env.model.axles import front_axle
    from slope_env.model.stresses import towed_wheel_stresses

    v = model.vehicle
    s = model.solve(PI36, np.linspace(-0.15, 0.15, 5), 35.0, 0.2)
    assert np.all(np.abs(s.residuals["front_torque"]) < 1e-9)
    th_f, skid = s.front_entry_angle, s.front_skid
    assert np.all((np.cos(th_f) - 1.0 < skid) & (skid < 0.0))       # three states, not eq (15)
    # the torque changes sign across the skid (a root, not a flat spot)
    q = [front_axle(model, th_f, skid + d, np.full(5, 0.2)).wheel.torque for d in (-1e-3, 1e-3)]
    assert np.all(np.sign(q[0]) == -np.sign(q[1]))
    for k in range(5):
        xi = float(front_axle(model, th_f[k:k + 1], skid[k:k + 1], np.array([0.2])).xi[0])
        args = (float(th_f[k]), float(skid[k]), model.front_soil, v.front_width,
                v.front_radius, xi, model.options)
        theta_p = np.arccos(1.0 + skid[k])
        exit_angle = float(s.front_exit_angle[k])
        assert 0.0 < theta_p < th_f[k]

        def tau(t, args=args):
            return float(towed_wheel_stresses(t, *args)[1])

        # eq (16) = 0 with an adaptive rule, independent of the solver's fixed one (to
        # 1e-4 W R_f: quad is not told where τ switches from unloading to reverse)
        torque = quad(tau, -exit_angle, th_f[k], points=[0.0, theta_p], limit=200)[0]
        torque *= 2 * v.front_width * v.front_radius**2
        assert abs(torque) < 1e-4 * v.weight * v.front_radius
        ahead = np.linspace(theta_p, th_f[k], 12)[1:-1]
        assert all(tau(t) > 0 for t in ahead)                         # loading, eq (12)
        after = np.linspace(theta_p, theta_p - 0.02, 6)
        assert np.all(np.diff([tau(t) for t in after]) < 0)          # unloading, eq (13)
        behind = np.linspace(-exit_angle, theta_p, 40)[1:-1]
        assert min(tau(t) for t in behind) < 0                        # reverse, eq (14)


def test_force_balances_hold(model):
    s = model.solve(0.1, 0.1, 20.0, 0.25)
    W = model.vehicle.weight
    assert s.front_load + s.rear_load == pytest.approx(W * np.cos(0.1), rel=1e-12)   # (6)
    assert s.tractive_effort == pytest.approx(s.rear_thrust + s.front_resistance)   # (5)
    t_d = (s.driving_force * np.cos(s.rear_resultant_angle) - s.rear_compaction
           - s.front_compaction - W * np.sin(0.1))
    assert s.tractive_effort == pytest.approx(t_d, rel=1e-9)
    # the rear ground reaction passes through the axle: tan θ_red = L / (W_r − Q sin θ / R)
    n_r = s.rear_load - s.driving_force * np.sin(s.rear_resultant_angle)
    assert np.tan(s.rear_resultant_angle) == pytest.approx(s.rear_compaction / n_r, rel=1e-9)
    assert np.sin(s.inclination) == pytest.approx((s.rear_sinkage - s.front_sinkage) / 50.0)


def test_level_ground_has_no_slope_terms(model):
    s = model.solve(0.0, 0.0, 0.0, 0.2)
    assert s.front_resistance == pytest.approx(-s.front_compaction)
    assert s.front_load + s.rear_load == pytest.approx(model.vehicle.weight)


def test_no_net_thrust_as_slip_vanishes(model):
    # β = 0: T_rd = Q_rd cos θ_red / R_r − L_rcd, the net thrust of the driven axle.
    # Eq (8) leaves j = R (θ_f − sin θ_f) > 0 at i = 0 (arc longer than chord), so the
    # driving force does not vanish; the net thrust does, to within a few % of W.
    s = model.solve(0.0, 0.0, 0.0, np.array([1e-4, 0.01, 0.05]))
    W = model.vehicle.weight
    assert abs(s.rear_thrust[0]) < 0.03 * W
    assert s.rear_thrust[0] < s.rear_thrust[1] < s.rear_thrust[2]
    assert s.tractive_effort[0] < 0          # the towed front wheel still resists


def test_load_transfer_directions(model):
    e = np.linspace(-0.2, 0.2, 5)
    s = model.solve(PI36, e, 15.0, 0.2)
    assert np.all(np.diff(s.rear_load) > 0)           # e rearward → rear load up
    h = np.linspace(0.0, 35.0, 5)
    s = model.solve(PI36, 1 / 6, h, 0.3)
    sign = np.sign(s.tractive_effort[0])
    assert np.all(np.sign(s.tractive_effort) == sign)
    # H enters eq (7) only via H·T_D: H up moves load rearward when T_D > 0
    assert np.all(np.sign(np.diff(s.rear_load)) == sign)


def test_batch_matches_single_points(model):
    rng = np.random.default_rng(1)
    pts = np.column_stack([rng.uniform(0, 0.17, 6), rng.uniform(-1 / 6, 1 / 6, 6),
                           rng.uniform(0, 35, 6), rng.uniform(0.05, 0.5, 6)])
    batch = model.solve(*pts.T)
    for k, p in enumerate(pts):
        one = model.solve(*p)
        for name in ("tractive_effort", "rear_load", "front_skid", "rear_sinkage",
                     "front_sinkage", "inclination"):
            assert float(getattr(one, name)) == pytest.approx(
                getattr(batch, name)[k], rel=1e-9, abs=1e-9), name


def test_state_indexing():
    s = MODELS["calibrated"].solve(PI36, 1 / 6, 35.0, np.array([0.1, 0.2, 0.3]))
    one = s[1]
    assert float(one.tractive_effort) == s.tractive_effort[1]
    assert float(one.residuals["moment_eq7"]) == s.residuals["moment_eq7"][1]


@pytest.mark.parametrize("point", [(PI36, 1 / 6, 35.0, 0.2), (0.2, -0.2, 10.0, 0.7)])
def test_agrees_with_scalar_reference(model, point):
    ref = reference_solve(model, *point)
    fast = model.solve(*point)
    W = model.vehicle.weight
    assert ref["residual"] < 1e-8
    assert float(fast.tractive_effort) == pytest.approx(ref["tractive_effort"], abs=1e-5 * W)
    assert float(fast.rear_load) == pytest.approx(ref["rear_load"], rel=1e-5)
    assert float(fast.front_skid) == pytest.approx(ref["front_skid"], abs=1e-5)
    assert float(fast.rear_sinkage) == pytest.approx(ref["rear_sinkage"], rel=1e-4)
    assert float(fast.front_sinkage) == pytest.approx(ref["front_sinkage"], rel=1e-4)


def test_resultant_angle_closed_form():
    th = resultant_angle(3000.0, 900.0, 1300.0 * 15.0, 15.0)
    assert np.tan(th) == pytest.approx(900.0 / (3000.0 - 1300.0 * np.sin(th)), rel=1e-12)


def test_bad_inputs_raise_clear_errors():
    m = MODELS["calibrated"]
    with pytest.raises(ValueError, match="slip_ratio"):
        m.solve(0.0, 0.0, 0.0, 1.2)
    with pytest.raises(ValueError, match="slip_ratio"):
        m.solve(0.0, 0.0, 0.0, 0.0)
    with pytest.raises(ValueError, match="eccentricity"):
        m.solve(0.0, 0.6, 0.0, 0.2)
    with pytest.raises(ValueError, match="hook_height"):
        m.solve(0.0, 0.0, -1.0, 0.2)
    with pytest.raises(ValueError, match="slope"):
        m.solve(np.nan, 0.0, 0.0, 0.2)
    with pytest.raises(ValueError, match="on_infeasible"):
        m.solve(0.0, 0.0, 0.0, 0.2, on_infeasible="ignore")


def test_infeasible_point_raises_or_is_flagged():
    m = MODELS["calibrated"]
    # pushed vehicle (T_D << 0) with a high hook and G forward: the rear axle lifts
    point = (0.2, -0.3, 60.0, 0.5)
    s = m.solve(*point, on_infeasible="flag")
    assert not bool(s.feasible)
    assert np.isnan(s.tractive_effort)
    with pytest.raises(InfeasibleStateError, match="axle load"):
        m.solve(*point)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(beta=st.floats(0.0, 0.25), e=st.floats(-0.3, 0.3), h=st.floats(0.0, 60.0),
       i=st.floats(0.01, 0.9))
def test_operating_range_is_finite_or_documented_error(beta, e, h, i):
    m = MODELS["calibrated"]
    try:
        s = m.solve(beta, e, h, i)
    except InfeasibleStateError:
        s = m.solve(beta, e, h, i, on_infeasible="flag")
        assert not bool(s.feasible)
        return
    assert bool(s.feasible)
    for name in ("tractive_effort", "rear_load", "front_load", "rear_sinkage",
                 "front_sinkage", "front_skid", "inclination", "residual"):
        assert np.isfinite(getattr(s, name)), name
    assert float(s.residual) <= 1e-6


def test_single_wheels_match_the_vehicle_state(model):
    s = model.solve(PI36, 1 / 6, 35.0, 0.25)
    rear = model.rear_wheel(s.rear_load, 0.25)
    assert abs(float(rear["residual"])) < 1e-9
    assert float(rear["sinkage"]) == pytest.approx(float(s.rear_sinkage), rel=1e-7)
    assert float(rear["compaction"]) == pytest.approx(float(s.rear_compaction), rel=1e-7)
    assert float(rear["resultant_angle"]) == pytest.approx(float(s.rear_resultant_angle),
                                                           rel=1e-7)
    assert float(rear["static_sinkage"]) + float(rear["slip_sinkage"]) == pytest.approx(
        float(rear["sinkage"]))
    front = model.front_wheel(s.front_load, 0.25)
    assert float(front["residual"]) < 1e-9
    assert float(front["skid"]) == pytest.approx(float(s.front_skid), abs=1e-8)
    assert float(front["sinkage"]) == pytest.approx(float(s.front_sinkage), rel=1e-7)


def test_stress_distributions_integrate_to_the_wheel_forces(model):
    from scipy.integrate import quad

    v = model.vehicle
    rear = model.rear_wheel(3000.0, 0.2)
    lo, hi = -float(rear["exit_angle"]), float(rear["entry_angle"])

    def sig(t):
        return float(rear["stresses"](t)[0])

    def tau(t):
        return float(rear["stresses"](t)[1])

    vert = quad(lambda t: sig(t) * np.cos(t) + tau(t) * np.sin(t), lo, hi, points=[0.0])[0]
    torque = quad(tau, lo, hi, points=[0.0])[0]
    assert 2 * v.rear_width * v.rear_radius * vert == pytest.approx(3000.0, rel=1e-4)
    assert 2 * v.rear_width * v.rear_radius**2 * torque == pytest.approx(
        float(rear["torque"]), rel=1e-4)
    front = model.front_wheel(2500.0)
    lo, hi = -float(front["exit_angle"]), float(front["entry_angle"])
    tq = quad(lambda t: float(front["stresses"](t)[1]), lo, hi, points=[0.0], limit=200)[0]
    # unpowered rolling: the shear's torque about the axle vanishes (eq 16 = 0)
    assert abs(tq) * 2 * v.front_width * v.front_radius**2 < 1e-3 * 2500.0 * v.front_radius
    sig_f, tau_f = front["stresses"](np.linspace(lo, hi, 50))
    assert np.all(sig_f >= 0) and np.any(tau_f > 0) and np.any(tau_f < 0)  # three states
