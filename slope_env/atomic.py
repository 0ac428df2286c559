"""Atomic file writes: the one writer every artefact of the project goes through.

A write goes to a uniquely named temporary file in the destination's folder, is flushed to
disk (``fsync``) and is then renamed over the destination with :func:`os.replace`, which is
atomic on POSIX and Windows. A process killed at any instant therefore leaves either the old
complete file or the new complete file, never half of one; a writer that raises leaves the
old file untouched and its temporary file removed. Two concurrent writers never share a
temporary name.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Callable
from pathlib import Path

__all__ = ["atomic_write", "atomic_write_text"]


def _fsync_dir(directory: Path) -> None:
    # the rename itself is durable only once the folder's entry is on disk
    with contextlib.suppress(OSError):
        fd = os.open(directory, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


def _default_mode() -> int:
    # mkstemp creates 0600; an artefact gets the mode a plain open() would give it
    umask = os.umask(0)
    os.umask(umask)
    return 0o666 & ~umask


def atomic_write(path: str | Path, write: Callable[[str], object]) -> Path:
    """Call ``write(tmp_path)`` to produce the file, then move it onto ``path`` atomically.

    Parameters
    ----------
    path : str or Path
        Destination. Its folder is created if missing.
    write : callable
        Called with the temporary file's path (a ``str`` ending in ``path``'s suffix, so
        that writers which add or check an extension, such as SB3's ``save`` or
        matplotlib's ``savefig``, keep the format); it must write the complete file there.

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    Whatever ``write`` raises; ``path`` is then unchanged (an ``OSError`` with an errno,
    such as a full disk, is raised again naming ``path``). A writer that produced no
    file, or an empty one, raises ``OSError`` and ``path`` is unchanged.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp" + path.suffix,
                               dir=path.parent)
    os.close(fd)
    try:
        write(tmp)
        if not os.path.exists(tmp) or os.path.getsize(tmp) == 0:
            raise OSError(f"writing {path}: the writer produced no data")
        with open(tmp, "rb+") as fh:
            os.fsync(fh.fileno())
        os.chmod(tmp, _default_mode())
        os.replace(tmp, path)
    except OSError as exc:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        if exc.errno is None:
            raise
        # named by the destination, not the temporary file (a full disk, a read-only folder)
        raise OSError(exc.errno, exc.strerror or str(exc), str(path)) from exc
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise
    _fsync_dir(path.parent)
    return path


def atomic_write_text(path: str | Path, text: str, encoding: str = "utf-8") -> Path:
    """Write ``text`` to ``path`` atomically (see :func:`atomic_write`)."""
    return atomic_write(path, lambda tmp: Path(tmp).write_text(text, encoding=encoding))
