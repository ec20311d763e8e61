"""``-q`` is quiet (issue 18): Python warnings are captured at the CLI boundary, numerical
noise dropped, a warning that says something printed as ``warning: ...`` after the summary;
with ``-q`` nothing but an error reaches stderr, and no progress bar is drawn without a
terminal."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest
import typer
from typer.testing import CliRunner

from fts_tool.cli.common import JsonOpt, QuietOpt, boundary

from ..conftest import FTS_PLANT, run_fts, run_fts_process, write_json


def _noisy_app() -> typer.Typer:
    app = typer.Typer()

    @app.command()
    @boundary
    def noisy(quiet: bool = QuietOpt, json_out: bool = JsonOpt,
              fail: bool = typer.Option(False, "--fail")) -> None:
        with np.errstate(all="warn"):
            np.log(np.zeros(2))  # divide by zero: noise
            np.exp(np.array([1e3]))  # overflow: noise
        warnings.warn("the old spelling", DeprecationWarning, stacklevel=1)  # not the user's
        for _ in range(3):  # said once
            warnings.warn("the matrix is ill-conditioned", UserWarning, stacklevel=1)
        if fail:
            raise typer.Exit(1)
        typer.echo("result")

    return app


def _invoke(*args: str) -> tuple[int, str, str]:
    res = CliRunner().invoke(_noisy_app(), list(args), env={"NO_COLOR": "1"})
    return res.exit_code, res.stdout, res.stderr


def test_informative_warning_once_noise_dropped():
    code, out, err = _invoke()
    assert code == 0 and out == "result\n"
    assert err == "warning: the matrix is ill-conditioned (UserWarning)\n"


def test_a_finished_failing_run_still_warns():
    code, _, err = _invoke("--fail")
    assert code == 1 and err == "warning: the matrix is ill-conditioned (UserWarning)\n"


@pytest.mark.parametrize("flag", ["-q", "--json"])
def test_quiet_and_json_silence_every_warning(flag):
    code, out, err = _invoke(flag)
    assert code == 0 and out == "result\n" and err == ""


def test_tune_quiet_on_an_aliased_plant(tmp_path: Path):
    """The FTS plant's 3.2 kHz mode above the 2.5 kHz Nyquist frequency of a 5 kHz loop:
    the summary warns of it, -q prints nothing."""
    write_json(tmp_path / "plant.json", FTS_PLANT)
    # the warning comes before the design: the cheapest design that exists at 5 kHz
    lp = ("--method", "lp", "--no-dob", "--no-ff", "--crossover-hz", "200")
    r = run_fts("tune", "plant.json", "--sample-rate-hz", "5000", "-q", *lp, cwd=tmp_path)
    assert r.code == 0 and r.stderr == "", r.stderr
    r = run_fts("tune", "plant.json", "--sample-rate-hz", "5000", "-o", "c2.json", *lp,
                cwd=tmp_path)
    assert r.code == 0
    assert "warning: plant.json: the mode at 3215 Hz lies above the loop's Nyquist" in \
        " ".join(r.stderr.split())


@pytest.mark.slow
def test_verify_monte_carlo_quiet_and_no_bar_without_a_terminal(tmp_path: Path):
    write_json(tmp_path / "plant.json", FTS_PLANT)
    assert run_fts("tune", "plant.json", "-q", "--no-dob", "--no-ff", cwd=tmp_path).code == 0
    args = ("verify", "plant.json", "controller.json", "--monte-carlo", "10",
            "--hysteresis", "0", "--duration-s", "0.02")
    r = run_fts(*args, "-q", cwd=tmp_path)
    assert r.code in (0, 1) and r.stderr == "", r.stderr
    r = run_fts(*args, cwd=tmp_path)
    assert r.code in (0, 1) and "Monte-Carlo" in r.stdout + r.stderr
    assert "ETA" not in r.stderr and "/11" not in r.stderr  # no bar (10 + 1 steps) on a pipe


@pytest.mark.slow
def test_optimize_pareto_quiet_subprocess(tmp_path: Path):
    r = run_fts_process("optimize", "--evaluate", "--pareto", "3", "--tolerance", "0.01mm",
                        "-q", "-o", "m.json", cwd=tmp_path)
    assert r.code == 0 and r.stderr == "", r.stderr


def _noisy(fn):
    def wrapped(*args, **kwargs):
        with np.errstate(all="warn"):
            np.log(np.zeros(2))  # noise: dropped
        for _ in range(2):
            warnings.warn("the matrix is ill-conditioned", UserWarning, stacklevel=1)
        return fn(*args, **kwargs)
    return wrapped


def test_library_warnings_are_written_into_the_artefact(tmp_path: Path, monkeypatch):
    """What the summary says is what the file holds: a Python warning raised inside the
    computation lands in the controller's (and a plant fit's) ``warnings``, once, and the
    summary shows it once; numerical noise in neither."""
    import json

    from fts_tool.ident import identify as ident_mod
    from fts_tool.tuning import pid as pid_mod

    text = "the matrix is ill-conditioned (UserWarning)"
    monkeypatch.setattr(pid_mod, "_synthesise", _noisy(pid_mod._synthesise))
    plant = write_json(tmp_path / "plant.json", FTS_PLANT)
    r = run_fts("tune", str(plant), "--method", "lp", "--no-dob", "--no-ff",
                "-o", str(tmp_path / "c.json"))
    assert r.code == 0, r.stderr
    assert r.stderr.count(text) == 1 and "divide by zero" not in r.stderr
    assert json.loads((tmp_path / "c.json").read_text())["warnings"].count(text) == 1

    monkeypatch.setattr(ident_mod, "_all_candidates", _noisy(ident_mod._all_candidates))
    f = np.geomspace(100, 10e3, 200)
    h = 1.0 / (1 - (f / 3000) ** 2 + 2j * 0.02 * f / 3000)
    np.savetxt(tmp_path / "frf.csv", np.column_stack([f, h.real, h.imag]), delimiter=",",
               header="freq_hz,re,im", comments="")
    r = run_fts("identify", str(tmp_path / "frf.csv"), "-o", str(tmp_path / "p.json"))
    assert r.code == 0, r.stderr
    assert r.stderr.count(text) == 1
    fit = json.loads((tmp_path / "p.json").read_text())["fit"]
    assert fit["warnings"].count(text) == 1 and not any("divide" in w for w in fit["warnings"])
