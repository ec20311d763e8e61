"""Subcommands that are planned but not implemented yet: they say so and exit 2."""

from __future__ import annotations

import typer

from .._version import __version__
from . import app
from .common import fail

_PLANNED = {
    "optimize": "flexure-mechanism model and dimension optimisation",
}


def _make(name: str, what: str) -> None:
    def command(ctx: typer.Context) -> None:
        raise fail(f"fts {name} ({what}) is not implemented yet in fts {__version__}; "
                   f"no output was written", 2)

    command.__doc__ = f"[not implemented yet] {what[0].upper()}{what[1:]}."
    app.command(name, context_settings={"allow_extra_args": True,
                                        "ignore_unknown_options": True})(command)


for _name, _what in _PLANNED.items():
    _make(_name, _what)
