"""benchmark.py on a folder another one runs in, on an address nothing answers at, and
killed while its trials train: one line and exit 2, or no process left behind."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from agent_helpers import kill_session, session_pids

from agents.sweep.ledger import sweep_lock
from agents.sweep.ray_tune import driver_alive, driver_identity

ROOT = Path(__file__).resolve().parents[2]
SMALL = ["--algos", "ppo", "--tasks", "SlopeTraction-v0", "--seeds", "0", "--episodes", "10"]


def _benchmark(*args: str, timeout: float = 120) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k != "RAY_ADDRESS"}
    return subprocess.run([sys.executable, str(ROOT / "benchmark.py"), *args], cwd=ROOT,
                          capture_output=True, text=True, timeout=timeout, env=env)


def test_a_second_benchmark_on_one_folder_is_refused(tmp_path):
    out = tmp_path / "sweep"
    with sweep_lock(out):  # as a first benchmark.py holds it while it runs
        run = _benchmark(*SMALL, "--timesteps", "2048", "--output", str(out))
    assert run.returncode == 2, run.stdout + run.stderr
    err = run.stderr.strip()
    assert "is being written by pid" in err and "another --output" in err
    assert len(err.splitlines()) == 1
    assert sorted(p.name for p in out.iterdir()) == [".lock"]  # nothing ran, nothing written


@pytest.mark.parametrize("address", ["bogus:1", "127.0.0.1:1", "ray://bogus:10001", "nonsense"])
def test_an_address_nothing_answers_at_fails_with_one_line(tmp_path, address):
    # Ray itself retries such an address for minutes; the timeout only guards the test
    run = _benchmark(*SMALL, "--address", address, "--output", str(tmp_path / "sweep"))
    assert run.returncode == 2, run.stdout + run.stderr
    err = run.stderr.strip()
    assert err.startswith(f"benchmark.py: error: --address {address!r}")
    assert len(err.splitlines()) == 1
    assert not (tmp_path / "sweep").exists()


def test_driver_alive_tells_the_driver_from_a_dead_or_reused_pid():
    me = driver_identity()
    assert driver_alive(me)
    assert not driver_alive(dict(me, start="0"))  # the same pid, another process
    child = subprocess.Popen([sys.executable, "-c", "pass"])
    child.wait()
    assert not driver_alive({"host": me["host"], "pid": child.pid, "start": None})


#: Ray's per-node agents: not workers (no trial runs in them).
NODE_AGENTS = {"ray::DashboardAgent", "ray::RuntimeEnvAgent"}


def _command(pid: int) -> str:
    try:
        return Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode()[:120]
    except OSError:
        return "(gone)"


def test_the_trials_of_a_killed_driver_end(tmp_path):
    """SIGKILL the driver alone (no exit path runs) while a trial trains: the trial's Ray
    worker ends within seconds (it watches the driver), not after Ray's own timeouts."""
    pytest.importorskip("ray")
    out = tmp_path / "sweep"
    env = {k: v for k, v in os.environ.items() if k != "RAY_ADDRESS"}
    proc = subprocess.Popen(
        [sys.executable, str(ROOT / "benchmark.py"), *SMALL, "--timesteps", "10000000",
         "--num-cpus", "2", "--output", str(out)], cwd=ROOT, env=env,
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    latest = out / "runs" / "ppo" / "SlopeTraction-v0" / "seed_0" / "checkpoints" / "latest.json"
    try:
        deadline = time.monotonic() + 300
        while not latest.is_file():  # the learner trial trains in a Ray worker
            assert proc.poll() is None and time.monotonic() < deadline
            time.sleep(0.5)
        assert json.loads(latest.read_text())["timesteps"] == 0
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)
        deadline = time.monotonic() + 30
        while session_pids(proc.pid) and time.monotonic() < deadline:
            time.sleep(0.5)
        # what is left are Ray's node agents, which exit on their own (about a minute)
        left = {(_command(p).split() or ["(gone)"])[0] for p in session_pids(proc.pid)}
        left -= {"(gone)"}
        assert left <= NODE_AGENTS, left
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
        kill_session(proc.pid, grace_s=0)
