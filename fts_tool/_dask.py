"""Batches evaluated on an existing Dask cluster (a scheduler address as the workers, issue 27).

A design sweep that outgrows one machine's process pool runs its batches on a distributed
engine the user already has: a Dask scheduler with workers on which fts is installed (the
functions sent are fts's own, imported there by name). ``dask.distributed`` is the optional
extra ``dask`` and is imported only when an address is given, so the command line's help and
runs without one never load it.

A batch's results do not depend on where it is evaluated (each design's cost, each sample's
figures are computed on their own), so a run on a cluster gives the results of one worker
process. :func:`fts_tool._pool.open_pool` picks this pool for an address.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Iterator, Sequence
from typing import Any

from ._pool import PoolBase
from .errors import InputError

__all__ = ["SCHEDULER_ADDRESS", "DaskPool", "is_scheduler_address"]

# what a Dask scheduler listens on: tcp://host:port (tls:// needs a security context with
# certificates, which fts does not set up: refused as an address rather than failing inside
# distributed)
SCHEDULER_ADDRESS = re.compile(r"tcp://[^\s/:]+:[0-9]{1,5}")
# how long connecting may take before the scheduler counts as unreachable
CONNECT_TIMEOUT_S = 10.0
INSTALL_HINT = "pip install 'fts-toolchain[dask]' (and fts on every worker)"


def is_scheduler_address(text: str) -> bool:
    """Whether ``text`` is a Dask scheduler address (``tcp://host:port``).

    Parameters
    ----------
    text : str
        The value given for the workers.

    Returns
    -------
    bool
        True for ``tcp://`` followed by a host and a port number.
    """
    return bool(SCHEDULER_ADDRESS.fullmatch(text))


class DaskPool(PoolBase):
    """Map batches over the workers of a Dask scheduler, with one payload shipped once.

    Parameters
    ----------
    address : str
        The scheduler, ``tcp://host:port``.
    payload : object
        Sent to every worker once (``Client.scatter(..., broadcast=True)``) and passed to
        each call as its second argument (e.g. the optimisation's configuration).

    Raises
    ------
    InputError
        ``dask.distributed`` is not installed, or the scheduler cannot be reached within
        ``CONNECT_TIMEOUT_S``.
    """

    def __init__(self, address: str, payload: Any):
        try:
            from distributed import Client
        except ImportError:
            raise InputError(f"a Dask scheduler ({address}) needs the optional extra 'dask'",
                             where="${workers}", hint=INSTALL_HINT) from None
        self.address = address
        try:
            self.client = Client(address, timeout=CONNECT_TIMEOUT_S, set_as_default=False)
        except (OSError, TimeoutError) as err:
            raise InputError(f"cannot reach the Dask scheduler at {address} within "
                             f"{CONNECT_TIMEOUT_S:g} s ({type(err).__name__}: {err})",
                             where="${workers}") from None
        try:
            self.slots = max(1, sum(self.client.nthreads().values()))
            self._payload = self.client.scatter(payload, broadcast=True)
        except BaseException:
            self.close()
            raise

    def imap(self, fn: Callable[[Any, Any], Any], items: Sequence[Any]) -> Iterator[Any]:
        """``fn(item, payload)`` for each item, evaluated on the cluster, yielded in order.

        All the calls are submitted at once; each result is yielded when it and those
        before it are done (so a caller can report progress).

        Parameters
        ----------
        fn : callable
            A module-level function of fts (the workers import it by name).
        items : sequence
            One argument per call.

        Returns
        -------
        iterator
            The results in the order of ``items``.

        Raises
        ------
        InputError
            The workers cannot import fts, or the connection to the scheduler was lost.
        """
        try:
            items = list(items)
            # the payload as the second positional argument, as the other pools pass it
            futures = self.client.map(fn, items, [self._payload] * len(items), pure=False)
            for future in futures:
                yield future.result()
        except ImportError as err:
            raise InputError(f"the Dask workers at {self.address} cannot run fts ({err})",
                             where="${workers}", hint=INSTALL_HINT) from None
        except OSError as err:
            raise InputError(f"lost the Dask scheduler at {self.address} ({err})",
                             where="${workers}") from None

    def close(self) -> None:
        """Disconnect from the scheduler (the cluster itself keeps running).

        Returns
        -------
        None
        """
        self.client.close()
