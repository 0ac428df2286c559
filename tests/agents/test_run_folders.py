"""Run folders: locked while written, a finished run left alone, damaged files refused before
anything is touched, every artefact atomic, statistics never silently dropped."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import gymnasium as gym
import pytest
from agent_helpers import pendulum_config

import agents.training.trainer as trainer
from agents.runs.files import ModelLoadError
from agents.runs.loading import load_trained_agent
from agents.runs.lock import RunLock, RunLockedError
from agents.training.trainer import RunFinished, train

REPO = Path(__file__).resolve().parents[2]


def _state(folder: Path) -> dict:
    """Every file's bytes and mtime, and the folder listing: 'touched' is any change."""
    return {str(p.relative_to(folder)): (p.read_bytes(), p.stat().st_mtime_ns)
            for p in sorted(folder.rglob("*")) if p.is_file()}


@pytest.fixture
def run_copy(tmp_path, pendulum_run) -> Path:
    out = tmp_path / "runs"
    shutil.copytree(pendulum_run.parents[2], out)
    return out / "ppo" / "Pendulum-v1" / "seed_0"


def _cli(run_copy: Path, yaml_path: Path, *extra: str) -> list[str]:
    return ["--env", "Pendulum-v1", "--output", str(run_copy.parents[2]), "--hyperparams",
            str(yaml_path), "--no-progress", "--eval-freq", "1024", "--checkpoint-freq", "1024",
            *extra]


def test_a_second_train_refuses_while_the_first_writes(tmp_path, pendulum_yaml, capsys):
    """Two processes: the first trains (a long budget), the second is refused at once."""
    import train as train_cli

    out = tmp_path / "runs"
    run_dir = out / "ppo" / "Pendulum-v1" / "seed_0"
    args = ["--env", "Pendulum-v1", "--output", str(out), "--hyperparams", str(pendulum_yaml),
            "--no-progress", "--timesteps", "10000000", "--eval-freq", "10000000",
            "--checkpoint-freq", "1024", "--no-tensorboard"]
    first = subprocess.Popen([sys.executable, "train.py", *args], cwd=REPO,
                             stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    try:
        deadline = time.monotonic() + 120
        while not (run_dir / "checkpoints" / "latest.json").is_file():
            assert first.poll() is None, first.stderr.read().decode()
            assert time.monotonic() < deadline, "the first train.py never checkpointed"
            time.sleep(0.2)
        for extra in ([], ["--overwrite"], ["--resume"]):
            start = time.monotonic()
            assert train_cli.main([*args, *extra]) == 2
            assert time.monotonic() - start < 10  # at once, not after waiting
            err = capsys.readouterr().err
            assert f"pid {first.pid}" in err and "started" in err, err
        assert first.poll() is None  # the first run is unharmed and still training
        assert (run_dir / "config.yml").is_file()
    finally:
        first.kill()  # a kill: the kernel releases the lock
        first.wait()
    RunLock.check_free(run_dir)  # free again, though the lock file stays behind


def test_lock_names_its_holder_and_is_exclusive(tmp_path):
    # flock binds to an open file description: a second open() conflicts even in-process
    with RunLock(tmp_path):
        with pytest.raises(RunLockedError, match=f"pid {os.getpid()} on .*started"):
            RunLock.check_free(tmp_path)
        with pytest.raises(RunLockedError, match=f"pid {os.getpid()}"):
            RunLock(tmp_path).acquire()
    RunLock.check_free(tmp_path)
    RunLock(tmp_path).acquire().release()


def test_resume_of_a_finished_run_touches_nothing(run_copy, pendulum_yaml, capsys):
    import train as train_cli

    before = _state(run_copy)
    time.sleep(0.01)
    assert train_cli.main(_cli(run_copy, pendulum_yaml, "--resume")) == 0
    assert "finished" in capsys.readouterr().out
    assert _state(run_copy) == before
    assert sorted(os.listdir(run_copy)) == sorted(
        {Path(p).parts[0] for p in before} | {"checkpoints"})
    with pytest.raises(RunFinished, match="2048 of 2048"):
        train(pendulum_config(run_copy.parents[2], pendulum_yaml, resume=True))


@pytest.mark.parametrize("damage", [
    ("checkpoints/ckpt_2048_vecnormalize.json", b"{not json"),
    ("checkpoints/ckpt_2048_vecnormalize.json", b'{"format": "slope_env.vecnormalize/1"}'),
    ("checkpoints/ckpt_2048_state.npz", b"PK\x03\x04 truncated"),
    ("checkpoints/latest.json", b"{\"timesteps\": 2048}"),
    ("checkpoints/latest.json", b"[1, 2"),
    ("checkpoints/latest.json", b'{"timesteps": 2048, "model": "../../x.zip", "evaluations": []}'),
    ("config.yml", b"env_id: [unclosed"),
    ("config.yml", b"algo: ppo\n"),
    ("config.yml", b"env_id: Pendulum-v1\nhyperparams: {Pendulum-v1: {n_envs: many}}\n"),
])
def test_damaged_checkpoint_files_give_a_clear_error_and_touch_nothing(
        run_copy, pendulum_yaml, capsys, damage):
    import train as train_cli

    name, content = damage
    (run_copy / name).write_bytes(content)
    before = _state(run_copy)
    assert train_cli.main(_cli(run_copy, pendulum_yaml, "--resume", "--timesteps", "4096")) == 2
    err = capsys.readouterr().err
    assert "error" in err and ("damaged" in err or "foreign" in err or "n_envs" in err), err
    assert "Traceback" not in err
    assert _state(run_copy) == before


def test_a_missing_checkpoint_state_is_refused(run_copy, pendulum_yaml):
    (run_copy / "checkpoints" / "ckpt_2048_state.npz").unlink()
    with pytest.raises(ModelLoadError, match="state.npz is missing"):
        train(pendulum_config(run_copy.parents[2], pendulum_yaml, resume=True,
                              total_timesteps=4096))


def test_interrupted_final_save_leaves_the_old_files(run_copy, pendulum_yaml, monkeypatch):
    """A kill in the middle of writing model.zip (or the PNG) leaves the old complete file."""
    cfg = pendulum_config(run_copy.parents[2], pendulum_yaml, resume=True, total_timesteps=3072)
    old = {n: (run_copy / n).read_bytes() for n in ("model.zip", "learning_curve.png")}
    real_save = trainer.save_final

    def killed_while_saving(model, *args):
        def half(path, *a, **k):
            Path(path).write_bytes(b"PK half a zip")
            raise KeyboardInterrupt
        monkeypatch.setattr(model, "save", half)
        real_save(model, *args)

    monkeypatch.setattr(trainer, "save_final", killed_while_saving)
    with pytest.raises(KeyboardInterrupt):
        train(cfg)
    for name, blob in old.items():
        assert (run_copy / name).read_bytes() == blob
    assert not [p for p in run_copy.iterdir() if ".tmp" in p.name]
    # the statistics were already replaced: the pair is caught, and a resume finishes it
    with pytest.raises(ModelLoadError, match="belongs to step 3072 but model.zip to step 2048"):
        load_trained_agent(run_copy)
    monkeypatch.setattr(trainer, "save_final", real_save)
    train(cfg)
    assert load_trained_agent(run_copy).model.num_timesteps == 3072


def test_a_model_without_its_statistics_is_refused(run_copy, tmp_path):
    alone = tmp_path / "alone"
    alone.mkdir()
    shutil.copy(run_copy / "model.zip", alone / "model.zip")
    env = gym.make("Pendulum-v1")
    with pytest.raises(ModelLoadError, match="no config.yml.*--no-normalization"):
        load_trained_agent(alone / "model.zip", env)
    shutil.copy(run_copy / "config.yml", alone / "config.yml")
    with pytest.raises(ModelLoadError, match="vecnormalize.json is missing"):
        load_trained_agent(alone / "model.zip", env, no_normalization=True)  # config wins
    (alone / "config.yml").unlink()
    agent = load_trained_agent(alone / "model.zip", env, no_normalization=True)
    assert agent.obs_normalizer is None


def test_evaluate_checks_its_arguments_before_any_work(tmp_path, capsys):
    import evaluate

    a_file = tmp_path / "a_file"
    a_file.write_text("x")
    for argv, message in [
        (["--episodes", "0"], "at least 1 episode"),
        (["--episodes", "-3"], "at least 1 episode"),
        (["--env-kwargs", "foo=1"], "foo"),
        (["--output", str(a_file)], "is a file"),
        (["--output", str(a_file / "sub")], "is a file"),
        (["--env", "NoSuchEnv-v0"], "NoSuchEnv"),
    ]:
        start = time.monotonic()
        assert evaluate.main(["--baselines", "greedy_oracle", *argv]) == 2
        err = capsys.readouterr().err
        assert "error" in err and message in err and "Traceback" not in err, (argv, err)
        assert time.monotonic() - start < 20
    assert a_file.read_text() == "x"


def test_config_records_the_algorithm(run_copy):
    import yaml

    config = yaml.safe_load((run_copy / "config.yml").read_text())
    assert config["algo"] == "ppo" and config["train_config"]["algo"] == "ppo"
    latest = json.loads((run_copy / "checkpoints" / "latest.json").read_text())
    assert latest["model"] == "ckpt_2048.zip"


@pytest.mark.parametrize("key, message", [
    ("env/venv:step_wait", "not a data attribute"),
    ("env/venv:__class__", "not a data attribute"),
    ("env/venv.nowhere:x", "does not fit this env"),
    ("model/policy", "unknown model entry"),
])
def test_a_tampered_state_file_cannot_reach_methods_or_the_model(run_copy, pendulum_yaml, key,
                                                                 message):
    import numpy as np

    path = run_copy / "checkpoints" / "ckpt_2048_state.npz"
    with np.load(path, allow_pickle=False) as npz:
        arrays = {k: npz[k] for k in npz.files}
    arrays[key] = np.zeros(3)
    with open(path, "wb") as fh:
        np.savez(fh, **arrays)
    with pytest.raises(ModelLoadError, match=message):
        train(pendulum_config(run_copy.parents[2], pendulum_yaml, resume=True,
                              total_timesteps=4096))


def test_resume_with_a_larger_budget_records_it(run_copy, pendulum_yaml):
    import yaml

    train(pendulum_config(run_copy.parents[2], pendulum_yaml, resume=True,
                          total_timesteps=3072))
    config = yaml.safe_load((run_copy / "config.yml").read_text())
    assert config["n_timesteps"] == 3072
    assert config["hyperparams"]["Pendulum-v1"]["n_timesteps"] == 3072
    with pytest.raises(RunFinished, match="3072 of 3072"):  # and it is now finished
        train(pendulum_config(run_copy.parents[2], pendulum_yaml, resume=True))
