"""Zip bombs: a model zip or state npz whose members would inflate beyond the stated limits
is refused from its directory alone, before anything is inflated (fast, small memory)."""

from __future__ import annotations

import resource
import shutil
import time
import zipfile
from pathlib import Path

import pytest

from agents.runs import loading
from agents.runs.files import ModelLoadError
from agents.runs.loading import load_trained_agent, read_model_data
from agents.training.checkpoints import read_train_state

MiB = 2**20


def _stream(archive: zipfile.ZipFile, name: str, n_mib: int, byte: bytes = b" ") -> None:
    """A highly compressible member written 1 MiB at a time (the test never holds it)."""
    chunk = byte * MiB
    with archive.open(name, "w", force_zip64=True) as fh:
        for _ in range(n_mib):
            fh.write(chunk)


def _bomb(path: Path, genuine: Path, member: str, n_mib: int) -> Path:
    """``genuine``'s members, with ``member`` replaced by ``n_mib`` MiB of one byte."""
    with zipfile.ZipFile(genuine) as src, zipfile.ZipFile(path, "w",
                                                          zipfile.ZIP_DEFLATED) as dst:
        for info in src.infolist():
            if info.filename != member:
                dst.writestr(info.filename, src.read(info.filename))
        _stream(dst, member, n_mib)
    return path


@pytest.fixture
def run_copy(tmp_path, pendulum_run) -> Path:
    out = tmp_path / "runs"
    shutil.copytree(pendulum_run.parents[2], out)
    return out / "ppo" / "Pendulum-v1" / "seed_0"


@pytest.mark.parametrize(("member", "n_mib", "match"), [
    ("data", 17, r"member 'data' inflates to \d+ bytes, above the limit of 16777216"),
    ("policy.pth", 40, r"member 'policy.pth' inflates \d+-fold"),
])
def test_a_zip_bomb_is_refused_before_anything_is_inflated(run_copy, member, n_mib, match,
                                                           monkeypatch):
    model = run_copy / "model.zip"
    bomb = _bomb(run_copy / "bomb.zip", model, member, n_mib)
    assert bomb.stat().st_size < 1 * MiB
    shutil.move(bomb, model)
    # nothing may read a member: SB3's loader and zipfile's own reads are never reached
    monkeypatch.setattr(zipfile.ZipFile, "testzip", lambda self: pytest.fail("inflated"))
    monkeypatch.setattr(zipfile.ZipFile, "read", lambda self, n: pytest.fail("inflated"))
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    start = time.perf_counter()
    for load in (read_model_data, load_trained_agent):
        with pytest.raises(ModelLoadError, match=match) as err:
            load(model)
        assert str(model) in str(err.value) and "\n" not in str(err.value)
    assert time.perf_counter() - start < 5
    assert resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - rss < 50 * 1024  # KiB


def test_the_total_and_member_limits(tmp_path, monkeypatch):
    """Each limit on its own (lowered, so that the archives stay small)."""
    monkeypatch.setattr(loading, "MAX_MEMBER_BYTES", 2 * MiB)
    monkeypatch.setattr(loading, "MAX_ARCHIVE_BYTES", 3 * MiB)
    path = tmp_path / "a.zip"
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as archive:
        _stream(archive, "big", 3)
    with zipfile.ZipFile(path) as archive, pytest.raises(ModelLoadError,
                                                         match="'big' inflates to 3145728"):
        loading.check_archive_sizes(path, archive)
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as archive:
        for name in ("a", "b"):
            _stream(archive, name, 2)
    with zipfile.ZipFile(path) as archive, pytest.raises(ModelLoadError,
                                                         match="inflate to 4194304 bytes"):
        loading.check_archive_sizes(path, archive)


def test_a_state_npz_bomb_is_refused(run_copy):
    state = next((run_copy / "checkpoints").glob("ckpt_*_state.npz"))
    _bomb(run_copy / "bomb.npz", state, "meta.npy", 40)
    shutil.move(run_copy / "bomb.npz", state)
    with pytest.raises(ModelLoadError, match=r"member 'meta.npy' inflates \d+-fold"):
        read_train_state(state)


def test_genuine_files_are_within_the_limits(pendulum_run):
    read_model_data(pendulum_run / "model.zip")
    for state in (pendulum_run / "checkpoints").glob("ckpt_*_state.npz"):
        read_train_state(state)
