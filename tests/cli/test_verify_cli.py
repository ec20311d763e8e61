"""`fts verify` through the CLI: exit codes, JUnit, requirements files, several plants, the
loop that runs (issues #5, #15)."""

from __future__ import annotations

import json
import os
import re
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from ..conftest import FTS_PLANT, one_line_error, run_fts, write_json
from ..plots.htmlcheck import absolute_paths_shown, check_phone_layout, check_report_html

# the plant of issue 15 (2.4 kHz, 30 us delay), as identified through a 40 kHz hold
ISSUE_PLANT = {"schema": "fts.plant/1", "model": {"structure": "fts3", "params": {
    "gain": 1e-6, "f0_hz": 2400.0, "zeta": 0.02, "tau_s": 5e-5}, "delay_s": 42.5e-6}}
ISSUE_TUNE = ["--gain-margin", "2", "--phase-margin", "45", "--crossover-hz", "300",
              "--sample-rate-hz", "40e3"]


@pytest.fixture(scope="module")
def designed(tmp_path_factory):
    """The paper's LP on the continuous loop, with feedforward, no DOB (its sampled PM is
    49 deg, see tests/verify/test_verify.py; the checks here ask for 45)."""
    d = tmp_path_factory.mktemp("verify")
    plant = write_json(d / "plant.json", FTS_PLANT)
    r = run_fts("tune", str(plant), "--no-dob", "--method", "lp", "--loop", "continuous", "-q",
                "-o", str(d / "controller.json"))
    assert r.code == 0, r.stderr
    return plant, d / "controller.json", d


def test_verify_passes_with_junit_and_plots(designed):
    plant, ctrl, d = designed
    r = run_fts("verify", str(plant), str(ctrl), "-o", str(d / "report.json"), "--junit",
                str(d / "j.xml"), "--plots", str(d / "plots"), "--phase-margin-min-deg", "45")
    assert r.code == 0, r.stderr
    assert r.stdout == "" and "PASSED" in r.stderr
    assert "loop (sampled): GM" in r.stderr and "loop (sampled): PM" in r.stderr
    assert "loop (continuous design)" in r.stderr
    rep = json.loads((d / "report.json").read_text())
    assert rep["schema"] == "fts.report/4" and rep["passed"] is True
    assert len(rep["plants"]) == 1 and rep["settings"]["loop"] == "sampled"
    assert len(rep["provenance"]["inputs"]) == 2
    root = ET.parse(d / "j.xml").getroot()
    assert root.tag == "testsuites" and root.attrib["failures"] == "0"
    assert len(root.findall(".//testcase")) == len(rep["checks"])
    assert (d / "plots" / "report.md").exists() and (d / "plots" / "nyquist.png").exists()
    pngs = list((d / "plots").glob("*.png"))
    check_report_html((d / "plots" / "report.html").read_text(encoding="utf-8"), rep,
                      figures=len(pngs))


def test_report_html_shows_no_path_of_the_machine(designed):
    """Issue 27: the page of a run given absolute paths shows them relative to the working
    directory (the provenance's inputs, the plant's name), and reads at a phone's width."""
    plant, ctrl, d = designed
    r = run_fts("verify", str(plant), str(ctrl), "-o", str(d / "rel.json"), "-q",
                "--plots", str(d / "rel_plots"), "--phase-margin-min-deg", "45", cwd=d)
    assert r.code == 0, r.stderr
    page = (d / "rel_plots" / "report.html").read_text(encoding="utf-8")
    rep = json.loads((d / "rel.json").read_text())
    assert str(plant) in rep["provenance"]["inputs"]  # the artefact keeps what it records
    assert str(d) not in page and os.path.realpath(d) not in page
    assert absolute_paths_shown(page) == []
    assert "<td>plant.json</td>" in page and "<td>controller.json</td>" in page
    check_phone_layout(page)
    caps = re.findall(r"<figcaption>(.*?)</figcaption>", page)
    assert len(caps) == len(list((d / "rel_plots").glob("*.png")))
    assert any("Nyquist plot of the loop that runs" in c for c in caps)


def test_verify_failing_spec_exit_1_and_junit_failure(designed):
    plant, ctrl, d = designed
    r = run_fts("verify", str(plant), str(ctrl), "-o", str(d / "r1.json"),
                "--phase-margin-min-deg", "80", "--junit", str(d / "j1.xml"),
                "--plots", str(d / "p1"), "--plot-format", "svg")
    assert r.code == 1
    assert "FAILED phase_margin_deg: " in r.stderr and "sampled at 50000 Hz" in r.stderr
    fails = ET.parse(d / "j1.xml").getroot().findall(".//testcase/failure")
    assert len(fails) == 1 and "phase_margin_deg" in fails[0].attrib["message"]
    rep = json.loads((d / "r1.json").read_text())
    assert rep["passed"] is False
    # the page says which check failed (the report is written on exit 1, so is the page)
    page = (d / "p1" / "report.html").read_text(encoding="utf-8")
    check_report_html(page, rep, figures=len(list((d / "p1").glob("*.svg"))))
    assert 'class="banner fail"' in page


def test_verify_that_cannot_run_writes_no_page(designed):
    plant, ctrl, d = designed
    r = run_fts("verify", str(plant), str(ctrl), "-o", str(d / "r2.json"),
                "--plots", str(d / "p2"), "--scenario", "nonsense")
    assert r.code == 2 and one_line_error(r)
    assert not (d / "p2").exists() and not (d / "r2.json").exists()


def test_unknown_spec_key_exit_2(designed):
    plant, ctrl, d = designed
    spec = d / "req.toml"
    spec.write_text("[requirements]\nphase_margin_min = 50\n")
    r = run_fts("verify", str(plant), str(ctrl), "-o", str(d / "r2.json"), "--spec", str(spec))
    assert r.code == 2 and r.stderr.count("\n") == 1
    assert "phase_margin_min_deg" in r.stderr  # lists the valid keys
    assert not (d / "r2.json").exists()


def test_spec_file_and_other_plant_warning(designed, tmp_path: Path):
    plant, ctrl, d = designed
    other = write_json(tmp_path / "other.json", {**FTS_PLANT, "model": {
        **FTS_PLANT["model"], "delay_s": 2e-6}})
    spec = tmp_path / "req.toml"
    spec.write_text("[requirements]\ngain_margin_min = 1.5\nphase_margin_min_deg = 45\n"
                    "tracking_error_max_m = 0.5e-6\n")
    r = run_fts("verify", str(other), str(ctrl), "-q", "-o", str(tmp_path / "r.json"),
                "--spec", str(spec))
    assert r.code == 0, r.stderr
    assert r.stderr == ""  # -q is quiet; the warning is in the report
    rep = json.loads((tmp_path / "r.json").read_text())
    assert any("designed for another plant" in w for w in rep["warnings"])
    r = run_fts("verify", str(other), str(ctrl), "-o", str(tmp_path / "r.json"),
                "--spec", str(spec))
    assert "warning: the controller was designed for another plant" in r.stderr
    assert any(c["name"].startswith("max_abs_error") for c in rep["checks"])


def test_units_mismatch_exit_2(designed, tmp_path: Path):
    _, ctrl, _ = designed
    other = write_json(tmp_path / "p.json", {**FTS_PLANT, "units": {"input": "V",
                                                                     "output": "rad"}})
    r = run_fts("verify", str(other), str(ctrl), "-o", str(tmp_path / "r.json"))
    assert r.code == 2 and "units mismatch" in r.stderr and r.stderr.count("\n") == 1
    assert str(ctrl) in r.stderr  # the subject is named by its file


def test_several_plants_each_checked_and_the_failure_names_its_plant(designed, tmp_path):
    """The same controller on the nominal plant and on one with a 20 us delay (about 4 deg
    less phase at the 520 Hz crossover): the second fails PM 47, the first passes it."""
    plant, ctrl, _ = designed
    slow = write_json(tmp_path / "slow.json", {**FTS_PLANT, "model": {
        **FTS_PLANT["model"], "delay_s": 20e-6}})
    out = tmp_path / "r.json"
    r = run_fts("verify", str(plant), str(slow), str(ctrl), "-o", str(out), "--junit",
                str(tmp_path / "j.xml"), "--phase-margin-min-deg", "47")
    assert r.code == 1, r.stderr
    assert f"FAILED phase_margin_deg on {slow}" in r.stderr
    assert f"FAILED phase_margin_deg on {plant}" not in r.stderr
    rep = json.loads(out.read_text())
    assert [p["name"] for p in rep["plants"]] == [str(plant), str(slow)]
    assert [p["passed"] for p in rep["plants"]] == [True, False]
    assert {c["plant"] for c in rep["checks"]} == {str(plant), str(slow)}
    assert len(rep["provenance"]["inputs"]) == 3
    names = [tc.attrib["name"] for tc in ET.parse(tmp_path / "j.xml").getroot().iter("testcase")]
    assert f"phase_margin_deg [{slow}]" in names


def test_verify_needs_a_plant_and_a_controller(designed):
    _, ctrl, d = designed
    r = run_fts("verify", str(ctrl), "-o", str(d / "r3.json"))
    assert r.code == 2 and one_line_error(r) and "PLANT... CONTROLLER" in r.stderr


def test_a_rate_other_than_the_blocks_is_refused(designed):
    plant, ctrl, d = designed
    r = run_fts("verify", str(plant), str(ctrl), "-o", str(d / "r4.json"), "--sample-rate-hz",
                "40e3")
    assert r.code == 2 and one_line_error(r) and "--sample-rate-hz" in r.stderr
    assert "50000 Hz" in r.stderr


def test_step_limit_that_fails(designed, tmp_path):
    """docs/verify.md's step example: the feedforward's step kick overshoots; a 1 % limit
    fails and names the check."""
    plant, ctrl, _ = designed
    r = run_fts("verify", str(plant), str(ctrl), "-o", str(tmp_path / "r.json"), "--scenario",
                "step", "--overshoot-max-pct", "1", "--settling-time-max-s", "0.01",
                "--phase-margin-min-deg", "45", "--hysteresis", "0")
    assert r.code == 1, r.stderr
    assert "FAILED overshoot_pct[pid+ff/step]" in r.stderr
    rep = json.loads((tmp_path / "r.json").read_text())
    st = rep["plants"][0]["metrics"]["tracking"]["pid+ff"]["step"]["step"]
    assert st["overshoot_pct"] > 1 and st["settling_band_pct"] == 2.0


@pytest.fixture(scope="module")
def issue_plant(tmp_path_factory):
    d = tmp_path_factory.mktemp("issue")
    return write_json(d / "plant.json", ISSUE_PLANT), d


def test_dob_5k_design_tune_warns_verify_exit_1_naming_the_dob_loop_and_saturation(
        issue_plant):
    """Issue 15 acceptance: fts tune --dob-cutoff-hz 5000 refuses it (issue 24: the loop at
    the plant input breaks the margins), and with --accept-dob-margins warns; fts verify
    exits 1 naming the DOB loop margin, and with one sample of computation delay the
    saturation gate too."""
    plant, d = issue_plant
    ctrl = d / "dob5k.json"
    args = ("tune", str(plant), *ISSUE_TUNE, "--hold-delay-s", "12.5e-6", "--method", "lp",
            "--dob-cutoff-hz", "5000", "-o", str(ctrl))
    r = run_fts(*args)
    assert r.code == 1 and "plant input" in r.stderr and "--accept-dob-margins" in r.stderr
    assert not ctrl.exists()
    r = run_fts(*args, "--accept-dob-margins")
    assert r.code == 0, r.stderr
    assert "warning:" in r.stderr and "DOB" in r.stderr
    r = run_fts("verify", str(plant), str(ctrl), "-q", "-o", str(d / "r.json"))
    assert r.code == 1 and "FAILED dob_phase_margin_deg" in r.stderr
    assert "hold delay" not in r.stderr  # the hold delay came from the design record
    r = run_fts("verify", str(plant), str(ctrl), "-q", "-o", str(d / "r1.json"),
                "--computation-delay-samples", "1")
    assert r.code == 1
    for name in ("dob_phase_margin_deg", "closed_loop_stable[pid+ff+dob]",
                 "saturation[pid+ff+dob/sine]"):
        assert f"FAILED {name}" in r.stderr, name
    rep = json.loads((d / "r1.json").read_text())
    assert rep["settings"]["hold_delay_s"] == 12.5e-6


def test_design_tuned_with_the_computation_delay_meets_its_specs(issue_plant):
    """Issue 15 acceptance: tuned for one sample of computation delay, the design meets
    GM >= 2 / PM >= 45 deg on that loop (verify takes the loop from the design record);
    tuned without it (the paper's continuous LP), the same loop flags it."""
    plant, d = issue_plant
    ctrl = d / "with.json"
    r = run_fts("tune", str(plant), *ISSUE_TUNE, "--computation-delay-samples", "1",
                "--hold-delay-s", "12.5e-6", "--method", "lp", "--no-dob", "--no-ff", "-q",
                "-o", str(ctrl))
    assert r.code == 0, r.stderr
    spec = ["--gain-margin-min", "2", "--phase-margin-min-deg", "45"]
    r = run_fts("verify", str(plant), str(ctrl), "-q", "-o", str(d / "rw.json"), *spec)
    assert r.code == 0, r.stderr
    without = d / "without.json"
    r = run_fts("tune", str(plant), *ISSUE_TUNE, "--loop", "continuous", "--method", "lp",
                "--no-dob", "--no-ff", "-q", "-o", str(without))
    assert r.code == 0, r.stderr
    r = run_fts("verify", str(plant), str(without), "-q", "-o", str(d / "rn.json"), *spec,
                "--computation-delay-samples", "1", "--hold-delay-s", "12.5e-6")
    assert r.code == 1 and "FAILED gain_margin" in r.stderr


def test_an_frf_only_integrating_plant_is_verified_with_the_counts_it_was_designed_for(
        tmp_path: Path):
    """An FRF cannot tell its poles at the origin: tune is told (--open-loop-integrators 1)
    and records it, and verify takes it from the controller (it had exited 2 with "Nyquist
    count is not an integer" and had no such option). Forcing 0 reproduces that failure,
    now with a hint naming the option."""
    f = np.geomspace(1, 24_900, 400)
    s = 2j * np.pi * f
    h = 1e-6 * 2 * np.pi * 50 / (s * (s / (2 * np.pi * 2000) + 1))
    p = write_json(tmp_path / "p.json", {
        "schema": "fts.plant/2", "units": {"input": "V", "output": "m"},
        "frf": {"freq_hz": f.tolist(), "re": h.real.tolist(), "im": h.imag.tolist()}})
    c = tmp_path / "c.json"
    r = run_fts("tune", str(p), "--use-frf", "--open-loop-integrators", "1",
                "--crossover-hz", "100", "-o", str(c), "-q")
    assert r.code == 0, r.stderr
    rec = json.loads(c.read_text())["design"]["plants"][0]
    assert rec["open_loop_integrators"] == 1 and rec["open_loop_unstable_poles"] == 0
    r = run_fts("verify", str(p), str(c), "--use-frf", "-o", str(tmp_path / "v.json"), "-q")
    assert r.code == 0, r.stderr
    r = run_fts("verify", str(p), str(c), "--use-frf", "--open-loop-integrators", "0",
                "-o", str(tmp_path / "v2.json"), "-q")
    assert r.code == 2 and "--open-loop-integrators" in r.stderr


def test_periodic_rows_in_the_output_unit():
    # the periodic record is in the plant's output unit: nm only for a length (the rows had
    # said nm and scaled by 1e9 whatever the unit)
    from types import SimpleNamespace

    from rich.table import Table

    from fts_tool.cli.verify import _periodic_rows

    v = SimpleNamespace(revolutions=10, frequency_hz=100.0, diverged=False,
                        max_abs_error_m=2e-3, rms_error_m=1e-3, form_error_pv_m=4e-3,
                        form_error_rms_m=5e-4, converged_revolution=3, error_ratio=None)
    for unit, value, shown in (("rad", "0.002", "rad"), ("m", "2000000.00", "nm")):
        t = Table()
        for col in ("quantity", "value", "unit"):
            t.add_column(col)
        _periodic_rows(t, "pid", v, unit)
        values, units = list(t.columns[1].cells), list(t.columns[2].cells)
        assert values[0].startswith(value), values
        assert units[0] == units[1] == shown
