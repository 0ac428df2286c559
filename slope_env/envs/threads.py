"""torch's intra-op thread count for the suite adapters' callers.

The policies trained on these envs are small MLPs stepped a batch at a time on the CPU,
where torch's default of one intra-op thread per core loses: the threads contend with
the env stepping and with each other on every tiny matrix product. Tianshou's PPO
through :func:`~slope_env.envs.adapters.make_tianshou_env` ran several times slower
with torch's default threads than with one thread on this project's 2-core machines
(``benchmarks/bench_threads.py`` measures the ratio). The adapters therefore call
:func:`limit_torch_threads` with their ``torch_threads`` keyword:

* ``"auto"`` (the default): one thread, unless the process was told its thread count
  (``OMP_NUM_THREADS`` or ``MKL_NUM_THREADS`` set, which torch reads for its default)
  or torch already runs on one thread. When it lowers the count it says so once, in a
  ``UserWarning`` naming the old and new counts, so nobody's setting changes unseen.
* an int ``n``: ``torch.set_num_threads(n)``, silently (the caller asked for it).
* ``None``: torch is left as it is.

The setting is process-wide (torch has one intra-op pool per process).
"""

from __future__ import annotations

import os
import warnings
from typing import Literal

__all__ = ["AUTO", "TorchThreads", "limit_torch_threads"]

#: ``torch_threads="auto"``: one thread unless the process was told otherwise.
AUTO = "auto"
TorchThreads = int | None | Literal["auto"]
#: The environment variables torch (OpenMP / MKL) reads for its default thread count.
THREAD_ENV_VARS = ("OMP_NUM_THREADS", "MKL_NUM_THREADS")


def limit_torch_threads(torch_threads: TorchThreads = AUTO, caller: str = "slope_env",
                        ) -> int | None:
    """Apply a ``torch_threads`` setting (see the module docstring); the count after it.

    Returns ``None`` when torch is not installed or ``torch_threads`` is ``None``. Raises
    ``ValueError`` for anything but ``"auto"``, ``None`` or an int >= 1. ``caller`` names
    the function in the warning.
    """
    if torch_threads is None:
        return None
    auto = isinstance(torch_threads, str) and torch_threads == AUTO
    if not auto and (isinstance(torch_threads, bool) or not isinstance(torch_threads, int)
                     or torch_threads < 1):
        raise ValueError(f"torch_threads={torch_threads!r}: must be 'auto', None or an "
                         "int >= 1")
    try:
        import torch
    except ImportError:
        return None
    before = torch.get_num_threads()
    if not auto:
        if before != torch_threads:
            torch.set_num_threads(torch_threads)
        return torch.get_num_threads()
    if before <= 1 or any(os.environ.get(name) for name in THREAD_ENV_VARS):
        return before
    torch.set_num_threads(1)
    warnings.warn(
        f"{caller}: torch's intra-op threads set from {before} to 1 (small policies run "
        "fastest on one; see slope_env.envs.threads). Pass torch_threads=None to keep "
        "torch's setting, or torch_threads=N for N threads.", UserWarning, stacklevel=3)
    return 1
