"""The position-target pilot on SlopeTractionAnticipation-v1 (docs/experiments.md, "Actions
as position targets"): PPO (the recipe of docs/experiments/ppo_target.yml, 16 envs) with
actions as position targets, scored on the first 20 suite episodes.

    python scripts/target_pilot.py target <gamma> <seed> <steps>   # e.g. target 0.9 0 2e6
    python scripts/target_pilot.py rate <gamma> <seed> <steps>     # the env as registered

Prints one JSON line: the 20 returns and their sum. The targets go through the wrapper
below (it predates ``action_mode="target"``, which moves the mechanism to the same
positions up to rounding; the pilot's numbers were measured with it).
"""

from __future__ import annotations

import json
import sys
import time

import gymnasium as gym
import numpy as np
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

import slope_env  # noqa: F401

ENV = "SlopeTractionAnticipation-v1"


class Target(gym.ActionWrapper):
    """a in [-1, 1]^2 names the target (e, H) over the mechanism's range; the mechanism
    moves toward it at its rates (the rate action the env takes: clip((target − now) / rate))."""

    def __init__(self, env):
        super().__init__(env)
        s = env.unwrapped.setup
        self.lo = np.array([s.eccentricity_range[0], s.hook_height_range[0]])
        self.hi = np.array([s.eccentricity_range[1], s.hook_height_range[1]])
        self.rate = np.array([s.eccentricity_rate, s.hook_height_rate])

    def action(self, a):
        a = np.clip(np.asarray(a, dtype=np.float64), -1, 1)
        target = self.lo + (a + 1) / 2 * (self.hi - self.lo)
        u = self.env.unwrapped
        now = np.array([u.eccentricity, u.hook_height])
        return np.clip((target - now) / self.rate, -1, 1)


def _env(mode: str) -> gym.Env:
    env = gym.make(ENV)
    return Target(env) if mode == "target" else env


def train(gamma: float, seed: int, steps: int, mode: str):
    def make(k):
        def build():
            env = _env(mode)
            env.reset(seed=seed * 1000 + k)
            return env
        return build

    venv = VecNormalize(DummyVecEnv([make(k) for k in range(16)]), norm_obs=True,
                        norm_reward=True, gamma=max(gamma, 0.0))
    model = PPO("MlpPolicy", venv, n_steps=200, batch_size=800, n_epochs=10, gamma=gamma,
                gae_lambda=0.9, learning_rate=lambda f: f * 1e-3, clip_range=0.2,
                ent_coef=0.0, seed=seed, device="cpu", verbose=0,
                policy_kwargs=dict(log_std_init=-0.5,
                                   net_arch=dict(pi=[64, 64], vf=[64, 64])))
    start = time.time()
    model.learn(steps)
    venv.training = False
    return model, venv, time.time() - start


def score(policy, mode: str, n: int = 20) -> np.ndarray:
    returns = []
    for k in range(n):
        env = _env(mode)
        obs, _ = env.reset(seed=1_000_000 + k)
        done, total = False, 0.0
        while not done:
            obs, r, terminated, truncated, _ = env.step(policy(obs))
            total += r
            done = terminated or truncated
        returns.append(total)
    return np.array(returns)


if __name__ == "__main__":
    torch.set_num_threads(1)
    mode, gamma, seed = sys.argv[1], float(sys.argv[2]), int(sys.argv[3])
    steps = int(float(sys.argv[4]))
    model, venv, wall = train(gamma, seed, steps, mode)
    r = score(lambda o: model.predict(venv.normalize_obs(o[None]), deterministic=True)[0][0],
              mode)
    print(json.dumps({"mode": mode, "gamma": gamma, "seed": seed, "steps": steps,
                      "wall": wall, "returns": r.tolist(), "sum": float(r.sum())}), flush=True)
