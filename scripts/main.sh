#!/usr/bin/env bash
# The main job with its embedded defaults: install into a fresh virtual environment,
# train PPO on SlopeTraction-v0 (about 5 minutes on 2 CPU cores), then benchmark it
# beside every baseline against the model's analytical optimum.
# torch==2.13.0 is the CPU build on this machine's disk (an unpinned torch would pull
# a multi-GB CUDA build).
set -euo pipefail
cd "$(dirname "$0")/.."
VENV="${VENV:-.venv}"
[ -x "$VENV/bin/python" ] || python3 -m venv "$VENV"
"$VENV/bin/python" -m pip install -q --disable-pip-version-check "torch==2.13.0" -e .
"$VENV/bin/python" train.py "$@"
"$VENV/bin/python" evaluate.py
