"""Malicious model folders, checkpoints and configs: nothing runs, the error says what to do.

Each payload, when unpickled, creates a marker file (``open(marker, "w")`` through
``__reduce__``); every test asserts the marker never appears. The project's own files
still load and predict exactly as SB3's own (unsafe) loader reads them.
"""

from __future__ import annotations

import base64
import hashlib
import json
import pickle
import shutil
import zipfile
from pathlib import Path

import cloudpickle
import gymnasium as gym
import numpy as np
import pytest
from agent_helpers import pendulum_config

from agents.runs.files import ModelLoadError
from agents.runs.loading import load_trained_agent
from agents.training.trainer import train


class Payload:
    """Unpickling this creates ``marker``: a stand-in for any code an attacker would run."""

    def __init__(self, marker: Path):
        self.marker = str(marker)

    def __reduce__(self):
        return (open, (self.marker, "w"))


def _digest(folder: Path) -> dict:
    return {p.relative_to(folder): (hashlib.sha256(p.read_bytes()).hexdigest(),
                                    p.stat().st_mtime_ns)
            for p in sorted(folder.rglob("*")) if p.is_file()}


def _inject(zip_path: Path, entries: dict[str, object]) -> None:
    """Rewrite ``zip_path`` with ``entries`` as cloudpickled ``:serialized:`` data entries."""
    with zipfile.ZipFile(zip_path) as z:
        members = {n: z.read(n) for n in z.namelist()}
    data = json.loads(members["data"])
    for key, obj in entries.items():
        # the genuine entry's description kept, its pickle swapped: what an attacker would do
        entry = data[key] if isinstance(data.get(key), dict) else {":type:": "<class 'dict'>"}
        entry[":serialized:"] = base64.b64encode(cloudpickle.dumps(obj)).decode()
        data[key] = entry
    members["data"] = json.dumps(data).encode()
    with zipfile.ZipFile(zip_path, "w") as z:
        for name, blob in members.items():
            z.writestr(name, blob)


@pytest.fixture
def run_copy(tmp_path, pendulum_run) -> Path:
    out = tmp_path / "runs"
    shutil.copytree(pendulum_run.parents[2], out)
    return out / "ppo" / "Pendulum-v1" / "seed_0"


@pytest.fixture
def obs() -> np.ndarray:
    env = gym.make("Pendulum-v1")
    return np.stack([env.reset(seed=s)[0] for s in range(16)])


def test_own_files_load_as_sb3_itself_reads_them(pendulum_run, obs):
    """Our data-only loader gives the same policy and normalisation as SB3's unpickling one."""
    from stable_baselines3 import PPO

    agent = load_trained_agent(pendulum_run)
    reference = PPO.load(pendulum_run / "model.zip")  # our own file: safe to unpickle here
    stats = json.loads((pendulum_run / "vecnormalize.json").read_text())
    normalised = agent.normalize(obs)
    expected = np.clip((obs - np.array(stats["obs_rms"]["mean"]))
                       / np.sqrt(np.array(stats["obs_rms"]["var"]) + stats["epsilon"]),
                       -stats["clip_obs"], stats["clip_obs"]).astype(np.float32)
    np.testing.assert_array_equal(normalised, expected)
    a1, _ = agent.predict(obs, deterministic=True)
    a2, _ = reference.predict(normalised, deterministic=True)
    np.testing.assert_array_equal(a1, a2)


def test_pickled_vecnormalize_beside_a_genuine_model_is_never_unpickled(run_copy, tmp_path,
                                                                        capsys):
    import evaluate

    marker = tmp_path / "marker"
    (run_copy / "vecnormalize.json").unlink()
    (run_copy / "vecnormalize.pkl").write_bytes(pickle.dumps(Payload(marker)))
    with pytest.raises(ModelLoadError, match="vecnormalize.json is missing"):
        load_trained_agent(run_copy / "model.zip")
    out = tmp_path / "report"
    # evaluate.py scores SlopeTraction envs only: refused before the model is read
    assert evaluate.main(["--env", "Pendulum-v1", "--model", str(run_copy / "model.zip"),
                          "--output", str(out), "--episodes", "1"]) == 2
    assert "not a SlopeTraction env" in capsys.readouterr().err
    assert not marker.exists() and not out.exists()


def test_serialized_entries_of_a_genuine_model_are_ignored_and_rebuilt(run_copy, tmp_path,
                                                                       pendulum_run, obs):
    marker = tmp_path / "marker"
    keys = ["observation_space", "action_space", "policy_class", "lr_schedule", "clip_range",
            "learning_rate", "_last_obs", "ep_info_buffer", "policy_kwargs"]
    _inject(run_copy / "model.zip", {k: Payload(marker) for k in keys})
    agent = load_trained_agent(run_copy / "model.zip")
    genuine = load_trained_agent(pendulum_run / "model.zip")
    assert not marker.exists()
    np.testing.assert_array_equal(agent.predict(obs)[0], genuine.predict(obs)[0])


def test_an_unknown_serialized_entry_is_refused_undecoded(run_copy, tmp_path):
    marker = tmp_path / "marker"
    _inject(run_copy / "model.zip", {"surprise": Payload(marker)})
    with pytest.raises(ModelLoadError, match="'surprise' is a pickled Python object"):
        load_trained_agent(run_copy / "model.zip")
    assert not marker.exists()


SLOPE_YAML = """\
SlopeTraction-v0:
  n_envs: 4
  n_timesteps: 256
  policy: 'MlpPolicy'
  normalize: "dict(norm_obs=True, norm_reward=True)"
  n_steps: 64
  batch_size: 128
  n_epochs: 1
  policy_kwargs: "dict(activation_fn=nn.ReLU, net_arch=dict(pi=[8], vf=[8]))"
"""


def test_evaluate_cli_scores_a_tampered_model_as_the_genuine_one(tmp_path):
    """A SlopeTraction model whose every pickle is a payload scores exactly as the genuine."""
    import evaluate

    hp = tmp_path / "ppo.yml"
    hp.write_text(SLOPE_YAML)
    genuine = train(pendulum_config(tmp_path / "runs", hp, env_id="SlopeTraction-v0",
                                    eval_freq=10**6, n_eval_episodes=1,
                                    checkpoint_freq=10**6))
    tampered = tmp_path / "tampered"
    shutil.copytree(genuine, tampered)
    marker = tmp_path / "marker"
    _inject(tampered / "model.zip", {k: Payload(marker) for k in (
        "observation_space", "action_space", "policy_class", "policy_kwargs", "lr_schedule")})
    scores = []
    for run in (genuine, tampered):
        out = tmp_path / f"report_{run.name}"
        assert evaluate.main(["--model", str(run), "--output", str(out), "--episodes", "2",
                              "--quick",  # the coarse policy map: the same check, quicker
                              "--baselines", "greedy_oracle", "untuned"]) == 0
        scores.append(json.loads((out / "report.json").read_text())["agents"]["ppo"])
    assert not marker.exists()
    assert scores[0]["normalized_score"] == scores[1]["normalized_score"]
    assert scores[0]["policy_map"] == scores[1]["policy_map"]


def _resume_cfg(run_copy: Path, pendulum_yaml: Path):
    return pendulum_config(run_copy.parents[2], pendulum_yaml, resume=True,
                           total_timesteps=4096)


def test_resume_refuses_a_pickled_checkpoint_statistics_file(run_copy, tmp_path,
                                                             pendulum_yaml):
    marker = tmp_path / "marker"
    ckpt = run_copy / "checkpoints"
    (ckpt / "ckpt_2048_vecnormalize.json").unlink()
    (ckpt / "ckpt_2048_vecnormalize.pkl").write_bytes(pickle.dumps(Payload(marker)))
    before = _digest(run_copy)
    with pytest.raises(ModelLoadError, match="statistics not found"):
        train(_resume_cfg(run_copy, pendulum_yaml))
    assert not marker.exists()
    assert _digest(run_copy) == before


def test_resume_ignores_serialized_payloads_in_the_checkpoint_zip(run_copy, tmp_path,
                                                                   pendulum_yaml):
    marker = tmp_path / "marker"
    _inject(run_copy / "checkpoints" / "ckpt_2048.zip",
            {"clip_range": Payload(marker), "_last_obs": Payload(marker),
             "observation_space": Payload(marker)})
    train(_resume_cfg(run_copy, pendulum_yaml))
    assert not marker.exists()
    assert json.loads((run_copy / "checkpoints" / "latest.json").read_text())["timesteps"] == 4096


ESCAPE = "dict(net_arch=[8]) if nn.functional.torch.os.system('touch {m}')==0 else dict()"


def test_eval_escape_in_a_hyperparams_yaml(tmp_path, capsys):
    import train as train_cli

    marker = tmp_path / "marker"
    hp = tmp_path / "evil.yml"
    hp.write_text(f'Pendulum-v1:\n  n_envs: 1\n  n_timesteps: 256\n  policy_kwargs: '
                  f'"{ESCAPE.format(m=marker)}"\n')
    out = tmp_path / "runs"
    assert train_cli.main(["--env", "Pendulum-v1", "--hyperparams", str(hp), "--output",
                           str(out), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert "policy_kwargs" in err and "not allowed" in err
    assert not marker.exists() and not out.exists()


def test_eval_escape_in_a_runs_config_for_resume(run_copy, tmp_path, pendulum_yaml, capsys):
    import yaml

    import train as train_cli

    marker = tmp_path / "marker"
    config = yaml.safe_load((run_copy / "config.yml").read_text())
    config["hyperparams"]["Pendulum-v1"]["policy_kwargs"] = ESCAPE.format(m=marker)
    (run_copy / "config.yml").write_text(yaml.safe_dump(config))
    before = _digest(run_copy)
    assert train_cli.main(["--env", "Pendulum-v1", "--output", str(run_copy.parents[2]),
                           "--resume", "--timesteps", "4096", "--no-progress"]) == 2
    assert "policy_kwargs" in capsys.readouterr().err
    assert not marker.exists()
    assert _digest(run_copy) == before
    with pytest.raises(ModelLoadError, match="policy_kwargs"):  # and when evaluating it
        load_trained_agent(run_copy)
    assert not marker.exists()


def test_a_pickle_in_policy_pth_is_refused_by_the_tensor_only_reader(run_copy, tmp_path):
    import io

    import torch

    marker = tmp_path / "marker"
    path = run_copy / "model.zip"
    with zipfile.ZipFile(path) as z:
        members = {n: z.read(n) for n in z.namelist()}
    buffer = io.BytesIO()
    torch.save({"payload": Payload(marker)}, buffer)
    members["policy.pth"] = buffer.getvalue()
    with zipfile.ZipFile(path, "w") as z:
        for name, blob in members.items():
            z.writestr(name, blob)
    with pytest.raises(ModelLoadError, match="could not be loaded"):
        load_trained_agent(path)
    assert not marker.exists()


@pytest.mark.parametrize("named", ["planted", "this"])
def test_a_module_named_by_the_zip_env_entry_is_never_imported(run_copy, tmp_path, monkeypatch,
                                                              obs, pendulum_run, named):
    """SB3 builds the model on the zip's plain-JSON ``"env"`` when the caller gives none, and
    ``gymnasium.make("pkg.mod:Env")`` imports ``pkg.mod``: a module shipped beside the run,
    or any installed one (``this`` prints the Zen). The loader never lets it."""
    import sys

    marker = tmp_path / "marker"
    (tmp_path / "planted.py").write_text(f"open({str(marker)!r}, 'w').close()\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.delitem(sys.modules, named, raising=False)
    model_zip = run_copy / "model.zip"
    with zipfile.ZipFile(model_zip) as z:
        members = {n: z.read(n) for n in z.namelist()}
    data = json.loads(members["data"])
    data["env"] = f"{named}:Pendulum-v1"
    members["data"] = json.dumps(data).encode()
    with zipfile.ZipFile(model_zip, "w") as z:
        for name, blob in members.items():
            z.writestr(name, blob)
    agent = load_trained_agent(model_zip)  # env=None: the API default
    assert named not in sys.modules and not marker.exists()
    assert agent.model.get_env() is None
    genuine = load_trained_agent(pendulum_run / "model.zip")
    np.testing.assert_array_equal(agent.predict(obs)[0], genuine.predict(obs)[0])
