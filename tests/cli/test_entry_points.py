"""The CLI as a user runs it: one real subprocess per subcommand and the installed script.

Every other CLI test runs in-process (typer's CliRunner), which is what keeps the suite fast;
the subprocess runs of identify, excite, simulate and optimize are marked slow (CI runs them).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from fts_tool import DISTRIBUTION, __version__

from ..conftest import EXAMPLES, FTS_PLANT, run_fts_process, write_json
from ..plots.htmlcheck import check_report_html


def test_installed_console_script():
    script = Path(sys.executable).parent / ("fts.exe" if os.name == "nt" else "fts")
    if not script.exists():
        pytest.skip(f"no console script beside {sys.executable} (not installed with pip)")
    proc = subprocess.run([str(script), "--version"], capture_output=True, text=True,
                          timeout=60)
    assert proc.returncode == 0 and proc.stdout.strip() == f"fts {__version__} ({DISTRIBUTION})"


@pytest.fixture(scope="module")
def workdir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    d = tmp_path_factory.mktemp("entry")
    write_json(d / "plant.json", FTS_PLANT)
    f = np.geomspace(100, 10000, 200)
    w0 = 2 * np.pi * 3215
    s = 2j * np.pi * f
    h = 1.1e-6 * w0**2 / ((1 + 1.5e-4 * s) * (s**2 + 2 * 0.008 * w0 * s + w0**2))
    np.savetxt(d / "frf.csv", np.column_stack([f, h.real, h.imag]), delimiter=",",
               header="freq_hz,re,im", comments="")
    return d


def test_schema_subprocess():
    r = run_fts_process("schema", "report")
    assert r.code == 0 and json.loads(r.stdout)["properties"]["schema"]["const"] == \
        "fts.report/4"


def test_tune_then_verify_subprocess(workdir: Path):
    r = run_fts_process("tune", "plant.json", "-q", "--no-dob", "--no-ff", "--method", "lp",
                        "-o", "c.json", cwd=workdir)
    assert r.code == 0 and r.stderr == "", r.stderr
    r = run_fts_process("verify", "plant.json", "c.json", "-q", "--hysteresis", "0",
                        "--duration-s", "0.02",
                        "-o", "r.json", cwd=workdir)
    assert r.code == 0, r.stderr
    assert json.loads((workdir / "r.json").read_text())["passed"]


@pytest.mark.slow
def test_identify_subprocess(workdir: Path):
    r = run_fts_process("identify", "frf.csv", "-q", "-o", "p.json", cwd=workdir)
    assert r.code == 0, r.stderr
    p = json.loads((workdir / "p.json").read_text())
    assert p["model"]["params"]["f0_hz"] == pytest.approx(3215, rel=1e-3)


@pytest.mark.slow
def test_excite_and_simulate_subprocess(workdir: Path):
    r = run_fts_process("excite", "--duration", "0.05", "-q", "-o", "exc.csv", cwd=workdir)
    assert r.code == 0, r.stderr
    r = run_fts_process("simulate", "plant.json", "exc.csv", "-q", "-o", "sw.csv", cwd=workdir)
    assert r.code == 0, r.stderr
    assert (workdir / "sw.csv").read_text().startswith("t,u,y\n")


@pytest.mark.slow
def test_optimize_evaluate_subprocess(workdir: Path):
    r = run_fts_process("optimize", "--evaluate", "-q", "-o", "m.json", cwd=workdir)
    assert r.code == 0, r.stderr
    assert json.loads((workdir / "m.json").read_text())["schema"] == "fts.mechanism/2"


@pytest.mark.slow
def test_demo_subprocess(tmp_path: Path):
    """The README's main job: the whole chain on the paper's system."""
    from fts_tool.mechanism.optimize import OptimizeConfig

    out = tmp_path / "demo"
    r = run_fts_process("demo", "--out", str(out), "--json")
    assert r.code == 0, r.stderr
    s = json.loads(r.stdout)
    assert s["passed"]  # its wall time is measured by benchmarks/demo.py, not asserted
    for name in ("mechanism.json", "sweep.csv", "plant.json", "controller.json", "controller.h",
                 "report.json", "junit.xml", "report.md", "report.html", "bode.png",
                 "nyquist.png"):
        assert (out / name).exists(), name
    # the chain is consistent: identified f0 near Eq. 19, errors ordered as Fig. 7
    assert s["identified_f0_hz"] == pytest.approx(3215, rel=0.005)
    assert s["error_pid_um"] > s["error_pid_ff_um"] > s["error_pid_ff_dob_um"]
    rep = json.loads((out / "report.json").read_text())
    assert rep["passed"] and len(rep["provenance"]["inputs"]) == 2
    # report.html: the demo's four figures and the verification's, inline
    figures = len(list(out.glob("*.png"))) + len(list((out / "verify").glob("*.png")))
    check_report_html((out / "report.html").read_text(encoding="utf-8"), rep, figures=figures)
    # the paper's optimisation as the demo runs it (seeded, default DE): converged, meets its
    # fatigue constraint, stays in its bounds, best-so-far history never rises
    m = json.loads((out / "mechanism.json").read_text())
    opt = m["optimizer"]
    assert "successfully" in opt["message"]
    assert m["performance"]["fatigue_safety_factor"] >= 1.5 - 1e-6
    for k, (lo, hi) in OptimizeConfig().bounds.items():
        assert lo - 1e-12 <= m["design"][k] <= hi + 1e-12
    assert opt["history"] == sorted(opt["history"], reverse=True)
    assert m["objective"]["value"] == pytest.approx(opt["history"][-1], rel=1e-6)
    # provenance hashes are those of the files written
    import hashlib

    for path, digest in rep["provenance"]["inputs"].items():
        assert hashlib.sha256(Path(path).read_bytes()).hexdigest() == digest


def test_examples_exist():
    assert (EXAMPLES / "fts_zhu2019" / "run.sh").exists()


def test_the_entry_point_runs_blas_on_one_thread_unless_the_environment_says_otherwise():
    # a second BLAS thread spun against other work: identify of a 3840-line FRF took 38-59 s
    # at load average 5 on two cores, 4.1 s on one thread (fts_tool._entry)
    code = ("import os, sys; from fts_tool._entry import one_blas_thread; one_blas_thread(); "
            "import numpy; print(' '.join(os.environ[v] for v in "
            "('OPENBLAS_NUM_THREADS', 'OMP_NUM_THREADS', 'MKL_NUM_THREADS')))")
    env = {k: v for k, v in os.environ.items() if not k.endswith("_NUM_THREADS")}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         env=env, timeout=60, check=True).stdout.split()
    assert out == ["1", "1", "1"]
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         env={**env, "OPENBLAS_NUM_THREADS": "2"}, timeout=60,
                         check=True).stdout.split()
    assert out == ["2", "1", "1"]
    main = Path(__file__).parents[2] / "fts_tool" / "_entry.py"
    src = main.read_text()
    assert src.index("one_blas_thread()\n    startup_signal_handlers()") < src.index(
        "from .cli import main as cli_main")  # before numpy is imported
