"""benchmark.py on a folder another one runs in, on an address nothing answers at, and
killed while its trials train: one line and exit 2, or no trial left running."""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from agents.sweep.driver import driver_alive, driver_identity
from agents.sweep.ledger import sweep_lock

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


WATCHER = """\
import sys, time
sys.path.insert(0, {root!r})
from agents.sweep.driver import watch_driver
watch_driver({driver!r}, period_s=0.2)
print("watching", flush=True)
time.sleep(600)
"""


def test_a_trial_process_ends_when_its_driver_is_killed():
    """What each trial runs first (``tune_trainable``): a watch on the sweep's driver. The
    driver SIGKILLed (no exit path runs), the trial's process ends within seconds instead of
    training for nobody until Ray notices."""
    driver = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(600)"])
    identity = {"host": socket.gethostname(), "pid": driver.pid, "start": None}
    trial = subprocess.Popen([sys.executable, "-c", WATCHER.format(root=str(ROOT),
                                                                   driver=identity)],
                             cwd=ROOT, stdout=subprocess.PIPE, text=True)
    try:
        assert trial.stdout.readline().strip() == "watching"
        time.sleep(1)
        assert trial.poll() is None  # the driver lives: the trial goes on
        driver.kill()
        driver.wait()
        assert trial.wait(timeout=60) == 1
    finally:
        for proc in (driver, trial):
            if proc.poll() is None:
                proc.kill()
                proc.wait()
