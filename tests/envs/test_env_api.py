"""The registered environments: API conformance, seeding, spaces, safety, pickling.

Uses the real traction model; its tables are cached (``~/.cache/slope_env`` or
``$SLOPE_ENV_CACHE``), so only the first run builds them.
"""

from __future__ import annotations

import math
import pickle
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env

import slope_env  # noqa: F401
from slope_env.envs import ENV_IDS, SlopeTractionEnv
from slope_env.envs._core import INFO_KEYS

IDS = list(ENV_IDS)


def _rollout(env, seed, steps=60, action_seed=0):
    obs, info = env.reset(seed=seed)
    rng = np.random.default_rng(action_seed)
    out = [(obs, 0.0, False, False, info)]
    for _ in range(steps):
        r = env.step(rng.uniform(-1, 1, 2).astype(np.float32))
        out.append(r)
        if r[2] or r[3]:
            out.append(env.reset())
    return out


def _assert_same(a, b):
    assert len(a) == len(b)
    for x, y in zip(a, b, strict=True):
        for u, v in zip(x, y, strict=True):
            if isinstance(u, dict):
                assert u.keys() == v.keys()
                for k in u:
                    assert u[k] == v[k], k
            else:
                np.testing.assert_array_equal(u, v)


@pytest.mark.parametrize("env_id", IDS)
def test_gymnasium_check_env_without_warnings(env_id):
    env = gym.make(env_id, render_mode="rgb_array")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        gym_check_env(env.unwrapped)
    env.close()


@pytest.mark.parametrize("env_id", IDS)
def test_sb3_check_env_without_warnings(env_id):
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    env = gym.make(env_id)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sb3_check_env(env, warn=True)


@pytest.mark.parametrize("env_id", IDS)
def test_spaces_and_attributes(env_id):
    env = gym.make(env_id)
    u = env.unwrapped
    assert env.spec.max_episode_steps == 200
    assert env.action_space == gym.spaces.Box(-1, 1, (2,), np.float32)
    n_obs = 4 + len(ENV_IDS[env_id].get("preview_distances", ())) + (
        ENV_IDS[env_id].get("slip_sensor") == "speeds")
    assert env.observation_space.shape == (n_obs,) == (len(u.observation_names),)
    assert env.observation_space.dtype == np.float32
    assert u.eccentricity_rate == pytest.approx(ENV_IDS[env_id].get("eccentricity_rate", 1 / 60))
    assert u.hook_height_rate == pytest.approx(ENV_IDS[env_id].get("hook_height_rate", 3.5))
    assert u.safety_eccentricity_range == pytest.approx((-1 / 6, 1 / 6))
    assert u.safety_hook_height_range == pytest.approx((0.0, 35.0))
    wide = ENV_IDS[env_id].get("eccentricity_range") == (-0.30, 0.30)
    assert u.eccentricity_range == pytest.approx((-0.3, 0.3) if wide else (-1 / 6, 1 / 6))
    assert u.hook_height_range == pytest.approx((0.0, 60.0) if wide else (0.0, 35.0))
    lo, hi = env.observation_space.low, env.observation_space.high
    assert lo[2:4] == pytest.approx(u.eccentricity_range[0:1] + u.hook_height_range[0:1])
    assert hi[2:4] == pytest.approx(u.eccentricity_range[1:] + u.hook_height_range[1:])


@pytest.mark.parametrize("env_id", IDS)
def test_same_seed_same_episode_different_seed_different(env_id):
    a = _rollout(gym.make(env_id), seed=11)
    b = _rollout(gym.make(env_id), seed=11)
    _assert_same(a, b)
    c = _rollout(gym.make(env_id), seed=12)
    assert not np.array_equal(a[0][0], c[0][0])
    assert any(x[4]["slope"] != y[4]["slope"] for x, y in zip(a, c, strict=False))


def test_reset_with_seed_fully_reseeds():
    env = gym.make("SlopeTraction-v0")
    _rollout(env, seed=5, steps=230)  # beyond an episode and a noise block
    again = _rollout(env, seed=3)
    fresh = _rollout(gym.make("SlopeTraction-v0"), seed=3)
    _assert_same(again, fresh)


@pytest.mark.parametrize("env_id", IDS)
def test_long_random_rollouts_stay_in_space_and_finite(env_id):
    env = gym.make(env_id)
    space = env.observation_space
    obs, info = env.reset(seed=0)
    rng = np.random.default_rng(1)
    episodes = 0
    for _ in range(1500):
        obs, r, term, trunc, info = env.step(rng.uniform(-1.2, 1.2, 2).astype(np.float32))
        assert space.contains(obs), obs
        assert math.isfinite(r)
        for k in INFO_KEYS:
            assert isinstance(info[k], float) and math.isfinite(info[k]), k
        if term or trunc:
            episodes += 1
            obs, info = env.reset()
            assert space.contains(obs)
    assert episodes >= 7


def test_info_keys_and_reward_definition():
    env = gym.make("SlopeTraction-v0")
    obs, info = env.reset(seed=2)
    assert set(INFO_KEYS) <= set(info)
    u = env.unwrapped
    for _ in range(20):
        obs, r, term, trunc, info = env.step(np.array([1.0, 1.0], np.float32))
    assert r == pytest.approx(info["tractive_effort"] / u.weight)
    assert info["regret"] == pytest.approx(info["T_D_opt"] - info["tractive_effort"])
    assert info["eccentricity"] == pytest.approx(1 / 6) and info["hook_height"] == 35.0
    assert obs[2] == pytest.approx(1 / 6) and obs[3] == pytest.approx(35.0)
    assert info["front_load"] + info["rear_load"] == pytest.approx(
        u.weight * math.cos(info["slope"]), rel=2e-3)
    e_opt, h_opt, t_opt = u.table.optimum(info["slope"], info["slip_ratio"])
    assert (info["e_opt"], info["H_opt"], info["T_D_opt"]) == pytest.approx(
        (float(e_opt), float(h_opt), float(t_opt)), rel=1e-6, abs=1e-6)


def test_mechanism_rates_and_clipping():
    env = gym.make("SlopeTraction-v0", clinometer_noise=0.0)
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.array([1.0, 1.0], np.float32))
    assert info["eccentricity"] == pytest.approx(1 / 60)
    assert info["hook_height"] == pytest.approx(3.5)
    for _ in range(9):
        _, _, _, _, info = env.step(np.array([1.0, 1.0], np.float32))
    assert info["eccentricity"] == pytest.approx(1 / 6) and info["hook_height"] == 35.0
    _, _, _, _, info = env.step(np.array([1.0, 1.0], np.float32))
    assert info["eccentricity"] == pytest.approx(1 / 6) and info["hook_height"] == 35.0
    # out-of-range values are clipped to [-1, 1]
    a, b = gym.make("SlopeTraction-v0"), gym.make("SlopeTraction-v0")
    a.reset(seed=4)
    b.reset(seed=4)
    ra = a.step(np.array([7.0, -3.0], np.float32))
    rb = b.step(np.array([1.0, -1.0], np.float32))
    np.testing.assert_array_equal(ra[0], rb[0])
    assert ra[1] == rb[1]


@pytest.mark.parametrize("bad", [np.array([np.nan, 0.0]), np.array([0.0, np.inf]),
                                 np.zeros(3), np.zeros((1, 2)), [0.1], "up", None])
def test_bad_actions_raise_clear_errors(bad):
    env = gym.make("SlopeTraction-v0").unwrapped
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action"):
        env.step(bad)


def test_reset_options_hold_slope_and_slip_constant():
    env = gym.make("SlopeTraction-v0")
    obs, info = env.reset(seed=0, options={"slope": 0.1, "slip_ratio": 0.22,
                                           "eccentricity": 0.1, "hook_height": 20.0})
    assert (info["slope"], info["slip_ratio"]) == (0.1, 0.22)
    assert (info["eccentricity"], info["hook_height"]) == (0.1, 20.0)
    for _ in range(40):
        _, _, _, _, info = env.step(env.action_space.sample())
        assert (info["slope"], info["slip_ratio"]) == (0.1, 0.22)
    _, info = env.reset(seed=0)  # options do not persist
    assert info["eccentricity"] == 0.0 and info["hook_height"] == 0.0
    with pytest.raises(ValueError, match="slip_ratio"):
        env.reset(options={"slip_ratio": 1.5})
    with pytest.raises(ValueError, match="unknown"):
        env.reset(options={"slop": 0.1})


@pytest.mark.parametrize("mode", ["ou", "steps", "log_steps", "constant"])
def test_slip_modes_stay_in_range(mode):
    env = gym.make("SlopeTraction-v0", slip_mode=mode, slip_range=(0.1, 0.3))
    _, info = env.reset(seed=1)
    slips = [info["slip_ratio"]]
    slopes = [info["slope"]]
    for _ in range(199):
        _, _, _, _, info = env.step(np.zeros(2, np.float32))
        slips.append(info["slip_ratio"])
        slopes.append(info["slope"])
    slips = np.array(slips)
    assert slips.min() >= 0.1 and slips.max() <= 0.3
    assert (np.ptp(slips) == 0) == (mode == "constant")
    assert 0.0 <= min(slopes) and max(slopes) <= math.pi / 18
    assert np.ptp(slopes) > 0.005  # the terrain changes along the traverse


def _beaten_steps(env, steps=600, seed=7):
    """(steps checked, steps on which a random action's objective beat the optimum in
    ``info``: regret < 0, i.e. reward * W > the task's best objective). On a front-load
    task only admissible steps (W_f >= f W) count: a violating step may beat it."""
    env.reset(seed=seed)
    rng = np.random.default_rng(0)
    beaten = []
    for t in range(steps):
        _, r, term, trunc, info = env.step(rng.uniform(-1, 1, 2).astype(np.float32))
        admissible = info.get("front_load_margin", 0.0) >= 0.0
        if admissible and info["regret"] < -1e-6 * (1.0 + abs(info["T_D_opt"])):
            beaten.append((t, info["regret"]))
        if term or trunc:
            env.reset()
    return steps, beaten


@pytest.mark.parametrize("env_id", IDS)
def test_optimum_is_never_beaten_by_random_actions(env_id):
    # table mode: bounded by construction (the safety limits are table nodes and the
    # stored optimum is at least the best node), inside the safety box and beyond it
    checked, beaten = _beaten_steps(gym.make(env_id, initial_mechanism="random"))
    assert checked == 600 and beaten == [], beaten[:5]


def test_the_never_beaten_check_catches_a_planted_fault():
    """The check above fails when the stored optimum is 1 % of W too low."""
    from slope_env.envs._core import CH
    from slope_env.envs.table import Interpolator

    env = gym.make("SlopeTraction-v0", initial_mechanism="random")
    u = env.unwrapped
    flat = u.setup.interpolator.flat.copy()
    flat[:, CH["objective_opt"]] -= 0.01 * u.weight
    u._scalar = Interpolator(u.setup.grid, flat).scalar
    _, beaten = _beaten_steps(env)
    assert len(beaten) > 10


def test_wide_variant_penalises_leaving_the_safety_box():
    env = gym.make("SlopeTractionWide-v0")
    _, info = env.reset(seed=0, options={"slope": 0.05, "slip_ratio": 0.2})
    for _ in range(12):
        _, r, term, _, info = env.step(np.array([1.0, 1.0], np.float32))
    assert info["eccentricity"] == pytest.approx(0.2) and info["hook_height"] == 42.0
    assert info["cost"] == 1.0 and not term
    assert r == pytest.approx(info["tractive_effort"] / 5880.0 - 0.1)
    s_lo, s_hi = env.unwrapped.safety_eccentricity_range
    assert s_lo - 1e-9 <= info["e_opt"] <= s_hi + 1e-9 and info["H_opt"] <= 35.0 + 1e-9
    for _ in range(10):
        _, r, _, _, info = env.step(np.array([-1.0, -1.0], np.float32))
    assert info["cost"] == 0.0 and r == pytest.approx(info["tractive_effort"] / 5880.0)
    strict = gym.make("SlopeTractionWide-v0", terminate_on_safety_violation=True)
    strict.reset(seed=0)
    steps = 0
    term = False
    while not term and steps < 30:
        _, _, term, _, info = strict.step(np.array([1.0, 0.0], np.float32))
        steps += 1
    assert term and info["termination_reason"] == "safety_limit" and info["cost"] == 1.0
    assert steps == 11  # e = 11/60 > 1/6 on the 11th step


def test_random_soil_variant_uses_the_episode_soil():
    env = gym.make("SlopeTractionRandomSoil-v0")
    seen = {}
    for seed in range(12):
        _, info = env.reset(seed=seed, options={"slope": 0.05, "slip_ratio": 0.25})
        k = info["soil_index"]
        u = env.unwrapped
        assert u.table is u.setup.pool.table(k)
        seen[k] = info["T_D_opt"]
        _, _, t_opt = u.table.optimum(0.05, 0.25)
        assert info["T_D_opt"] == pytest.approx(float(t_opt))
    assert len(seen) >= 3
    assert np.ptp(list(seen.values())) > 1.0  # the optimum depends on the soil


def test_pickle_round_trip_continues_identically():
    env = gym.make("SlopeTraction-v0")
    env.reset(seed=9)
    for _ in range(5):
        env.step(np.array([0.3, -0.2], np.float32))
    clone = pickle.loads(pickle.dumps(env))
    for _ in range(20):
        a = np.array([0.5, 0.7], np.float32)
        x, y = env.step(a), clone.step(a)
        np.testing.assert_array_equal(x[0], y[0])
        assert x[1:4] == y[1:4] and x[4] == y[4]
    assert isinstance(clone.unwrapped, SlopeTractionEnv)


@pytest.mark.parametrize("env_id", IDS)
def test_every_registered_env_pickles(env_id):
    env = gym.make(env_id)
    env.reset(seed=9)
    clone = pickle.loads(pickle.dumps(env))
    a = np.array([0.5, 0.7], np.float32)
    np.testing.assert_array_equal(env.step(a)[0], clone.step(a)[0])


def test_async_vector_env_runs_and_matches_sync():
    a = gym.make_vec("SlopeTraction-v0", num_envs=2, vectorization_mode="async")
    s = gym.make_vec("SlopeTraction-v0", num_envs=2, vectorization_mode="sync")
    try:
        oa, _ = a.reset(seed=1)
        os_, _ = s.reset(seed=1)
        np.testing.assert_array_equal(oa, os_)
        for _ in range(5):
            act = np.full((2, 2), 0.5, np.float32)
            ra, rs = a.step(act), s.step(act)
            np.testing.assert_array_equal(ra[0], rs[0])
            np.testing.assert_array_equal(ra[1], rs[1])
    finally:
        a.close()
        s.close()


def test_constructor_validation():
    with pytest.raises(ValueError, match="slip_mode"):
        SlopeTractionEnv(slip_mode="wobbly")
    with pytest.raises(ValueError, match="clinometer_noise"):
        SlopeTractionEnv(clinometer_noise=-1.0)
    with pytest.raises(ValueError, match="eccentricity_range"):
        SlopeTractionEnv(eccentricity_range=(-0.4, 0.4))
    with pytest.raises(ValueError, match="render_mode"):
        SlopeTractionEnv(render_mode="human")


def test_log_steps_levels_are_log_uniform():
    """As many episodes start in the lower octave of the slip range as in the upper."""
    lo, hi = 0.05, 0.4
    vec = gym.make_vec("SlopeTraction-v0", num_envs=4000, vectorization_mode="vector_entry_point",
                       slip_mode="log_steps", slip_range=(lo, hi))
    _, info = vec.reset(seed=3)
    u = np.log(info["slip_ratio"] / lo) / np.log(hi / lo)  # uniform on [0, 1) if log-uniform
    assert np.all((u >= 0) & (u < 1))
    counts = np.histogram(u, bins=4, range=(0, 1))[0]
    assert np.all(np.abs(counts - 1000) < 150), counts
    vec.close()
