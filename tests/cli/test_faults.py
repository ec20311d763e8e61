"""Faults: SIGTERM (what CI runners send on cancel) and SIGINT during long work leave the old
artefact intact and no temporary file; the process pool of the optimiser gives the same
optimum as the single process. Issue 25: file-size limits on every multi-output command, and
SIGINT, SIGTERM and SIGKILL at random moments (start-up included) on the optimiser with
workers, verify's Monte-Carlo and identify."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest

from ..conftest import FTS_PLANT, write_json

OLD = b"old artefact\n"


def _run_and_signal(args: list[str], cwd: Path, sig: int, wait_s: float) -> int:
    env = {**os.environ, "NO_COLOR": "1"}
    # a background job inherits SIGINT ignored (and Python then keeps it ignored): give the
    # child the default disposition a terminal user's process has
    proc = subprocess.Popen([sys.executable, "-m", "fts_tool", *args], cwd=cwd, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    time.sleep(wait_s)
    assert proc.poll() is None, proc.communicate()  # still working
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    assert b"Traceback" not in err and err.count(b"\n") == 1, err
    return proc.returncode


@pytest.fixture(scope="module")
def designed(tmp_path_factory: pytest.TempPathFactory) -> Path:
    from fts_tool.artefacts import dumps_artefact, parse_artefact
    from fts_tool.tuning.pid import tune_pid

    d = tmp_path_factory.mktemp("faults")
    write_json(d / "plant.json", FTS_PLANT)
    c = tune_pid(parse_artefact(FTS_PLANT, "plant")).artefact
    (d / "controller.json").write_text(dumps_artefact(c))
    return d


@pytest.mark.slow
@pytest.mark.parametrize("sig, code", [(signal.SIGTERM, 143), (signal.SIGINT, 130)])
def test_signal_during_monte_carlo(designed: Path, sig: int, code: int):
    out = designed / f"report-{code}.json"
    out.write_bytes(OLD)
    rc = _run_and_signal(["verify", "plant.json", "controller.json", "--monte-carlo", "5000",
                          "-q", "-o", out.name], designed, sig, 4.0)
    assert rc == code
    assert out.read_bytes() == OLD
    assert not [p for p in designed.iterdir() if p.name.endswith(".tmp")]


@pytest.mark.slow
@pytest.mark.parametrize("sig, code", [(signal.SIGTERM, 143), (signal.SIGINT, 130)])
def test_signal_during_optimize(tmp_path: Path, sig: int, code: int):
    out = tmp_path / "mechanism.json"
    out.write_bytes(OLD)
    rc = _run_and_signal(["optimize", "--maxiter", "5000", "--workers", "2", "-q", "-o",
                          out.name], tmp_path, sig, 4.0)
    assert rc == code
    assert out.read_bytes() == OLD
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mechanism.json"]


def test_workers_give_the_same_optimum():
    from fts_tool.mechanism.optimize import OptimizeConfig, optimize_design

    cfg = OptimizeConfig()
    one = optimize_design(cfg, seed=3, maxiter=12, workers=1)
    two = optimize_design(cfg, seed=3, maxiter=12, workers=2)
    assert two.design == one.design and two.objective == one.objective
    assert two.history == one.history


# --- issue 25: file-size limits and signals at random moments --------------------------------

def _sweep_files(d: Path) -> None:
    """A short noisy chirp through the FTS paper's plant, and a controller for it."""
    from fts_tool.artefacts import dumps_artefact, parse_artefact
    from fts_tool.tuning.pid import tune_pid

    from .test_reproducible import chirp_sweep

    chirp_sweep(d)
    c = tune_pid(parse_artefact(FTS_PLANT, "plant"), grid_points=800, dob_cutoff_hz=None,
                 ff_cutoff_hz=None)
    (d / "controller.json").write_text(dumps_artefact(c.artefact))


@pytest.fixture(scope="module")
def inputs(tmp_path_factory: pytest.TempPathFactory) -> Path:
    d = tmp_path_factory.mktemp("fault-inputs")
    _sweep_files(d)
    return d


def _fresh(inputs: Path, where: Path) -> Path:
    """A run directory with copies of the inputs (each run alone in its directory)."""
    where.mkdir(parents=True)
    for name in ("plant.json", "sweep.csv", "controller.json"):
        shutil.copy(inputs / name, where / name)
    return where


INPUTS = {"plant.json", "sweep.csv", "controller.json"}

# every command that writes several outputs, with all of them
MULTI_OUTPUT = {
    "tune": ["tune", "plant.json", "--method", "lp", "--loop", "continuous", "-o", "out.json",
             "--plot", "n.png", "--export-c", "c.h"],
    "verify": ["verify", "plant.json", "controller.json", "--hysteresis", "0", "--duration-s",
               "0.02", "-o", "r.json", "--junit", "j.xml", "--plots", "pl"],
    "identify": ["identify", "sweep.csv", "-o", "p.json", "--plot", "b.png"],
    "optimize": ["optimize", "--maxiter", "3", "-o", "m.json", "--plot", "conv.png",
                 "--plot-mode", "mode.png", "--plant-out", "pp.json"],
}


def _run(args: list[str], cwd: Path, *, fsize: int | None = None,
         timeout: float = 300) -> subprocess.CompletedProcess[str]:
    def child() -> None:
        signal.signal(signal.SIGINT, signal.SIG_DFL)
        if fsize is not None:
            import resource

            resource.setrlimit(resource.RLIMIT_FSIZE, (fsize, fsize))

    return subprocess.run([sys.executable, "-m", "fts_tool", *args, "-q"], cwd=cwd,
                          capture_output=True, text=True, timeout=timeout, preexec_fn=child,
                          env={**os.environ, "NO_COLOR": "1"})


def _tree(d: Path) -> dict[str, bytes]:
    return {str(p.relative_to(d)): p.read_bytes() for p in sorted(d.rglob("*"))
            if p.is_file()}


@pytest.mark.slow
@pytest.mark.parametrize("command", list(MULTI_OUTPUT))
def test_file_size_limits_leave_every_file_as_it_was(command: str, inputs: Path,
                                                    tmp_path: Path):
    """``ulimit -f`` below the size of the smallest, the middle and the largest output (so
    that a different output is the first to fail each time), and at one byte: exit 2, one
    line saying so, the old outputs byte-identical, nothing new, no temporary file."""
    args = MULTI_OUTPUT[command]
    ref = _fresh(inputs, tmp_path / "reference")
    r = _run(args, ref)
    assert r.returncode == 0, r.stderr
    sizes = sorted({len(v) for k, v in _tree(ref).items() if k not in INPUTS})
    limits = sorted({1, sizes[0] - 1, sizes[len(sizes) // 2] - 1, sizes[-1] - 1})
    for limit in limits:
        d = _fresh(inputs, tmp_path / f"limit-{limit}")
        old = args[args.index("-o") + 1]
        (d / old).write_bytes(OLD)  # an existing output, to be kept
        before = _tree(d)
        r = _run(args, d, fsize=limit)
        assert r.returncode == 2, (limit, r.stderr)
        assert r.stderr.count("\n") == 1 and "File too large" in r.stderr, (limit, r.stderr)
        assert _tree(d) == before, (limit, set(_tree(d)) ^ set(before))
        assert sorted(p.name for p in d.iterdir()) == sorted(before)  # no empty directory


@pytest.mark.slow
@pytest.mark.parametrize("limit", [1000, 40_000])
def test_file_size_limits_on_the_demo(limit: int, tmp_path: Path):
    (tmp_path / "d").mkdir()
    (tmp_path / "d" / "report.md").write_bytes(OLD)
    r = _run(["demo", "--out", "d"], tmp_path, fsize=limit)
    assert r.returncode == 2 and r.stderr.count("\n") == 1, r.stderr
    assert "File too large" in r.stderr
    assert _tree(tmp_path) == {"d/report.md": OLD}
    assert [p.name for p in (tmp_path / "d").iterdir()] == ["report.md"]


def _proc_stat(pid: int) -> list[str] | None:
    """The fields of /proc/PID/stat after the command name (state first), or None."""
    try:
        text = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    return text.rsplit(")", 1)[1].split()


def _handlers_ready(pid: int) -> bool:
    """Whether fts's own code runs: its start-up handler of SIGTERM is installed (Python has
    none of its own); before that the interpreter is starting, which fts cannot reach."""
    try:
        status = Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return False
    caught = next(line for line in status.splitlines() if line.startswith("SigCgt:"))
    return bool(int(caught.split()[1], 16) & (1 << (signal.SIGTERM - 1)))


def _living_in(d: Path) -> list[int]:
    """Processes (not zombies) whose working directory is ``d``: the run's, and any worker
    it forked, wherever it was reparented."""
    out = []
    for p in Path("/proc").iterdir():
        if not p.name.isdigit():
            continue
        try:
            cwd = os.readlink(p / "cwd")
        except OSError:
            continue
        st = _proc_stat(int(p.name))
        if cwd == str(d) and st is not None and st[0] != "Z":
            out.append(int(p.name))
    return out


SIGNALLED = {
    "optimize --workers 2": ["optimize", "--maxiter", "60", "--workers", "2", "--json", "-o",
                             "m.json", "--plot", "conv.png"],
    "verify --monte-carlo": ["verify", "plant.json", "controller.json", "--monte-carlo", "150",
                             "--json", "-o", "r.json", "--junit", "j.xml"],
    "identify": ["identify", "sweep.csv", "--model", "rational", "--order", "auto", "--json",
                 "-o", "p.json", "--plot", "b.png"],
}
EXIT = {signal.SIGINT: (130, "fts: error: interrupted\n"),
        signal.SIGTERM: (143, "fts: error: terminated\n")}


def _signalled_run(args: list[str], d: Path, sig: int, delay: float) -> tuple[int, str, str]:
    """``fts args`` in ``d``, ``sig`` sent ``delay`` s after fts's code started (SIGKILL:
    after the process started). Standard output is a pipe read to its end: a worker that
    outlived the parent and held it would hang this."""
    proc = subprocess.Popen([sys.executable, "-m", "fts_tool", *args], cwd=d,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env={**os.environ, "NO_COLOR": "1"},
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    if sig != signal.SIGKILL:
        t_end = time.monotonic() + 60
        while not _handlers_ready(proc.pid) and proc.poll() is None:
            assert time.monotonic() < t_end, "fts never started"
            time.sleep(0.001)
    time.sleep(delay)
    if proc.poll() is None:
        proc.send_signal(sig)
    out, err = proc.communicate(timeout=60)
    return proc.returncode, out, err


def _check_signalled(args: list[str], d: Path, sig: int, rc: int, out: str, err: str,
                     before: dict[str, bytes]) -> None:
    outputs = [args[i + 1] for i, a in enumerate(args) if a in ("-o", "--plot", "--junit")]
    deadline = time.monotonic() + 10
    while _living_in(d):  # no worker outlives the run
        assert time.monotonic() < deadline, f"orphans {_living_in(d)} after {sig!r}"
        time.sleep(0.05)
    if rc == 0:  # it finished before the signal, or had written its outputs: a whole run
        assert err == "" and json.loads(out)["schema"].startswith("fts.")
        assert all((d / o).exists() for o in outputs)
        return
    if sig == signal.SIGKILL:  # nothing can run after it: each output is old or complete
        assert rc == -signal.SIGKILL, (rc, err)
        for o in outputs:
            if (d / o).exists() and o.endswith(".json") and (d / o).read_bytes() != OLD:
                json.loads((d / o).read_text())
        return
    code, line = EXIT[signal.Signals(sig)]
    assert (rc, err) == (code, line)
    # the old output as it was, nothing new, no temporary file (only what standard output,
    # written last, had taken before the signal cannot be taken back)
    assert _tree(d) == before


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM, signal.SIGKILL],
                         ids=["SIGINT", "SIGTERM", "SIGKILL"])
@pytest.mark.parametrize("command", list(SIGNALLED))
def test_signals_at_random_moments(command: str, sig: int, inputs: Path, tmp_path: Path):
    """Twenty runs, each signalled at a random moment from fts's first line on (start-up
    and imports included) to the end of the work, four at a time: one line and 130/143 with
    every file as it was; SIGKILL leaves each output old or whole, and no worker behind."""
    args = SIGNALLED[command]
    ref = _fresh(inputs, tmp_path / "reference")
    t0 = time.monotonic()
    assert _run(args, ref).returncode == 0
    span = time.monotonic() - t0
    rng = np.random.default_rng(sum(map(ord, command)) + int(sig))
    delays = rng.uniform(0.0, 1.1 * span, 20)
    for batch in range(0, 20, 4):
        dirs = [_fresh(inputs, tmp_path / f"run{k}") for k in range(batch, batch + 4)]
        befores = []
        for d in dirs:
            (d / args[args.index("-o") + 1]).write_bytes(OLD)
            befores.append(_tree(d))
        with ThreadPoolExecutor(4) as pool:
            results = list(pool.map(lambda dk: _signalled_run(args, dk[0], sig, dk[1]),
                                    zip(dirs, delays[batch:batch + 4], strict=True)))
        for d, before, (rc, out, err) in zip(dirs, befores, results, strict=True):
            _check_signalled(args, d, sig, rc, out, err, before)
