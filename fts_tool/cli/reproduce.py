"""``fts reproduce``: regenerate or check docs/reproduction.md (a developer command)."""

from __future__ import annotations

import sys
from pathlib import Path

import typer

from . import app
from .common import boundary

WRITE_COMMAND = "fts reproduce --write"


@app.command("reproduce", hidden=True)
@boundary
def reproduce_cmd(
    write: bool = typer.Option(False, "--write", help="Rewrite the file."),
    check_only: bool = typer.Option(False, "--check", help="Exit 1 if the file is stale."),
    path: Path = typer.Option(None, "--path", help="Default: docs/reproduction.md in the "
                              "working directory (the repository root)."),
) -> None:
    """The papers' numbers beside what fts computes (docs/reproduction.md)."""
    from .._files import write_atomic
    from ..workflows.reproduce import compute_sections, find_doc, render

    # found before the table is computed (a minute): a missing file is not "stale"
    target = find_doc(path, Path.cwd()) if (write or check_only) else None
    text = render(compute_sections(), WRITE_COMMAND)
    if write:
        assert target is not None
        write_atomic(target, text)
    elif check_only:
        assert target is not None
        current = target.read_text(encoding="utf-8")
        if current != text:
            sys.stderr.write(f"{target} is stale: run {WRITE_COMMAND}\n")
            raise typer.Exit(1)
    else:
        sys.stdout.write(text)
