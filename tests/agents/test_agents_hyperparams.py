from pathlib import Path

import pytest

from agents.config.algorithms import default_hyperparams_file
from agents.config.expressions import HyperparamsError
from agents.config.hyperparams import load_hyperparams, parse_hyperparams
from agents.sweep.matrix import registered_tasks


def test_default_file_has_every_slope_env_id():
    tasks = registered_tasks()  # every id slope_env registers
    assert len(tasks) >= 4
    for env_id in tasks:
        hp = load_hyperparams(env_id)
        assert hp.n_envs >= 1 and hp.n_timesteps >= 1
        assert hp.policy == "MlpPolicy"
    assert default_hyperparams_file().is_file()


def test_zoo_conventions_are_understood():
    hp = parse_hyperparams("X-v0", {
        "n_envs": 8, "n_timesteps": 1e5, "policy": "MlpPolicy",
        "normalize": "dict(norm_obs=True, norm_reward=False)", "learning_rate": "lin_3e-4",
        "clip_range": 0.1, "policy_kwargs": "dict(activation_fn=nn.ReLU, net_arch=[8])",
        "gamma": 0.9,
    })
    assert (hp.n_envs, hp.n_timesteps, hp.normalize) == (8, 100_000, True)
    assert hp.normalize_kwargs == {"norm_obs": True, "norm_reward": False, "gamma": 0.9}
    lr = hp.algo_kwargs["learning_rate"]
    assert lr(1.0) == pytest.approx(3e-4) and lr(0.5) == pytest.approx(1.5e-4)
    import torch.nn as nn

    assert hp.algo_kwargs["policy_kwargs"]["activation_fn"] is nn.ReLU
    assert hp.algo_kwargs["gamma"] == 0.9


@pytest.mark.parametrize("entry, message", [
    ({"frame_stack": 4}, "not supported"),
    ({"not_a_ppo_arg": 1}, "unknown PPO keywords"),
    ({"learning_rate": "exp_1e-3"}, "lin_"),
])
def test_bad_entries_raise(entry, message):
    with pytest.raises(HyperparamsError, match=message):
        parse_hyperparams("X-v0", entry)


def test_missing_file_and_env_id(tmp_path: Path):
    with pytest.raises(HyperparamsError, match="not found"):
        load_hyperparams("SlopeTraction-v0", tmp_path / "nope.yml")
    f = tmp_path / "ppo.yml"
    f.write_text("Other-v0:\n  n_envs: 1\n")
    with pytest.raises(HyperparamsError, match="no entry for 'SlopeTraction-v0'"):
        load_hyperparams("SlopeTraction-v0", f)


@pytest.mark.parametrize("algo", ["ppo", "a2c", "sac", "td3", "tqc", "recurrent_ppo"])
def test_every_algorithm_has_an_entry_for_every_slope_env_id(algo):
    from agents.config.algorithms import default_hyperparams_file

    if algo in ("tqc", "recurrent_ppo"):
        pytest.importorskip("sb3_contrib")
    assert default_hyperparams_file(algo).is_file()
    for env_id in ("SlopeTraction-v0", "SlopeTractionWide-v0", "SlopeTractionRandomSoil-v0"):
        hp = load_hyperparams(env_id, algo=algo)
        assert hp.algo == algo and hp.n_envs >= 1


def test_zoo_action_noise():
    import gymnasium as gym
    from stable_baselines3.common.noise import NormalActionNoise

    from agents.config.hyperparams import algorithm_kwargs

    hp = parse_hyperparams("X-v0", {"noise_type": "normal", "noise_std": 0.3}, algo="td3")
    noise = algorithm_kwargs(hp, gym.spaces.Box(-1, 1, (2,)))["action_noise"]
    assert isinstance(noise, NormalActionNoise) and list(noise._sigma) == [0.3, 0.3]
    with pytest.raises(HyperparamsError, match="noise_type"):
        parse_hyperparams("X-v0", {"noise_type": "pink"}, algo="td3")
