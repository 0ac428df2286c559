"""What produced a result: :func:`provenance` (package versions and the git commit), recorded
in ``report.json`` and ``results.json``, and :data:`SMOKE_TEST_BANNER`, the line a quick run's
outputs carry."""

from __future__ import annotations

import subprocess
from importlib import metadata
from pathlib import Path
from typing import Any

#: The packages whose versions a result records.
PACKAGES = ("slope_env", "gymnasium", "stable-baselines3", "torch", "numpy", "rliable")

#: The first line of the outputs of ``benchmark.py --quick`` and ``evaluate.py --quick``.
SMOKE_TEST_BANNER = ("**Smoke test — not for citation.** A quick run (few seeds, short "
                     "training, a small suite) checks that every stage works; its numbers "
                     "measure nothing.")


def package_versions() -> dict[str, str | None]:
    """The installed version of each of :data:`PACKAGES` (None: not installed)."""
    out: dict[str, str | None] = {}
    for name in PACKAGES:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = None
    return out


def git_commit(folder: Path | None = None) -> dict[str, Any] | None:
    """The commit of the checkout this code runs from, and whether it has uncommitted
    changes; None when it is not a git checkout (an installed wheel) or git is missing."""
    folder = folder or Path(__file__).resolve().parent
    try:
        commit = subprocess.run(["git", "rev-parse", "HEAD"], cwd=folder, capture_output=True,
                                text=True, timeout=10, check=True).stdout.strip()
        status = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"],
                                cwd=folder, capture_output=True, text=True, timeout=10,
                                check=True).stdout
    except (OSError, subprocess.SubprocessError):
        return None
    return {"commit": commit, "dirty": bool(status.strip())} if commit else None


def provenance() -> dict[str, Any]:
    """``{"versions": {...}, "git": {"commit": ..., "dirty": ...} or None}``."""
    return {"versions": package_versions(), "git": git_commit()}
