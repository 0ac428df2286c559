"""What a received run folder cannot change on ``train.py --resume``: the table cache's
folder (``config.yml``'s ``env_kwargs.cache_dir``) and the env's settings (a state file
that sets ``max_episode_steps`` or the normalisation's ``gamma``, or adds a name a wrapper
forwards such as ``weight``). Each is refused with one line, before the folder is written."""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path

import numpy as np
import pytest
import yaml
from agent_helpers import StopAt, pendulum_config

import train as train_cli
from agents.runs.files import ModelLoadError
from agents.training.trainer import train

SLOPE_YAML = {"SlopeTraction-v0": {
    "n_envs": 4, "n_timesteps": 1024, "policy": "MlpPolicy",
    "normalize": "dict(norm_obs=True, norm_reward=True)", "n_steps": 32, "batch_size": 64,
    "n_epochs": 1, "gamma": 0.2, "policy_kwargs": "dict(net_arch=dict(pi=[8], vf=[8]))"}}
ENV = "venv.venv.venv.venv"  # VecNormalize > VecMonitor > the SB3 adapter > the vector env


def _config(out: Path, hp: Path, **kw):
    return pendulum_config(out, hp, env_id="SlopeTraction-v0", total_timesteps=1024,
                           eval_freq=10**6, n_eval_episodes=1, checkpoint_freq=256, **kw)


@pytest.fixture(scope="module")
def stopped_run(tmp_path_factory) -> tuple[Path, Path]:
    """A SlopeTraction-v0 run stopped after its checkpoint at step 512: (output, yaml)."""
    tmp = tmp_path_factory.mktemp("stopped")
    hp = tmp / "ppo.yml"
    hp.write_text(yaml.safe_dump(SLOPE_YAML))
    train(_config(tmp / "runs", hp), callbacks=[StopAt(600)])
    return tmp / "runs", hp


@pytest.fixture
def run_copy(stopped_run, tmp_path) -> tuple[Path, Path, Path]:
    out, hp = stopped_run
    shutil.copytree(out, tmp_path / "runs")
    return tmp_path / "runs", hp, tmp_path / "runs" / "ppo" / "SlopeTraction-v0" / "seed_0"


def _files(folder: Path) -> dict:
    return {str(p.relative_to(folder)): (p.read_bytes(), p.stat().st_mtime_ns)
            for p in sorted(folder.rglob("*")) if p.is_file() and p.name != ".lock"}


def _cli(out: Path, hp: Path, *extra: str) -> list[str]:
    return ["--env", "SlopeTraction-v0", "--output", str(out), "--hyperparams", str(hp),
            "--eval-freq", "1000000", "--eval-episodes", "1", "--checkpoint-freq", "256",
            "--no-progress", "--no-tensorboard", "--resume", *extra]


def _plant(run_dir: Path, key: str, value) -> None:
    """Set the state file's ``env_values[key]`` to ``{"value": value}``."""
    path = run_dir / "checkpoints" / "ckpt_512_state.npz"
    with np.load(path, allow_pickle=False) as npz:
        arrays = {k: npz[k] for k in npz.files}
    meta = json.loads(str(arrays["meta"]))
    meta["env_values"][key] = {"value": value}
    arrays["meta"] = np.array(json.dumps(meta))
    with open(path, "wb") as fh:
        np.savez(fh, **arrays)


@pytest.mark.parametrize("key, value, message", [
    (f"{ENV}:max_episode_steps", 3, "max_episode_steps = 3, but the env config.yml builds "
     "has 20"),
    ("venv:gamma", 0.5, "venv.gamma = 0.5, but the env config.yml builds has 0.2"),
    (f"{ENV}:weight", 1.0, "not a data attribute"),
])
def test_a_state_file_cannot_change_the_envs_settings(run_copy, capsys, key, value, message):
    out, hp, run_dir = run_copy
    _plant(run_dir, key, value)
    before = _files(run_dir)
    assert train_cli.main(_cli(out, hp)) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1, err
    assert _files(run_dir) == before


def test_a_state_file_repeating_the_settings_resumes(run_copy):
    out, hp, run_dir = run_copy
    _plant(run_dir, f"{ENV}:max_episode_steps", 20)
    assert train_cli.main(_cli(out, hp)) == 0
    assert (run_dir / "model.zip").is_file()


def test_config_yml_cannot_move_the_table_cache_on_resume(run_copy, tmp_path, capsys):
    out, hp, run_dir = run_copy
    planted = tmp_path / "planted_tables"
    config = yaml.safe_load((run_dir / "config.yml").read_text())
    config["env_kwargs"]["cache_dir"] = str(planted)
    (run_dir / "config.yml").write_text(yaml.safe_dump(config))
    before = _files(run_dir)
    assert train_cli.main(_cli(out, hp)) == 2
    err = capsys.readouterr().err.strip()
    assert "env_kwargs.cache_dir is not taken from a run folder" in err
    assert len(err.splitlines()) == 1
    assert _files(run_dir) == before and not planted.exists()


@pytest.fixture
def fresh_memo():
    from slope_env.envs import table

    table.clear_memory()
    yield
    table.clear_memory()


def test_a_cache_dir_of_the_callers_is_used_and_not_recorded(tmp_path, fresh_memo):
    from slope_env.envs.table import cache_dir

    hp = tmp_path / "ppo.yml"
    hp.write_text(yaml.safe_dump(SLOPE_YAML))
    mine = tmp_path / "my_cache"
    shutil.copytree(cache_dir(), mine)  # the same tables, in a folder of the caller's
    for path in mine.iterdir():
        os.utime(path, ns=(0, 0))
    cfg = _config(tmp_path / "runs", hp, env_kwargs={"cache_dir": str(mine)})
    run_dir = train(cfg, callbacks=[StopAt(600)])
    # the tables were read where the caller said (a load marks a file used)
    assert any(p.stat().st_mtime_ns > 0 for p in mine.glob("response-*.npz"))
    config = yaml.safe_load((run_dir / "config.yml").read_text())
    assert "cache_dir" not in config["env_kwargs"]
    assert "cache_dir" not in config["train_config"]["env_kwargs"]
    cfg.resume = True
    train(cfg)  # resumes, with the caller's cache again
    assert (run_dir / "model.zip").is_file()
    with pytest.raises(ModelLoadError, match="cache_dir"):
        config["env_kwargs"]["cache_dir"] = str(mine)
        (run_dir / "config.yml").write_text(yaml.safe_dump(config))
        cfg.total_timesteps = 2048
        train(cfg)
