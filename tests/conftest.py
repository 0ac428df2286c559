"""The suite's order: the longest modules first.

``scripts/test.sh`` runs the suite on two workers with ``--dist loadscope`` (a module's
tests on one worker, so a module-scoped fixture is built once). The scheduler hands out
modules in collection order, so the longest go first, while the other worker works through
the many short ones: the run does not end with one worker still in a long module. The
list is of measured durations (``pytest --durations=0``, 2026-12-22); a module not in it
keeps its place after them.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path
from types import ModuleType

import pytest

LONGEST_FIRST = (
    "tests/agents/test_benchmark.py",  # benchmark.py --quick, killed and restarted
    "tests/agents/test_oracle_certification.py",  # every id's suite bound and baselines
    "tests/agents/test_resume_sigkill.py",  # train.py killed and resumed, eight ids
    "tests/envs/test_hindsight_bound.py",  # every id's bound on two episodes
    "tests/agents/test_fitted_rule.py",
    "tests/integrations/test_ray.py",
    "tests/agents/test_benchmark_cluster.py",
    "tests/envs/test_hindsight_refined_upper.py",
)


def pytest_collection_modifyitems(config, items):
    rank = {path: k for k, path in enumerate(LONGEST_FIRST)}

    def key(item):
        path = item.nodeid.split("::", 1)[0]
        return rank.get(path, len(LONGEST_FIRST))

    items.sort(key=key)  # stable: a module's own order is kept


@pytest.fixture
def project_script():
    """A loader of the project's ``scripts/<name>.py`` as a module (they are not a package)."""
    scripts = Path(__file__).resolve().parents[1] / "scripts"

    def load(name: str) -> ModuleType:
        spec = importlib.util.spec_from_file_location(name, scripts / f"{name}.py")
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        return module

    return load
