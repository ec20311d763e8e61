"""Reproducible results (issue 28): the same inputs and options give the same artefact on an
idle and on a loaded machine, apart from the provenance timestamp and the measured durations
(``solve_time_s``, ``wall_s``, ``seconds``), which record how long the run took.

Two kinds of test. The quick ones run each command with the clock frozen and with a clock
that races ahead 10^4 s at every reading: a stopping rule on elapsed time gives a different
answer under one of them. The slow ones are the issue's acceptance: four runs at once beside a
CPU burner per core, artefacts compared byte for byte.
"""

from __future__ import annotations

import itertools
import os
import re
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

import pytest

from ..conftest import FTS_PLANT, run_fts, write_json

# the fields that hold a time of day or a measured duration; everything else must match
_CLOCK_FIELDS = re.compile(rb'("(?:created_utc|solve_time_s|wall_s|seconds)"\s*:\s*)'
                           rb'("[^"]*"|[-+0-9.eE]+)')


def masked(data: bytes) -> bytes:
    """The artefact's bytes with the timestamp and the measured durations blanked."""
    out, n = _CLOCK_FIELDS.subn(rb"\1null", data)
    assert b'"created_utc"' not in data or n >= 1  # the mask found what it is for
    return out


@contextmanager
def _clock(step_s: float) -> Iterator[None]:
    """Every reading of ``time.perf_counter``/``monotonic``/``time`` ``step_s`` after the
    last (0: a frozen clock)."""
    ticks = itertools.count(1e6, step_s) if step_s else itertools.repeat(1e6)

    def fake() -> float:
        return float(next(ticks))

    saved = time.perf_counter, time.monotonic, time.time
    time.perf_counter = time.monotonic = time.time = fake
    try:
        yield
    finally:
        time.perf_counter, time.monotonic, time.time = saved


def chirp_sweep(d: Path) -> None:
    """A short noisy chirp through the FTS paper's plant (plant.json and sweep.csv in ``d``)."""
    write_json(d / "plant.json", FTS_PLANT)
    for args in (["excite", "--kind", "chirp", "--f-start", "20", "--f-stop", "5000",
                  "--duration", "0.2", "-o", "exc.csv", "-q"],
                 ["simulate", "plant.json", "exc.csv", "--noise", "0.5%", "-o", "sweep.csv",
                  "-q"]):
        r = run_fts(*args, cwd=d)
        assert r.code == 0, r.stderr


def _plant(d: Path) -> None:
    write_json(d / "plant.json", FTS_PLANT)


def _loop(d: Path) -> None:
    """The plant and a PID tuned for it (no DOB or feedforward: cheap) for verify."""
    from fts_tool.artefacts import dumps_artefact, parse_artefact
    from fts_tool.tuning.pid import tune_pid

    _plant(d)
    c = tune_pid(parse_artefact(FTS_PLANT, "plant"), grid_points=800, dob_cutoff_hz=None,
                 ff_cutoff_hz=None)
    (d / "controller.json").write_text(dumps_artefact(c.artefact))


# (name, inputs builder, arguments) for the quick clock tests: cheap settings of the commands
# that stop on a count or a tolerance (verify's Monte-Carlo is a fixed number of seeded
# samples: only the slow test runs it)
QUICK: list[tuple[str, Callable[[Path], None], list[str]]] = [
    ("tune", _plant, ["tune", "plant.json", "--grid-points", "800", "--loop", "continuous",
                      "--no-dob", "--no-ff", "-q", "-o", "out.json"]),
    ("optimize", lambda d: None, ["optimize", "--maxiter", "6", "--popsize", "6", "--seed",
                                  "5", "-q", "-o", "out.json"]),
    ("identify --order auto", chirp_sweep, ["identify", "sweep.csv", "--fmin", "20", "--fmax",
                                       "5000", "--model", "rational", "--order", "auto",
                                       "--max-order", "8", "-q", "-o", "out.json"]),
]


@pytest.mark.parametrize("name, build, args", QUICK, ids=[q[0] for q in QUICK])
def test_the_clock_does_not_change_the_result(name: str, build: Callable[[Path], None],
                                              args: list[str], tmp_path: Path):
    """A frozen clock (no budget can run out) and a racing one (every budget runs out at
    once) give the same artefact."""
    build(tmp_path)
    results = []
    for step in (0.0, 1e4):
        with _clock(step):
            r = run_fts(*args, cwd=tmp_path)
        assert r.code == 0, (step, r.stderr)
        results.append((tmp_path / "out.json").read_bytes())
    assert masked(results[0]) == masked(results[1])


# --- the acceptance: four runs at once on a loaded machine ---------------------------------

def _burners() -> list[subprocess.Popen[bytes]]:
    """Two busy loops per CPU: the four runs get a third of the machine they would alone."""
    return [subprocess.Popen([sys.executable, "-c", "while True: pass"])
            for _ in range(2 * (os.cpu_count() or 2))]


def _under_load(d: Path, args: list[str], runs: int = 4) -> list[bytes]:
    """``fts args`` alone, then ``runs`` copies of it at once beside the burners, each in its
    own copy of ``d``'s inputs (the same relative paths, so the recorded command is the same);
    the alone run's artefact first. (Four loaded runs can agree with each other on the wrong
    answer: a budget runs out at the same iteration in each.)"""
    dirs = []
    for i in range(runs + 1):
        sub = d / f"run{i}"
        sub.mkdir()
        for f in d.iterdir():
            if f.is_file():
                (sub / f.name).write_bytes(f.read_bytes())
        dirs.append(sub)
    env = {**os.environ, "NO_COLOR": "1"}
    command = [sys.executable, "-m", "fts_tool", *args]
    alone = subprocess.run(command, cwd=dirs[0], env=env, capture_output=True, timeout=600)
    assert alone.returncode == 0, alone.stderr.decode()
    burners = _burners()
    try:
        procs = [subprocess.Popen(command, cwd=sub, env=env, stdout=subprocess.PIPE,
                                  stderr=subprocess.PIPE) for sub in dirs[1:]]
        outs = [p.communicate(timeout=600) for p in procs]
    finally:
        for b in burners:
            b.kill()
            b.wait()
    for p, (_, err) in zip(procs, outs, strict=True):
        assert p.returncode == 0, err.decode()
    return [(sub / "out.json").read_bytes() for sub in dirs]


LOADED: list[tuple[str, Callable[[Path], None], list[str]]] = [
    ("tune", _plant, ["tune", "plant.json", "--sample-rate-hz", "20e3",
                      "--computation-delay-samples", "1", "-q", "-o", "out.json"]),
    ("optimize --workers 2", lambda d: None, ["optimize", "--maxiter", "20", "--seed", "3",
                                              "--workers", "2", "-q", "-o", "out.json"]),
    ("identify --order auto", chirp_sweep, ["identify", "sweep.csv", "--fmin", "20", "--fmax",
                                       "5000", "--model", "rational", "--order", "auto",
                                       "-q", "-o", "out.json"]),
    ("verify --monte-carlo", _loop, ["verify", "plant.json", "controller.json",
                                     "--monte-carlo", "100", "--noise", "2nm", "-q", "-o",
                                     "out.json"]),
]


@pytest.mark.slow
@pytest.mark.parametrize("name, build, args", LOADED, ids=[q[0] for q in LOADED])
def test_parallel_runs_under_load_are_byte_identical(name: str, build: Callable[[Path], None],
                                                     args: list[str], tmp_path: Path):
    build(tmp_path)
    first, *rest = _under_load(tmp_path, args)
    for other in rest:
        assert masked(other) == masked(first)
