"""`fts tune` through the real CLI (issue #3)."""

from __future__ import annotations

import json
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from fts_tool.artefacts import parse_artefact
from fts_tool.cli.common import fmt_duration, fmt_sig
from fts_tool.errors import InputError

from ..conftest import IFF_PLANT, one_line_error, run_fts, write_json


def test_tune_writes_artefact_and_summary(fts_plant_file: Path, tmp_path: Path):
    out = tmp_path / "controller.json"
    r = run_fts("tune", str(fts_plant_file), "-o", str(out), "--plot", str(tmp_path / "n.png"))
    assert r.code == 0, r.stderr
    assert r.stdout == ""  # results on stdout only with --json
    assert "phase margin" in r.stderr and "wrote" in r.stderr
    data = json.loads(out.read_text())
    assert data["schema"] == "fts.controller/4" and data["strategy"] == "pid"
    prov = data["provenance"]
    assert prov["tool"] == "fts" and len(next(iter(prov["inputs"].values()))) == 64
    assert {"numpy", "scipy", "control", "cvxpy"} <= set(prov["libraries"])
    assert data["solver"]["status"] == "optimal" and data["solver"]["iterations"] > 0
    assert (tmp_path / "n.png").stat().st_size > 10_000


def test_tune_json_to_stdout(fts_plant_file: Path, tmp_path: Path):
    r = run_fts("tune", str(fts_plant_file), "--json", "--method", "lp", "-o",
                str(tmp_path / "c.json"))
    assert r.code == 0 and r.stderr == ""
    assert json.loads(r.stdout)["pid"]["ki"] > 2.968e9


def test_tune_default_output_in_cwd(fts_plant_file: Path, tmp_path: Path):
    r = run_fts("tune", str(fts_plant_file), "-q", "--no-dob", "--no-ff", "--method", "lp",
                cwd=tmp_path)
    assert r.code == 0 and r.stderr == "" and (tmp_path / "controller.json").exists()


def test_tune_infeasible_exit_1(fts_plant_file: Path, tmp_path: Path):
    out = tmp_path / "c.json"
    r = run_fts("tune", str(fts_plant_file), "--crossover-hz", "3000", "--phase-margin", "80",
                "-o", str(out))
    assert r.code == 1 and r.stdout == ""
    assert "binding constraint" in r.stderr and r.stderr.count("\n") == 1
    assert not out.exists()


def test_tune_bad_margin_exit_2(fts_plant_file: Path, tmp_path: Path):
    r = run_fts("tune", str(fts_plant_file), "--gain-margin", "-1", "-o", str(tmp_path / "c"))
    assert r.code == 2 and "--gain-margin" in r.stderr and r.stderr.count("\n") == 1


@pytest.mark.skipif(shutil.which("cc") is None, reason="no C compiler")
def test_exported_c_header_compiles_and_matches_sosfilt(fts_plant_file: Path, tmp_path: Path):
    """The header's reference implementation gives the same samples as scipy's sosfilt."""
    from scipy.signal import sosfilt

    header = tmp_path / "controller.h"
    out = tmp_path / "c.json"
    r = run_fts("tune", str(fts_plant_file), "-q", "-o", str(out), "--export-c", str(header))
    assert r.code == 0, r.stderr
    src = tmp_path / "main.c"
    src.write_text('#include <stdio.h>\n#include "controller.h"\nint main(void){\n'
                   "fts_feedback_state s = {{0}}; fts_dob_q_inverse_plant_state d = {{0}};\n"
                   "for (int k = 0; k < 200; ++k) { double x = (k % 37) * 1e-7 - 1e-6;\n"
                   'printf("%.17g %.17g\\n", fts_feedback_step(&s, x), '
                   "fts_dob_q_inverse_plant_step(&d, x)); }\nreturn 0; }\n")
    exe = tmp_path / "main"
    subprocess.run(["cc", "-std=c99", "-O1", "-o", str(exe), str(src), f"-I{tmp_path}"],
                   check=True)
    got = np.loadtxt(subprocess.run([str(exe)], capture_output=True, text=True,
                                    check=True).stdout.splitlines())
    blocks = json.loads(out.read_text())["discrete"]["blocks"]
    x = (np.arange(200) % 37) * 1e-7 - 1e-6
    for col, name in enumerate(["feedback", "dob_q_inverse_plant"]):
        ref = sosfilt(np.array(blocks[name]["sos"]), x)
        np.testing.assert_allclose(got[:, col], ref, rtol=1e-9, atol=1e-12 * np.max(abs(ref)))


IFF_EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "iff_teo2014" / "plant.json"


def test_tune_iff_cli(tmp_path: Path):
    out = tmp_path / "c.json"
    r = run_fts("tune", str(IFF_EXAMPLE), "--strategy", "iff", "--damping", "0.707",
                "--integral-gain", "4e10", "-o", str(out), "--export-c", str(tmp_path / "c.h"))
    assert r.code == 0, r.stderr
    data = json.loads(out.read_text())
    assert data["strategy"] == "iff" and data["tracking"]["kind"] == "structured_pi"
    assert data["iff"]["beta"] == pytest.approx(-6.98e7, rel=0.01)
    assert set(data["discrete"]["blocks"]) == {"feedback", "iff"}
    assert "fts_iff_step" in (tmp_path / "c.h").read_text()


def test_tune_iff_bad_damping_exit_2(tmp_path: Path):
    r = run_fts("tune", str(IFF_EXAMPLE), "--strategy", "iff", "--damping", "1.2",
                "-o", str(tmp_path / "c.json"))
    assert r.code == 2 and "--damping" in r.stderr and r.stderr.count("\n") == 1
    assert not (tmp_path / "c.json").exists()


def test_tune_iff_without_force_channel_exit_2(fts_plant_file: Path, tmp_path: Path):
    r = run_fts("tune", str(fts_plant_file), "--strategy", "iff", "-o", str(tmp_path / "c"))
    assert r.code == 2 and "force_model" in r.stderr


def test_physical_plant_with_a_voltage_input_refused(tmp_path):
    """Issue 18: a physical plant's input is the piezo expansion (m); a file that declares a
    voltage input is refused, naming the field, and one that leaves units out gets m/m."""
    bad = write_json(tmp_path / "p.json", {**IFF_PLANT, "units": {"input": "V", "output": "m"}})
    r = run_fts("tune", str(bad), "--strategy", "iff", "-o", str(tmp_path / "c.json"))
    assert r.code == 2 and one_line_error(r)
    assert "p.json" in r.stderr and "units.input" in r.stderr and "'V'" in r.stderr
    assert not (tmp_path / "c.json").exists()
    with pytest.raises(InputError, match="units.output"):
        parse_artefact({**IFF_PLANT, "units": {"input": "m", "output": "V"}}, "plant")
    no_units = {k: v for k, v in IFF_PLANT.items() if k != "units"}
    p = parse_artefact(no_units, "plant")
    assert (p.units.input, p.units.output) == ("m", "m")


@pytest.mark.parametrize(("value", "text"), [
    (0.029228, "0.029228"), (1730.42, "1730.4"), (500.0, "500.00"), (12345.6, "12346"),
    (5e7, "5e+07"), (2.5e-4, "0.00025"), (0.0, "0"), (None, "inf")])
def test_frequencies_keep_their_significant_digits(value, text):
    """A crossover of 0.029 Hz printed as '.1f' was "0.0"; five significant digits now."""
    assert fmt_sig(value) == text


@pytest.mark.parametrize(("seconds", "text"), [
    (12.35e-6, ("12.35", "µs")), (0.0032, ("3.200", "ms")), (5.9649, ("5.965", "s"))])
def test_durations_in_a_readable_unit(seconds, text):
    assert fmt_duration(seconds) == text


def test_several_plants_get_a_stage_table_with_short_names_and_whole_numbers(tmp_path: Path):
    """The stage table of a 3-plant design in an 80-column terminal: every number whole,
    plants by file name, the crossover in significant digits (0.029 Hz, not 0.0)."""
    files = []
    for name, num, den, delay in (("g1", [4.0], [10.0, 1.0], 3.0),
                                  ("g2", [1.0], [1.0, 14.0, 7.5], 5.0),
                                  ("g3", [2.0], [20.0, 1.0], 1.0)):
        files.append(str(write_json(tmp_path / f"{name}.json", {
            "schema": "fts.plant/2", "units": {"input": "V", "output": "m"},
            "model": {"num": num, "den": den, "delay_s": delay}})))
    r = run_fts("tune", *files, "--method", "lp", "--loop", "continuous", "--no-dob", "--no-ff",
                "--gain-margin", "3", "--phase-margin", "60", "--derivative-pole-rad-s", "20",
                "--crossover-hz", "0.028619", "--crossover-hz", "0.0012689",
                "--crossover-hz", "0.011767", "-o", str(tmp_path / "c.json"))
    assert r.code == 0, r.stderr
    c = json.loads((tmp_path / "c.json").read_text())
    rows = [ln.split() for ln in r.stderr.splitlines() if ln.strip().startswith("LP ")]
    assert [row[1] for row in rows] == ["g1.json", "g2.json", "g3.json"]
    for row, loop in zip(rows, c["design"]["stages"][0]["loops"], strict=True):
        # "PM deg (Hz)": the PM beside the crossover it was taken at, then the lowest one
        assert float(row[5]) == pytest.approx(loop["phase_margin_deg"], abs=6e-3)
        assert float(row[6].strip("()")) == pytest.approx(loop["phase_margin_hz"], rel=1e-4)
        assert float(row[7]) == pytest.approx(loop["crossover_hz"], rel=1e-4)
        assert float(row[2]) == pytest.approx(c["design"]["stages"][0]["integral_gain"],
                                              rel=1e-3)
        assert row[-1] == "met"
