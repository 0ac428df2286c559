"""A recurrent policy is scored with its LSTM state and episode starts carried per row:
the lock-step pool's rollout equals a hand-written stateful rollout of each episode, and
the same rollout with the state dropped differs."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from agents.environments import make_env
from agents.evaluation.rollouts import EnvPool
from agents.runs.loading import TrainedAgent

ENV_ID = "SlopeTraction-v0"
SEEDS = [1_000_000, 1_000_001, 1_000_002]
STEPS = 25


@pytest.fixture(scope="module")
def recurrent_agent():
    sb3_contrib = pytest.importorskip("sb3_contrib")
    env = make_env(ENV_ID, {})
    model = sb3_contrib.RecurrentPPO(
        "MlpLstmPolicy", env, seed=3, device="cpu",
        policy_kwargs=dict(net_arch=[16], lstm_hidden_size=8, n_lstm_layers=2))
    env.close()
    # an untrained LSTM with a fixed seed: the point is the equality of two rollouts; the
    # action head scaled up so that actions (and what the state does to them) are not ~0
    with torch.no_grad():
        model.policy.action_net.weight.mul_(30.0)
    return TrainedAgent(model, name="recurrent_ppo", algo="recurrent_ppo")


def _by_hand(agent, seed: int, carry_state: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """One episode, one env, the state and episode start handed back as SB3 documents."""
    env = make_env(ENV_ID, {})
    obs, _ = env.reset(seed=seed)
    state, start, rewards, actions = None, np.ones(1, dtype=bool), [], []
    for _ in range(STEPS):
        action, new_state = agent.predict(obs[None], state=state, episode_start=start,
                                          deterministic=True)
        if carry_state:
            state, start = new_state, np.zeros(1, dtype=bool)
        obs, reward, terminated, truncated, _ = env.step(action[0])
        rewards.append(reward)
        actions.append(action[0])
        if terminated or truncated:
            break
    env.close()
    return np.asarray(rewards, dtype=np.float64), np.asarray(actions, dtype=np.float64)


@pytest.mark.parametrize("pool_size", [3, 2])  # 2: two chunks, each row's state its own
def test_pool_scores_a_recurrent_policy_like_a_stateful_rollout(recurrent_agent, pool_size):
    pool = EnvPool(ENV_ID, pool_size)
    episodes = pool.run(recurrent_agent, SEEDS, max_steps=STEPS)
    pool.close()
    for seed, ep in zip(SEEDS, episodes, strict=True):
        rewards, actions = _by_hand(recurrent_agent, seed)
        np.testing.assert_allclose(ep.actions, actions, rtol=0, atol=1e-6)
        np.testing.assert_allclose(ep.rewards, rewards, rtol=0, atol=1e-9)
        # the planted fault: the state dropped at every step is another policy
        _, stateless = _by_hand(recurrent_agent, seed, carry_state=False)
        assert np.abs(ep.actions - stateless).max() > 1e-2


class StepCounter:
    """A stateful controller whose state counts the steps of each row's episode (the
    layout of SB3's recurrent state: a tuple of ``(layers, rows, ...)`` arrays)."""

    def __init__(self, extra_rows: int = 0):
        self.extra_rows = extra_rows
        self.seen: list[np.ndarray] = []

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        n = len(observation)
        count = np.zeros((1, n, 1)) if state is None else np.array(state[0], copy=True)
        count[:, np.asarray(episode_start, dtype=bool)] = 0.0
        self.seen.append(count[0, :, 0].copy())
        new = np.ones((1, n + self.extra_rows, 1)) + (count if not self.extra_rows else 0)
        return np.zeros((n, 2), dtype=np.float32), (new,)


@pytest.mark.parametrize("pool_size", [3, 2])  # 2: two chunks, the second starts afresh
def test_pool_hands_each_row_its_own_state_from_its_episode_start(pool_size):
    agent = StepCounter()
    pool = EnvPool(ENV_ID, pool_size)
    pool.run(agent, SEEDS, max_steps=4)
    pool.close()
    chunks = -(-len(SEEDS) // pool_size)
    assert [float(s[0]) for s in agent.seen] == [0.0, 1.0, 2.0, 3.0] * chunks
    assert all((s == s[0]).all() for s in agent.seen)  # every row its own count


def test_pool_refuses_a_state_that_does_not_fit_its_rows():
    pool = EnvPool(ENV_ID, 2)
    with pytest.raises(ValueError, match="rows"):
        pool.run(StepCounter(extra_rows=1), SEEDS[:2], max_steps=2)
    pool.close()


class Labelled:
    """A controller under an algorithm's label (what TrainedAgent carries as ``algo``)."""

    def __init__(self, algo: str, env):
        from agents.controllers.baselines import make_baseline

        self.algo, self.inner = algo, make_baseline("paper_rule", env)

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        return self.inner.predict(observation, state, episode_start, deterministic)


def test_every_table_and_summary_line_names_the_algorithm():
    from agents.evaluation.report import Benchmark, markdown_table, run_benchmark

    env = make_env(ENV_ID, {})
    models = {"a2c_seed_0": Labelled("a2c", env), "a2c_seed_1": Labelled("a2c", env),
              "sac": Labelled("sac", env)}
    env.close()
    bench = Benchmark(env_id=ENV_ID, n_episodes=4, n_blocks=2, n_slopes=2, n_slips=2,
                      settle_steps=5, pool_size=4)
    report = run_benchmark(bench, models, ["greedy_oracle", "untuned", "paper_rule"])["report"]
    assert {n: report["agents"][n]["kind"] for n in models} == {
        "a2c_seed_0": "a2c", "a2c_seed_1": "a2c", "sac": "sac"}
    assert report["agents"]["greedy_oracle"]["kind"] == "baseline"
    assert set(report["aggregate"]) == {"a2c", "sac"}
    assert report["aggregate"]["a2c"]["runs"] == ["a2c_seed_0", "a2c_seed_1"]
    # the (runs x blocks) matrices behind the aggregates: the paper's rule under another
    # label gains 0 on every block, and scores what the paper's rule scores there
    gains = np.array(report["aggregate"]["a2c"]["block_gains"])
    scores = np.array(report["aggregate"]["a2c"]["block_scores"])
    assert gains.shape == scores.shape == (2, 2)
    np.testing.assert_allclose(gains, 0.0, atol=1e-12)
    np.testing.assert_allclose(scores[0], scores[1], rtol=0, atol=0)
    assert report["aggregate"]["a2c"]["iqm"] == pytest.approx(np.mean(scores))
    table = markdown_table(report)
    assert "a2c over 2 run(s)" in table and "sac over 1 run(s)" in table
    assert "PPO" not in table and "ppo" not in table
