"""``benchmark.py --address``: the sweep on a Ray cluster that is already running.

A real cluster started by ``ray start --head`` (one node on this machine, its own temp dir
and port, in a session of its own so that it can be torn down without touching any other
Ray on the machine); the sweep connects to it instead of starting its own Ray, runs its
trials there and writes the ledger and the leaderboard as the embedded path does.
"""

from __future__ import annotations

import json
import os
import shutil
import socket
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest
from agent_helpers import kill_session, session_pids

pytest.importorskip("ray", reason="ray is not installed: pip install -e '.[bench]'")

ROOT = Path(__file__).resolve().parents[2]
RAY = Path(sys.executable).with_name("ray")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


#: Starts of the head tried before the fixture gives up: the port is free when drawn, but
#: another test's Ray (the other pytest worker's embedded one) may take it before this
#: one binds it, so a failed start is tried again on a fresh port.
START_ATTEMPTS = 3


@pytest.fixture
def ray_cluster():
    """``ray start --head`` with one CPU; yields its address; kills its whole session."""
    if not RAY.is_file():
        pytest.skip(f"no ray command beside {sys.executable}")
    env = {k: v for k, v in os.environ.items() if k != "RAY_ADDRESS"}
    outputs = []
    for _ in range(START_ATTEMPTS):
        temp = tempfile.mkdtemp(prefix="rc", dir="/tmp")  # Ray's socket paths must stay short
        port = _free_port()
        proc = subprocess.Popen(
            [str(RAY), "start", "--head", f"--port={port}", "--num-cpus=1",
             "--include-dashboard=false", f"--temp-dir={temp}", "--disable-usage-stats"],
            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env,
            start_new_session=True)
        out, _ = proc.communicate(timeout=300)
        sid = proc.pid
        if proc.returncode == 0:
            break
        outputs.append(out)
        kill_session(sid, grace_s=0)
        kill_session(sid)
        shutil.rmtree(temp, ignore_errors=True)
    else:
        pytest.fail(f"ray start --head failed {START_ATTEMPTS} times; the last said:\n"
                    + outputs[-1])
    try:
        yield {"address": f"127.0.0.1:{port}", "sid": sid}
    finally:
        kill_session(sid, grace_s=0)
        kill_session(sid)  # and wait until the killed processes are gone
        shutil.rmtree(temp, ignore_errors=True)


def test_the_sweep_runs_on_a_running_cluster_with_address(ray_cluster, tmp_path):
    out = tmp_path / "bench"
    cmd = [sys.executable, str(ROOT / "benchmark.py"), "--address", ray_cluster["address"],
           "--algos", "ppo", "--tasks", "SlopeTraction-v0", "--seeds", "0",
           "--timesteps", "2048", "--episodes", "10", "--output", str(out)]
    env = {k: v for k, v in os.environ.items() if k != "RAY_ADDRESS"}
    run = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=600, env=env)
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-3000:]
    (sweep,) = json.loads((out / "sweeps.json").read_text())
    assert sweep["finished"] and sweep["errors"] == []
    # it used the cluster (one node, the one CPU it was started with), not an embedded Ray
    assert sweep["ray"] == {"address": ray_cluster["address"], "nodes": 1, "cpus": 1.0}
    assert sorted(sweep["ran"]) == ["baselines/SlopeTraction-v0", "ppo/SlopeTraction-v0/seed_0"]
    results = json.loads((out / "results.json").read_text())
    assert results["missing_trials"] == []
    assert {r["agent"] for r in results["tasks"]["SlopeTraction-v0"]} >= {"greedy_oracle", "ppo"}
    assert (out / "leaderboard.md").is_file()
    # the cluster outlives the sweep (the driver disconnected; it did not own it)
    assert session_pids(ray_cluster["sid"])
