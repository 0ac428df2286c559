"""PPO-Lagrangian machinery on a tiny synthetic env with a cost signal in ``info``."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3 import PPO
from stable_baselines3.common.logger import KVWriter, Logger
from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

from agents.config.lagrangian_settings import LagrangianConfig, split_lagrangian_hyperparams
from agents.training.lagrangian import (
    DEFAULT_LAGRANGIAN_HYPERPARAMS_FILE,
    LagrangeMultiplierCallback,
    LagrangianRewardWrapper,
    PIDState,
    find_lagrangian_wrapper,
    load_lagrangian_hyperparams,
    pid_lagrangian_update,
)

EPISODE = 10


class CostEnv(gym.Env):
    """Reward 1 per step; cost 1 when the action exceeds ``threshold`` (``"action"``),
    always (``"always"``) or never (``"never"``); 10-step episodes."""

    def __init__(self, mode: str = "action", threshold: float = 0.0):
        self.observation_space = gym.spaces.Box(-1.0, 1.0, (1,), np.float32)
        self.action_space = gym.spaces.Box(-1.0, 1.0, (1,), np.float32)
        self.mode, self.threshold, self.t = mode, threshold, 0

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.t = 0
        return np.zeros(1, np.float32), {}

    def step(self, action):
        self.t += 1
        cost = {"always": 1.0, "never": 0.0}.get(
            self.mode, float(np.asarray(action)[0] > self.threshold))
        return np.zeros(1, np.float32), 1.0, False, self.t >= EPISODE, {"cost": cost}


def _venv(mode="action", n=2):
    return DummyVecEnv([lambda: CostEnv(mode) for _ in range(n)])


def test_wrapped_reward_is_reward_minus_lambda_cost():
    w = LagrangianRewardWrapper(_venv(), lagrange_multiplier=0.5)
    w.reset()
    _, rew, _, infos = w.step(np.array([[1.0], [-1.0]]))     # copy 0 violates, copy 1 not
    np.testing.assert_allclose(rew, [1.0 - 0.5, 1.0])
    assert [i["cost"] for i in infos] == [1.0, 0.0]
    assert [i["reward_unpenalized"] for i in infos] == [1.0, 1.0]
    w.normalize_by_lambda = True
    _, rew, _, _ = w.step(np.array([[1.0], [-1.0]]))
    np.testing.assert_allclose(rew, [0.5 / 1.5, 1.0 / 1.5])


def test_episode_costs_are_summed_reported_and_popped():
    w = LagrangianRewardWrapper(_venv())
    w.reset()
    for t in range(EPISODE):
        _, _, dones, infos = w.step(np.array([[1.0], [1.0 if t < 3 else -1.0]]))
    assert dones.all()
    assert [i["episode_cost"] for i in infos] == [10.0, 3.0]
    assert sorted(w.pop_episode_costs()) == [3.0, 10.0]
    assert w.pop_episode_costs() == []


def test_missing_cost_raises_and_the_wrapper_is_found_under_vecnormalize():
    class NoCost(CostEnv):
        def step(self, action):
            obs, r, term, trunc, _ = super().step(action)
            return obs, r, term, trunc, {}

    w = LagrangianRewardWrapper(DummyVecEnv([NoCost]))
    w.reset()
    with pytest.raises(KeyError, match="cost"):
        w.step(np.array([[0.0]]))
    inner = LagrangianRewardWrapper(_venv())
    assert find_lagrangian_wrapper(VecNormalize(inner)) is inner
    with pytest.raises(ValueError, match="LagrangianRewardWrapper"):
        find_lagrangian_wrapper(_venv())


def test_pid_update_is_projected_dual_ascent_by_default():
    cfg = LagrangianConfig(cost_limit=2.0, ki=0.1)
    st = PIDState()
    assert pid_lagrangian_update(st, 7.0, cfg) == pytest.approx(0.5)     # 0 + 0.1 (7 − 2)
    assert pid_lagrangian_update(st, 4.0, cfg) == pytest.approx(0.7)
    assert pid_lagrangian_update(st, 0.0, cfg) == pytest.approx(0.5)
    for _ in range(10):
        lam = pid_lagrangian_update(st, 0.0, cfg)
    assert lam == 0.0 and st.integral == 0.0                              # projected at 0
    capped = LagrangianConfig(cost_limit=0.0, ki=1.0, kp=1.0, kd=1.0, lambda_max=3.0)
    st = PIDState()
    assert pid_lagrangian_update(st, 1.0, capped) == pytest.approx(2.0)  # kp 1 + I 1 + D 0
    assert pid_lagrangian_update(st, 5.0, capped) == 3.0                 # clipped
    with pytest.raises(ValueError, match="ki"):
        LagrangianConfig(ki=-1.0)


class _Capture(KVWriter):
    def __init__(self):
        self.rows = []

    def write(self, key_values, key_excluded, step=0):
        self.rows.append(dict(key_values))


def _learn(mode, **cfg):
    wrapper = LagrangianRewardWrapper(_venv(mode))
    cb = LagrangeMultiplierCallback(config=LagrangianConfig(**cfg))
    model = PPO("MlpPolicy", wrapper, n_steps=20, batch_size=40, n_epochs=1, seed=0,
                policy_kwargs=dict(net_arch=[8]), device="cpu")
    capture = _Capture()
    model.set_logger(Logger(folder=None, output_formats=[capture]))
    model.learn(total_timesteps=200, callback=cb)
    return cb, wrapper, capture


def test_lambda_rises_while_the_episode_cost_exceeds_the_limit():
    cb, wrapper, capture = _learn("always", cost_limit=2.0, ki=0.01)
    lams = [lam for _, lam, _ in cb.history]
    costs = [c for _, _, c in cb.history]
    assert all(c == pytest.approx(10.0) for c in costs)     # 20 steps/rollout: one episode each
    assert np.all(np.diff(lams) > 0) and lams[-1] == pytest.approx(0.01 * 8.0 * len(lams))
    assert wrapper.lagrange_multiplier == lams[-1]
    logged = [r for r in capture.rows if "lagrangian/lambda" in r]
    assert logged and logged[-1]["lagrangian/lambda"] == pytest.approx(lams[-1])
    assert logged[-1]["lagrangian/episode_cost"] == pytest.approx(10.0)
    assert logged[-1]["lagrangian/cost_limit"] == 2.0


def test_lambda_falls_to_zero_when_the_limit_is_met():
    cb, wrapper, _ = _learn("never", cost_limit=2.0, ki=0.2, lambda_init=1.0)
    lams = [lam for _, lam, _ in cb.history]
    assert lams[0] == pytest.approx(1.0 - 0.2 * 2.0)
    assert lams[-1] == 0.0 and wrapper.lagrange_multiplier == 0.0
    assert np.all(np.diff(lams) <= 0)


def test_hyperparams_file_loads():
    hp, cfg = load_lagrangian_hyperparams("SlopeTractionStable-v0")
    assert DEFAULT_LAGRANGIAN_HYPERPARAMS_FILE.is_file()
    assert cfg.cost_limit == 2.0 and cfg.lambda_max == 1.0
    assert "lagrangian" not in hp.algo_kwargs and hp.n_envs == 64
    entry, cfg = split_lagrangian_hyperparams({"n_envs": 2, "lagrangian": {"ki": 0.5}})
    assert entry == {"n_envs": 2} and cfg.ki == 0.5
    with pytest.raises(ValueError, match="unknown keys"):
        split_lagrangian_hyperparams({"lagrangian": "dict(lr=1)"})


def test_lagrangian_settings_are_parsed_not_evaluated(tmp_path):
    from agents.config.expressions import HyperparamsError

    marker = tmp_path / "marker"
    escape = (f"dict(cost_limit=1.0) if __import__('os').system('touch {marker}') == 0 "
              "else dict()")
    with pytest.raises(HyperparamsError, match="lagrangian"):
        split_lagrangian_hyperparams({"lagrangian": escape})
    assert not marker.exists()
