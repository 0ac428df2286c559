"""PPO-Lagrangian through train.py / agents.training on the constrained task: the run folder,
the safe loader and evaluate.py, the cost limit's scaling, and an exact resume."""

from __future__ import annotations

import json

import pytest
import torch
import yaml
from agent_helpers import StopAt, pendulum_config, policy_parameters
from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

from agents.config.expressions import HyperparamsError
from agents.config.hyperparams import load_hyperparams, parse_hyperparams
from agents.config.lagrangian_settings import LagrangianConfig
from agents.training.checkpoints import latest_checkpoint
from agents.training.lagrangian import (
    LagrangeMultiplierCallback,
    LagrangianRewardWrapper,
    make_lagrangian_training_env,
    training_cost_limit,
)
from agents.training.trainer import train

ENV = "SlopeTractionStable-v0"

# A tiny recipe. front_load_fraction=0.45 (training envs only) makes the constraint bind
# over much of the mechanism box, so the untrained policy pays cost and λ moves.
TINY_YAML = f"""\
{ENV}:
  n_envs: 8
  n_timesteps: 2048
  policy: 'MlpPolicy'
  normalize: "dict(norm_obs=True, norm_reward=True)"
  n_steps: 64
  batch_size: 256
  n_epochs: 2
  gamma: 0.2
  learning_rate: lin_1e-3
  policy_kwargs: "dict(log_std_init=-0.5, net_arch=dict(pi=[16], vf=[16]))"
  lagrangian: "dict(cost_limit=2.0, ki=0.05, kp=0.01, lambda_max=1.0)"
"""
TRAIN_KWARGS = {"initial_mechanism": "random", "max_episode_steps": 20,
                "slip_mode": "log_steps", "slip_range": [0.035, 0.55],
                "front_load_fraction": 0.45}



def _config(out, hp, **kw):
    defaults = dict(algo="ppo_lagrangian", env_id=ENV, total_timesteps=2048, eval_freq=1024,
                    n_eval_episodes=1, checkpoint_freq=512, env_kwargs=dict(TRAIN_KWARGS))
    defaults.update(kw)
    return pendulum_config(out, hp, **defaults)


@pytest.fixture(scope="module")
def tiny_yaml(tmp_path_factory):
    path = tmp_path_factory.mktemp("hp") / "ppo_lagrangian.yml"
    path.write_text(TINY_YAML)
    return path


@pytest.fixture(scope="module")
def lagrangian_run(tmp_path_factory, tiny_yaml):
    return train(_config(tmp_path_factory.mktemp("runs"), tiny_yaml, tensorboard=True))


def test_the_registry_maps_ppo_lagrangian_to_ppo_and_keeps_its_lagrangian_key():
    hp = load_hyperparams(ENV, algo="ppo_lagrangian")
    assert "lagrangian" not in hp.algo_kwargs and "lagrangian" in hp.raw
    assert hp.extra["lagrangian"].startswith("dict(")
    with pytest.raises(HyperparamsError, match="lagrangian"):   # plain PPO: no such key
        parse_hyperparams(ENV, {"lagrangian": "dict(ki=1.0)"}, algo="ppo")
    with pytest.raises(HyperparamsError, match="unknown keys"):
        parse_hyperparams(ENV, {"lagrangian": "dict(lr=1.0)"}, algo="ppo_lagrangian")


def test_the_cost_limit_is_scaled_to_the_training_episodes():
    assert training_cost_limit(ENV, {"max_episode_steps": 20}, 2.0) == (0.2, 20, 200)
    assert training_cost_limit(ENV, {}, 2.0) == (2.0, 200, 200)
    import gymnasium as gym

    from agents.environments import make_env

    env = make_env(ENV)
    assert env.unwrapped.cost_limit_for(20) == pytest.approx(0.2)  # the env's own rule
    env.close()
    assert gym.spec(ENV).max_episode_steps == 200


def test_the_wrapper_order_is_monitor_penalty_normalisation():
    venv = make_lagrangian_training_env(ENV, 2, 0, TRAIN_KWARGS, normalize=True)
    try:
        assert isinstance(venv, VecNormalize)
        assert isinstance(venv.venv, LagrangianRewardWrapper)
        assert isinstance(venv.venv.venv, VecMonitor)
        venv.reset()
        _, _, _, infos = venv.step(venv.action_space.sample()[None].repeat(2, 0))
        assert all("cost" in i and "reward_unpenalized" in i for i in infos)
    finally:
        venv.close()


def test_train_writes_a_ppo_lagrangian_run_that_evaluate_loads_and_scores(lagrangian_run,
                                                                          tmp_path):
    run = lagrangian_run
    record = yaml.safe_load((run / "config.yml").read_text())
    assert record["algo"] == "ppo_lagrangian"
    assert "lagrangian" in record["hyperparams"][ENV]  # Zoo format: reusable as the yml
    lag = record["lagrangian"]
    assert lag["cost_limit_per_episode"] == 2.0
    assert lag["training_episode_steps"] == 20 and lag["registered_episode_steps"] == 200
    assert lag["cost_limit"] == lag["cost_limit_per_training_episode"] == pytest.approx(0.2)
    history = json.loads((run / "evaluations.json").read_text())
    assert all("lagrange_multiplier" in h and "mean_cost" in h for h in history)
    assert history[-1]["lagrange_multiplier"] > 0  # cost above the limit: λ rose
    assert history[-1]["train_cost_limit"] == pytest.approx(0.2)
    state = json.loads(sorted((run / "checkpoints").glob("ckpt_*_lagrangian.json"))[-1]
                       .read_text())
    assert state["lagrange_multiplier"] == history[-1]["lagrange_multiplier"]
    assert any((run / "tb").rglob("events.out.tfevents*"))  # λ, cost: lagrangian/* tags

    import evaluate

    out = tmp_path / "eval"
    assert evaluate.main(["--env", ENV, "--model", str(run), "--episodes", "2",
                          "--baselines", "greedy_oracle", "paper_rule", "untuned",
                          "--output", str(out)]) == 0
    report = json.loads((out / "report.json").read_text())
    entry = report["agents"]["ppo_lagrangian"]
    for key in ("normalized_score", "gain_over_paper_rule", "mean_cost"):
        assert entry[key] is not None


def test_lambda_state_round_trips_and_damage_is_refused():
    cb = LagrangeMultiplierCallback(config=LagrangianConfig(ki=0.1))
    cb.lagrange_multiplier, cb.pid.integral, cb.pid.previous_cost = 0.3, 0.3, 1.5
    cb.history = [(64, 0.3, 1.5), (128, 0.3, float("nan"))]
    state = json.loads(json.dumps(cb.state_dict()))  # plain JSON, no NaN
    other = LagrangeMultiplierCallback(config=LagrangianConfig(ki=0.1))
    other.load_state_dict(state)
    assert other.lagrange_multiplier == 0.3 and other.pid.previous_cost == 1.5
    assert other.history[0] == (64, 0.3, 1.5)
    with pytest.raises(ValueError):
        other.load_state_dict({**state, "lagrange_multiplier": -1.0})
    with pytest.raises(ValueError):
        other.load_state_dict({"format": "other"})


def test_resume_of_ppo_lagrangian_is_bit_exact(tmp_path, tiny_yaml, lagrangian_run):
    cfg = _config(tmp_path / "b", tiny_yaml)
    resumed = train(cfg, callbacks=[StopAt(1300)])
    assert latest_checkpoint(resumed)["timesteps"] == 1024
    assert not (resumed / "model.zip").exists()
    cfg.resume = True
    train(cfg)
    a, b = policy_parameters(lagrangian_run, "PPO"), policy_parameters(resumed, "PPO")
    for key in a:
        assert torch.equal(a[key], b[key]), key
    evals = [json.loads((r / "evaluations.json").read_text()) for r in (lagrangian_run, resumed)]
    for key in ("mean_return", "lagrange_multiplier", "train_episode_cost", "mean_cost"):
        assert [e[key] for e in evals[0]] == [e[key] for e in evals[1]], key
    states = [json.loads((r / "checkpoints" / "ckpt_2048_lagrangian.json").read_text())
              for r in (lagrangian_run, resumed)]
    assert states[0] == states[1]


def test_resume_refuses_a_checkpoint_without_its_lambda_state(tmp_path, tiny_yaml):
    from agents.runs.files import ModelLoadError

    cfg = _config(tmp_path / "c", tiny_yaml)
    run = train(cfg, callbacks=[StopAt(700)])
    (run / "checkpoints" / "ckpt_512_lagrangian.json").unlink()
    cfg.resume = True
    with pytest.raises(ModelLoadError, match="lagrangian"):
        train(cfg)


def test_train_py_command_line_trains_ppo_lagrangian(tmp_path, tiny_yaml, capsys):
    import train as train_script

    argv = ["--algo", "ppo_lagrangian", "--env", ENV, "--hyperparams", str(tiny_yaml),
            "--output", str(tmp_path), "--timesteps", "1024", "--n-envs", "8",
            "--eval-freq", "1024", "--eval-episodes", "1", "--checkpoint-freq", "512",
            "--no-progress", "--no-tensorboard"]
    assert train_script.main(argv) == 0
    run = tmp_path / "ppo_lagrangian" / ENV / "seed_0"
    record = yaml.safe_load((run / "config.yml").read_text())
    assert record["algo"] == "ppo_lagrangian" and (run / "model.zip").is_file()
    assert record["lagrangian"]["cost_limit_per_training_episode"] == pytest.approx(0.2)
    assert train_script.main(argv + ["--resume"]) == 0  # finished: nothing to do
    assert "nothing to resume" in capsys.readouterr().out
