"""Exceptions raised by the fts library.

The numerical core raises these; only the CLI boundary turns them into a one-line message on
stderr and an exit code (``exit_code``: 2 = could not run, 1 = ran but the result is unacceptable).
"""

from __future__ import annotations

__all__ = [
    "FtsError",
    "InputError",
    "SchemaError",
    "SolverError",
    "InfeasibleError",
    "NotImplementedYet",
]


class FtsError(Exception):
    """Base class of every error fts raises on purpose.

    Parameters
    ----------
    message : str
        What is wrong, ideally "expected X but found Y".
    where : str, optional
        The file and/or field the message is about, e.g. ``"plant.json: model.den"``.
    hint : str, optional
        What the user can do about it.
    """

    exit_code = 2

    def __init__(self, message: str, *, where: str | None = None, hint: str | None = None):
        self.message = message
        self.where = where
        self.hint = hint
        super().__init__(self.one_line())

    def one_line(self) -> str:
        """The message as a single line: ``where: message (hint)``."""
        text = f"{self.where}: {self.message}" if self.where else self.message
        if self.hint:
            text += f"; hint: {self.hint}"
        return " ".join(text.split())

    def at(self, where: str) -> FtsError:
        """Prefix the location (e.g. the file name) and return self, for re-raising."""
        self.where = f"{where}: {self.where}" if self.where else where
        self.args = (self.one_line(),)
        return self


class InputError(FtsError, ValueError):
    """Invalid user input: a file, a field, an option or a value out of range."""


class SchemaError(InputError):
    """An artefact whose schema name or version this fts does not know."""


class SolverError(FtsError):
    """A numerical solver failed or returned an inaccurate result that must not be used."""


class InfeasibleError(FtsError):
    """The problem ran but the requested specifications cannot be met (exit code 1)."""

    exit_code = 1


class NotImplementedYet(FtsError):
    """A subcommand or option that is planned but not available in this version."""
