"""The ``fts`` command line: thin typer adapters over the public Python API."""

from __future__ import annotations

import typer

from .._version import __version__

app = typer.Typer(
    name="fts",
    help="Design, identify, tune and verify piezo-actuated fast tool servos.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    # plain click help: typer's rich help imports rich.markdown + markdown_it and would
    # double `fts --help` start-up (issue #2 budget: <= 2x `import typer, rich`)
    rich_markup_mode=None,
)


def _version(value: bool) -> None:
    if value:
        typer.echo(f"fts {__version__}")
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
from . import schema as _schema  # noqa: E402,F401
from . import tune as _tune  # noqa: E402,F401
from . import verify as _verify  # noqa: E402,F401


def main() -> None:
    """Console-script entry point."""
    app()


__all__ = ["app", "main"]
