"""The experiments' keywords: the terrain preview, the speed sensors, the mechanism's drive
and the hinge on the front-load deficit (docs/experiments.md)."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from hypothesis import given, settings
from hypothesis import strategies as st

import slope_env
from slope_env.envs import SlopeTractionEnv, SlopeTractionVectorEnv
from slope_env.envs._core import move_energy as array_energy
from slope_env.envs._scalar_rules import move_energy as float_energy
from slope_env.envs._setup import make_setup
from slope_env.model.mechanism_drive import MechanismDrive, move_coefficients, move_energy

HINGED = dict(eccentricity_range=(-0.3, 0.3), hook_height_range=(0.0, 60.0),
              front_load_fraction=0.2, front_load_tolerance=0.0, front_load_penalty_slope=1.0,
              terminate_on_infeasible=False)
ALL = dict(HINGED, mechanism_drive={}, preview_distances=(50.0, 120.0), preview_noise=0.002,
           slip_sensor="speeds", wheel_speed_noise=0.2, ground_speed_noise=0.5)


def test_every_capability_names_a_registered_id_that_passes_the_checker():
    assert set(slope_env.EXPERIMENTS) >= {"anticipation", "estimation"}
    for env_id in slope_env.EXPERIMENTS.values():
        env = gym.make(env_id)
        check_env(env.unwrapped, skip_render_check=True)
        names = env.unwrapped.observation_names
        assert len(names) == env.observation_space.shape[0]
        assert names[2:4] == ("eccentricity", "hook_height")  # the same on every id
        env.close()


def test_the_vector_env_reproduces_single_envs_with_every_experiment_keyword():
    n = 3
    venv = SlopeTractionVectorEnv(num_envs=n, **ALL)
    envs = [SlopeTractionEnv(**ALL) for _ in range(n)]
    obs_v, _ = venv.reset(seed=11)
    obs_s = np.stack([e.reset(seed=11 + k)[0] for k, e in enumerate(envs)])
    np.testing.assert_allclose(obs_v, obs_s, atol=1e-5)
    rng = np.random.default_rng(0)
    for _ in range(60):
        a = rng.uniform(-1, 1, (n, 2)).astype(np.float32)
        obs_v, r_v, _, _, info_v = venv.step(a)
        for k, env in enumerate(envs):
            obs, r, _, _, info = env.step(a[k])
            np.testing.assert_allclose(obs_v[k], obs, atol=1e-5)
            assert r_v[k] == pytest.approx(r, abs=1e-7)
            assert info_v["mechanism_energy"][k] == pytest.approx(info["mechanism_energy"],
                                                                 rel=1e-6, abs=1e-6)


@pytest.mark.parametrize("vector", [False, True])
def test_the_preview_reads_the_slope_the_vehicle_reaches(vector):
    """At a fixed slip the vehicle advances s_0 (1 − i) per step, so the map's slope one
    step's travel ahead is the slope of the control period after next."""
    slip = 0.25
    step = 7.07 * (1.0 - slip)
    kw = dict(preview_distances=(step, 2.0 * step), clinometer_noise=0.0,
              terrain_knot_spacing=60.0)
    env = (SlopeTractionVectorEnv(num_envs=1, **kw) if vector else SlopeTractionEnv(**kw))
    obs, _ = env.reset(seed=3, options={"slip_ratio": slip})
    previews, slopes = [], []
    for _ in range(40):
        previews.append(np.asarray(obs).reshape(-1)[4:6])
        obs, _, _, _, info = env.step(np.zeros((1, 2) if vector else 2, np.float32))
        slopes.append(float(np.asarray(info["slope"]).reshape(-1)[0]))
    previews, slopes = np.array(previews), np.array(slopes)
    assert np.ptp(slopes) > 0.02  # the terrain changes along the way
    np.testing.assert_allclose(previews[:-1, 0], slopes[1:], atol=2e-7)
    np.testing.assert_allclose(previews[:-2, 1], slopes[2:], atol=2e-7)


def test_the_speed_readings_give_the_slip_without_noise():
    env = SlopeTractionEnv(slip_sensor="speeds")
    obs, info = env.reset(seed=0)
    for _ in range(30):
        assert env.measured_slip(obs) == pytest.approx(info["slip_ratio"] if _ == 0 else
                                                       env.slip_ratio, abs=1e-6)
        obs, _, _, _, info = env.step(np.zeros(2, np.float32))
    assert obs[1] == pytest.approx(7.07, abs=1e-5)  # the wheel speed R_r ω_r [cm/s]


def test_noisy_speed_readings_scatter_the_slip_estimate():
    env = SlopeTractionEnv(slip_sensor="speeds", ground_speed_noise=0.5)
    obs, _ = env.reset(seed=0)
    err = []
    for _ in range(200):
        err.append(env.measured_slip(obs) - env.slip_ratio)
        obs, *_ = env.step(np.zeros(2, np.float32))
    assert 0.04 < np.std(err) < 0.1  # 0.5 cm/s over 7.07 cm/s: 0.071


@settings(max_examples=60, deadline=None)
@given(slope=st.floats(-0.3, 0.3), de=st.floats(-0.05, 0.05), dh=st.floats(-10.0, 10.0))
def test_the_float_and_the_array_move_energy_agree_with_the_model(slope, de, dh):
    setup = make_setup(mechanism_drive={})
    expected = float(move_energy(MechanismDrive(), 5880.0, 50.0, slope, de, dh))
    assert float_energy(setup, slope, de, dh) == pytest.approx(expected, rel=1e-12, abs=1e-12)
    assert float(array_energy(setup, np.array([slope]), np.array([de]), np.array([dh]))[0]) \
        == pytest.approx(expected, rel=1e-12, abs=1e-12)
    assert expected >= 0.0


def test_moving_the_centre_of_gravity_uphill_costs_more_than_downhill():
    drive = MechanismDrive()
    up = move_energy(drive, 5880.0, 50.0, 0.1, -0.01, 0.0)
    down = move_energy(drive, 5880.0, 50.0, 0.1, +0.01, 0.0)
    assert up > down >= 0.0
    # on the flat both directions cost the guide's friction: W D |Δe| μ / η
    flat = move_energy(drive, 5880.0, 50.0, 0.0, 0.01, 0.0)
    assert flat == pytest.approx(5880.0 * 50.0 * 0.01 * 0.05 / 0.8)
    ep, em, hp, hm = move_coefficients(drive, 5880.0, 50.0, 0.1)
    assert float(ep) == 0.0  # 0.05 cos β < sin β: gravity carries the ballast downhill
    assert float(hp) == pytest.approx(150.0 / 0.8) and float(hm) == 0.0


@pytest.mark.parametrize("vector", [False, True])
def test_the_reward_with_a_drive_is_drawbar_work_less_the_move(vector):
    env = (SlopeTractionVectorEnv(num_envs=1, **dict(HINGED, mechanism_drive={})) if vector
           else SlopeTractionEnv(**dict(HINGED, mechanism_drive={})))
    env.reset(seed=4)
    s0, w = 7.07, 5880.0
    for k in range(30):
        a = np.array([1.0 if k < 8 else 0.0, 0.5 if k % 3 else 0.0], np.float32)
        _, r, _, _, info = env.step(a[None] if vector else a)
        def get(key, info=info):
            return float(np.asarray(info[key]).reshape(-1)[0])

        deficit = max(0.2 * w - get("front_load"), 0.0)
        expected = (get("tractive_effort") * (1.0 - get("slip_ratio")) - deficit) / w \
            - get("mechanism_energy") / (w * s0)
        assert float(np.asarray(r).reshape(-1)[0]) == pytest.approx(expected, abs=1e-6)
        assert get("drawbar_work") == pytest.approx(
            get("tractive_effort") * s0 * (1.0 - get("slip_ratio")), rel=1e-9)
        if a[0] == 0.0 and a[1] == 0.0:
            assert get("mechanism_energy") == 0.0


def test_the_hinge_prices_the_front_load_deficit():
    env = SlopeTractionEnv(**HINGED)
    env.reset(seed=0, options={"slope": 0.15, "slip_ratio": 0.2})
    seen_deficit = False
    for _ in range(40):  # e rises into the region below f W
        _, r, _, _, info = env.step(np.array([1.0, 0.0], np.float32))
        deficit = max(0.2 * 5880.0 - info["front_load"], 0.0)
        seen_deficit |= deficit > 10.0
        assert r == pytest.approx((info["tractive_effort"] - deficit) / 5880.0, abs=1e-12)
        assert info["cost"] == (1.0 if deficit > 0 else 0.0)
    assert seen_deficit


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"front_load_penalty_slope": 1.0}, "needs front_load_fraction"),
    (dict(HINGED, front_load_penalty_slope=-1.0), "front_load_penalty_slope"),
    ({"mechanism_drive": {"efficiency": 0.0}}, "efficiency"),
    ({"mechanism_drive": {"speed": 1.0}}, "unknown field"),
    ({"mechanism_drive": "fast"}, "mechanism_drive"),
    ({"preview_distances": (-5.0,)}, "preview_distances"),
    ({"preview_distances": "far"}, "preview_distances"),
    ({"preview_distances": (math.nan,)}, "preview_distances"),
    ({"preview_noise": 0.1}, "needs preview_distances"),
    ({"slip_sensor": "radar"}, "slip_sensor"),
    ({"slip_sensor": "speeds", "slip_noise": 0.1}, "slip_noise"),
    ({"ground_speed_noise": 0.1}, "slip_sensor='speeds'"),
])
def test_bad_experiment_keywords_are_refused_by_name(kwargs, message):
    with pytest.raises(ValueError, match=message):
        SlopeTractionEnv(**kwargs)


def test_generalisation_trains_on_one_pool_and_is_scored_on_another():
    from agents.environments import training_env_kwargs

    held_out = slope_env.EXPERIMENTS["generalisation"]
    train_kwargs = training_env_kwargs(held_out)
    assert train_kwargs["soil_pool_seed"] == 0
    scored = gym.make(held_out).unwrapped.setup.pool
    trained = gym.make(held_out, **train_kwargs).unwrapped.setup.pool
    assert len(scored) == len(trained) == 8
    # the same distribution, no soil in common
    soils = {(s[0].k_c, s[0].n, s[1].k_c) for s in trained.soils}
    assert not soils & {(s[0].k_c, s[0].n, s[1].k_c) for s in scored.soils}


@pytest.mark.parametrize("vector", [False, True])
def test_the_energy_experiment_charges_its_drives_move_energy(vector):
    """On the registered id, single and vector: each step's ``mechanism_energy`` is the
    drive's (μ_b = 0.15, η = 0.3) energy of the mechanism's change at the step's slope, and
    the reward is the drawbar work less it over W s_0, less the hinge."""
    env_id = slope_env.EXPERIMENTS["energy"]
    env = gym.make_vec(env_id, num_envs=1, vectorization_mode="vector_entry_point") \
        if vector else gym.make(env_id)
    drive = MechanismDrive(ballast_friction=0.15, efficiency=0.3)
    assert env.unwrapped.mechanism_drive == drive
    w, s0, wheelbase = 5880.0, 7.07, 50.0
    _, info = env.reset(seed=2)

    def get(key, info):
        return float(np.asarray(info[key]).reshape(-1)[0])

    e, h = get("eccentricity", info), get("hook_height", info)
    rng = np.random.default_rng(1)
    spent = 0.0
    for _ in range(60):
        a = rng.uniform(-1, 1, 2).astype(np.float32)
        _, r, _, _, info = env.step(a[None] if vector else a)
        e1, h1 = get("eccentricity", info), get("hook_height", info)
        energy = float(move_energy(drive, w, wheelbase, get("slope", info), e1 - e, h1 - h))
        assert get("mechanism_energy", info) == pytest.approx(energy, rel=1e-6, abs=1e-6)
        deficit = max(0.2 * w - get("front_load", info), 0.0)
        assert float(np.asarray(r).reshape(-1)[0]) == pytest.approx(
            (get("drawbar_work", info) - energy) / (w * s0) - deficit / w, abs=1e-6)
        spent += energy
        e, h = e1, h1
    assert spent > 0.0
    env.close()


def test_anticipation_v3_and_its_control_run_the_same_route_with_a_constant_slip():
    """v3's future is the terrain's alone: the slip does not change through an episode, and
    the control (the map masked) sees the same episode and earns the same rewards."""
    with_map = gym.make("SlopeTractionAnticipation-v3")
    control = gym.make("SlopeTractionAnticipationNoMap-v3")
    assert with_map.observation_space.shape == (20,) and control.observation_space.shape == (4,)
    rng = np.random.default_rng(3)
    for seed in (1_000_000, 1_000_005):
        obs_m, _ = with_map.reset(seed=seed)
        obs_c, _ = control.reset(seed=seed)
        slips = set()
        for _ in range(60):
            a = rng.uniform(-1, 1, 2).astype(np.float32)
            obs_m, r_m, *_, info_m = with_map.step(a)
            obs_c, r_c, *_, info_c = control.step(a)
            assert r_m == r_c and np.array_equal(obs_m[:4], obs_c)
            slips.add(info_m["slip_ratio"])
        assert len(slips) == 1
    with_map.close()
    control.close()
