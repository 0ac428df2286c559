#!/usr/bin/env bash
# Install into a fresh virtual environment and run the linter and the test suite.
# torch==2.13.0 is the CPU build on this machine's disk (an unpinned torch would pull
# a multi-GB CUDA build).
set -euo pipefail
cd "$(dirname "$0")/.."
VENV="${VENV:-.venv}"
[ -x "$VENV/bin/python" ] || python3 -m venv "$VENV"
"$VENV/bin/python" -m pip install -q --disable-pip-version-check "torch==2.13.0" -e ".[dev]"
"$VENV/bin/ruff" check .
"$VENV/bin/python" -m pytest -q -n 2 --dist loadscope -p no:cacheprovider --durations=25
