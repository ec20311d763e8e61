"""Multi-input / multi-output records, and which columns of a file are inputs and outputs.

A CSV's inputs are its column ``u`` or, without one, its columns ``u1``, ``u2`` ... (``u_1``,
``u 1``; units in the name as usual), and its outputs ``y`` or ``y1``, ``y2`` ...; or the
columns named explicitly. An .npz/.mat file's inputs and outputs are its arrays ``u`` and
``y``: shape (N,) for one signal, (N, signals) for several, or the layout of multi-experiment
periodic measurements (the CubeSpec mirror's): (N, signals, experiments, periods), N samples
per period. A record of several inputs is a :class:`MultiSeries`: one experiment per row of
its (experiments, samples, signals) arrays.

A single input named out of several that are excited together would take the others'
response for noise; such a run is refused unless the channel is named (then the FRF matrix
is estimated from every input and the channel taken from it).
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from ..errors import InputError
from .columns import find_column, split_unit

__all__ = ["MultiSeries", "signal_columns", "numbered", "parse_channel"]


@dataclass(frozen=True)
class MultiSeries:
    """Sampled records of several inputs and/or outputs, SI units.

    ``u`` is (experiments, samples, inputs), ``y`` (experiments, samples, outputs); every
    experiment has the same length. ``period_samples`` is the excitation's period when the
    file says it (the multi-experiment layout), else None (detected from the data).
    """

    fs: float
    u: NDArray[np.float64]
    y: NDArray[np.float64]
    input_names: tuple[str, ...]
    output_names: tuple[str, ...]
    input_unit: str = "V"
    output_unit: str = "m"
    period_samples: int | None = None
    notes: tuple[str, ...] = field(default=())


def numbered(names: list[str], letter: str) -> list[str]:
    """The columns named ``<letter><n>`` (``u1``, ``u_2``, ``u 3``; a unit after the name
    allowed), in the order of n.

    Parameters
    ----------
    names : list of str
        The header's column names.
    letter : str
        The signal letter, ``"u"`` (inputs) or ``"y"`` (outputs); matched case-insensitively,
        followed by an optional ``_``, ``-`` or blank and a number (inserted into a regular
        expression as is, so it should be a plain letter).

    Returns
    -------
    list of str
        The full matching names (units included, e.g. ``"u2 [mV]"``) sorted by their number;
        empty when none matches.
    """
    pat = re.compile(rf"^{letter}[ _-]?(\d+)$", re.IGNORECASE)
    hits = []
    for n in names:
        m = pat.match(split_unit(n)[0])
        if m:
            hits.append((int(m.group(1)), n))
    return [n for _, n in sorted(hits)]


def signal_columns(names: list[str], asked: list[str] | None, letter: str, where: str,
                   what: str) -> list[str]:
    """The columns of the inputs (``letter`` "u") or outputs ("y"): those ``asked`` for,
    else ``u``, else ``u1``, ``u2`` ..., else the one column named ``u_<something>``.

    Parameters
    ----------
    names : list of str
        The header's column names.
    asked : list of str or None
        Columns named explicitly by the caller, each exactly or by its base name (``u2`` for
        ``u2 [mV]``, as :func:`~fts_tool.io.columns.find_column`). None or empty: found from
        ``names``.
    letter : str
        ``"u"`` for the inputs, ``"y"`` for the outputs.
    where : str
        Location put in front of the error message (the file).
    what : str
        What the signal is called in the error message (``"input"``, ``"output"``).

    Returns
    -------
    list of str
        Full column names, in order: those ``asked`` name; else the column ``letter`` or the
        one whose base name (unit removed) is ``letter``; else the numbered ones
        (:func:`numbered`); else the single column named ``letter`` followed by ``_`` or a
        blank and a word character.

    Raises
    ------
    InputError
        An asked column is missing or ambiguous; several columns have the base name
        ``letter`` (and none is named exactly so); none found (listing the columns there
        are), including when several columns are named ``<letter>_<something>``, the hint
        naming the ``input_col``/``output_col`` parameter.
    """
    # looked up like any column (exactly, or by the base name, refusing a missing or an
    # ambiguous one): asked names were returned unchecked, and of several columns with the
    # base name ``letter`` the last won silently
    if asked:
        return [find_column(names, a, where).name for a in asked]
    if letter in names or any(split_unit(n)[0] == letter for n in names):
        return [find_column(names, letter, where).name]
    many = numbered(names, letter)
    if many:
        return many
    prefixed = [n for n in names if re.match(rf"^{letter}[ _]\w", n, re.IGNORECASE)]
    if len(prefixed) == 1:
        return prefixed
    raise InputError(f"missing {what} column {letter!r} (or {letter}1, {letter}2 ...); columns "
                     f"found: {', '.join(names)}", where=where,
                     hint=f"name it with ${{{'input_col' if letter == 'u' else 'output_col'}}}")


def parse_channel(text: str, outputs: tuple[str, ...], inputs: tuple[str, ...],
                  where: str = "${channel}") -> tuple[int, int]:
    """(output index, input index) of a channel written ``OUT,IN``: names (``y2,u1``) or 1-based
    numbers (``2,1``).

    Parameters
    ----------
    text : str
        The channel, e.g. ``"y2,u1"`` or ``"2,1"``.
    outputs, inputs : tuple of str
        The record's output and input names.
    where : str
        Name used in error messages (the option).

    Returns
    -------
    tuple of int
        0-based (output, input) indices.

    Raises
    ------
    InputError
        ``text`` is not two comma-separated parts, or names an output or input the record
        does not have.
    """
    parts = [p.strip() for p in text.split(",")]
    if len(parts) != 2 or not all(parts):
        raise InputError(f"expected a channel as OUTPUT,INPUT (e.g. 'y1,u2' or '1,2'), found "
                         f"{text!r}", where=where)

    def index(p: str, names: tuple[str, ...], what: str) -> int:
        if p in names:
            return names.index(p)
        if p.isdigit() and 1 <= int(p) <= len(names):
            return int(p) - 1
        raise InputError(f"no {what} {p!r}; the {what}s are {', '.join(names)} (or 1 to "
                         f"{len(names)})", where=where)

    return index(parts[0], outputs, "output"), index(parts[1], inputs, "input")
