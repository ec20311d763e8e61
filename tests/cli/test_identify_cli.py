"""`fts identify` / `excite` / `simulate` through the CLI (issue #9)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from ..conftest import run_fts


@pytest.fixture(scope="module")
def sweep(tmp_path_factory):
    d = tmp_path_factory.mktemp("ident")
    plant = Path(__file__).resolve().parents[2] / "examples" / "fts_zhu2019" / "plant.json"
    assert run_fts("excite", "-o", str(d / "exc.csv"), "--duration", "1", "-q").code == 0
    r = run_fts("simulate", str(plant), str(d / "exc.csv"), "-o", str(d / "sweep.csv"),
                "--noise", "0.5%", "-q")
    assert r.code == 0, r.stderr
    return d


def test_chain_excite_simulate_identify(sweep):
    out = sweep / "plant.json"
    r = run_fts("identify", str(sweep / "sweep.csv"), "--model", "fts3", "--fmin", "10",
                "--fmax", "5000", "-o", str(out), "--plot", str(sweep / "bode.png"))
    assert r.code == 0, r.stderr
    assert "f0" in r.stderr and r.stdout == ""
    p = json.loads(out.read_text())
    assert p["schema"] == "fts.plant/3" and p["model"]["structure"] == "fts3"
    assert p["model"]["params"]["f0_hz"] == pytest.approx(3215, rel=0.002)
    assert {"nrmse", "param_std", "warnings"} <= set(p["fit"])
    assert len(p["frf"]["freq_hz"]) == len(p["frf"]["coherence"])
    assert (sweep / "bode.png").stat().st_size > 10_000


def test_output_unit_conversion(sweep, tmp_path: Path):
    """The same sweep with y written in um and --output-unit um gives the same SI gain."""
    data = np.loadtxt(sweep / "sweep.csv", delimiter=",", skiprows=1)
    data[:, 2] *= 1e6
    p = tmp_path / "um.csv"
    np.savetxt(p, data, delimiter=",", header="t,u,y", comments="", fmt="%.10g")
    r = run_fts("identify", str(p), "--output-unit", "um", "--model", "fts3", "--fmin", "10",
                "--fmax", "5000", "--json", "-o", str(tmp_path / "p.json"))
    assert r.code == 0, r.stderr
    assert json.loads(r.stdout)["model"]["params"]["gain"] == pytest.approx(1.1013e-6, rel=0.02)


def _bad(tmp_path: Path, name: str, text: str, *args: str):
    p = tmp_path / name
    p.write_text(text)
    out = tmp_path / "plant.json"
    r = run_fts("identify", str(p), "-o", str(out), *args)
    assert r.code == 2, (r.code, r.stderr)
    assert r.stdout == "" and r.stderr.count("\n") == 1 and "Traceback" not in r.stderr
    assert not out.exists()
    return r.stderr


def test_bad_inputs(tmp_path: Path):
    t = np.arange(200) / 1e3
    rows = "\n".join(f"{a},{np.sin(50 * a)},{np.cos(50 * a)}" for a in t)
    assert "empty" in _bad(tmp_path, "e.csv", "")
    assert "columns found: t, u, out" in _bad(tmp_path, "m.csv", "t,u,out\n" + rows)
    assert "finite" in _bad(tmp_path, "n.csv", "t,u,y\n" + rows.replace(
        str(np.cos(50 * t[5])), "nan", 1))
    assert "increasing time" in _bad(tmp_path, "r.csv", "t,u,y\n0,1,1\n0.002,1,2\n0.001,2,1\n"
                                     + rows)
    uneven = "\n".join(f"{a + (0.0004 if i % 2 else 0)},{np.sin(a)},{np.cos(a)}"
                       for i, a in enumerate(t))
    assert "uniform sampling" in _bad(tmp_path, "u.csv", "t,u,y\n" + uneven)
    zero = "\n".join(f"{a},0,{np.cos(a)}" for a in t)
    assert "constant" in _bad(tmp_path, "z.csv", "t,u,y\n" + zero)
    assert "shorter than 2 periods" in _bad(tmp_path, "s.csv", "t,u,y\n" + rows,
                                            "--fmin", "1")
    assert "Nyquist" in _bad(tmp_path, "b.csv", "t,u,y\n" + rows, "--fmin", "600")
