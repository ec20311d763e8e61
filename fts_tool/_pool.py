"""``workers``: one value, three ways to evaluate independent tasks (issue 27, item 7).

The optimiser's generations, the tolerance Monte-Carlo, the Pareto candidates and their FE
checks, and verify's Monte-Carlo samples all take ``workers``: 1 evaluates in this process,
N > 1 in N local processes tied to it (:class:`fts_tool._process.ProcessPool`), and a Dask
scheduler address ``tcp://host:port`` on that cluster's workers
(:class:`fts_tool._dask.DaskPool`, imported only then). The pools share one interface:
``imap``/``map`` of a module-level ``fn(item, payload)`` in the order of the items, ``slots``
(how many tasks run at once) and ``close``. Callers split their work into the same items
whatever the pool and draw every random number before, so the results do not depend on it.
"""

from __future__ import annotations

import numbers
from collections.abc import Callable, Iterator, Sequence
from typing import Any, Protocol

from .errors import InputError

__all__ = ["MAX_WORKERS", "Pool", "PoolBase", "SerialPool", "check_workers", "open_pool"]

MAX_WORKERS = 64


class Pool(Protocol):
    """What the three pools have in common."""

    slots: int

    def imap(self, fn: Callable[[Any, Any], Any], items: Sequence[Any]) -> Iterator[Any]:
        """``fn(item, payload)`` for each item, in order."""

    def map(self, fn: Callable[[Any, Any], Any], items: Sequence[Any]) -> list[Any]:
        """``[fn(item, payload) for item in items]``."""

    def close(self) -> None:
        """Release the workers."""


class PoolBase:
    """``map`` from ``imap``, the one way every pool collects its results."""

    def imap(self, fn: Callable[[Any, Any], Any], items: Sequence[Any]) -> Iterator[Any]:
        """``fn(item, payload)`` for each item, in order (each pool's own).

        Parameters
        ----------
        fn : callable
            A module-level function of (item, payload).
        items : sequence
            One argument per call.

        Returns
        -------
        iterator
            The results in the order of ``items``.

        Raises
        ------
        NotImplementedError
            In the base class.
        """
        raise NotImplementedError

    def map(self, fn: Callable[[Any, Any], Any], items: Sequence[Any]) -> list[Any]:
        """``[fn(item, payload) for item in items]``, in the pool, in order.

        Parameters
        ----------
        fn : callable
            A module-level function of (item, payload) (sent by name to other processes).
        items : sequence
            One argument per call.

        Returns
        -------
        list
            The results in the order of ``items``.

        Raises
        ------
        InputError
            As the pool's ``imap`` (a Dask cluster that cannot run fts or was lost).
        """
        return list(self.imap(fn, items))


class SerialPool(PoolBase):
    """``workers = 1``: the tasks run here, one after the other.

    Parameters
    ----------
    payload : object
        Passed to each call as its second argument.
    """

    slots = 1

    def __init__(self, payload: Any):
        self._payload = payload

    def imap(self, fn: Callable[[Any, Any], Any], items: Sequence[Any]) -> Iterator[Any]:
        """``fn(item, payload)`` for each item, in this process, in order.

        Parameters
        ----------
        fn : callable
            Any function of (item, payload).
        items : sequence
            One argument per call.

        Returns
        -------
        iterator
            The results in the order of ``items``.
        """
        return (fn(item, self._payload) for item in items)

    def close(self) -> None:
        """Nothing to release.

        Returns
        -------
        None
        """


def check_workers(workers: int | str) -> int | str:
    """``workers`` checked: 1 to 64 processes or a Dask scheduler address.

    Parameters
    ----------
    workers : int or str
        A number of local processes (a numpy integer, or a float with no fraction, is taken
        as that int), or ``tcp://host:port``.

    Returns
    -------
    int or str
        The number as an int, or the address.

    Raises
    ------
    InputError
        ``workers`` is out of range, not an integer, or a malformed address.
    """
    from ._dask import is_scheduler_address  # no dask import: a regular expression

    if isinstance(workers, str):
        if is_scheduler_address(workers):
            return workers
        tls = " (tls:// is not supported: it needs certificates fts does not set up)" \
            if workers.startswith("tls://") else ""
        raise InputError(f"expected 1 to {MAX_WORKERS} worker processes or a Dask scheduler "
                         f"address tcp://host:port, found {workers!r}{tls}",
                         where="${workers}")
    ok = (isinstance(workers, numbers.Real) and not isinstance(workers, bool)
          and float(workers).is_integer() and 1 <= workers <= MAX_WORKERS)
    if not ok:
        raise InputError(f"expected 1 to {MAX_WORKERS} worker processes, found {workers!r}",
                         where="${workers}")
    return int(workers)


def open_pool(workers: int | str, payload: Any) -> Pool:
    """The pool ``workers`` asks for, with ``payload`` handed to every worker once.

    Parameters
    ----------
    workers : int or str
        1 (this process), 2 to 64 local processes, or a Dask scheduler address.
    payload : object
        Passed to every call as its second argument (picklable for the process pool and
        Dask).

    Returns
    -------
    Pool
        :class:`SerialPool`, :class:`fts_tool._process.ProcessPool` or
        :class:`fts_tool._dask.DaskPool`; close it when done.

    Raises
    ------
    InputError
        ``workers`` is invalid (:func:`check_workers`), or the Dask scheduler cannot be
        used (``distributed`` not installed, the scheduler unreachable).
    """
    workers = check_workers(workers)
    if isinstance(workers, str):
        from ._dask import DaskPool

        return DaskPool(workers, payload)
    if workers == 1:
        return SerialPool(payload)
    from ._process import ProcessPool

    return ProcessPool(workers, payload)
