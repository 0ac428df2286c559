"""Fixtures for the environment tests."""

from __future__ import annotations

import pytest
from synthetic_traction import SyntheticModel


@pytest.fixture
def synthetic_model():
    return SyntheticModel()


@pytest.fixture
def tmp_cache(tmp_path, monkeypatch):
    """An empty table cache directory, an empty folder of trusted digests and an empty
    in-memory table cache."""
    monkeypatch.setenv("SLOPE_ENV_CACHE", str(tmp_path / "cache"))
    monkeypatch.setenv("SLOPE_ENV_TRUST_DIR", str(tmp_path / "trusted"))
    from slope_env.envs import table

    table.clear_memory()
    yield tmp_path / "cache"
    table.clear_memory()

