"""Exceptions raised by the fts library.

The numerical core raises these; only the CLI boundary turns them into a one-line message on
stderr and an exit code (``exit_code``: 2 = could not run, 1 = ran but the result is unacceptable).

The core never names a command-line flag. A message names the *parameter* it is about as
``${name}`` (the Python keyword, e.g. ``${crossover_hz}``) and the *subject* it is about as
``${plant}``, ``${controller}``, ``${data}`` ...; :meth:`FtsError.render` substitutes them. From
Python the tokens render as the bare names; the CLI renders parameters as their flags
(``crossover_hz`` -> its long option) and subjects as the file the user gave.
"""

from __future__ import annotations

import re
from collections.abc import Mapping

__all__ = [
    "FtsError",
    "InputError",
    "InputTypeError",
    "SchemaError",
    "SolverError",
    "InfeasibleError",
    "NotImplementedYet",
    "render_names",
]

_TOKEN = re.compile(r"\$\{([A-Za-z_][A-Za-z0-9_]*)\}")


def render_names(text: str, names: Mapping[str, str] | None = None) -> str:
    """Replace every ``${name}`` in ``text`` by ``names[name]`` (default: the bare name).

    Parameters
    ----------
    text : str
        A message that may hold tokens ``${name}`` (``name`` a Python identifier).
    names : Mapping of str to str, optional
        Replacement of each token name (the CLI maps a parameter to its flag and a subject to
        the file the user gave). A token not in it, or every token when None, renders as its
        bare name (``${crossover_hz}`` -> ``crossover_hz``).

    Returns
    -------
    str
        ``text`` with every token substituted; the rest (whitespace included) is unchanged.
    """
    table = names or {}
    return _TOKEN.sub(lambda m: table.get(m.group(1), m.group(1)), text)


class FtsError(Exception):
    """Base class of every error fts raises on purpose.

    Parameters
    ----------
    message : str
        What is wrong, ideally "expected X but found Y". May name parameters as ``${name}``.
    where : str, optional
        The subject and/or field the message is about, e.g. ``"${plant}: model.den"``.
    hint : str, optional
        What the user can do about it (may name parameters as ``${name}``).
    """

    exit_code = 2

    def __init__(self, message: str, *, where: str | None = None, hint: str | None = None):
        self.message = message
        self.where = where
        self.hint = hint
        super().__init__(self.one_line())

    def render(self, names: Mapping[str, str] | None = None) -> str:
        """The message as one line, ``where: message; hint: ...``, tokens substituted."""
        text = f"{self.where}: {self.message}" if self.where else self.message
        if self.hint:
            text += f"; hint: {self.hint}"
        return " ".join(render_names(text, names).split())

    def one_line(self) -> str:
        """The message as a single line with parameter and subject names as in Python."""
        return self.render()

    def at(self, where: str) -> FtsError:
        """Prefix the location (e.g. the file name) and return self, for re-raising."""
        self.where = f"{where}: {self.where}" if self.where else where
        self.args = (self.one_line(),)
        return self


class InputError(FtsError, ValueError):
    """Invalid user input: a file, a field, an option or a value out of range."""


class InputTypeError(InputError, TypeError):
    """An argument of the wrong type given from Python (e.g. a path where a Plant is expected).

    It is an :class:`InputError` (exit code 2, one line) and a :class:`TypeError`, so code
    that catches either catches it.
    """


class SchemaError(InputError):
    """An artefact whose schema name or version this fts does not know."""


class SolverError(FtsError):
    """A numerical solver failed or returned an inaccurate result that must not be used."""


class InfeasibleError(FtsError):
    """The problem ran but the requested specifications cannot be met (exit code 1)."""

    exit_code = 1


class NotImplementedYet(FtsError):
    """A subcommand or option that is planned but not available in this version."""
