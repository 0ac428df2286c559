"""The table cache: its folder, file format, size limit, keys, and the in-process memo.

Files are ``.npz`` archives of plain arrays (loaded with ``allow_pickle=False``) plus a
JSON ``meta`` entry holding the file's key, what it was computed for (the model identity,
the grid spec, ...) and a SHA-256 checksum of its arrays; a load verifies all three, so
a file for another model or grid, a truncated file or a file edited after it was written
is refused (and then rebuilt by the caller with a :class:`TableCacheWarning`). Writes go
through the project's one atomic writer, :func:`slope_env.atomic.atomic_write`.

Every model change (parameters, options or the model's source) keys new files, so old
ones pile up: after each build the cache is pruned least-recently-used first to
``$SLOPE_ENV_CACHE_MAX_MB`` (a load marks a file used).

Trust: the checksum inside a file only tells a damaged file from a whole one; whoever can
write the cache folder can write a file whose checksum fits. So the digests of the files
this user built, or checked, are kept outside the cache folder (:func:`trust_dir`,
:func:`is_trusted`, :func:`mark_trusted`); a file without one is spot-checked against the
model before it is used (``ResponseTable.spot_check`` and the optimum files' check in
``build``), and rebuilt if the check disagrees.
"""

from __future__ import annotations

import ast
import contextlib
import hashlib
import inspect
import json
import logging
import math
import os
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any, TypeVar

import numpy as np

from slope_env.atomic import atomic_write

__all__ = ["TableCacheWarning", "cache_dir", "cache_max_bytes", "prune_cache",
           "model_identity", "content_checksum", "write_arrays", "read_arrays", "memo",
           "clear_memory", "trust_dir", "is_trusted", "mark_trusted", "CACHE_MAX_MB",
           "CACHE_PATTERNS"]

log = logging.getLogger("slope_env.envs.table")

#: Default size limit of the cache (``$SLOPE_ENV_CACHE_MAX_MB`` overrides it).
CACHE_MAX_MB = 1024.0
#: The only files the cache ever deletes.
CACHE_PATTERNS = ("response-*.npz", "optimum-*.npz", "bound-*.npz")

T = TypeVar("T")


class TableCacheWarning(UserWarning):
    """A cached table file could not be used and is being rebuilt."""


def cache_dir() -> Path:
    """The table cache directory: ``$SLOPE_ENV_CACHE`` or ``~/.cache/slope_env``."""
    env = os.environ.get("SLOPE_ENV_CACHE")
    return Path(env).expanduser() if env else Path.home() / ".cache" / "slope_env"


def trust_dir() -> Path:
    """Where the digests of trusted cache files are kept, outside any cache folder:
    ``$SLOPE_ENV_TRUST_DIR`` or ``~/.local/state/slope_env/trusted-tables`` (created
    readable by this user only)."""
    env = os.environ.get("SLOPE_ENV_TRUST_DIR")
    return (Path(env).expanduser() if env
            else Path.home() / ".local" / "state" / "slope_env" / "trusted-tables")


def _digest_path(path: Path) -> Path:
    # a file's name is its key (the model identity, grid, format): one digest per name
    return trust_dir() / (Path(path).name + ".sha256")


def is_trusted(path: Path, checksum: str) -> bool:
    """Whether a file named as ``path`` with content ``checksum`` was built or checked here."""
    try:
        return _digest_path(path).read_text().strip() == checksum
    except (OSError, UnicodeDecodeError):
        return False


def mark_trusted(path: Path, checksum: str) -> None:
    """Record that the file named as ``path`` with content ``checksum`` is trusted (a
    read-only trust folder only costs the spot check again next time)."""
    folder = trust_dir()
    try:
        folder.mkdir(parents=True, exist_ok=True, mode=0o700)
        atomic_write(_digest_path(path), lambda tmp: Path(tmp).write_text(checksum + "\n"))
    except OSError as err:
        log.warning("table cache: could not record the digest of %s in %s: %s", path,
                    folder, err)


def cache_max_bytes() -> int:
    """The cache's size limit in bytes (``$SLOPE_ENV_CACHE_MAX_MB``, default 1024 MB).

    Raises ``ValueError`` naming the variable unless it is a finite number >= 0 (the envs
    call this at construction, before any table is built).
    """
    text = os.environ.get("SLOPE_ENV_CACHE_MAX_MB")
    if text is None or not text.strip():
        return int(CACHE_MAX_MB * 2**20)
    try:
        mb = float(text)
    except ValueError:
        mb = float("nan")
    if not (math.isfinite(mb) and mb >= 0.0):
        raise ValueError(f"SLOPE_ENV_CACHE_MAX_MB={text!r}: must be a finite number of "
                         "megabytes >= 0")
    return int(mb * 2**20)


def prune_cache(directory: Path | None = None, max_bytes: int | None = None,
                keep: Sequence[Path] = ()) -> list[Path]:
    """Delete the least recently used cache files until the cache fits ``max_bytes``.

    Files in ``keep`` are never deleted. Returns the deleted paths. Only
    :data:`CACHE_PATTERNS` files are considered: nothing else in the folder is touched,
    but for a deleted bound's lock file (``bound-<key>.lock``, empty).
    """
    directory = Path(directory) if directory is not None else cache_dir()
    max_bytes = cache_max_bytes() if max_bytes is None else int(max_bytes)
    keep_set = {Path(k).resolve() for k in keep}
    files = []
    for pattern in CACHE_PATTERNS:
        for path in directory.glob(pattern):
            try:
                st = path.stat()
            except OSError:  # removed meanwhile
                continue
            files.append((st.st_mtime, st.st_size, path))
    total = sum(size for _, size, _ in files)
    deleted = []
    for _, size, path in sorted(files, key=lambda f: f[0]):
        if total <= max_bytes:
            break
        if path.resolve() in keep_set:
            continue
        try:
            path.unlink()
        except OSError:
            continue
        total -= size
        deleted.append(path)
        if path.name.startswith("bound-"):  # its lock file (empty) goes with it
            with contextlib.suppress(OSError):
                path.with_suffix(".lock").unlink()
    if deleted:
        log.info("table cache: pruned %d least recently used files from %s", len(deleted),
                 directory)
    return deleted


def mark_used(path: Path) -> None:
    try:
        os.utime(path)
    except OSError:  # a read-only cache still works
        pass


# ---- keys --------------------------------------------------------------------------
def _module_closure(path: Path) -> list[Path]:
    """``path`` and the sibling modules it imports (relative imports, transitively)."""
    seen: dict[Path, None] = {}
    todo = [path, path.parent / "__init__.py"]
    while todo:
        f = todo.pop()
        if f in seen or not f.is_file():
            continue
        seen[f] = None
        try:
            tree = ast.parse(f.read_text())
        except (SyntaxError, UnicodeDecodeError):
            continue
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom) and node.level == 1:
                if node.module:
                    todo.append(f.parent / (node.module.split(".")[0] + ".py"))
                else:
                    todo.extend(f.parent / (a.name + ".py") for a in node.names)
    return sorted(seen)


def model_identity(model: Any) -> str:
    """``model.cache_key`` plus a hash of the source code that computes it.

    ``cache_key`` covers every parameter and option; the source hash (of the model's
    module and the sibling modules it imports, e.g. ``slope_env/model/vehicle.py``,
    ``wheels.py``, ``solver.py``, and of the retry policy the tables solve with,
    ``slope_env/model/retry.py``) makes a changed solver rebuild its tables too, while
    editing unrelated files (reports, calibration scripts) does not.
    """
    try:
        path = Path(inspect.getfile(type(model))).resolve()
    except (TypeError, OSError):
        return str(model.cache_key)
    from slope_env.model import retry

    return f"{model.cache_key}+code-{source_hash(path, Path(retry.__file__).resolve())}"


def source_hash(*paths: Path) -> str:
    """A hash of the source files ``paths`` and the sibling modules they import
    (memoised per process)."""
    def compute() -> str:
        h = hashlib.sha256()
        files = sorted({f for p in paths for f in _module_closure(Path(p))})
        for f in files:
            h.update(f.name.encode())
            h.update(f.read_bytes())
        return h.hexdigest()[:12]

    return memo("code-hash", tuple(str(p) for p in paths), compute)


def key_of(description: Mapping[str, Any]) -> str:
    """A file key: the hash of a JSON description."""
    text = json.dumps(description, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:20]


# ---- files -------------------------------------------------------------------------
def content_checksum(arrays: Mapping[str, np.ndarray]) -> str:
    """SHA-256 over the arrays' names, dtypes, shapes and bytes (sorted by name)."""
    h = hashlib.sha256()
    for name in sorted(arrays):
        a = np.ascontiguousarray(arrays[name])
        h.update(f"{name}:{a.dtype.str}:{a.shape}".encode())
        h.update(a.tobytes())
    return h.hexdigest()


def write_arrays(path: Path, arrays: Mapping[str, np.ndarray], meta: Mapping[str, Any]
                 ) -> str:
    """Write ``arrays`` and ``meta`` (+ the arrays' checksum) to ``path`` atomically;
    return the checksum."""
    meta = dict(meta, checksum=content_checksum(arrays))

    def write(tmp: str) -> None:
        with open(tmp, "wb") as f:
            np.savez(f, meta=np.array(json.dumps(meta)), **arrays)
        os.chmod(tmp, 0o644)  # mkstemp makes 0600; the cache is shared

    atomic_write(path, write)
    return meta["checksum"]


def read_arrays(path: Path, expect: Mapping[str, Any], names: Sequence[str]
                ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """Load ``names`` from ``path`` and verify its meta and checksum.

    Every item of ``expect`` must equal the stored meta's; the checksum must match the
    arrays read. Raises ``ValueError`` (or the loader's error) on any mismatch.
    """
    with np.load(path, allow_pickle=False) as z:
        meta = json.loads(str(z["meta"]))
        arrays = {name: np.array(z[name]) for name in names}
    if not isinstance(meta, dict):
        raise ValueError("meta is not a JSON object")
    for name, want in expect.items():
        if meta.get(name) != want:
            raise ValueError(f"{name} {meta.get(name)!r} does not match {want!r}")
    if meta.get("checksum") != content_checksum(arrays):
        raise ValueError("content checksum does not match (the file was changed)")
    return arrays, meta


# ---- the one in-process memo ---------------------------------------------------------
_MEMORY: dict[tuple[str, Any], Any] = {}


def memo(kind: str, key: Any, make: Callable[[], T]) -> T:
    """``make()`` once per (kind, key) in this process (tables, optima, pools, hashes)."""
    k = (kind, key)
    try:
        return _MEMORY[k]
    except KeyError:
        value = make()
        _MEMORY[k] = value
        return value


def clear_memory(kind: str | None = None) -> None:
    """Forget memoised objects (of one ``kind``, or all)."""
    for k in [k for k in _MEMORY if kind is None or k[0] == kind]:
        del _MEMORY[k]
