"""Any registered SB3 / sb3-contrib algorithm: trained by name, recorded in config.yml,
loaded as data under its own label, and resumed bit for bit."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import torch
from agent_helpers import StopAt, max_difference, pendulum_config, policy_parameters

from agents.config.algorithms import algorithm_class
from agents.config.expressions import HyperparamsError
from agents.runs.loading import load_trained_agent
from agents.training.checkpoints import latest_checkpoint
from agents.training.trainer import train

YAML = {
    "a2c": "n_envs: 4\n  n_steps: 8\n  normalize: true\n  policy_kwargs: \"dict(net_arch=[16])\"",
    "sac": "n_envs: 2\n  learning_starts: 64\n  buffer_size: 2000\n  batch_size: 32\n"
           "  train_freq: 4\n  gradient_steps: 1\n  normalize: true\n"
           "  policy_kwargs: \"dict(net_arch=[16], activation_fn=nn.ReLU)\"",
    "td3": "n_envs: 2\n  learning_starts: 64\n  buffer_size: 2000\n  batch_size: 32\n"
           "  train_freq: 4\n  policy_kwargs: \"dict(net_arch=[16])\"\n  normalize: false\n"
           "  noise_type: 'normal'\n  noise_std: 0.3",
    "tqc": "n_envs: 2\n  learning_starts: 64\n  buffer_size: 2000\n  batch_size: 32\n"
           "  train_freq: 4\n  normalize: false\n"
           "  policy_kwargs: \"dict(net_arch=[16], n_critics=2, n_quantiles=5)\"",
    "recurrent_ppo": "n_envs: 2\n  n_steps: 64\n  batch_size: 64\n  n_epochs: 2\n"
                     "  normalize: true\n"
                     "  policy_kwargs: \"dict(net_arch=[16], lstm_hidden_size=8)\"",
}
# random actions before learning_starts span the checkpoint: the action space's RNG is state
YAML["sac_warmup"] = YAML["sac"].replace("learning_starts: 64", "learning_starts: 400")
POLICY = {"recurrent_ppo": "MlpLstmPolicy"}
ALGO = {"sac_warmup": "sac"}


def _yaml(tmp_path, algo: str, steps: int):
    path = tmp_path / f"{algo}.yml"  # the YAML variant's name
    path.write_text(f"Pendulum-v1:\n  n_timesteps: {steps}\n  policy: "
                    f"'{POLICY.get(algo, 'MlpPolicy')}'\n  {YAML[algo]}\n")
    return path



@pytest.mark.parametrize("algo", sorted(YAML))
def test_algorithm_trains_loads_under_its_label_and_resumes_exactly(tmp_path, algo):
    pytest.importorskip("sb3_contrib") if algo in ("tqc", "recurrent_ppo") else None
    hp = _yaml(tmp_path, algo, 512)
    algo = ALGO.get(algo, algo)
    kw = dict(algo=algo, total_timesteps=512, eval_freq=256, checkpoint_freq=256,
              n_eval_episodes=1)
    straight = train(pendulum_config(tmp_path / "a", hp, **kw))
    assert straight.parts[-3] == algo  # runs/<algo>/<env>/seed_<s>
    agent = load_trained_agent(straight, gym.make("Pendulum-v1"))
    assert agent.algo == algo and isinstance(agent.model, algorithm_class(algo))
    obs = np.zeros((3, 3), np.float32)
    actions, _ = agent.predict(obs)
    assert actions.shape == (3, 1)

    cfg = pendulum_config(tmp_path / "b", hp, **kw)
    resumed = train(cfg, callbacks=[StopAt(300)])
    assert latest_checkpoint(resumed)["timesteps"] < 300
    cfg.resume = True
    train(cfg)
    a, b = policy_parameters(straight), policy_parameters(resumed)
    worst = max_difference(a, b)
    assert worst == 0.0, f"{algo}: max |dw| = {worst}"
    for key in a:
        assert torch.equal(a[key], b[key])


def test_unknown_algorithm_is_a_clear_error():
    with pytest.raises(HyperparamsError, match="unknown algorithm 'dqn2'.*ppo"):
        algorithm_class("dqn2")


def test_train_cli_algo_default_yaml_is_required(tmp_path, capsys):
    import train as train_cli

    assert train_cli.main(["--algo", "ddpg", "--output", str(tmp_path), "--no-progress"]) == 2
    assert "ddpg.yml" in capsys.readouterr().err


class MyPPO(algorithm_class("ppo")):
    """Your own algorithm: any SB3-style class, registered by one entry in ALGORITHMS."""


def test_your_own_algorithm_is_one_registry_line(tmp_path, monkeypatch):
    from agents.config.algorithms import ALGORITHMS, Algorithm

    monkeypatch.setitem(ALGORITHMS, "my_ppo", Algorithm("my_ppo", f"{__name__}:MyPPO"))
    hp = tmp_path / "my_ppo.yml"
    hp.write_text("Pendulum-v1:\n  n_envs: 2\n  n_timesteps: 256\n  n_steps: 64\n"
                  "  batch_size: 64\n  normalize: false\n")
    run = train(pendulum_config(tmp_path, hp, algo="my_ppo", eval_freq=10**6,
                                checkpoint_freq=10**6, n_eval_episodes=1))
    agent = load_trained_agent(run)
    assert agent.algo == "my_ppo" and type(agent.model) is MyPPO
