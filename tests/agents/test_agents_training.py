"""Short PPO runs on Pendulum-v1: save/reload/predict, resume, and refusing to clobber runs."""

import json
import shutil

import gymnasium as gym
import numpy as np
import pytest
from agent_helpers import StopAt, pendulum_config
from stable_baselines3.common.callbacks import BaseCallback

from agents.runs.loading import load_trained_agent
from agents.training.checkpoints import latest_checkpoint
from agents.training.trainer import RunExistsError, train


def test_run_folder_contents(pendulum_run):
    for name in ("model.zip", "vecnormalize.json", "config.yml", "evaluations.json",
                 "learning_curve.png"):
        assert (pendulum_run / name).is_file(), name
    history = json.loads((pendulum_run / "evaluations.json").read_text())
    assert [h["timesteps"] for h in history] == [0, 1024, 2048]


def test_save_reload_predicts_same_actions(pendulum_run):
    env = gym.make("Pendulum-v1")
    obs = np.stack([env.reset(seed=s)[0] for s in range(16)])
    first = load_trained_agent(pendulum_run / "model.zip", env)
    second = load_trained_agent(pendulum_run, env)  # a run folder works too
    a1, _ = first.predict(obs, deterministic=True)
    a2, _ = second.predict(obs, deterministic=True)
    np.testing.assert_array_equal(a1, a2)
    assert first.model.num_timesteps == 2048
    # observations are normalised with the saved statistics, not passed raw
    assert first.obs_normalizer is not None
    assert not np.allclose(first.normalize(obs), obs)


def test_resume_continues_the_timestep_count(tmp_path, pendulum_yaml):
    cfg = pendulum_config(tmp_path, pendulum_yaml, total_timesteps=4096)
    run_dir = train(cfg, callbacks=[StopAt(1500)])  # "interrupted" mid-rollout
    assert not (run_dir / "model.zip").exists()
    assert latest_checkpoint(run_dir)["timesteps"] == 1024  # lost < one checkpoint interval
    with pytest.raises(RunExistsError, match="--resume"):
        train(cfg)
    cfg.resume = True
    train(cfg)
    agent = load_trained_agent(run_dir / "model.zip", gym.make("Pendulum-v1"))
    assert agent.model.num_timesteps == 4096
    history = json.loads((run_dir / "evaluations.json").read_text())
    assert [h["timesteps"] for h in history] == [0, 1024, 2048, 3072, 4096]


def test_train_cli_resume(tmp_path, pendulum_run, pendulum_yaml):
    import train as train_cli

    out = tmp_path / "runs"
    shutil.copytree(pendulum_run.parents[2], out)
    common = ["--env", "Pendulum-v1", "--output", str(out), "--hyperparams",
              str(pendulum_yaml), "--no-progress", "--eval-freq", "1024",
              "--checkpoint-freq", "1024"]
    assert train_cli.main(common) == 2  # exists: refuses, nothing touched
    assert train_cli.main([*common, "--resume", "--timesteps", "3072"]) == 0
    agent = load_trained_agent(out / "ppo" / "Pendulum-v1" / "seed_0" / "model.zip")
    assert agent.model.num_timesteps == 3072


SLOPE_YAML = """\
SlopeTraction-v0:
  n_envs: 8
  n_timesteps: 1024
  policy: 'MlpPolicy'
  normalize: "dict(norm_obs=True, norm_reward=True)"
  n_steps: 64
  batch_size: 256
  n_epochs: 1
  gamma: 0.2
"""


@pytest.mark.parametrize("env_kwargs", [None, {}, {"slip_mode": "steps"}])
def test_training_distribution_is_the_default_and_recorded(tmp_path, env_kwargs):
    """No env keywords: the env id's training distribution; {}: the env as registered."""
    import yaml

    from agents.environments import TRAINING_ENV_KWARGS, make_training_env

    hp = tmp_path / "ppo.yml"
    hp.write_text(SLOPE_YAML)
    cfg = pendulum_config(tmp_path / "runs", hp, env_id="SlopeTraction-v0", eval_freq=10**6,
                          n_eval_episodes=1, checkpoint_freq=10**6, env_kwargs=env_kwargs)
    run = train(cfg)
    saved = yaml.safe_load((run / "config.yml").read_text())["env_kwargs"]
    expected = TRAINING_ENV_KWARGS["SlopeTraction-v0"] if env_kwargs is None else env_kwargs
    assert saved == expected
    venv = make_training_env("SlopeTraction-v0", 2, 0, saved)
    inner = venv.venv.venv.unwrapped  # VecMonitor -> SB3 adapter -> native vector env
    assert inner.max_episode_steps == saved.get("max_episode_steps", 200)
    assert inner.setup.slip_mode == saved.get("slip_mode", "ou")
    venv.close()


def test_train_cli_env_kwargs():
    import train as train_cli

    assert train_cli.parse_args([]).env_kwargs is None          # the training distribution
    assert train_cli.parse_args(["--env-kwargs"]).env_kwargs == []  # the env as registered
    assert train_cli.main(["--env-kwargs", "slip_mode"]) == 2     # not KEY=VALUE: clear error


class Bandit(gym.Env):
    """One-step task with a known optimum: reward -(a - 0.6)^2, so the best action is 0.6."""

    observation_space = gym.spaces.Box(-1.0, 1.0, (1,), np.float32)
    action_space = gym.spaces.Box(-1.0, 1.0, (1,), np.float32)
    optimum = 0.6
    metadata = {"render_modes": ["rgb_array"]}

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        return np.zeros(1, np.float32), {}

    def step(self, action):
        reward = -float((np.clip(action[0], -1, 1) - self.optimum) ** 2)
        return np.zeros(1, np.float32), reward, True, False, {}


BANDIT_YAML = """\
TrustBandit-v0:
  n_envs: 4
  n_timesteps: 3072
  policy: 'MlpPolicy'
  n_steps: 64
  batch_size: 64
  n_epochs: 10
  gamma: 0.0
  learning_rate: {lr}
  policy_kwargs: "dict(net_arch=[16], log_std_init=-1.0)"
"""


def _bandit_learns(tmp_path, lr: float) -> tuple[float, float, float]:
    """(action distance to the optimum before, after, largest parameter change)."""
    from stable_baselines3 import PPO

    if "TrustBandit-v0" not in gym.registry:
        gym.register("TrustBandit-v0", entry_point=Bandit, max_episode_steps=1)
    hp = tmp_path / f"bandit_{lr}.yml"
    hp.write_text(BANDIT_YAML.format(lr=lr))
    cfg = pendulum_config(tmp_path / f"runs_{lr}", hp, env_id="TrustBandit-v0",
                          eval_freq=10**6, checkpoint_freq=10**6, n_eval_episodes=1)
    run = train(cfg)
    # the same seed and settings, untrained: where the policy started
    start = PPO("MlpPolicy", "TrustBandit-v0", seed=0,
                policy_kwargs={"net_arch": [16], "log_std_init": -1.0})
    trained = load_trained_agent(run / "model.zip").model
    obs = np.zeros((1, 1), np.float32)
    before = abs(float(start.predict(obs, deterministic=True)[0][0, 0]) - Bandit.optimum)
    after = abs(float(trained.predict(obs, deterministic=True)[0][0, 0]) - Bandit.optimum)
    p0, p1 = start.policy.state_dict(), trained.policy.state_dict()
    change = max(float((p0[k] - p1[k]).abs().max()) for k in p0)
    return before, after, change


def test_sb3_ppo_learns_a_few_steps(tmp_path):
    """Real learning, not just 'it ran': the parameters move and the deterministic action
    goes most of the way to the known optimum."""
    before, after, change = _bandit_learns(tmp_path, 1e-2)
    assert before > 0.5  # starts near 0
    assert change > 1e-2
    assert after < 0.15, (before, after)


def test_the_learning_check_fails_when_nothing_is_learned(tmp_path):
    """The planted fault (a zero learning rate): the same criterion rejects it."""
    before, after, change = _bandit_learns(tmp_path, 0.0)
    assert change == 0.0
    assert after > 0.5


def test_progress_bar_is_sb3s_starting_at_a_resumed_count(tmp_path, pendulum_yaml,
                                                          monkeypatch):
    """SB3's ProgressBarCallback, extended: the whole run's total, a resumed run's start,
    the last held-out score as postfix."""
    from stable_baselines3.common.callbacks import CallbackList, ProgressBarCallback

    import agents.training.trainer as trainer
    from agents.training.callbacks import RunProgressBar

    cfg = pendulum_config(tmp_path, pendulum_yaml, total_timesteps=3072)
    train(cfg, callbacks=[StopAt(1500)])  # interrupted; the last checkpoint is at 1024
    seen: dict = {}

    class Spy(BaseCallback):
        """Runs after the bar: reads its count and postfix at each rollout start."""

        def _on_rollout_start(self) -> None:
            bar = next(c for c in self.parent_list if isinstance(c, RunProgressBar))
            seen.setdefault("start", (bar.pbar.n, bar.pbar.total))
            seen["postfix"] = bar.pbar.postfix
            seen["is_sb3s"] = isinstance(bar, ProgressBarCallback)

        def _on_step(self) -> bool:
            return True

    def with_spy(callbacks):
        spy = Spy()
        spy.parent_list = callbacks
        return CallbackList([*callbacks, spy])

    monkeypatch.setattr(trainer, "CallbackList", with_spy)
    cfg.resume, cfg.progress_bar = True, True
    train(cfg)
    assert seen["is_sb3s"]
    assert seen["start"] == (1024, 3072)
    assert "score=" in str(seen["postfix"])
