"""The sweep's driver as its trials see it: :func:`driver_identity` (taken by the driver,
passed to every trial), :func:`driver_alive` and :func:`watch_driver` (run by each trial:
its process ends once the driver is gone, killed or not)."""

from __future__ import annotations

import os
import socket
import threading
import time
from pathlib import Path
from typing import Any


def driver_identity() -> dict[str, Any]:
    """This process as a trial can check it is still alive: host, pid and start time."""
    return {"host": socket.gethostname(), "pid": os.getpid(), "start": _start_time(os.getpid())}


def _start_time(pid: int) -> str | None:
    """The process's start time in clock ticks since boot (``/proc``), or None."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    return stat.rsplit(")", 1)[1].split()[19]  # field 22, after the command's parentheses


def driver_alive(driver: dict[str, Any]) -> bool:
    """Whether the driver :func:`driver_identity` described still runs (a reused pid with
    another start time is another process)."""
    pid = int(driver["pid"])
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        pass
    return driver.get("start") is None or _start_time(pid) == driver["start"]


#: The driver this process already watches (Ray Tune runs trial after trial in one process).
_WATCHED: dict[str, Any] | None = None


def watch_driver(driver: dict[str, Any] | None, period_s: float = 1.0) -> None:
    """End this trial's process once the sweep's driver is gone (killed: no exit path ran),
    instead of training for nobody until Ray notices. Only on the driver's host (on a
    cluster's other nodes Ray ends the trials itself)."""
    global _WATCHED
    if not driver or driver.get("host") != socket.gethostname() or _WATCHED == driver:
        return
    _WATCHED = dict(driver)  # a reused trial process watches its driver once

    def watch() -> None:
        while driver_alive(driver):
            time.sleep(period_s)
        os._exit(1)  # the trial resumes from its last checkpoint when the sweep reruns

    threading.Thread(target=watch, name="sweep-driver-watch", daemon=True).start()
