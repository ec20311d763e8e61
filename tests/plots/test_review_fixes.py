"""Regression tests of reviewed defects in fts_tool.plots (verify's figures and reports)."""

from __future__ import annotations

import dataclasses
import functools
import os
import re

import numpy as np
import pytest

from fts_tool.artefacts import Check, parse_artefact
from fts_tool.plots.html import report_html
from fts_tool.plots.verify import _nyquist, report_markdown, verify_figures

from ..verify.test_report import V2

TAU = 0.01  # s
GAIN = 2.0  # K/W
AMP = 0.5  # K
F_HZ = 10.0


@functools.cache
def _thermal():
    """A heater (W) warming a part (K): P = 2/(0.01 s + 1) K/W under C = 1 at 40 kHz."""
    from fts_tool.verify.common import VerifyOptions
    from fts_tool.verify.requirements import Requirements
    from fts_tool.verify.run import check

    plant = parse_artefact({"schema": "fts.plant/1", "units": {"input": "W", "output": "K"},
                            "model": {"num": [GAIN], "den": [TAU, 1.0]}}, "plant")
    block = {"num": [1.0], "den": [1.0], "sos": [[1.0, 0.0, 0.0, 1.0, 0.0, 0.0]]}
    c = parse_artefact({"schema": "fts.controller/3", "feedback": {"num": [1.0], "den": [1.0]},
                        "discrete": {"sample_rate_hz": 40e3, "method": "tustin",
                                     "blocks": {"feedback": block}}}, "controller")
    return check(plant, c, Requirements(), VerifyOptions(
        scenarios=("sine",), frequency_hz=F_HZ, amplitude=AMP, hysteresis=0.0,
        saturation=0.0, duration_s=0.5))


# --- tracking figures and rows in the plant's output unit ----------------------------------

def test_tracking_figure_in_the_output_unit():
    res = _thermal()
    assert res.plants[0].output_unit == "K"
    fig = verify_figures(res)["tracking_pid_sine"]
    top, bottom = fig.axes
    assert top.get_ylabel() == "output (K)" and bottom.get_ylabel() == "error (K)"
    trace = res.traces["pid"]["sine"]
    np.testing.assert_array_equal(top.lines[0].get_ydata(), trace.r)  # not scaled by 1e6
    assert np.max(np.abs(top.lines[0].get_ydata())) == pytest.approx(AMP, rel=1e-3)


def test_tracking_rows_in_the_output_unit():
    res = _thermal()
    page = report_html(res.artefact, {})
    row = re.search(r"<td>tracking \(pid, sine\): max \|error\|</td><td[^>]*>([^<]*)</td>"
                    r"<td>([^<]*)</td>", page)
    assert row is not None
    value, unit = row.groups()
    assert unit == "K (% span)"
    # steady state: |S(j w)| A with S = 1/(1 + L) = (tau s + 1)/(tau s + 1 + 2) (closed form)
    wt = 2 * np.pi * F_HZ * TAU
    expected = AMP * np.hypot(1, wt) / np.hypot(1 + GAIN, wt)
    assert float(value.split()[0]) == pytest.approx(expected, rel=0.02)


def test_length_output_stays_in_micrometres():
    from fts_tool.artefacts.report import TrackingMetrics
    from fts_tool.plots.html import _tracking_rows

    t = TrackingMetrics(max_abs_error_m=2e-6, max_abs_error_pct=10.0, rms_error_m=1e-6,
                        u_peak=1.0)
    rows = _tracking_rows("pid", "sine", t)
    assert rows[0][1].startswith("2.0000 ") and rows[0][2] == "µm (% span)"
    assert rows[1][1:] == ("1.0000", "µm")


# --- Nyquist with a loop through -1 -----------------------------------------------------------

def test_nyquist_with_a_zero_stability_margin():
    pr = _thermal().plants[0]
    pr = dataclasses.replace(pr, margins=dataclasses.replace(pr.margins, stability_margin=0.0))
    fig = _nyquist(pr)
    labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert "|1+L| = 0.00 (Ms = inf)" in labels


# --- report.md: paths, none, escaped pipes -----------------------------------------------------

def _md_report(plant: str, value=None):
    r = parse_artefact(V2, "report")
    checks = [Check(name="bandwidth_hz", value=value, limit=500.0, unit="Hz", passed=False,
                    plant=plant)]
    return r.model_copy(update={"checks": checks})


def _row(md: str) -> list[str]:
    line = next(x for x in md.splitlines() if "bandwidth_hz" in x)
    # split on the table's own pipes, not on escaped ones
    return [c.strip() for c in re.split(r"(?<!\\)\|", line)[1:-1]]


def test_markdown_shows_plant_paths_relative(tmp_path):
    md = report_markdown(_md_report(os.path.join(str(tmp_path), "sub", "plant.json")), [],
                         cwd=tmp_path)
    assert _row(md)[0] == os.path.join("sub", "plant.json")
    assert str(tmp_path) not in md
    md = report_markdown(_md_report("/elsewhere/x/plant.json"), [], cwd=tmp_path)
    assert _row(md)[0] == "…/plant.json"
    keep = report_markdown(_md_report("/elsewhere/x/plant.json"), [], cwd=tmp_path,
                           absolute_paths=True)
    assert _row(keep)[0] == "/elsewhere/x/plant.json"


def test_markdown_none_value_as_the_html_shows_it():
    row = _row(report_markdown(_md_report("p"), []))
    assert row[3] == "none"  # not "inf": a None is infinite or not measurable


def test_markdown_escapes_pipes():
    md = report_markdown(_md_report("a|b", value=1.0), [])
    row = _row(md)
    assert len(row) == 7
    assert row[0] == r"a\|b"


# --- FE figures: the mode shape's y axis, the P2 node count --------------------------------

def _unit_square_fe():
    from fts_tool.mechanism.fe import FeResult

    # two triangles on a 1 mm square: 4 vertices, 5 edges -> 4 + 5 = 9 P2 nodes
    p = np.array([[0.0, 1e-3, 1e-3, 0.0], [0.0, 0.0, 1e-3, 1e-3]])
    t = np.array([[0, 0], [1, 2], [2, 3]])
    u = np.array([[0.0, 1.0, 1.0, 0.0], [0.0, 0.0, 0.5, 0.5]])
    return FeResult(k_in_n_per_m=1.0, k_out_n_per_m=1.0, amplification=1.0, f1_hz=1000.0,
                    f2_hz=2000.0, max_von_mises_pa=1.0, max_von_mises_at="x", nodes=4,
                    triangles=2, plane="stress", seconds=0.0, mesh=(p, t), mode_shape=u)


def test_fe_figures_label_and_count():
    from fts_tool.plots.fe import fe_figures

    figs = fe_figures(_unit_square_fe())
    mode = figs["fe_mode1"].axes[0]
    assert mode.get_xlabel() == "x (mm)" and mode.get_ylabel() == "y (mm)"
    title = figs["fe_mesh"].axes[0].get_title()
    assert "4 vertices" in title and "9 P2 nodes" in title and "2 P2 triangles" in title
