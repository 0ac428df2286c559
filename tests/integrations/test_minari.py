"""Minari records SlopeTraction episodes with their infos; agents.datasets writes datasets.

Driven through the real ``minari`` (0.5.x, the ``datasets`` extra: ``minari[create,hdf5]``).
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

minari = pytest.importorskip(
    "minari", reason="minari is not installed: pip install -e '.[datasets]'")
pytest.importorskip("jax", reason="Minari's DataCollector needs jax: pip install "
                    "'minari[create]' (the datasets extra)")
pytest.importorskip("h5py", reason="Minari's HDF5 storage needs h5py: pip install "
                    "'minari[hdf5]' (the datasets extra)")

import slope_env  # noqa: E402, F401
from agents.controllers.baselines import make_baseline  # noqa: E402
from agents.datasets import DatasetError, collect_dataset, main  # noqa: E402
from slope_env.envs._core import INFO_KEYS, INFO_STR_KEYS  # noqa: E402

ALL_INFO_KEYS = set(INFO_KEYS) | set(INFO_STR_KEYS)


@pytest.fixture(autouse=True)
def datasets_path(tmp_path, monkeypatch):
    monkeypatch.setenv("MINARI_DATASETS_PATH", str(tmp_path / "datasets"))
    return tmp_path / "datasets"


def test_data_collector_records_infos_on_a_terminating_task():
    env = gym.make("SlopeTractionWide-v0", terminate_on_safety_violation=True)
    collector = minari.DataCollector(env, record_infos=True)
    push = np.ones(2, np.float32)  # out of the safety box: terminates after a few steps
    for seed in (0, 1):
        collector.reset(seed=seed)
        terminated = truncated = False
        while not (terminated or truncated):
            *_, terminated, truncated, _ = collector.step(push)
        assert terminated
    dataset = collector.create_dataset("slope_env/wide/push-v0", algorithm_name="push",
                                       eval_env=gym.spec("SlopeTractionWide-v0"),
                                       author="test", author_email="-", code_permalink="-",
                                       description="push out of the safety box")
    collector.close()
    dataset = minari.load_dataset("slope_env/wide/push-v0")
    assert dataset.total_episodes == 2
    for episode in dataset.iterate_episodes():
        assert set(episode.infos) == ALL_INFO_KEYS
        n = len(episode)  # infos: the reset's and one per step
        assert episode.observations.shape == (n + 1, 4) and episode.actions.shape == (n, 2)
        assert episode.terminations[-1] and not episode.terminations[:-1].any()
        reasons = [r.decode() if isinstance(r, bytes) else str(r)
                   for r in episode.infos["termination_reason"]]
        assert reasons == [""] * n + ["safety_limit"]
        assert episode.infos["cost"][-1] == 1.0


def test_oracle_dataset_reads_back_with_its_spaces_episodes_and_returns():
    env = gym.make("SlopeTraction-v0")
    dataset = collect_dataset("SlopeTraction-v0", make_baseline("greedy_oracle", env),
                              "slope_env/traction/oracle-v0", episodes=3, seed=7, env=env)
    assert dataset.total_episodes == 3 and dataset.total_steps == 600
    dataset = minari.load_dataset("slope_env/traction/oracle-v0")
    assert dataset.observation_space == env.observation_space
    assert dataset.action_space == env.action_space
    assert dataset.storage.metadata["algorithm_name"] == "greedy_oracle"
    assert dataset.recover_environment(eval_env=True).spec.id == "SlopeTraction-v0"
    # the episodes are the seeded ones: replay episode 1 (seed 8) with a fresh oracle
    episode = list(dataset.iterate_episodes())[1]
    assert set(episode.infos) == ALL_INFO_KEYS
    oracle = make_baseline("greedy_oracle", env)  # a fresh one: baselines keep no state
    obs, _ = env.reset(seed=8)
    rewards = []
    for _ in range(200):
        action, _ = oracle.predict(obs[None])
        obs, reward, *_ = env.step(action[0])
        rewards.append(reward)
    np.testing.assert_allclose(episode.rewards, rewards)
    np.testing.assert_allclose(episode.observations[-1], obs)
    assert episode.truncations[-1] and not episode.terminations.any()
    # regret is the oracle's: small, and the optimum recorded on every step
    assert np.mean(episode.infos["regret"][1:]) < 30.0


def test_existing_or_malformed_dataset_ids_are_refused():
    def _oracle():
        return make_baseline("greedy_oracle", gym.make("SlopeTraction-v0"))

    collect_dataset("SlopeTraction-v0", _oracle(), "slope_env/traction/twice-v0", episodes=1)
    with pytest.raises(DatasetError, match="already exists"):
        collect_dataset("SlopeTraction-v0", _oracle(), "slope_env/traction/twice-v0", episodes=1)
    for bad in ("greedy_oracle", "slope_env/oracle-vx", "bad id-v0!"):
        with pytest.raises(DatasetError, match="malformed"):
            collect_dataset("SlopeTraction-v0", _oracle(), bad, episodes=1)
    again = collect_dataset("SlopeTraction-v0", _oracle(), "slope_env/traction/twice-v0",
                            episodes=2, overwrite=True)
    assert again.total_episodes == 2


def test_command_writes_a_baseline_and_a_trained_agent_dataset(datasets_path, tiny_slope_run,
                                                               capsys):
    assert main(["--env", "SlopeTraction-v0", "--agent", "untuned", "--episodes", "2",
                 "--dataset-id", "slope_env/traction/untuned-v0",
                 "--env-kwargs", "slip_mode=constant"]) == 0
    assert "2 episodes, 400 steps" in capsys.readouterr().out
    untuned = minari.load_dataset("slope_env/traction/untuned-v0")
    assert np.all(untuned[0].actions == 0)
    eval_env = untuned.recover_environment(eval_env=True)
    assert eval_env.spec.kwargs["slip_mode"] == "constant"

    assert main(["--model", str(tiny_slope_run), "--episodes", "2",
                 "--dataset-id", "slope_env/traction/ppo-v0"]) == 0
    ppo = minari.load_dataset("slope_env/traction/ppo-v0")
    assert ppo.total_episodes == 2 and ppo.storage.metadata["algorithm_name"] == "ppo"
    assert (datasets_path / "slope_env" / "traction" / "ppo-v0").is_dir()

    # errors exit 2 with a message, no traceback
    assert main(["--model", str(datasets_path / "missing"), "--episodes", "1",
                 "--dataset-id", "slope_env/traction/none-v0"]) == 2
    assert "model file not found" in capsys.readouterr().err


def test_arrow_storage_writes_the_same_dataset():
    pytest.importorskip("pyarrow", reason="Minari's arrow storage needs pyarrow "
                        "(minari[arrow]; ray brings it)")
    env = gym.make("SlopeTraction-v0")
    dataset = collect_dataset("SlopeTraction-v0", make_baseline("paper_rule", env),
                              "slope_env/traction/arrow-v0", episodes=1, seed=3, env=env,
                              data_format="arrow")
    episode = minari.load_dataset("slope_env/traction/arrow-v0")[0]
    assert dataset.total_steps == 200 and set(episode.infos) == ALL_INFO_KEYS
    assert list(episode.infos["termination_reason"]) == [""] * 201
