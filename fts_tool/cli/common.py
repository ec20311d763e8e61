"""Shared CLI plumbing: the one error boundary, output conventions, rich console on stderr."""

from __future__ import annotations

import functools
import sys
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypeVar

import typer

if TYPE_CHECKING:
    from pydantic import BaseModel
    from rich.console import Console

F = TypeVar("F", bound=Callable[..., Any])

_console: Console | None = None


def console() -> Console:
    """Rich console on stderr; plain text without a TTY or with NO_COLOR (rich honours both)."""
    global _console
    if _console is None:
        from rich.console import Console

        _console = Console(stderr=True, highlight=False)
    return _console


def fail(message: str, code: int = 2) -> typer.Exit:
    """Print one line on stderr and return the Exit to raise."""
    sys.stderr.write(f"error: {' '.join(message.split())}\n")
    return typer.Exit(code)


def boundary(fn: F) -> F:
    """The single user-error boundary: FtsError -> one line on stderr + its exit code."""

    @functools.wraps(fn)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        from ..errors import FtsError

        try:
            return fn(*args, **kwargs)
        except FtsError as err:
            raise fail(err.one_line(), err.exit_code) from None
        except KeyboardInterrupt:
            sys.stderr.write("interrupted\n")
            raise typer.Exit(130) from None

    return wrapper  # type: ignore[return-value]


def emit_artefact(model: BaseModel, output: Path | None, *, json_out: bool) -> None:
    """Write the artefact atomically (if ``output``) and print it on stdout with ``--json``."""
    from ..artefacts import dumps_artefact, write_text_atomic

    text = dumps_artefact(model)
    if output is not None:
        write_text_atomic(output, text)
    if json_out:
        sys.stdout.write(text)


def fmt(value: float | None, spec: str = ".4g", unit: str = "") -> str:
    """Human formatting; ``None`` margins are infinite."""
    if value is None:
        return "inf"
    return f"{value:{spec}}{(' ' + unit) if unit else ''}"


OutputOpt = typer.Option(None, "-o", "--output", help="Artefact file to write.")
JsonOpt = typer.Option(False, "--json", help="Print the artefact as JSON on stdout "
                       "instead of the summary.")
QuietOpt = typer.Option(False, "-q", "--quiet", help="No summary or progress on stderr.")
