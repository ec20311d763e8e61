"""Worker processes that never outlive the process that started them.

A pool's workers (:class:`ProcessPool`: the optimiser's generations, the tolerance and
verification Monte-Carlo samples, the Pareto candidates and FE checks) are forked with the
parent's standard streams and signal handlers. If the parent is killed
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
from collections.abc import Callable, Iterator, Sequence
from functools import partial
from typing import Any

from ._pool import PoolBase

__all__ = ["worker_started", "ProcessPool"]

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
    """Tie a worker process to ``parent_pid`` (see the module docstring).

    Parameters
    ----------
    parent_pid : int
        The process that started the pool.

    Returns
    -------
    None
    """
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


# a local worker's payload (set once by the pool's initializer, read by every task)
_PAYLOAD: dict[str, Any] = {}


def _pool_worker_init(payload: Any, parent_pid: int) -> None:
    worker_started(parent_pid)
    _PAYLOAD["payload"] = payload


def _pool_call(fn: Callable[[Any, Any], Any], item: Any) -> Any:
    return fn(item, _PAYLOAD["payload"])


class ProcessPool(PoolBase):
    """Map tasks over ``workers`` local processes tied to this one (:func:`worker_started`).

    The interface of :class:`fts_tool._dask.DaskPool`: ``payload`` is handed to every worker
    once (it is inherited when the worker is forked) and passed to each call as its second
    argument.

    Parameters
    ----------
    workers : int
        Number of processes (2 or more).
    payload : object
        What every task needs besides its item (e.g. the configuration).
    """

    def __init__(self, workers: int, payload: Any):
        from concurrent.futures import ProcessPoolExecutor

        self.slots = int(workers)
        self._executor = ProcessPoolExecutor(self.slots, initializer=_pool_worker_init,
                                             initargs=(payload, os.getpid()))

    def imap(self, fn: Callable[[Any, Any], Any], items: Sequence[Any]) -> Iterator[Any]:
        """``fn(item, payload)`` for each item, evaluated in the processes, yielded in order.

        Parameters
        ----------
        fn : callable
            A module-level function (sent to the workers by name).
        items : sequence
            One argument per call.

        Returns
        -------
        iterator
            The results in the order of ``items``, each as soon as it and those before it
            are done.
        """
        return self._executor.map(partial(_pool_call, fn), list(items))

    def close(self) -> None:
        """Stop the workers (tasks not started are cancelled).

        Returns
        -------
        None
        """
        self._executor.shutdown(cancel_futures=True)
