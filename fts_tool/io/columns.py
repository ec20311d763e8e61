"""Column names that carry their unit: ``y_um``, ``y [um]``, ``Displacement (µm)``, ``t_ms``.

A requested column ``y`` matches a header name ``y`` exactly, or a name whose base (the part
before the unit) is ``y``. The unit found there is used when no unit is given explicitly, and
an explicit unit that contradicts it is an error: a µm column must never be read as metres.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from ..errors import InputError
from ..units import SIGNAL_UNITS, parse_unit

__all__ = ["ColumnRef", "find_column", "split_unit"]

_BRACKETS = re.compile(r"^(?P<base>.*?)\s*[\[(](?P<unit>[^\])]+)[\])]\s*$")


def split_unit(name: str) -> tuple[str, str | None]:
    """(base, unit) of a column name; unit None when the name carries none we know.

    A unit is read from brackets (``y [um]``) or after the last underscore (``y_um``).

    Parameters
    ----------
    name : str
        A column name.

    Returns
    -------
    base : str
        The name without its unit (``name`` itself when it carries none).
    unit : str or None
        The unit as written in the name (e.g. ``"um"``), None when there is no known one.
    """
    m = _BRACKETS.match(name)
    if m:
        try:
            return m.group("base").strip(), parse_unit(m.group("unit"))
        except InputError:
            return name, None
    if "_" in name:
        base, _, tail = name.rpartition("_")
        try:
            return base, parse_unit(tail)
        except InputError:
            return name, None
    return name, None


@dataclass(frozen=True)
class ColumnRef:
    """A column found in a header: its index, full name and the unit its name declares."""

    index: int
    name: str
    unit: str | None


def find_column(names: list[str], wanted: str, where: str, *, what: str = "column"
                ) -> ColumnRef:
    """The header column ``wanted`` names (exactly, or by its base name).

    Parameters
    ----------
    names : list of str
        The header's column names.
    wanted : str
        The name asked for; ``y`` also finds ``y_um`` or ``y [um]``.
    where : str
        Name used in error messages (the file).
    what : str
        What a column is called in messages (``"column"``, ``"array"``).

    Returns
    -------
    ColumnRef
        The column's index, its full name and the unit its name carries (or None).

    Raises
    ------
    InputError
        No column has that name, or several have that base name.
    """
    if wanted in names:
        i = names.index(wanted)
        return ColumnRef(i, wanted, split_unit(wanted)[1])
    hits = [(i, n) for i, n in enumerate(names) if split_unit(n)[0] == wanted]
    if len(hits) == 1:
        i, n = hits[0]
        return ColumnRef(i, n, split_unit(n)[1])
    if len(hits) > 1:
        raise InputError(f"{what} {wanted!r} is ambiguous: {', '.join(n for _, n in hits)}",
                         where=where)
    raise InputError(f"missing {what} {wanted!r}; {what}s found: {', '.join(names)}",
                     where=where)


def resolve_unit(ref: ColumnRef, given: str | None, default: str, where: str,
                 notes: list[str], option: str | None = None) -> str:
    """The unit of a column: the one given, else the one its name declares, else the default
    (said in ``notes``, naming the parameter ``option`` that gives it, when one does).

    Raises when the given unit and the name's unit have different SI dimensions or scale.

    Parameters
    ----------
    ref : ColumnRef
        The column, with the unit its name declares (``ref.unit``, None when none).
    given : str or None
        The unit given explicitly by the caller (e.g. the ``input_unit`` parameter); None when
        none was given.
    default : str
        Unit assumed when neither ``given`` nor the name says one (``"V"`` for an input,
        ``"m"`` for an output, ``"N"`` for a force, ``"s"`` for time).
    where : str
        Location put in front of an error message (the option, or the file).
    notes : list of str
        Appended to, in place: a note when the unit was taken from the column's name, and one
        when the default was assumed and ``option`` is not None.
    option : str, optional
        Name of the parameter that sets this unit, cited as a ``${...}`` token (the
        parameter's name in Python, its flag on the command line) in the note on an assumed
        default; None (default) adds no such note.

    Returns
    -------
    str
        The canonical unit name (a key of :data:`fts_tool.units.UNITS`): the name's unit when it
        declares one, else ``given``, else ``default`` (not checked for dimension). The name's
        unit and a ``given`` one must be a signal unit (:data:`fts_tool.units.SIGNAL_UNITS`),
        or a time unit when ``default`` is ``"s"``.

    Raises
    ------
    InputError
        The name declares a unit not of the admissible dimension (``t_mm`` for time, ``y_ms``
        for a signal), or a different one from that given (``"mm"`` for a ``y_um`` column;
        compared by canonical spelling, so ``"µm"`` for ``y_um`` passes), or the given unit is
        unknown or not of the admissible dimension.
    """
    like = "s" if default == "s" else SIGNAL_UNITS
    if ref.unit is not None:
        # the name's unit must be of the column's kind too: a time column 't_mm' or an
        # output 'y_ms' were taken as they said (a time in mm, an output in ms)
        try:
            parse_unit(ref.unit, like=like)
        except InputError:
            kind = "a time unit" if like == "s" else "a signal unit"
            raise InputError(f"column {ref.name!r}: expected {kind}, found {ref.unit!r} in "
                             "its name", where=where, hint="rename the column") from None
        if given is not None and parse_unit(given, where=where, like=SIGNAL_UNITS) != ref.unit:
            raise InputError(f"column {ref.name!r} declares the unit {ref.unit!r} but "
                             f"{given!r} was given", where=where,
                             hint="drop the explicit unit or rename the column")
        if given is None:
            notes.append(f"unit of column {ref.name!r} taken from its name: {ref.unit}")
        return ref.unit
    if given is None:
        if option is not None:
            notes.append(f"no unit in the name of column {ref.name!r}: taken as {default} "
                         f"(${{{option}}})")
        return parse_unit(default)
    # a length, an angle or a force may each be a plant's output: only time must be time
    return parse_unit(given, where=where, like=like)
