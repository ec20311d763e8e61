"""`fts demo` and the example scripts (issue #8)."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from ..conftest import EXAMPLES, run_fts


def test_demo_end_to_end(tmp_path: Path):
    out = tmp_path / "demo"
    r = run_fts("demo", "--out", str(out), "--json")
    assert r.code == 0, r.stderr
    s = json.loads(r.stdout)
    assert s["passed"]  # its wall time is measured by benchmarks/demo.py, not asserted
    for name in ("mechanism.json", "sweep.csv", "plant.json", "controller.json", "controller.h",
                 "report.json", "junit.xml", "report.md", "bode.png", "nyquist.png"):
        assert (out / name).exists(), name
    # the chain is consistent: identified f0 near Eq. 19, errors ordered as Fig. 7
    assert s["identified_f0_hz"] == pytest.approx(3215, rel=0.005)
    assert s["error_pid_um"] > s["error_pid_ff_um"] > s["error_pid_ff_dob_um"]
    rep = json.loads((out / "report.json").read_text())
    assert rep["passed"] and len(rep["provenance"]["inputs"]) == 2


@pytest.mark.skipif(shutil.which("bash") is None, reason="no bash")
@pytest.mark.parametrize("example", ["fts_zhu2019", "iff_teo2014"])
def test_example_scripts_run_clean_and_pass(example, tmp_path: Path):
    env = {**os.environ, "NO_COLOR": "1"}
    # make `fts` resolve to this interpreter's installation
    env["PATH"] = f"{Path(sys.executable).parent}{os.pathsep}{env.get('PATH', '')}"
    proc = subprocess.run(["bash", str(EXAMPLES / example / "run.sh"), str(tmp_path / "out")],
                          capture_output=True, text=True, env=env, timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert json.loads((tmp_path / "out" / "report.json").read_text())["passed"]
