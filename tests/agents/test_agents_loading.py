"""A missing, truncated or foreign model file gives a clear error and overwrites nothing."""

import hashlib
import shutil
import zipfile

import gymnasium as gym
import pytest
from agent_helpers import pendulum_config

from agents.runs.files import ModelLoadError
from agents.runs.loading import load_trained_agent
from agents.training.trainer import train


def _digest(folder):
    return {p.relative_to(folder): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob("*")) if p.is_file()}


@pytest.fixture
def bad_models(tmp_path, pendulum_run):
    good = pendulum_run / "model.zip"
    data = good.read_bytes()
    files = {}
    files["truncated"] = tmp_path / "truncated" / "model.zip"
    files["text"] = tmp_path / "text" / "model.zip"
    files["foreign_zip"] = tmp_path / "foreign_zip" / "model.zip"
    for f in files.values():
        f.parent.mkdir()
    files["truncated"].write_bytes(data[: len(data) // 2])
    files["text"].write_text("not a model\n")
    with zipfile.ZipFile(files["foreign_zip"], "w") as z:
        z.writestr("readme.txt", "a zip, but not from stable-baselines3")
    return files


@pytest.mark.parametrize("kind, message", [
    ("truncated", "not a zip archive|damaged|truncated"),
    ("text", "not a zip archive"),
    ("foreign_zip", "not a complete stable-baselines3 model"),
])
def test_bad_files_raise_clear_errors(bad_models, kind, message):
    with pytest.raises(ModelLoadError, match=message):
        load_trained_agent(bad_models[kind])


def test_missing_file(tmp_path):
    with pytest.raises(ModelLoadError, match="not found.*train.py"):
        load_trained_agent(tmp_path / "model.zip")


def test_model_for_another_env(pendulum_run):
    env = gym.make("MountainCarContinuous-v0")  # obs (2,) instead of Pendulum's (3,)
    with pytest.raises(ModelLoadError, match="different env"):
        load_trained_agent(pendulum_run / "model.zip", env)


def test_evaluate_cli_refuses_bad_model_and_writes_nothing(bad_models, tmp_path, capsys):
    import evaluate

    out = tmp_path / "report"
    for path in bad_models.values():
        assert evaluate.main(["--env", "Pendulum-v1", "--model", str(path), "--output",
                              str(out)]) == 2
        assert "error" in capsys.readouterr().err
    assert evaluate.main(["--env", "Pendulum-v1", "--model", str(tmp_path / "missing.zip"),
                          "--output", str(out)]) == 2
    assert not out.exists()


def test_resume_from_truncated_checkpoint_overwrites_nothing(tmp_path, pendulum_run,
                                                             pendulum_yaml):
    out = tmp_path / "runs"
    shutil.copytree(pendulum_run.parents[2], out)
    cfg = pendulum_config(out, pendulum_yaml, resume=True, total_timesteps=4096)
    run_dir = cfg.run_dir()
    ckpt = run_dir / "checkpoints" / "ckpt_2048.zip"
    ckpt.write_bytes(ckpt.read_bytes()[:1000])
    before = _digest(run_dir)
    with pytest.raises(ModelLoadError, match="ckpt_2048.zip"):
        train(cfg)
    assert _digest(run_dir) == before


@pytest.mark.parametrize("fraction", [0.05, 0.3, 0.7, 0.98])
def test_any_truncation_is_caught(tmp_path, pendulum_run, fraction):
    data = (pendulum_run / "model.zip").read_bytes()
    path = tmp_path / "model.zip"
    path.write_bytes(data[: int(len(data) * fraction)])
    with pytest.raises(ModelLoadError):
        load_trained_agent(path)


def test_models_with_the_same_run_folder_name_are_never_merged(pendulum_run, tmp_path):
    """Two runs named seed_0 (two sweeps, two variants): each keeps a row of its own."""
    import shutil

    from agents.evaluation.report import load_models

    copies = []
    for variant in ("a", "b", "c"):
        dest = tmp_path / variant / "Pendulum-v1" / pendulum_run.name
        if variant == "c":  # the folder above seed_0 tells this one from the others
            dest = tmp_path / "c" / "b" / pendulum_run.name
        shutil.copytree(pendulum_run, dest)
        copies.append(dest)
    one = load_models(copies[:1], "Pendulum-v1", {})
    assert list(one) == ["ppo"]
    many = load_models(copies + [copies[0]], "Pendulum-v1", {})
    assert list(many) == [f"ppo_{pendulum_run.name}", f"ppo_Pendulum-v1_{pendulum_run.name}",
                          f"ppo_b_{pendulum_run.name}",
                          f"ppo_Pendulum-v1_{pendulum_run.name}_2"]  # the first one again
    assert all(agent.name == name for name, agent in many.items())
