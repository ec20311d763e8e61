"""The ``fts`` command line: thin typer adapters over the public Python API.

Exit codes: 0 success, 1 the run finished but the result is unacceptable (a failed check,
infeasible specs), 2 the run could not be done (bad option or input, or an internal error,
which says so), 130 interrupted (Ctrl-C), 143 terminated (SIGTERM). Every error is one line on
stderr starting ``fts: error:``.
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from typing import Any

import typer
from typer.core import TyperGroup

from .._version import DISTRIBUTION, __version__
from .common import EXIT_ERROR, EXIT_INTERRUPTED, error_line


class _Unusable(Exception):
    """A command-line value refused before click converts it."""


# the options whose value is a directory (every other path an option or argument takes names
# a file)
DIRECTORY_OPTIONS = ("--plots", "--plot-fe", "--out")


def _refuse_unusable(args: list[str]) -> None:
    """Values the conversion to a path would change into something else, refused as given:
    an empty one (no file, number or unit is ''; as a path it becomes the current directory)
    and a file name ending in '/', '/.' or '/..' (the OS reads a directory there; as a path
    ``out.json/`` becomes ``out.json``)."""
    for i, a in enumerate(args):
        if a == "--":
            return
        opt, value = (a.split("=", 1) if a.startswith("--") and "=" in a else
                      (args[i - 1] if i and args[i - 1].startswith("-") else "argument", a))
        if a.startswith("-") and "=" not in a:
            continue
        if value == "":
            raise _Unusable(f"{opt}: expected a value, found an empty string")
        if opt not in DIRECTORY_OPTIONS and value.endswith(("/", "/.", "/..")):
            ending = value[len(value.rstrip("./")):]
            raise _Unusable(f"{value}: expected a file name, found a directory path (it "
                            f"ends in '{ending}')")


class _OneLineGroup(TyperGroup):
    """Click's usage errors (three lines with a usage banner) folded into one line."""

    def main(self, args: Sequence[str] | None = None, prog_name: str | None = None,
             complete_var: str | None = None, standalone_mode: bool = True,
             windows_expand_args: bool = True, **extra: Any) -> Any:
        try:
            _refuse_unusable(list(sys.argv[1:] if args is None else args))
            rv = super().main(args, prog_name, complete_var, standalone_mode=False,
                              windows_expand_args=windows_expand_args, **extra)
            code = rv if isinstance(rv, int) else 0
        except _Unusable as err:
            error_line(str(err))
            code = EXIT_ERROR
        except typer.Abort:
            error_line("interrupted")
            code = EXIT_INTERRUPTED
        except typer.TyperException as err:
            ctx = getattr(err, "ctx", None)
            where = f" (see '{ctx.command_path} --help')" if ctx is not None else ""
            error_line(f"{err.format_message()}{where}")
            code = EXIT_ERROR
        if standalone_mode:
            sys.exit(code)
        return code


app = typer.Typer(
    name="fts",
    cls=_OneLineGroup,
    help="Design, identify, tune and verify piezo-actuated fast tool servos.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    # plain click help: typer's rich help imports rich.markdown + markdown_it and would
    # double `fts --help` start-up (budget: <= 2x `import typer, rich`)
    rich_markup_mode=None,
)


def _version(value: bool) -> None:
    if value:
        typer.echo(f"fts {__version__} ({DISTRIBUTION})")
        raise typer.Exit(0)


@app.callback()
def _root(
    version: bool = typer.Option(False, "--version", callback=_version, is_eager=True,
                                 help="Print the version and exit."),
) -> None:
    """fts: the open toolchain for fast tool servos and nanopositioners."""


from . import demo as _demo  # noqa: E402,F401  (registers commands)
from . import identify as _identify  # noqa: E402,F401
from . import optimize as _optimize  # noqa: E402,F401
from . import reproduce as _reproduce  # noqa: E402,F401
from . import schema as _schema  # noqa: E402,F401
from . import tune as _tune  # noqa: E402,F401
from . import verify as _verify  # noqa: E402,F401


def main() -> None:
    """Console-script entry point.

    Runs the typer app and exits with its code (0 ok, 1 result unacceptable, 2 could not
    run, 130 interrupted).

    Returns
    -------
    None
        It exits through ``SystemExit``.
    """
    try:
        app()
    except KeyboardInterrupt:  # outside a command's boundary (parsing, start-up)
        error_line("interrupted")
        sys.exit(EXIT_INTERRUPTED)


__all__ = ["app", "main"]
