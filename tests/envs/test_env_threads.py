"""The adapters' ``torch_threads`` setting (slope_env.envs.threads)."""

from __future__ import annotations

import warnings

import pytest
import torch

from slope_env.envs.adapters import make_tianshou_env
from slope_env.envs.sb3 import make_sb3_vec_env
from slope_env.envs.threads import THREAD_ENV_VARS, limit_torch_threads


@pytest.fixture
def two_threads(monkeypatch):
    """torch on 2 intra-op threads, no thread variable set; restored afterwards."""
    for name in THREAD_ENV_VARS:
        monkeypatch.delenv(name, raising=False)
    before = torch.get_num_threads()
    torch.set_num_threads(2)
    yield
    torch.set_num_threads(before)


def test_auto_lowers_torch_to_one_thread_and_says_so(two_threads):
    with pytest.warns(UserWarning, match=r"make_x: torch's intra-op threads set from 2 to 1"):
        assert limit_torch_threads("auto", "make_x") == 1
    assert torch.get_num_threads() == 1
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert limit_torch_threads() == 1  # already one thread: nothing to say


@pytest.mark.parametrize("name", THREAD_ENV_VARS)
def test_auto_keeps_a_count_the_process_was_given(two_threads, monkeypatch, name):
    monkeypatch.setenv(name, "2")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert limit_torch_threads("auto") == 2
    assert torch.get_num_threads() == 2


def test_an_explicit_count_is_set_silently_and_none_leaves_torch_alone(two_threads):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert limit_torch_threads(3) == 3
        assert torch.get_num_threads() == 3
        assert limit_torch_threads(None) is None
        assert torch.get_num_threads() == 3


@pytest.mark.parametrize("bad", [0, -1, True, 1.0, "one", "AUTO"])
def test_bad_settings_are_refused(bad):
    with pytest.raises(ValueError, match="torch_threads="):
        limit_torch_threads(bad)


def test_the_adapters_apply_their_setting(two_threads):
    with pytest.warns(UserWarning, match="make_tianshou_env: .* from 2 to 1"):
        make_tianshou_env("SlopeTraction-v0", num_envs=2).close()
    assert torch.get_num_threads() == 1
    make_sb3_vec_env("SlopeTraction-v0", num_envs=2, torch_threads=2).close()
    assert torch.get_num_threads() == 2
    with pytest.warns(UserWarning, match="make_sb3_vec_env: .* from 2 to 1"):
        make_sb3_vec_env("SlopeTraction-v0", num_envs=2).close()
    make_tianshou_env("SlopeTraction-v0", num_envs=2, torch_threads=None).close()
    assert torch.get_num_threads() == 1


def test_the_training_env_keeps_the_threads_train_py_set(two_threads):
    from agents.environments import make_training_env

    with warnings.catch_warnings():
        warnings.simplefilter("error", UserWarning)
        make_training_env("SlopeTraction-v0", n_envs=2, seed=0).close()
    assert torch.get_num_threads() == 2
