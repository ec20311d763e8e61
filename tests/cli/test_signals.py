"""Signals inside a command (issue 25), in-process: the boundary's handlers make Ctrl-C and
SIGTERM one line and 130/143 even when a library swallows or replaces the exception they
raise, and a run whose outputs are written is done. Each test sends the signal to this
process while the boundary's handlers are installed (the boundary restores the previous ones
when the command ends)."""

from __future__ import annotations

import signal
from pathlib import Path

import pytest
import typer
from typer.testing import CliRunner

from fts_tool._files import OutputSet
from fts_tool.cli.common import boundary


def _app(body: object) -> typer.Typer:
    app = typer.Typer()

    @app.command()
    @boundary
    def run(out: str = typer.Option("out.txt", "-o")) -> None:
        body(out)  # type: ignore[operator]

    return app


def _invoke(body: object, tmp_path: Path) -> tuple[int, str]:
    res = CliRunner().invoke(_app(body), ["-o", str(tmp_path / "out.txt")])
    return res.exit_code, res.stderr


class _Swallowed:
    """An object whose finaliser raises: Python cannot propagate that, it reports it as
    'unraisable' (as Cython code that ignores exceptions does)."""

    def __init__(self, exc: BaseException) -> None:
        self.exc = exc

    def __del__(self) -> None:
        raise self.exc


@pytest.mark.parametrize("sig, code, line", [(signal.SIGINT, 130, "interrupted"),
                                             (signal.SIGTERM, 143, "terminated")])
def test_a_signal_a_library_swallowed_still_stops_the_run(sig: int, code: int, line: str,
                                                          tmp_path: Path):
    """The signal's exception raised where it cannot propagate (scipy's Sobol set-up under
    SIGTERM printed a traceback and the run went on to exit 0)."""
    ran_on: list[int] = []

    def step(i: int) -> None:
        ran_on.append(i)

    def body(out: str) -> None:
        try:
            signal.raise_signal(sig)
        except BaseException as exc:  # noqa: BLE001  (as the C code would: it is lost)
            _Swallowed(exc)  # finalised at once: reported as unraisable
        for i in range(10_000):  # the next Python call stops on the signal raised again
            step(i)
        outs = OutputSet()  # and at the latest, nothing is committed
        outs.add(out, "never\n")
        outs.commit()

    assert _invoke(body, tmp_path) == (code, f"fts: error: {line}\n")
    assert ran_on == []
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("sig, code, line", [(signal.SIGINT, 130, "interrupted"),
                                             (signal.SIGTERM, 143, "terminated")])
def test_a_signal_a_library_replaced_is_still_that_signal(sig: int, code: int, line: str,
                                                          tmp_path: Path):
    """pydantic turned a KeyboardInterrupt raised while it built a validator into a
    SchemaError: 'internal error ... please report' for a Ctrl-C."""
    def body(out: str) -> None:
        try:
            signal.raise_signal(sig)
        except BaseException as exc:  # noqa: BLE001
            raise RuntimeError("Error building validator") from exc

    assert _invoke(body, tmp_path) == (code, f"fts: error: {line}\n")


def test_a_signal_after_the_outputs_are_written_does_not_undo_the_run(tmp_path: Path):
    def body(out: str) -> None:
        outs = OutputSet()
        outs.add(out, "done\n")
        outs.commit()
        signal.raise_signal(signal.SIGTERM)  # while the summary is printed, say
        typer.echo("summary", err=True)

    assert _invoke(body, tmp_path) == (0, "summary\n")
    assert (tmp_path / "out.txt").read_text() == "done\n"


def test_a_signal_before_the_commit_writes_nothing(tmp_path: Path):
    def body(out: str) -> None:
        outs = OutputSet()
        outs.add(out, "never\n")
        signal.raise_signal(signal.SIGINT)
        outs.commit()

    assert _invoke(body, tmp_path) == (130, "fts: error: interrupted\n")
    assert list(tmp_path.iterdir()) == []


def test_a_swallowed_signal_stops_the_commit_at_the_latest(tmp_path: Path):
    """Should the one-shot trace function be lost (another tool's settrace), the commit is
    vetoed: the run stops with nothing written."""
    import sys

    def body(out: str) -> None:
        outs = OutputSet()
        outs.add(out, "never\n")
        try:
            signal.raise_signal(signal.SIGTERM)
        except BaseException as exc:  # noqa: BLE001
            _Swallowed(exc)
        sys.settrace(None)
        outs.commit()

    assert _invoke(body, tmp_path) == (143, "fts: error: terminated\n")
    assert list(tmp_path.iterdir()) == []
