"""The progress callback every long library step takes: ``progress(stage, done, total)``.

The library only calls it (it never prints); the CLI renders it as a bar on stderr. ``stage``
names the step; text after a colon is a status shown with it ("differential evolution: best
O = 0.0912"), so a new name before the colon starts a new bar. ``done`` counts from 0 up to
``total`` within the stage, and reaches ``total`` when the stage ends.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator

from .errors import InputError

__all__ = ["Progress", "chunks"]

Progress = Callable[[str, int, int], None]


def chunks(n: int, size: int) -> Iterator[slice]:
    """Consecutive slices of at most ``size`` items covering ``range(n)``: a vectorised
    batch cut into pieces so that its progress can be reported between them.

    Parameters
    ----------
    n : int
        Number of items; no slice is given when ``n <= 0``.
    size : int
        Largest number of items per slice, at least 1.

    Returns
    -------
    Iterator of slice
        ``slice(start, min(start + size, n))`` for ``start = 0, size, 2 size, ...``; the last
        one may be shorter.

    Raises
    ------
    InputError
        ``size`` is below 1 (raised at the call, not when iterating).
    """
    # checked here, not in a generator, so that the error comes at the call; size 0 gave n
    # empty slices and a negative size slices with negative stops, e.g. slice(0, -1)
    if size < 1:
        raise InputError(f"expected a chunk size of at least 1, found {size}", where="size")
    return (slice(start, min(start + size, n)) for start in range(0, n, size))
