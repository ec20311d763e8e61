"""Checks of the arguments a public Python function is given (issue 27: the Python side).

The command line builds every object itself, so a wrong type or a fractional count only
reaches the core from Python. There it used to surface deep inside as ``'str' object has no
attribute 'fit'`` or numpy's "cannot be interpreted as an integer"; these checks say at the
entry which argument is wrong, what was expected and what was found, and how to get the right
thing (e.g. a Plant from a file).
"""

from __future__ import annotations

import dataclasses
import math
import numbers
import types
import typing
from collections.abc import Mapping, Sequence
from typing import Any, Literal, TypeVar, Union

import numpy as np

from .errors import InputError, InputTypeError

__all__ = ["expect_instance", "expect_instances", "expect_path", "expect_artefact",
           "whole_number", "finite_number", "checked_fields"]

T = TypeVar("T")

# how to get each artefact from its file, named in the error a wrong type gives
_LOAD_HINT = {
    "Plant": "load one with fts_tool.load_artefact(path, 'plant')",
    "Controller": "load one with fts_tool.load_artefact(path, 'controller')",
    "Requirements": "load them with fts_tool.load_requirements(path)",
}


def _a(name: str) -> str:
    """``name`` with its indefinite article ("an IdentifyOptions", "a Plant")."""
    return ("an " if name[:1].upper() in "AEIOU" else "a ") + name


def _found(value: Any) -> str:
    shown = isinstance(value, str | int | float | list | tuple) and len(repr(value)) <= 40
    return type(value).__name__ + (f" {value!r}" if shown else "")


def expect_instance(value: Any, cls: type[T], name: str) -> T:
    """``value`` itself if it is a ``cls``, else an :class:`InputTypeError` naming ``name``.

    Parameters
    ----------
    value : object
        The argument given.
    cls : type
        The type it must be.
    name : str
        The parameter's name (rendered as ``${name}``).

    Returns
    -------
    object
        ``value``, unchanged.

    Raises
    ------
    InputTypeError
        ``value`` is not an instance of ``cls``; a str or path given for an artefact gets
        the hint of how to load one.
    """
    if isinstance(value, cls):
        return value
    hint = _LOAD_HINT.get(cls.__name__)
    raise InputTypeError(f"expected {_a(cls.__name__)}, found {_found(value)}",
                         where="${" + name + "}", hint=hint)


def expect_path(value: Any, name: str = "path") -> Any:
    """``value`` if it is a path (str or os.PathLike), else an :class:`InputTypeError`.

    Parameters
    ----------
    value : object
        The argument given.
    name : str
        The parameter's name.

    Returns
    -------
    str or os.PathLike
        ``value``, unchanged.

    Raises
    ------
    InputTypeError
        ``value`` is not a str or os.PathLike (e.g. an artefact given where its file is
        expected, or the arguments swapped).
    """
    import os

    if isinstance(value, str | os.PathLike):
        return value
    raise InputTypeError(f"expected a path (str or os.PathLike), found {_found(value)}",
                         where=name)


def expect_artefact(value: Any, kind: str, name: str | None = None) -> Any:
    """``value`` if it is the artefact ``kind`` names, else an :class:`InputTypeError`.

    Parameters
    ----------
    value : object
        The argument given.
    kind : {"plant", "controller"}
        The artefact expected (its class is imported only when checked: the artefacts
        import this module).
    name : str, optional
        The parameter's name (default: ``kind``).

    Returns
    -------
    Plant or Controller
        ``value``, unchanged.
    """
    from . import artefacts

    cls: type = artefacts.Plant if kind == "plant" else artefacts.Controller
    return expect_instance(value, cls, name or kind)


def expect_instances(value: Any, cls: type[T], name: str) -> list[T]:
    """One ``cls`` or a non-empty sequence of them, as a list.

    Parameters
    ----------
    value : object
        The argument given: one instance, or a list/tuple of instances.
    cls : type
        The type of each.
    name : str
        The parameter's name (rendered as ``${name}``).

    Returns
    -------
    list
        The instances, in order.

    Raises
    ------
    InputTypeError
        ``value`` or one of its items is not a ``cls`` (the item's index is named).
    InputError
        An empty sequence.
    """
    if isinstance(value, cls):
        return [value]
    if isinstance(value, str | bytes) or not isinstance(value, Sequence):
        expect_instance(value, cls, name)
    items = list(value)
    if not items:
        raise InputError(f"expected at least one {cls.__name__}, found none",
                         where="${" + name + "}")
    for i, item in enumerate(items):
        if not isinstance(item, cls):
            raise InputTypeError(f"expected {_a(cls.__name__)} as item {i}, found "
                                 f"{_found(item)}", where="${" + name + "}",
                                 hint=_LOAD_HINT.get(cls.__name__))
    return items


def whole_number(value: Any, name: str, *, lo: int | None = None, hi: int | None = None,
                 what: str = "") -> int:
    """``value`` as an int if it is a whole number in ``[lo, hi]``.

    A float with no fraction (``2.0``) is accepted, since arithmetic makes them; ``1.5``
    samples, a bool or a str are not.

    Parameters
    ----------
    value : object
        The argument given.
    name : str
        The parameter's name (rendered as ``${name}``).
    lo, hi : int, optional
        Inclusive bounds (None: unbounded).
    what : str, optional
        What is counted, for the message (e.g. ``"samples"``).

    Returns
    -------
    int
        The value.

    Raises
    ------
    InputError
        Not a whole number, or outside the bounds.
    """
    unit = f" {what}" if what else ""
    of = f" of {what}" if what else ""
    ok = (not isinstance(value, bool) and isinstance(value, numbers.Real)
          and math.isfinite(float(value)) and float(value).is_integer())
    if not ok:
        raise InputError(f"expected a whole number{of}, found {_found(value)}",
                         where="${" + name + "}")
    n = int(value)
    if (lo is not None and n < lo) or (hi is not None and n > hi):
        span = (f"{lo} to {hi}" if lo is not None and hi is not None
                else f"at least {lo}" if lo is not None else f"at most {hi}")
        raise InputError(f"expected {span}{unit}, found {n}", where="${" + name + "}")
    return n


def finite_number(value: Any, name: str, *, minimum: float | None = None,
                  unit: str = "") -> float:
    """``value`` as a float if it is a finite real number (at least ``minimum``).

    Parameters
    ----------
    value : object
        The argument given.
    name : str
        The parameter's name (rendered as ``${name}``).
    minimum : float, optional
        The smallest value allowed (inclusive).
    unit : str, optional
        The unit, for the message (e.g. ``"s"``).

    Returns
    -------
    float
        The value.

    Raises
    ------
    InputError
        Not a finite real number (a bool, str, NaN or infinity), or below ``minimum``.
    """
    u = f" {unit}" if unit else ""
    if isinstance(value, bool) or not isinstance(value, numbers.Real) \
            or not math.isfinite(float(value)):
        paren = f" ({unit})" if unit else ""
        raise InputError(f"expected a finite number{paren}, found {_found(value)}",
                         where="${" + name + "}")
    x = float(value)
    if minimum is not None and x < minimum:
        raise InputError(f"expected at least {minimum:g}{u}, found {x:g}{u}",
                         where="${" + name + "}")
    return x


def _members(hint: Any) -> tuple[Any, ...]:
    """The alternatives of a type hint (``float | None`` -> float, NoneType)."""
    if typing.get_origin(hint) in (Union, types.UnionType):
        return tuple(typing.get_args(hint))
    return (hint,)


def _kind_ok(value: Any, hint: Any) -> bool | None:
    """Whether ``value`` fits one alternative ``hint`` (None: a hint this does not judge)."""
    origin = typing.get_origin(hint)
    if hint is type(None):
        return value is None
    if hint is Any:
        return True
    if origin is Literal:
        return value in typing.get_args(hint)
    if hint is bool:
        return isinstance(value, bool | np.bool_)
    if hint is float:
        return isinstance(value, numbers.Real) and not isinstance(value, bool)
    if hint is int:
        return (isinstance(value, numbers.Real) and not isinstance(value, bool)
                and math.isfinite(float(value)) and float(value).is_integer())
    if hint is str:
        return isinstance(value, str)
    if origin in (Sequence, list, tuple, typing.get_origin(Sequence[int])):
        if isinstance(value, str | bytes) or not isinstance(value, Sequence | np.ndarray):
            return False
        args = [a for a in typing.get_args(hint) if a is not Ellipsis]
        if len(args) == 1:
            return all(_kind_ok(v, args[0]) is not False for v in value)
        return True
    if origin in (dict, Mapping, typing.get_origin(Mapping[str, int])):
        return isinstance(value, Mapping)
    if isinstance(hint, type):
        return isinstance(value, hint)
    return None


def _describe(hint: Any, plural: bool = False) -> str:
    names = []
    for m in _members(hint):
        origin = typing.get_origin(m)
        if m is type(None):
            names.append("None")
        elif origin is Literal:
            names.extend(repr(a) for a in typing.get_args(m))
        elif origin in (dict, Mapping):
            names.append("mappings" if plural else "a mapping")
        elif origin is not None:
            args = [a for a in typing.get_args(m) if a is not Ellipsis]
            inner = f" of {_describe(args[0], plural=True)}" if len(args) == 1 else ""
            names.append(("sequences" if plural else "a sequence") + inner)
        elif m is int:
            names.append("whole numbers" if plural else "a whole number")
        elif m is float:
            names.append("numbers" if plural else "a number")
        elif m is str:
            names.append("strings" if plural else "a string")
        elif m is bool:
            names.append("True/False")
        else:
            names.append(getattr(m, "__name__", str(m)))
    return " or ".join(names)


def _takes_strings(hint: Any) -> bool:
    """Whether ``hint`` admits a sequence of strings (where a lone str is a likely slip)."""
    for m in _members(hint):
        origin = typing.get_origin(m)
        if origin is not None and origin not in (Literal, dict, Mapping):
            args = [a for a in typing.get_args(m) if a is not Ellipsis]
            if len(args) == 1 and str in _members(args[0]):
                return True
    return False


def checked_fields(obj: T) -> T:
    """``obj`` (an options dataclass) with each field checked against its annotation.

    A field annotated ``int`` must hold a whole number (``2.0`` becomes ``2``), ``float`` a
    real number that is not a bool, ``str`` and ``Literal`` a string (of the choices), a
    sequence a list/tuple/array and not a str (``"sine"`` would be read letter by letter);
    ``X | None`` admits None; numpy scalars become Python numbers. Ranges are the callers'
    own checks.

    Parameters
    ----------
    obj : dataclass instance
        The options, e.g. a ``PidOptions`` built in Python.

    Returns
    -------
    dataclass instance
        ``obj``, or a copy whose numpy scalars are Python numbers and whose whole-number
        fields given as floats are ints.

    Raises
    ------
    InputTypeError
        A field holds a value of another kind; the message names the field, what its
        annotation admits, and what was found.
    """
    try:
        hints = typing.get_type_hints(type(obj))
    except (NameError, TypeError):  # an annotation only importable when type checking
        return obj
    fixes: dict[str, Any] = {}
    for f in dataclasses.fields(obj):  # type: ignore[arg-type]
        hint = hints.get(f.name)
        if hint is None:
            continue
        value = getattr(obj, f.name)
        verdicts = [_kind_ok(value, m) for m in _members(hint)]
        if any(v is None for v in verdicts) or any(verdicts):
            members = _members(hint)
            if isinstance(value, np.generic) and not isinstance(value, np.str_):
                # numpy scalars as Python numbers: the range checks downstream (and
                # isinstance(x, int | float)) then see what a Python caller would pass
                value = value.item()
                fixes[f.name] = value
            if (int in members and float not in members
                    and isinstance(value, float) and value.is_integer()):
                fixes[f.name] = int(value)
            continue
        hint_text = ("; give a list, e.g. [" + repr(value) + "]"
                     if isinstance(value, str) and _takes_strings(hint) else "")
        raise InputTypeError(f"expected {_describe(hint)}, found {_found(value)}"
                             f"{hint_text}", where="${" + f.name + "}")
    return dataclasses.replace(obj, **fixes) if fixes else obj  # type: ignore[type-var]
