"""Standard streams and the environment (issue 25): ``--json`` writes only what it says, a
closed or dead standard error never changes the exit code, a closed standard output is refused
before the work, matplotlib's environment cannot break or clutter a run.

The in-process tests call the click group directly with ``sys.stderr`` replaced (CliRunner
would put its own capture there); the subprocess ones run the real console script's path,
file descriptors and all.
"""

from __future__ import annotations

import errno
import io
import json
import os
import subprocess
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import pytest

from ..conftest import FTS_PLANT, run_fts, write_json

LP = ["--method", "lp", "--loop", "continuous", "--no-dob", "--no-ff"]


def test_json_without_o_writes_no_default_file(tmp_path: Path):
    """``--json`` prints the artefact; the default controller.json is neither written nor
    replaced (it was silently overwritten)."""
    write_json(tmp_path / "plant.json", FTS_PLANT)
    (tmp_path / "controller.json").write_text("mine")
    r = run_fts("tune", "plant.json", *LP, "--json", cwd=tmp_path)
    assert r.code == 0, r.stderr
    assert json.loads(r.stdout)["schema"] == "fts.controller/4"
    assert (tmp_path / "controller.json").read_text() == "mine"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["controller.json", "plant.json"]


def test_json_with_o_writes_both(tmp_path: Path):
    write_json(tmp_path / "plant.json", FTS_PLANT)
    r = run_fts("tune", "plant.json", *LP, "--json", "-o", "c.json", cwd=tmp_path)
    assert r.code == 0, r.stderr
    assert json.loads(r.stdout) == json.loads((tmp_path / "c.json").read_text())


class _DeadPipe(io.StringIO):
    """A standard error whose reader has gone."""

    def write(self, s: str) -> int:
        raise BrokenPipeError(errno.EPIPE, "Broken pipe")

    def flush(self) -> None:
        raise BrokenPipeError(errno.EPIPE, "Broken pipe")

    def fileno(self) -> int:
        raise io.UnsupportedOperation("no descriptor")  # nothing to point at /dev/null


@contextmanager
def _stderr(stream: object) -> Iterator[None]:
    saved = sys.stderr
    sys.stderr = stream  # type: ignore[assignment]
    try:
        yield
    finally:
        sys.stderr = saved


def _app_code(*args: str, cwd: Path) -> int:
    from fts_tool.cli import app

    old = Path.cwd()
    os.chdir(cwd)
    try:
        return int(app(list(args), prog_name="fts", standalone_mode=False))
    finally:
        os.chdir(old)


@pytest.mark.parametrize("stream", [None, _DeadPipe()], ids=["closed", "dead pipe"])
def test_a_gone_stderr_keeps_the_exit_codes(stream: object, tmp_path: Path):
    """2 for bad input (the line escaped the boundary: exit 1), 0 for a run whose summary
    cannot be printed (exit 1 after writing its artefact), 1 for a failed check."""
    write_json(tmp_path / "plant.json", FTS_PLANT)
    with _stderr(stream):
        assert _app_code("tune", "missing.json", cwd=tmp_path) == 2
        assert _app_code("tune", "plant.json", *LP, "-o", "c.json", cwd=tmp_path) == 0
        assert _app_code("verify", "plant.json", "c.json", "--hysteresis", "0",
                         "--duration-s", "0.02", "--phase-margin-min-deg", "89", "-o",
                         "r.json", cwd=tmp_path) == 1
        assert _app_code("tune", "plant.json", "--bogus", cwd=tmp_path) == 2  # click's
    assert json.loads((tmp_path / "c.json").read_text())["schema"] == "fts.controller/4"
    assert not json.loads((tmp_path / "r.json").read_text())["passed"]


def _fts(*args: str, cwd: Path, env: dict[str, str] | None = None,
         close: tuple[int, ...] = (), **kw: object) -> subprocess.CompletedProcess[str]:
    """The CLI as the console script runs it, with descriptors in ``close`` closed."""
    def child() -> None:
        for fd in close:
            os.close(fd)

    return subprocess.run([sys.executable, "-m", "fts_tool", *args], cwd=cwd, text=True,
                          env={**os.environ, "NO_COLOR": "1", **(env or {})},
                          preexec_fn=child, timeout=300, **kw)  # type: ignore[call-overload]


def test_an_invalid_matplotlib_backend_does_not_matter(tmp_path: Path):
    """fts draws without pyplot: ``MPLBACKEND=bogus`` made the import fail (an internal
    error). A fresh interpreter, since matplotlib reads it once, at its import; the whole
    command is the slow test below."""
    code = ("from fts_tool.plots import figure_bytes, new_figure; import sys; "
            "sys.stdout.buffer.write(figure_bytes(new_figure(figsize=(1, 1)))[:4])")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, timeout=120,
                       env={**os.environ, "MPLBACKEND": "bogus"}, cwd=tmp_path)
    assert r.returncode == 0 and r.stderr == b"", r.stderr
    assert r.stdout == b"\x89PNG"


@pytest.mark.slow
def test_an_unwritable_matplotlib_home_neither_breaks_nor_clutters_a_run(tmp_path: Path):
    """No HOME or config directory to write (a file where a directory should be: refused to
    root too) and an invalid backend: the figure is written, ``-q`` prints nothing (matplotlib
    builds its font cache anew: seconds)."""
    write_json(tmp_path / "plant.json", FTS_PLANT)
    (tmp_path / "home").write_text("not a directory")
    env = {"HOME": str(tmp_path / "home"), "MPLCONFIGDIR": str(tmp_path / "home" / "mpl"),
           "XDG_CACHE_HOME": str(tmp_path / "home" / "cache"), "MPLBACKEND": "bogus"}
    r = _fts("tune", "plant.json", *LP, "-q", "-o", "c.json", "--plot", "n.png",
             cwd=tmp_path, env=env, capture_output=True)
    assert r.returncode == 0 and r.stderr == "", r.stderr
    assert (tmp_path / "n.png").read_bytes().startswith(b"\x89PNG")


@pytest.mark.slow
def test_matplotlib_environment_summary(tmp_path: Path):
    write_json(tmp_path / "plant.json", FTS_PLANT)
    (tmp_path / "home").write_text("not a directory")
    env = {"HOME": str(tmp_path / "home"), "MPLCONFIGDIR": str(tmp_path / "home" / "mpl")}
    r = _fts("tune", "plant.json", *LP, "-o", "c.json", "--plot", "n.png", cwd=tmp_path,
             env=env, capture_output=True)
    assert r.returncode == 0, r.stderr
    assert "atplotlib" not in r.stderr and "mkdir" not in r.stderr
    assert r.stderr.rstrip().endswith("wrote c.json, n.png")


def test_demo_json_with_a_closed_stdout_is_refused_before_the_work(tmp_path: Path):
    """It wrote all 17 files, then failed."""
    r = _fts("demo", "--out", "d", "--json", cwd=tmp_path, close=(1,), stderr=subprocess.PIPE)
    assert r.returncode == 2 and r.stderr.count("\n") == 1, r.stderr
    assert "standard output is closed" in r.stderr
    assert list(tmp_path.iterdir()) == []


@pytest.mark.slow
@pytest.mark.parametrize("close", [(2,), ()], ids=["closed", "dead pipe"])
def test_a_gone_stderr_keeps_the_exit_codes_in_a_process(close: tuple[int, ...],
                                                         tmp_path: Path):
    """The same as the in-process test, with real descriptors: ``2>&-`` and a pipe whose
    reader has gone. A closed descriptor 2 is taken by /dev/null at start-up, so no file the
    run opens becomes "standard error"."""
    write_json(tmp_path / "plant.json", FTS_PLANT)
    read_end, write_end = os.pipe()
    os.close(read_end)
    try:
        kw = {} if close else {"stderr": write_end}
        codes = [_fts(*args, cwd=tmp_path, close=close, **kw).returncode for args in (
            ["tune", "missing.json"],
            ["tune", "plant.json", *LP, "-o", "c.json", "--export-c", "c.h"],
            ["verify", "plant.json", "c.json", "--hysteresis", "0", "--duration-s", "0.02",
             "--phase-margin-min-deg", "89", "-o", "r.json"])]
    finally:
        os.close(write_end)
    assert codes == [2, 0, 1]
    assert json.loads((tmp_path / "c.json").read_text())["schema"] == "fts.controller/4"
    assert (tmp_path / "c.h").read_text().startswith("/*")


@pytest.mark.slow
def test_demo_json_to_a_dead_pipe_takes_the_directory_back(tmp_path: Path):
    """The summary on stdout is one of the demo's outputs: when it cannot be written, the
    directory's files go too."""
    read_end, write_end = os.pipe()
    os.close(read_end)
    try:
        r = _fts("demo", "--out", "d", "--json", cwd=tmp_path, stdout=write_end,
                 stderr=subprocess.PIPE)
    finally:
        os.close(write_end)
    assert r.returncode == 2 and r.stderr.count("\n") == 1, r.stderr
    assert "Broken pipe" in r.stderr
    assert list(tmp_path.iterdir()) == []
