"""Shared test helpers: the CLI in-process (typer's CliRunner) and in a subprocess, the paper's
plants, and the session-scoped paper chain."""

from __future__ import annotations

import functools
import json
import os
import subprocess
import sys
import warnings
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SHARED = ROOT.parent / "shared"
DATA = SHARED / "data"
EXAMPLES = ROOT / "examples"

# Eq. 19 of the FTS paper as an fts3 plant in SI (output m)
EQ19_PARAMS = {"gain": 1.1013e-6, "f0_hz": 3215.0, "zeta": 0.008, "tau_s": 1.5e-4}
FTS_PLANT = {
    "schema": "fts.plant/1",
    "units": {"input": "V", "output": "m"},
    "model": {"structure": "fts3", "params": dict(EQ19_PARAMS)},
}
# The FTS paper's design settings: its LP (Eqs. 10-11) on its continuous loop, DOB and
# feedforward cut-offs 800 Hz and 2 kHz (Sec. IV-B); fts's defaults differ (refined, sampled
# loop, DOB cut-off chosen to keep the margins at the plant input). The paper's 800 Hz breaks
# them (26 deg of phase margin at the plant input), which tune refuses unless accepted.
PAPER_TUNE = {"method": "lp", "loop": "continuous", "dob_cutoff_hz": 800.0,
              "ff_cutoff_hz": 2000.0, "accept_dob_margins": True}
# IFF paper, Sec. 5
PHYS = {"mass_kg": 0.25, "flexure_stiffness_n_per_m": 300e6,
        "actuator_stiffness_n_per_m": 100e6, "damping_n_s_per_m": 10.0}
IFF_PLANT = {"schema": "fts.plant/1", "units": {"input": "m", "output": "m"}, "physical": PHYS}


@dataclass
class Run:
    code: int
    stdout: str
    stderr: str


@functools.cache
def _runner():  # noqa: ANN202
    """typer's CliRunner, with the click command built once per test process.

    ``CliRunner.invoke`` rebuilds the click command from the typer app on every call (~8 ms,
    ~400 calls in the suite); the command holds no state between invocations, so building it
    once tests the same command.
    """
    import typer.testing

    typer.testing._get_command = functools.cache(typer.testing._get_command)
    return typer.testing.CliRunner()


def run_fts(*args: str, cwd: Path | None = None) -> Run:
    """The CLI in-process (typer's CliRunner): stdout, stderr and exit code kept apart."""
    from fts_tool.cli import app

    runner = _runner()
    old = Path.cwd()
    try:
        if cwd is not None:
            os.chdir(cwd)
        with warnings.catch_warnings():
            res = runner.invoke(app, list(args), env={"NO_COLOR": "1", "COLUMNS": "120"})
    finally:
        os.chdir(old)
    return Run(res.exit_code, res.stdout, res.stderr)


def run_fts_process(*args: str, cwd: Path | None = None,
                    env: dict[str, str] | None = None, timeout: float = 300) -> Run:
    """The CLI in a real subprocess (entry-point smoke tests, signals)."""
    full_env = {**os.environ, "NO_COLOR": "1", "COLUMNS": "120", **(env or {})}
    proc = subprocess.run([sys.executable, "-m", "fts_tool", *args], capture_output=True,
                          text=True, cwd=cwd, env=full_env, timeout=timeout)
    return Run(proc.returncode, proc.stdout, proc.stderr)


def one_line_error(r: Run) -> bool:
    """The CLI contract for a failed run: exactly one stderr line, no traceback."""
    return (r.stderr.count("\n") == 1 and r.stderr.startswith("fts: error: ")
            and "Traceback" not in r.stderr)


def write_json(path: Path, data: object) -> Path:
    path.write_text(json.dumps(data))
    return path


@pytest.fixture
def fts_plant_file(tmp_path: Path) -> Path:
    return write_json(tmp_path / "plant.json", FTS_PLANT)


def require_data(*parts: str) -> Path:
    """A data set of ../shared/data, or a reported skip (CI sets FTS_REQUIRE_DATA=1, which
    turns the skip into a failure)."""
    p = DATA.joinpath(*parts)
    if not p.exists():
        if os.environ.get("FTS_REQUIRE_DATA") == "1":
            pytest.fail(f"real data set missing: {p} (FTS_REQUIRE_DATA=1)")
        pytest.skip(f"real data set missing: {p} (../shared/data is not beside the checkout)")
    return p





@pytest.fixture(scope="module")
def scheduler():
    """A Dask scheduler address (``--workers tcp://...``, issue 27): a LocalCluster in this
    process, one worker with two threads, over TCP so that its address is one a user would
    give. One per test module: a cluster left running would keep drawing from Python's
    ``random`` in its threads, which hypothesis's tests elsewhere take for a flaw of theirs."""
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False,
                                  protocol="tcp://", host="127.0.0.1",
                                  dashboard_address="127.0.0.1:0") as cluster:
        yield cluster.scheduler_address
