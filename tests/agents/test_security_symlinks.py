"""Symbolic links inside a received run or sweep folder are refused before anything is
written: no truncation, write or prune lands outside the folder."""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import pytest
from agent_helpers import pendulum_config

from agents.runs.files import ModelLoadError, check_no_symlinks
from agents.runs.lock import RunLock
from agents.sweep.ledger import append_attempt, check_matrix, ledger_path
from agents.sweep.matrix import Matrix
from agents.training.trainer import train
from slope_env.atomic import atomic_write_text


@pytest.fixture
def outside(tmp_path) -> Path:
    """A file outside every folder under test, with known bytes and an old mtime."""
    target = tmp_path / "outside" / "precious.txt"
    target.parent.mkdir()
    target.write_bytes(b"do not touch\n")
    os.utime(target, ns=(1_000_000_000, 1_000_000_000))
    return target


def _untouched(target: Path) -> bool:
    folder = target.parent
    return (target.read_bytes() == b"do not touch\n"
            and target.stat().st_mtime_ns == 1_000_000_000
            and sorted(p.name for p in folder.iterdir()) == [target.name])


@pytest.fixture
def run_copy(tmp_path, pendulum_run) -> Path:
    out = tmp_path / "runs"
    shutil.copytree(pendulum_run.parents[2], out)
    return out / "ppo" / "Pendulum-v1" / "seed_0"


@pytest.mark.parametrize("flag", ["resume", "overwrite"])
def test_a_lock_symlink_is_refused_and_its_target_keeps_its_bytes(run_copy, pendulum_yaml,
                                                                   outside, flag):
    (run_copy / ".lock").unlink(missing_ok=True)
    (run_copy / ".lock").symlink_to(outside)
    cfg = pendulum_config(run_copy.parents[2], pendulum_yaml, total_timesteps=4096,
                          **{flag: True})
    with pytest.raises(ModelLoadError, match=r"\.lock is a symbolic link"):
        train(cfg)
    assert _untouched(outside)


def test_the_lock_itself_never_opens_through_a_link(tmp_path, outside):
    (tmp_path / ".lock").symlink_to(outside)
    with pytest.raises(ModelLoadError, match="symbolic link"):
        RunLock.check_free(tmp_path)
    with pytest.raises(ModelLoadError, match="symbolic link"):
        RunLock(tmp_path).acquire()
    assert _untouched(outside)


@pytest.mark.parametrize("flag", ["resume", "overwrite"])
def test_a_checkpoints_symlink_is_refused(run_copy, pendulum_yaml, tmp_path, flag):
    elsewhere = tmp_path / "elsewhere"
    shutil.move(run_copy / "checkpoints", elsewhere)
    (run_copy / "checkpoints").symlink_to(elsewhere, target_is_directory=True)
    before = {p.name: (p.read_bytes(), p.stat().st_mtime_ns) for p in elsewhere.iterdir()}
    cfg = pendulum_config(run_copy.parents[2], pendulum_yaml, total_timesteps=4096,
                          keep_checkpoints=1, **{flag: True})
    with pytest.raises(ModelLoadError, match=r"checkpoints is a symbolic link"):
        train(cfg)
    assert {p.name: (p.read_bytes(), p.stat().st_mtime_ns) for p in elsewhere.iterdir()} == before


def test_a_link_in_the_run_path_is_refused(tmp_path, pendulum_yaml):
    """``<output>/<algo>/<env>/seed_N`` itself must not lead out of ``--output``."""
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    out = tmp_path / "runs"
    (out / "ppo" / "Pendulum-v1").mkdir(parents=True)
    (out / "ppo" / "Pendulum-v1" / "seed_0").symlink_to(elsewhere, target_is_directory=True)
    with pytest.raises(ModelLoadError, match="seed_0 is a symbolic link"):
        train(pendulum_config(out, pendulum_yaml, overwrite=True))
    assert list(elsewhere.iterdir()) == []
    # the --output folder itself may be a link (a run tree on another disk): the user's choice
    linked = tmp_path / "linked_runs"
    linked.symlink_to(elsewhere, target_is_directory=True)
    check_no_symlinks(linked / "ppo" / "Pendulum-v1" / "seed_0", base=linked)


def test_an_attempts_symlink_is_refused(tmp_path, outside):
    key = "baselines/SlopeTraction-v0"
    path = ledger_path(tmp_path, key).with_suffix(".attempts")
    path.parent.mkdir(parents=True)
    path.symlink_to(outside)
    with pytest.raises(ModelLoadError, match=r"\.attempts is a symbolic link"):
        append_attempt(tmp_path, key, "1.0 pid 1\n")
    assert _untouched(outside)


@pytest.mark.parametrize("entry", ["trials", "runs", "matrix.json", "trials/x.attempts"])
def test_a_sweep_folder_with_a_link_inside_is_refused(tmp_path, outside, entry):
    out = tmp_path / "sweep"
    (out / "trials").mkdir(parents=True)
    link = out / entry
    link.unlink(missing_ok=True) if not link.is_dir() else shutil.rmtree(link)
    link.symlink_to(outside if "." in entry else outside.parent,
                    target_is_directory="." not in entry)
    m = Matrix(algorithms=["ppo"], tasks=["SlopeTraction-v0"], seeds=[0],
               timesteps={"ppo": 2048}, n_episodes=5, n_blocks=5)
    for overwrite in (False, True):
        with pytest.raises(ModelLoadError, match="is a symbolic link"):
            check_matrix(m, out, overwrite=overwrite)
    assert _untouched(outside)


def test_the_atomic_writer_replaces_a_link_at_the_destination(tmp_path, outside):
    """A link at the destination is replaced by the new file, never written through."""
    dest = tmp_path / "folder" / "config.yml"
    dest.parent.mkdir()
    dest.symlink_to(outside)
    atomic_write_text(dest, "new\n")
    assert not dest.is_symlink() and dest.read_text() == "new\n"
    assert _untouched(outside)
