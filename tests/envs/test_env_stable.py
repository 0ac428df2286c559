"""SlopeTractionStable-v0: the front-axle-load constraint W_f >= f W (issue 10).

Checks the keyword, the cost rule and its tolerance (table error, float32 path), the
info keys, the tabulated constrained optimum against ``slope_env.model.constrained``,
cost_limit, the reward, and the Safety-Gymnasium 6-tuple wrapper.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

import slope_env  # noqa: F401
from slope_env.envs import ENV_IDS
from slope_env.envs._core import CONSTRAINED_INFO_KEYS, INFO_KEYS
from slope_env.envs.wrappers import SafetyGymnasiumStep, SafetyGymnasiumVectorStep
from slope_env.model.constrained import (
    DEFAULT_COST_TOLERANCE,
    DEFAULT_FRONT_LOAD_FRACTION,
    constrained_optimum,
    constrained_optimum_grid,
    front_load_cost,
)

ID = "SlopeTractionStable-v0"
W = 5880.0


@pytest.fixture(scope="module")
def env():
    e = gym.make(ID)
    yield e
    e.close()


def _random_steps(env, n, seed=3, initial="random"):
    env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    infos = []
    for _ in range(n):
        _, r, term, trunc, info = env.step(rng.uniform(-1, 1, 2).astype(np.float32))
        infos.append((r, info))
        if term or trunc:
            env.reset()
    return infos


def test_registration_uses_the_model_default_and_a_cost_limit(env):
    kw = ENV_IDS[ID]
    assert kw["front_load_fraction"] == DEFAULT_FRONT_LOAD_FRACTION
    assert kw["eccentricity_range"] == (-0.30, 0.30) and kw["hook_height_range"] == (0.0, 60.0)
    u = env.unwrapped
    assert u.front_load_fraction == 0.2 and u.front_load_tolerance == DEFAULT_COST_TOLERANCE
    assert u.cost_limit == 2.0 and u.cost_limit_for(20) == pytest.approx(0.2)
    assert gym.make("SlopeTraction-v0").unwrapped.cost_limit_for(20) is None
    assert env.spec.reward_threshold > 0


@pytest.mark.parametrize("kwargs, match", [
    ({"front_load_fraction": 0.0}, "front_load_fraction"),
    ({"front_load_fraction": 1.0}, "front_load_fraction"),
    ({"front_load_fraction": -0.2}, "front_load_fraction"),
    ({"front_load_fraction": float("nan")}, "front_load_fraction"),
    ({"front_load_fraction": "0.2"}, "front_load_fraction"),
    ({"front_load_fraction": True}, "front_load_fraction"),
    ({"cost_limit": -1.0}, "cost_limit"),
    ({"cost_limit": float("inf")}, "cost_limit"),
    ({"terminate_on_safety_violation": True}, "terminate_on_safety_violation"),
])
def test_bad_keywords_raise_naming_them(kwargs, match):
    with pytest.raises(ValueError, match=match):
        gym.make(ID, **kwargs)


def test_front_load_fraction_with_random_soil_is_refused():
    with pytest.raises(ValueError, match="random_soil"):
        gym.make("SlopeTractionRandomSoil-v0", front_load_fraction=0.2)


def test_an_unreachable_front_load_raises_naming_f():
    # (a pushed vehicle, T_D < 0 on a high hook, still reaches W_f = 0.9 W; 0.99 W not)
    with pytest.raises(ValueError, match=r"front_load_fraction=0\.99.*no \(e, H\)"):
        gym.make(ID, front_load_fraction=0.99)


def test_every_info_key_on_every_step_and_cost_is_front_load_cost(env):
    _, info0 = env.reset(seed=0)
    keys = set(INFO_KEYS) | set(CONSTRAINED_INFO_KEYS) | {"termination_reason"}
    assert set(info0) == keys
    steps = _random_steps(env, 600)
    costs = []
    for r, info in steps:
        assert set(info) == keys
        assert info["cost"] == float(front_load_cost(info["front_load"], W))
        assert info["front_load_margin"] == pytest.approx(info["front_load"] / W - 0.2,
                                                          abs=1e-12)
        assert info["regret"] == pytest.approx(info["T_D_opt"] - info["tractive_effort"])
        assert r == pytest.approx(info["tractive_effort"] / W)  # no penalty by default
        assert info["T_D_opt_unconstrained"] >= info["T_D_opt"] - 1e-9
        costs.append(info["cost"])
    # random actions from the safety box reach both sides of the constraint
    assert 0 < sum(costs) < len(costs)


def test_cost_ignores_the_safety_box(env):
    """Outside |e| <= 1/6, H <= 35 cm but with W_f above f W: no cost, no snap."""
    env.reset(seed=0, options={"slope": 0.1, "slip_ratio": 0.2, "eccentricity": 0.0,
                               "hook_height": 55.0})
    _, _, _, _, info = env.step(np.array([0.0, 0.0], np.float32))
    assert info["hook_height"] == 55.0 and info["front_load_margin"] > 0
    assert info["cost"] == 0.0


def test_safety_penalty_is_charged_on_the_cost():
    env = gym.make(ID, safety_penalty=0.05)
    for r, info in _random_steps(env, 300):
        assert r == pytest.approx(info["tractive_effort"] / W - 0.05 * info["cost"])


def test_info_optimum_is_the_constrained_optimum_at_the_table_nodes(env):
    u = env.unwrapped
    t = u.table
    slopes, slips = t.slopes[::5], t.slip_ratios[::7]
    ref = constrained_optimum_grid(u.model, slopes, slips, 0.2,
                                   eccentricity_bounds=(-0.3, 0.3), hook_height_bounds=(0, 60))
    e, h, td = u.task_optimum(slopes[:, None], slips[None, :])
    np.testing.assert_allclose(td, ref.tractive_effort, atol=1e-6 * W)
    np.testing.assert_allclose(e, ref.eccentricity, atol=1e-6)
    np.testing.assert_allclose(h, ref.hook_height, atol=1e-4)
    # the info of a step at a node reports it, with the unconstrained optimum beside it
    _, info = env.reset(seed=0, options={"slope": float(slopes[1]), "slip_ratio":
                                         float(slips[1])})
    assert info["T_D_opt"] == pytest.approx(ref.tractive_effort[1, 1], abs=1e-3)
    assert info["T_D_opt_unconstrained"] == pytest.approx(
        ref.unconstrained_tractive_effort[1, 1], abs=0.5)
    assert info["H_opt"] == pytest.approx(0.0)


def test_info_optimum_between_nodes_is_within_0p1_percent_of_w_of_the_model(env):
    u = env.unwrapped
    rng = np.random.default_rng(1)
    b, i = rng.uniform(0, np.pi / 18, 12), rng.uniform(0.05, 0.40, 12)
    exact = constrained_optimum(u.model, b, i, 0.2)
    _, _, td = u.task_optimum(b, i)
    assert np.max(np.abs(td - exact.tractive_effort)) < 0.001 * W


def test_the_cost_tolerance_is_above_the_tables_front_load_error(env):
    """docs/constrained.md: the tolerance must exceed |W_f(table) - W_f(exact)|."""
    u = env.unwrapped
    err = u.table.max_error(u.model, n_points=400, seed=2)
    assert err["front_load"] < 0.6 * DEFAULT_COST_TOLERANCE * W, err["front_load"]


def _boundary_costs(threshold=None, vector=False):
    """Cost and W_f / W - f of a set-point agent aiming exactly at W_f = f W (the oracle
    without margin, no clinometer noise) through the float32 observation, settled at six
    constant (slope, slip); ``threshold`` overrides the cost rule's W_f threshold [N]."""
    from agents.controllers.baselines import OracleAgent

    kw = {"clinometer_noise": 0.0}
    env = (gym.make_vec(ID, num_envs=2, vectorization_mode="vector_entry_point", **kw)
           if vector else gym.make(ID, **kw))
    if threshold is not None:
        env.unwrapped.setup.front_load_threshold = threshold
    oracle = OracleAgent(gym.make(ID, **kw), front_load_margin=0.0)
    costs, margins = [], []
    for k, (b, s) in enumerate(zip(np.linspace(0.0, 0.17, 6), np.linspace(0.06, 0.39, 6),
                                   strict=True)):
        obs, _ = env.reset(seed=k, options={"slope": b, "slip_ratio": s})
        for t in range(40):
            obs, _, _, _, info = env.step(oracle.predict(obs)[0])
            if t >= 25:
                costs.append(info["cost"])
                margins.append(info["front_load_margin"])
    env.close()
    return np.array(costs, dtype=float), np.array(margins, dtype=float)


@pytest.mark.parametrize("vector", [False, True])
def test_sitting_on_the_constraint_through_float32_costs_nothing(vector):
    costs, margins = _boundary_costs(vector=vector)
    assert np.abs(margins).max() < 0.25 * DEFAULT_COST_TOLERANCE  # it is on the boundary
    assert costs.sum() == 0.0


def test_without_the_tolerance_sitting_on_the_constraint_costs():
    """Planted fault: the cost rule without its tolerance (threshold f W) charges the
    agent that sits on the optimum about half of the time."""
    costs, _ = _boundary_costs(threshold=0.2 * W)
    assert costs.mean() > 0.1


def test_single_env_arguments_table_lists_the_new_keywords():
    from slope_env.envs import SlopeTractionEnv

    doc = SlopeTractionEnv.__doc__
    for word in ("`front_load_fraction`", "`cost_limit`", "SlopeTractionStable-v0",
                 "front_load_margin", "T_D_opt_unconstrained"):
        assert word in doc


# ---- the Safety-Gymnasium step --------------------------------------------------------
def test_safety_gymnasium_step_gives_the_six_tuple():
    env = SafetyGymnasiumStep(gym.make(ID))
    assert env.cost_limit == 2.0
    obs, info = env.reset(seed=4, options={"slope": 0.0, "slip_ratio": 0.3})
    ref = gym.make(ID)
    ref.reset(seed=4, options={"slope": 0.0, "slip_ratio": 0.3})
    total = 0.0
    for _ in range(30):  # full speed to e = 0.3: crosses W_f = f W
        a = np.array([1.0, -1.0], np.float32)
        out = env.step(a)
        assert len(out) == 6
        obs, reward, cost, terminated, truncated, info = out
        r_obs, r_reward, r_term, r_trunc, r_info = ref.step(a)
        np.testing.assert_array_equal(obs, r_obs)
        assert reward == r_reward and terminated == r_term and truncated == r_trunc
        assert isinstance(cost, float) and cost == info["cost"] == r_info["cost"]
        total += cost
    assert total > 0


def test_safety_gymnasium_step_needs_a_cost():
    env = SafetyGymnasiumStep(gym.make("Pendulum-v1"))
    env.reset(seed=0)
    assert env.cost_limit is None
    with pytest.raises(KeyError, match="cost"):
        env.step(np.zeros(1, np.float32))


def test_safety_gymnasium_step_refuses_a_vector_env():
    venv = gym.make_vec(ID, num_envs=2, vectorization_mode="vector_entry_point")
    with pytest.raises(TypeError, match="SafetyGymnasiumVectorStep"):
        SafetyGymnasiumStep(venv)
    with pytest.raises(TypeError, match="SafetyGymnasiumStep"):
        SafetyGymnasiumVectorStep(gym.make(ID))


# ---- its vector form ------------------------------------------------------------------
VEC_STEPS, EPISODE = 60, 25  # episodes of 25 steps: every copy ends twice


def _vector_actions(num_envs: int) -> np.ndarray:
    """Actions that drive some copies across W_f = f W and keep others clear of it."""
    rng = np.random.default_rng(7)
    actions = rng.uniform(-1, 1, (VEC_STEPS, num_envs, 2)).astype(np.float32)
    actions[:, 0::2] = (1.0, -1.0)  # full speed to e = 0.3, H = 0: crosses W_f = f W
    return actions


def _single_costs(mode: AutoresetMode, num_envs: int, actions: np.ndarray) -> np.ndarray:
    """Costs that single SafetyGymnasiumStep envs give the vector env's steps, per mode."""
    costs = np.zeros((VEC_STEPS, num_envs))
    for k in range(num_envs):
        env = SafetyGymnasiumStep(gym.make(ID, max_episode_steps=EPISODE))
        env.reset(seed=10 + k)
        ended = False
        for t in range(VEC_STEPS):
            if ended and mode == AutoresetMode.NEXT_STEP:
                env.reset()  # the vector env's reset step: action ignored, no cost
                ended = False
                continue
            _, _, costs[t, k], terminated, truncated, _ = env.step(actions[t, k])
            ended = terminated or truncated
            if ended and mode != AutoresetMode.NEXT_STEP:
                env.reset()  # SAME_STEP resets in the step; DISABLED by the caller's mask
                ended = False
    return costs


@pytest.mark.parametrize("mode", list(AutoresetMode))
def test_safety_gymnasium_vector_step_gives_the_six_tuple_of_each_copy(mode):
    n = 4
    venv = gym.make_vec(ID, num_envs=n, vectorization_mode="vector_entry_point",
                        max_episode_steps=EPISODE, autoreset_mode=mode)
    ref = gym.make_vec(ID, num_envs=n, vectorization_mode="vector_entry_point",
                       max_episode_steps=EPISODE, autoreset_mode=mode)
    env = SafetyGymnasiumVectorStep(venv)
    assert env.cost_limit == 2.0 and env.num_envs == n
    assert env.single_observation_space == ref.single_observation_space
    assert env.action_space == ref.action_space
    obs, info = env.reset(seed=10)
    r_obs, r_info = ref.reset(seed=10)
    np.testing.assert_array_equal(obs, r_obs)
    assert set(info) == set(r_info)
    actions = _vector_actions(n)
    costs = np.zeros((VEC_STEPS, n))
    for t in range(VEC_STEPS):
        out = env.step(actions[t])
        assert len(out) == 6
        obs, reward, cost, terminated, truncated, info = out
        r_obs, r_reward, r_term, r_trunc, r_info = ref.step(actions[t])
        np.testing.assert_array_equal(obs, r_obs)
        np.testing.assert_array_equal(reward, r_reward)
        np.testing.assert_array_equal(terminated, r_term)
        np.testing.assert_array_equal(truncated, r_trunc)
        np.testing.assert_array_equal(info["cost"], r_info["cost"])  # infos unchanged
        assert isinstance(cost, np.ndarray) and cost.dtype == np.float64
        assert cost.shape == (n,) and set(np.unique(cost)) <= {0.0, 1.0}
        costs[t] = cost
        if mode == AutoresetMode.DISABLED and (terminated | truncated).any():
            mask = terminated | truncated
            env.reset(options={"reset_mask": mask})
            ref.reset(options={"reset_mask": mask})
    expected = _single_costs(mode, n, actions)
    assert expected.sum() >= 5 and (expected == 0).sum() >= 5  # the test sees both
    np.testing.assert_array_equal(costs, expected)


def test_safety_gymnasium_vector_step_counts_the_step_that_ends_an_episode():
    """SAME_STEP: the ended copy's info is the new episode's; its cost is the last step's."""
    venv = gym.make_vec(ID, num_envs=2, vectorization_mode="vector_entry_point",
                        max_episode_steps=1, autoreset_mode=AutoresetMode.SAME_STEP)
    env = SafetyGymnasiumVectorStep(venv)
    env.reset(seed=4, options={"slope": 0.0, "slip_ratio": 0.3})
    _, _, cost, _, truncated, info = env.step(np.array([[1.0, -1.0], [0.0, 0.0]], np.float32))
    assert truncated.all()
    np.testing.assert_array_equal(cost, info["final_info"]["cost"])


class _TwoStepCost(gym.Env):
    """Episodes of two steps costing 1 and 2; the reset's info reports a cost of 0.5."""

    observation_space = gym.spaces.Box(-1, 1, (1,), np.float32)
    action_space = gym.spaces.Box(-1, 1, (1,), np.float32)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.t = 0
        return np.zeros(1, np.float32), {"cost": 0.5}

    def step(self, action):
        self.t += 1
        return np.zeros(1, np.float32), 0.0, self.t == 2, False, {"cost": float(self.t)}


@pytest.mark.parametrize("mode, expected", [
    (AutoresetMode.NEXT_STEP, [1, 2, 0, 1, 2, 0]),  # the reset step took no step: no cost
    (AutoresetMode.SAME_STEP, [1, 2, 1, 2, 1, 2]),  # the ended step's cost, not the reset's
    (AutoresetMode.DISABLED, [1, 2, 1, 2, 1, 2]),   # (reset by the caller)
])
def test_safety_gymnasium_vector_step_on_gymnasiums_sync_vector_env(mode, expected):
    env = SafetyGymnasiumVectorStep(gym.vector.SyncVectorEnv([_TwoStepCost] * 2,
                                                             autoreset_mode=mode))
    env.reset(seed=0)
    costs = []
    for _ in expected:
        _, _, cost, terminated, _, _ = env.step(np.zeros((2, 1), np.float32))
        np.testing.assert_array_equal(cost, [cost[0]] * 2)
        costs.append(cost[0])
        if mode == AutoresetMode.DISABLED and terminated.any():
            env.reset(options={"reset_mask": terminated})
    assert costs == expected


def test_safety_gymnasium_vector_step_needs_a_cost():
    env = SafetyGymnasiumVectorStep(gym.make_vec("Pendulum-v1", num_envs=2,
                                                 vectorization_mode="sync"))
    env.reset(seed=0)
    assert env.cost_limit is None
    with pytest.raises(KeyError, match="cost"):
        env.step(np.zeros((2, 1), np.float32))


def test_sb3_adapter_passes_the_constrained_keys():
    from slope_env.envs.sb3 import make_sb3_vec_env

    venv = make_sb3_vec_env(ID, num_envs=2, seed=0)
    venv.reset()
    _, _, _, infos = venv.step(np.zeros((2, 2), np.float32))
    assert set(CONSTRAINED_INFO_KEYS) | {"cost"} <= set(infos[0])
    with pytest.raises(ValueError, match="front_load_margin"):
        make_sb3_vec_env("SlopeTraction-v0", num_envs=2, info_keys=["front_load_margin"])
    venv.close()
