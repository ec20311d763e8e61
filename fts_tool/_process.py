"""Worker processes that never outlive the process that started them.

A pool's workers (the optimiser's, :func:`fts_tool.mechanism.optimize.optimize_design`) are
forked with the parent's standard streams and signal handlers. If the parent is killed
(SIGKILL cannot be caught), orphaned workers would keep computing and keep the parent's
standard output open, so ``$(fts ...)`` or ``fts ... | tee`` would wait for them forever.
:func:`worker_started`, the first thing a worker runs, therefore

- asks the kernel to kill the worker when its parent dies (Linux ``PR_SET_PDEATHSIG``), and
  exits at once if the parent is already gone;
- points the worker's standard output and error at ``/dev/null`` (a worker reports through
  its results and exceptions, which the parent receives);
- ignores SIGINT and SIGTERM: Ctrl-C and a CI runner's SIGTERM reach the whole process group,
  and the parent alone handles them (it stops the pool and cleans up); the workers end with
  it.
"""

from __future__ import annotations

import ctypes
import os
import signal
import sys

__all__ = ["worker_started"]

_PR_SET_PDEATHSIG = 1


def _die_with_parent() -> None:
    if not sys.platform.startswith("linux"):
        return
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)
    except (OSError, AttributeError):
        pass


def worker_started(parent_pid: int) -> None:
    """Tie a worker process to ``parent_pid`` (see the module docstring)."""
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, signal.SIG_IGN)
    _die_with_parent()
    if os.getppid() != parent_pid:  # the parent died before the death signal was asked for
        os._exit(1)
    try:
        null = os.open(os.devnull, os.O_RDWR)
        for fd in (1, 2):
            os.dup2(null, fd)
        os.close(null)
    except OSError:
        pass
