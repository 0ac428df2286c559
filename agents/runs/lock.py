"""The lock a ``train()`` holds on its run folder while it writes there, and a sweep on its
sweep folder (:class:`RunLock`)."""

from __future__ import annotations

import datetime
import fcntl
import json
import os
import socket
from pathlib import Path

from agents.runs.files import LOCK_FILE, symlink_error


def _open_no_follow(path: Path, flags: int) -> int:
    """``os.open`` that refuses a link at ``path`` (the lock file is truncated once held)."""
    try:
        return os.open(path, flags | os.O_NOFOLLOW, 0o644)
    except OSError as exc:
        if path.is_symlink():
            raise symlink_error(path) from None
        raise exc


class RunLockedError(RuntimeError):
    """Another process holds the folder's lock (a ``train()`` its run folder, a
    ``benchmark.py`` its sweep folder)."""


class RunLock:
    """An exclusive, non-blocking ``fcntl.flock`` on ``<run_dir>/.lock``, naming its holder.

    The kernel drops the lock when the holder exits, killed or not: a stale file never
    blocks a later run. The file's content (pid, host, start time) is for the message only.
    """

    #: What the refusal suggests instead.
    advice = ("wait for it to finish or use another --seed/--output (--overwrite does not "
              "break the lock)")

    def __init__(self, run_dir: Path, advice: str | None = None):
        self.path = Path(run_dir) / LOCK_FILE
        self._fd: int | None = None
        if advice is not None:
            self.advice = advice

    @staticmethod
    def holder(path: Path) -> str:
        try:
            info = json.loads(path.read_text())
            return (f"pid {info['pid']} on {info['host']}, started {info['started']}"
                    + (f" ({info['command']})" if info.get("command") else ""))
        except (OSError, ValueError, KeyError, TypeError):
            return "another process"

    @classmethod
    def check_free(cls, run_dir: Path) -> None:
        """Refuse at once if a live process holds the lock (reads only; creates nothing)."""
        path = Path(run_dir) / LOCK_FILE
        if path.is_symlink():
            raise symlink_error(path)
        if not path.is_file():
            return
        fd = _open_no_follow(path, os.O_RDONLY)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise RunLockedError(cls._message(path)) from None
        finally:
            os.close(fd)  # closing drops the probe's lock

    @classmethod
    def _message(cls, path: Path, advice: str | None = None) -> str:
        return f"{path.parent} is being written by {cls.holder(path)}; {advice or cls.advice}"

    def acquire(self) -> RunLock:
        self.path.parent.mkdir(parents=True, exist_ok=True)
        fd = _open_no_follow(self.path, os.O_RDWR | os.O_CREAT)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            raise RunLockedError(self._message(self.path, self.advice)) from None
        info = {"pid": os.getpid(), "host": socket.gethostname(),
                "started": datetime.datetime.now().isoformat(timespec="seconds"),
                "command": " ".join(os.sys.argv)[:200]}
        os.ftruncate(fd, 0)
        os.write(fd, json.dumps(info).encode())
        self._fd = fd
        return self

    def release(self) -> None:
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None

    def __enter__(self) -> RunLock:
        return self.acquire()

    def __exit__(self, *exc: object) -> None:
        self.release()
