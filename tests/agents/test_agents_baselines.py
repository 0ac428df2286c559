"""Baselines and the evaluator on SlopeTraction-v0, checked against the traction model itself."""

import gymnasium as gym
import numpy as np
import pytest

from agents.controllers.baselines import (
    PAPER_ECCENTRICITY,
    PAPER_HOOK_HEIGHT,
    OracleAgent,
    PaperRuleAgent,
    RandomAgent,
    make_baseline,
)
from agents.environments import make_env
from agents.evaluation.policy_map import policy_map
from agents.evaluation.report import ACCEPTANCE, Benchmark, run_benchmark
from agents.evaluation.rollouts import EnvPool
from agents.evaluation.suite import evaluate_on_suite, suite_seeds
from slope_env.model.optima import optimum_at_slip

ENV_ID = "SlopeTraction-v0"


@pytest.fixture(scope="module")
def env():
    env = make_env(ENV_ID)
    yield env
    env.close()


@pytest.fixture(scope="module")
def map_pool():
    pool = EnvPool(ENV_ID, 30, {"clinometer_noise": 0.0})
    yield pool
    pool.close()


def test_setpoint_action_lands_on_target_within_rate(env):
    agent = PaperRuleAgent(env)
    obs = np.array([[0.1, 0.2, 0.0, 0.0], [0.1, 0.2, 0.16, 34.0], [0.1, 0.2, 1 / 6, 35.0]])
    actions, _ = agent.predict(obs)
    np.testing.assert_allclose(actions[0], [1.0, 1.0])  # far: full rate
    np.testing.assert_allclose(actions[1], [(1 / 6 - 0.16) * 60, 1.0 / 3.5], rtol=1e-5)
    np.testing.assert_allclose(actions[2], [0.0, 0.0], atol=1e-6)  # there: hold
    single, _ = agent.predict(obs[0])
    assert single.shape == (2,) and single.dtype == np.float32


def test_random_agent_is_seeded_and_in_bounds(env):
    a, b = RandomAgent(env, seed=3), RandomAgent(env, seed=3)
    obs = np.zeros((5, 4))
    x, y = a.predict(obs)[0], b.predict(obs)[0]
    np.testing.assert_array_equal(x, y)
    assert x.shape == (5, 2) and np.all(np.abs(x) <= 1.0)
    with pytest.raises(ValueError, match="unknown baseline"):
        make_baseline("genius", env)


def test_baselines_need_a_slope_env():
    with pytest.raises(TypeError, match="SlopeTraction"):
        OracleAgent(gym.make("Pendulum-v1"))


def test_oracle_settles_at_the_optimum(env, map_pool):
    """Settled e = e_opt, H = H_opt, T_D = T_D_opt over the acceptance grid of the policy
    map: the oracle passes the acceptance it sets for PPO."""
    oracle = OracleAgent(env)
    pm = policy_map(oracle, map_pool, settle_steps=40)
    assert ACCEPTANCE.judge(pm)["passes"]
    np.testing.assert_allclose(pm.eccentricity, pm.e_opt, atol=1e-6)
    np.testing.assert_allclose(pm.hook_height, pm.H_opt, atol=1e-3)
    np.testing.assert_allclose(pm.tractive_effort, pm.T_D_opt, atol=1e-3)
    assert pm.hook_height_spread.max() < 1e-4  # settled (cm): no chattering


def test_oracle_reads_the_terrain_slope_off_the_clinometer(env):
    """Measured slope = terrain slope + the body pitch at the current (e, H)."""
    oracle = OracleAgent(env)
    table = env.unwrapped.table
    beta = np.array([0.0, 0.03, 0.1, 0.15])
    slip, e, h = np.array([0.05, 0.2, 0.3, 0.4]), np.array([0.0, 0.1, 1 / 6, -0.1]), \
        np.array([0.0, 35.0, 12.0, 20.0])
    measured = beta + table.lookup(beta, slip, e, h)["inclination"]
    obs = np.stack([measured, slip, e, h], axis=1)
    np.testing.assert_allclose(oracle.terrain_slope(obs), beta, atol=1e-7)


def test_oracle_scores_just_below_the_bound_and_beats_every_setpoint_baseline():
    """Scores have the hindsight bound as 1: the greedy per-step oracle sits just below it
    on the default task (measured on the 100-episode suite: 0.9977)."""
    out = run_benchmark(Benchmark(ENV_ID, n_episodes=8, n_blocks=2, n_slopes=3, n_slips=3,
                                  settle_steps=20), models={})
    agents = out["report"]["agents"]
    assert 0.99 < agents["greedy_oracle"]["normalized_score"] <= 1.0
    assert agents["untuned"]["normalized_score"] == pytest.approx(0.0)
    for name in ("paper_rule", "untuned", "random"):
        assert agents["greedy_oracle"]["total_return"] >= agents[name]["total_return"]
    # the oracle's only regret is the ramp from e = 0, H = 0 at the start of each episode
    assert agents["greedy_oracle"]["mean_regret_N"] < 0.1 * agents["untuned"]["mean_regret_N"]


def test_paper_rule_numbers_agree_with_the_model(env):
    """Evaluator's return and regret for the paper rule == T_D from model.solve along the
    episode's true slope and slip, with e, H ramping at the documented rates from (0, 0)."""
    from slope_env.model import TractionModel

    model = TractionModel()
    base = env.unwrapped
    pool = EnvPool(ENV_ID, 2)
    seeds = suite_seeds(2)
    result = evaluate_on_suite(PaperRuleAgent(env), "paper_rule", pool, seeds,
                               keep_episodes=True)
    weight = base.weight
    for k, ep in enumerate(result.episodes):
        steps = np.arange(1, ep.length + 1)
        e = np.minimum(steps * base.eccentricity_rate, PAPER_ECCENTRICITY)
        h = np.minimum(steps * base.hook_height_rate, PAPER_HOOK_HEIGHT)
        state = model.solve(ep.info["slope"], e, h, ep.info["slip_ratio"])
        direct_return = np.sum(state.tractive_effort) / weight
        assert result.returns[k] == pytest.approx(direct_return, abs=0.005 * ep.length)
        np.testing.assert_allclose(ep.info["tractive_effort"], state.tractive_effort,
                                   atol=0.005 * weight)
        opt = optimum_at_slip(model, ep.info["slope"][::40], ep.info["slip_ratio"][::40])
        np.testing.assert_allclose(ep.info["T_D_opt"][::40], opt.tractive_effort,
                                   atol=0.005 * weight)
        # regret reported = T_D_opt − T_D, averaged over the episode
        assert result.mean_regret[k] == pytest.approx(
            np.mean(ep.info["T_D_opt"] - ep.info["tractive_effort"]), rel=1e-9)
    pool.close()


def test_paper_rule_policy_map_agrees_with_the_model(env, map_pool):
    from slope_env.model import TractionModel

    pm = policy_map(PaperRuleAgent(env), map_pool, n_slopes=4, n_slips=4, settle_steps=15)
    np.testing.assert_allclose(pm.eccentricity, PAPER_ECCENTRICITY, atol=1e-6)
    np.testing.assert_allclose(pm.hook_height, PAPER_HOOK_HEIGHT, atol=1e-4)
    b, i = np.meshgrid(pm.slopes, pm.slips, indexing="ij")
    direct = TractionModel().solve(b, PAPER_ECCENTRICITY, PAPER_HOOK_HEIGHT, i).tractive_effort
    np.testing.assert_allclose(pm.tractive_effort, direct, atol=0.005 * pm.weight)


# ---- the constrained task (SlopeTractionStable-v0) ----------------------------------------
STABLE = "SlopeTractionStable-v0"


@pytest.fixture(scope="module")
def stable_env():
    env = make_env(STABLE)
    yield env
    env.close()


def _obs_on_terrain(env, beta, slip, e, h):
    table = env.unwrapped.table
    measured = beta + table.lookup(beta, slip, e, h)["inclination"]
    return np.stack([measured, slip, e, h], axis=1)


def test_every_baseline_is_known_by_name(stable_env):
    from agents.controllers.baselines import BASELINES

    assert {"greedy_oracle", "reachable_greedy", "paper_rule", "untuned",
            "front_load_tracker", "random"} <= set(BASELINES)
    for name in BASELINES:
        actions, _ = make_baseline(name, stable_env).predict(np.zeros((3, 4)))
        assert actions.shape == (3, 2) and np.all(np.abs(actions) <= 1)


def test_stable_oracle_targets_the_constrained_optimum_with_its_front_load_margin(stable_env):
    from agents.controllers.baselines import ORACLE_FRONT_LOAD_MARGIN

    u = stable_env.unwrapped
    beta = np.array([0.0, 0.05, 0.12, 0.17])
    slip = np.array([0.07, 0.2, 0.33, 0.4])
    obs = _obs_on_terrain(stable_env, beta, slip, np.full(4, 0.2), np.zeros(4))
    exact = OracleAgent(stable_env, front_load_margin=0.0).targets(obs)
    e_opt, h_opt, _ = u.task_optimum(beta, slip)
    np.testing.assert_allclose(exact[0], e_opt, atol=1e-6)
    np.testing.assert_allclose(exact[1], h_opt, atol=1e-9)
    e, h = OracleAgent(stable_env).targets(obs)
    w_f = u.table.lookup(beta, slip, e, h)["front_load"]
    np.testing.assert_allclose(w_f / u.weight, 0.2 + ORACLE_FRONT_LOAD_MARGIN, atol=2e-5)
    assert np.all(e < e_opt)  # the margin moves e back (W_f falls with e)
    with pytest.raises(ValueError, match="front_load_margin"):
        OracleAgent(stable_env, front_load_margin=-0.1)


def test_front_load_tracker_is_statics_on_the_measured_slope(stable_env):
    from agents.controllers.baselines import TRACKER_FRONT_LOAD_MARGIN, FrontLoadTrackerAgent

    agent = FrontLoadTrackerAgent(stable_env)
    m = np.array([0.0, 0.1, 0.2])
    obs = np.stack([m, [0.1, 0.2, 0.3], np.zeros(3), np.full(3, 20.0)], axis=1)
    e, h = agent.targets(obs)
    share = 0.2 + TRACKER_FRONT_LOAD_MARGIN
    # statics: W_f / W = (1/2 - e) cos m - (h_g / D) sin m, h_g = 20 cm, D = 50 cm
    np.testing.assert_allclose((0.5 - e) * np.cos(m) - 0.4 * np.sin(m), share, atol=1e-12)
    np.testing.assert_array_equal(h, 0.0)
    # it ignores the slip (no soil model): the same target at any slip
    obs2 = obs.copy()
    obs2[:, 1] = 0.05
    np.testing.assert_array_equal(agent.targets(obs2)[0], e)
    # on a task without the constraint the target is clipped to the safety box
    for env_id in (ENV_ID, "SlopeTractionWide-v0"):
        small = FrontLoadTrackerAgent(make_env(env_id))
        assert small.targets(obs)[0].max() <= 1 / 6 + 1e-12


def test_training_env_for_ppo_lagrangian_on_stable():
    """What train.py's PPO-Lagrangian needs from agents.environments: the cost in the per-copy info,
    the Lagrangian wrapper before VecNormalize, and the limit scaled to the 20-step
    training episodes."""
    from agents.environments import make_training_env, training_env_kwargs
    from agents.training.lagrangian import LagrangianRewardWrapper, find_lagrangian_wrapper

    kwargs = training_env_kwargs(STABLE)
    assert kwargs["max_episode_steps"] == 20
    venv = make_training_env(STABLE, 4, 0, kwargs, normalize=True, info_keys=["cost"],
                             wrap=lambda v: LagrangianRewardWrapper(v, 0.5))
    wrapper = find_lagrangian_wrapper(venv)
    venv.reset()
    costs = []
    for _ in range(40):
        venv.step_async(np.tile([1.0, -1.0], (4, 1)).astype(np.float32))
        _, _, _, infos = venv.step_wait()
        costs += [info["cost"] for info in infos]
    assert sum(costs) > 0 and wrapper.pop_episode_costs()  # e = 0.3 violates: cost counted
    assert make_env(STABLE).unwrapped.cost_limit_for(kwargs["max_episode_steps"]) == 0.2
    venv.close()


def test_random_soil_oracle_steers_each_episode_on_its_own_soil():
    pool = EnvPool("SlopeTractionRandomSoil-v0", 2)
    try:
        oracle = make_baseline("greedy_oracle", pool.envs[0])
        # two held-out-range episodes on different soils, soil 0 in neither
        seeds = [s for s in range(500_000, 500_100)
                 if pool.envs[0].reset(seed=s)[1]["soil_index"] != 0][:40]
        soils = {}
        for s in seeds:
            soils.setdefault(pool.envs[0].reset(seed=s)[1]["soil_index"], s)
        (soil_a, seed_a), (soil_b, seed_b) = list(soils.items())[:2]
        pool.envs[0].reset(seed=seed_a)
        pool.envs[1].reset(seed=seed_b)
        soil_0 = pool.envs[0].unwrapped.setup.pool.table(0)
        # per row, a reading (slope, slip) where the episode's soil and soil 0 disagree on H
        grid = np.array([[m, i, 1 / 6, 35.0] for m in np.linspace(0, 0.17, 35)
                         for i in np.linspace(0.05, 0.4, 36)])
        obs = []
        for env in pool.envs:
            table = env.unwrapped.table
            assert table is env.unwrapped.setup.pool.table(env.unwrapped.soil_index)
            own = table.optimum(oracle.terrain_slope(grid, table), grid[:, 1])[1]
            other = soil_0.optimum(oracle.terrain_slope(grid, soil_0), grid[:, 1])[1]
            obs.append(grid[np.argmax(np.abs(own - other))])
        obs = np.array(obs)
        oracle.bind_envs(pool.envs)
        e, h = oracle.targets(obs)
        for k, env in enumerate(pool.envs):
            table = env.unwrapped.table
            e_opt, h_opt, _ = table.optimum(oracle.terrain_slope(obs[k:k + 1], table),
                                            obs[k:k + 1, 1])
            np.testing.assert_allclose([e[k], h[k]], [e_opt[0], h_opt[0]], rtol=1e-12)
            h_soil_0 = soil_0.optimum(oracle.terrain_slope(obs[k:k + 1], soil_0),
                                      obs[k:k + 1, 1])[1][0]
            assert abs(h[k] - h_soil_0) > 5.0  # soil 0's table would steer elsewhere
        # a rollout binds the rows' envs before each predict
        pool.run(oracle, [seed_a, seed_b], max_steps=2)
        assert [type(r).__name__ for r in oracle.row_envs] == ["SlopeTractionEnv"] * 2
        assert {r.soil_index for r in oracle.row_envs} == {soil_a, soil_b}
    finally:
        pool.close()


def test_reachable_greedy_takes_the_best_reachable_step_and_the_env_pays_what_it_scores():
    """On the slow-ballast task: the agent's pick is within one step of the mechanism and
    scores at least the greedy oracle's next (e, H) on the same table at the same readings;
    and at the true slope and slip its score is the reward the env pays (its reward rule is
    the env's)."""
    from agents.controllers.baselines import ReachableGreedyAgent

    env = gym.make("SlopeTractionAnticipation-v0")
    base = env.unwrapped
    agent = ReachableGreedyAgent(env, front_load_margin=0.0)
    oracle = OracleAgent(env, front_load_margin=0.0)
    rates = np.array([base.eccentricity_rate, base.hook_height_rate])
    lo = np.array([base.eccentricity_range[0], base.hook_height_range[0]])
    hi = np.array([base.eccentricity_range[1], base.hook_height_range[1]])
    obs, _ = env.reset(seed=123)
    wins = 0
    for _ in range(120):
        row = np.asarray(obs, dtype=np.float64)[None, :]
        beta, slip = agent.terrain_slope(row), row[:, 1]
        picks = [np.clip(row[0, 2:4] + a.predict(obs)[0] * rates, lo, hi)
                 for a in (agent, oracle)]
        scored = [float(agent.rewards(base, row, beta, slip, np.array([[p[0]]]),
                                      np.array([[p[1]]]))[0, 0]) for p in picks]
        assert np.all(np.abs(picks[0] - row[0, 2:4]) <= rates * (1 + 1e-6))
        assert scored[0] >= scored[1] - 1e-7
        wins += scored[0] > scored[1] + 1e-6
        true = float(agent.rewards(base, row, np.array([base.slope]),
                                   np.array([base.slip_ratio]), np.array([[picks[0][0]]]),
                                   np.array([[picks[0][1]]]))[0, 0])
        obs, reward, terminated, truncated, _ = env.step(agent.predict(obs)[0])
        assert abs(reward - true) < 1e-6
        if terminated or truncated:
            break
    assert wins > 0  # the ballast is slow: the oracle's next step is not the best one
    env.close()
