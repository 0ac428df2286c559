"""Damaged files and unwritable folders: each is one line on stderr naming the file (or the
flag) and what is wrong, exit code 2, no traceback, nothing in the folder changed; a full
disk leaves a run that ``--resume`` finishes."""

from __future__ import annotations

import errno
import hashlib
import io
import json
import os
import shutil
import zipfile
from pathlib import Path

import numpy as np
import pytest
from agent_helpers import max_difference, policy_parameters

import benchmark
import evaluate
import train
from agents.datasets import main as datasets_main

RUN = ("ppo", "Pendulum-v1", "seed_0")


def snapshot(folder: Path) -> dict[str, str]:
    """Every file below ``folder`` and its content's hash (the lock file's pid aside)."""
    return {str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob("*")) if p.is_file() and p.name != ".lock"}


def one_error_line(err: str, prefix: str) -> str:
    err = err.strip()
    assert "Traceback" not in err and "\n" not in err, err
    assert err.startswith(prefix), err
    return err


# ---------------------------------------------------------------------------- damage
def _zip_data(run: Path, change) -> None:
    path = run / "checkpoints" / "ckpt_2048.zip"
    with zipfile.ZipFile(path) as z:
        members = {n: z.read(n) for n in z.namelist()}
    data = json.loads(members["data"])
    change(data)
    members["data"] = json.dumps(data).encode()
    with zipfile.ZipFile(path, "w") as z:
        for name, blob in members.items():
            z.writestr(name, blob)


def _state(run: Path, change) -> None:
    path = run / "checkpoints" / "ckpt_2048_state.npz"
    with np.load(path, allow_pickle=False) as npz:
        arrays = {k: npz[k] for k in npz.files}
    meta = json.loads(str(arrays["meta"]))
    change(arrays, meta)
    arrays["meta"] = np.array(json.dumps(meta))
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    path.write_bytes(buf.getvalue())


def _reshape_env_array(arrays, meta):
    key = next(k for k, v in arrays.items() if k.startswith("env/") and v.size > 1)
    arrays[key] = np.zeros(arrays[key].size + 3, dtype=arrays[key].dtype)


def _string_env_value(arrays, meta):
    key = next(k for k, v in meta["env_values"].items()
               if "value" in v and isinstance(v["value"], (int, float))
               and not isinstance(v["value"], bool))
    meta["env_values"][key] = {"value": "seven"}


def _config(run: Path, change) -> None:
    path = run / "config.yml"
    import yaml

    record = yaml.safe_load(path.read_text())
    change(record)
    path.write_text(yaml.safe_dump(record, sort_keys=False))


def _policy_kwargs(text):
    def change(record):
        record["hyperparams"]["Pendulum-v1"]["policy_kwargs"] = text
    return change


def _hp(key, value):
    def change(record):
        record["hyperparams"]["Pendulum-v1"][key] = value
    return change


def _env_kwargs(kwargs):
    def change(record):
        record["env_kwargs"] = kwargs
    return change


def _duplicate_key(run: Path) -> None:
    path = run / "config.yml"
    path.write_text(path.read_text() + "seed: 7\n")


RESUME_DAMAGE = {
    # model.zip's JSON data values of the wrong kind
    "data num_timesteps a string": lambda r: _zip_data(r, lambda d: d.update(num_timesteps="2048")),
    "data n_steps a string": lambda r: _zip_data(r, lambda d: d.update(n_steps="many")),
    "data use_sde a number": lambda r: _zip_data(r, lambda d: d.update(use_sde=1)),
    "data gamma null": lambda r: _zip_data(r, lambda d: d.update(gamma=None)),
    # odd state.npz entries
    "state env array of another shape": lambda r: _state(r, _reshape_env_array),
    "state env value a string": lambda r: _state(r, _string_env_value),
    "state rollout obs of another shape": lambda r: _state(
        r, lambda a, m: a.update({"model/_last_obs": np.zeros((3, 3), np.float32)})),
    "state torch rng floats": lambda r: _state(
        r, lambda a, m: a.update({"rng/torch": np.zeros(7, np.float64)})),
    # config.yml env_kwargs the env cannot take
    "config env_kwargs unknown": lambda r: _config(r, _env_kwargs({"nosuch": 1})),
    "config env_kwargs model": lambda r: _config(r, _env_kwargs({"model": "TractionModel"})),
    "config env_kwargs num_envs": lambda r: _config(r, _env_kwargs({"num_envs": 3})),
    # policy_kwargs and classes
    "policy_kwargs nested past the parser": lambda r: _config(r, _policy_kwargs("-" * 9000 + "1")),
    "policy_kwargs longer than the limit": lambda r: _config(r, _policy_kwargs("[" * 20000)),
    "policy_kwargs deep lists": lambda r: _config(r, _policy_kwargs("[" * 150 + "]" * 150 + "x")),
    "activation_fn a string": lambda r: _config(r, _policy_kwargs("dict(activation_fn='relu')")),
    "optimizer_class a string": lambda r: _config(r, _policy_kwargs(
        "dict(optimizer_class='Adam')")),
    "rollout_buffer_class a string": lambda r: _config(r, _hp("rollout_buffer_class",
                                                             "RolloutBuffer")),
    "config duplicate key": _duplicate_key,
}


@pytest.fixture
def damaged_copy(tmp_path, pendulum_run) -> Path:
    out = tmp_path / "runs"
    shutil.copytree(pendulum_run.parents[2], out)
    (out / "ppo" / "Pendulum-v1" / "seed_0" / "model.zip").unlink()  # unfinished: resumable
    return out


@pytest.mark.parametrize("damage", list(RESUME_DAMAGE), ids=list(RESUME_DAMAGE))
def test_a_damaged_run_folder_is_refused_before_resuming(damage, damaged_copy, pendulum_yaml,
                                                         capsys):
    run = damaged_copy.joinpath(*RUN)
    RESUME_DAMAGE[damage](run)
    before = snapshot(damaged_copy)
    argv = ["--env", "Pendulum-v1", "--output", str(damaged_copy), "--hyperparams",
            str(pendulum_yaml), "--resume", "--timesteps", "4096", "--eval-freq", "1024",
            "--eval-episodes", "2", "--checkpoint-freq", "1024", "--no-progress",
            "--no-tensorboard"]
    assert train.main(argv) == 2
    err = one_error_line(capsys.readouterr().err, "train.py: error: ")
    assert str(run) in err, err  # names the file
    assert snapshot(damaged_copy) == before


def test_evaluate_refuses_a_model_whose_data_is_of_the_wrong_kind(damaged_copy, capsys,
                                                                   tmp_path):
    run = damaged_copy.joinpath(*RUN)
    _zip_data(run, lambda d: d.update(n_steps="many"))
    with pytest.raises(Exception, match="'n_steps' is a string"):
        from agents.runs.loading import load_trained_agent
        load_trained_agent(run / "checkpoints" / "ckpt_2048.zip", no_normalization=False)


def test_a_duplicate_key_in_a_hyperparameter_file_is_refused(tmp_path, pendulum_yaml, capsys):
    hp = tmp_path / "hp.yml"
    hp.write_text(pendulum_yaml.read_text() + "  n_envs: 2\n")
    out = tmp_path / "out"
    assert train.main(["--env", "Pendulum-v1", "--hyperparams", str(hp), "--output", str(out),
                       "--no-progress", "--no-tensorboard"]) == 2
    err = one_error_line(capsys.readouterr().err, "train.py: error: ")
    assert str(hp) in err and "'n_envs' is given twice" in err
    assert not out.exists()


# ---------------------------------------------------------------------------- sweep folders
SWEEP_DAMAGE = {
    "ledger record a list": ("trials/baselines__SlopeTraction-v0.json", "[1, 2]"),
    "ledger record a string": ("trials/baselines__SlopeTraction-v0.json", '"done"'),
    "sweeps.json an object": ("sweeps.json", '{"started": "then"}'),
    "sweeps.json cut short": ("sweeps.json", '[{"started": '),
    "matrix.json a list": ("matrix.json", "[]"),
}


@pytest.mark.parametrize("damage", list(SWEEP_DAMAGE), ids=list(SWEEP_DAMAGE))
def test_a_damaged_sweep_folder_is_refused(damage, tmp_path, capsys):
    out = tmp_path / "sweep"
    name, text = SWEEP_DAMAGE[damage]
    (out / name).parent.mkdir(parents=True)
    (out / name).write_text(text)
    before = snapshot(out)
    for extra in (["--gather-only"], []):  # before Ray starts, too
        assert benchmark.main(["--quick", "--tasks", "SlopeTraction-v0", "--output", str(out),
                               *extra]) == 2
        err = one_error_line(capsys.readouterr().err, "benchmark.py: error: ")
        assert str(out / name) in err, err
        assert snapshot(out) == before


# ---------------------------------------------------------------------------- read-only folders
@pytest.fixture
def read_only(monkeypatch, tmp_path):
    """Every creation of a file or folder below the returned folder fails with EACCES, as
    on a read-only folder (the tests run as root, whom chmod does not stop)."""
    folder = tmp_path / "read_only"
    folder.mkdir()
    real_open, real_mkdir = os.open, os.mkdir

    def inside(path) -> bool:
        return Path(os.path.abspath(os.fspath(path))).is_relative_to(folder)

    def guarded_open(path, flags, *args, **kwargs):
        if inside(path) and flags & (os.O_WRONLY | os.O_RDWR | os.O_CREAT):
            raise PermissionError(errno.EACCES, "Permission denied", os.fspath(path))
        return real_open(path, flags, *args, **kwargs)

    def guarded_mkdir(path, *args, **kwargs):
        if inside(path):
            raise PermissionError(errno.EACCES, "Permission denied", os.fspath(path))
        return real_mkdir(path, *args, **kwargs)

    monkeypatch.setattr(os, "open", guarded_open)
    monkeypatch.setattr(os, "mkdir", guarded_mkdir)
    return folder


READ_ONLY = {
    "train": (train.main, "train.py: error: --output",
              ["--output", "{ro}", "--no-progress", "--no-tensorboard"]),
    "evaluate": (evaluate.main, "evaluate.py: error: --output",
                 ["--baselines", "random", "--episodes", "1", "--output", "{ro}/eval"]),
    "benchmark": (benchmark.main, "benchmark.py: error: --output",
                  ["--quick", "--tasks", "SlopeTraction-v0", "--output", "{ro}/sweep"]),
    "datasets": (datasets_main, "python -m agents.datasets: error: --datasets-path",
                 ["--dataset-id", "slope_env/test/ro-v0", "--episodes", "1",
                  "--datasets-path", "{ro}/datasets"]),
}


@pytest.mark.parametrize("cli", list(READ_ONLY))
def test_a_read_only_output_folder_is_one_line(cli, read_only, capsys):
    main, prefix, argv = READ_ONLY[cli]
    assert main([a.format(ro=read_only) for a in argv]) == 2
    err = one_error_line(capsys.readouterr().err, prefix)
    assert "Permission denied" in err and str(read_only) in err
    assert list(read_only.iterdir()) == []


# ---------------------------------------------------------------------------- a full disk
@pytest.mark.parametrize("full_at", [0, 1024])
def test_a_full_disk_leaves_a_run_that_resume_finishes(full_at, tmp_path, pendulum_yaml,
                                                       monkeypatch, capsys):
    """The disk fills while checkpoint ``full_at`` is written: one line, exit 2; the folder
    keeps ``latest.json`` of the checkpoint before (none for the first), and ``--resume``
    finishes the run with the parameters of an uninterrupted one."""
    import agents.training.checkpoints as checkpoints

    real = checkpoints.atomic_write

    def full(path, write):
        if Path(path).name == f"ckpt_{full_at}_state.npz":
            raise OSError(errno.ENOSPC, "No space left on device", str(path))
        return real(path, write)

    monkeypatch.setattr(checkpoints, "atomic_write", full)
    out = tmp_path / "runs"
    argv = ["--env", "Pendulum-v1", "--output", str(out), "--hyperparams", str(pendulum_yaml),
            "--timesteps", "3072", "--eval-freq", "1024", "--eval-episodes", "2",
            "--checkpoint-freq", "1024", "--no-progress", "--no-tensorboard"]
    assert train.main(argv) == 2
    err = one_error_line(capsys.readouterr().err, "train.py: error: ")
    assert "No space left on device" in err and f"ckpt_{full_at}_state.npz" in err
    run = out.joinpath(*RUN)
    latest = run / "checkpoints" / "latest.json"
    if full_at == 0:
        assert not latest.exists() and (run / "config.yml").is_file()
    else:
        assert json.loads(latest.read_text())["timesteps"] == full_at - 1024
    assert not list(run.rglob("*.tmp*"))  # no temporary file left behind

    monkeypatch.setattr(checkpoints, "atomic_write", real)  # space freed
    assert train.main([*argv, "--resume"]) == 0
    import yaml

    record = yaml.safe_load((run / "config.yml").read_text())
    assert (run / "model.zip").is_file()
    assert record["n_timesteps"] == 3072 and record["trained_timesteps"] == 3072
    straight = tmp_path / "straight"
    assert train.main([*argv[:3], str(straight), *argv[4:]]) == 0
    assert max_difference(policy_parameters(run),
                          policy_parameters(straight.joinpath(*RUN))) == 0.0
