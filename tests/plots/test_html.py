"""``report.html`` (issue 18): one self-contained, escaped page of a verification."""

from __future__ import annotations

import json
import re

import numpy as np

from fts_tool.artefacts import Check, Provenance, dumps_artefact, parse_artefact
from fts_tool.plots import new_figure
from fts_tool.plots.html import inline_svg, report_html, shown_path
from fts_tool.plots.verify import figure_caption

from ..verify.test_report import V2
from .htmlcheck import absolute_paths_shown, check_phone_layout, check_report_html

HOSTILE = "<script>alert('x')</script> & \"q\" --> ]]>"


def _report():
    r = parse_artefact(V2, "report")
    checks = [*r.checks,
              Check(name=f"gain_margin {HOSTILE}", value=2.5, limit=1.5, unit="abs", passed=True,
                    plant=HOSTILE, kind="gate", detail=HOSTILE),
              Check(name="closed_loop_stable[pid]", value=True, limit=True, unit="",
                    passed=True, kind="gate"),
              Check(name="bandwidth_hz", value=None, limit=500.0, unit="Hz", passed=False)]
    prov = Provenance(tool_version="0", created_utc="2025-01-01T00:00:00Z",
                      command=["fts", "verify", HOSTILE], inputs={HOSTILE: "ab" * 32},
                      libraries={"numpy": np.__version__})
    return r.model_copy(update={"checks": checks, "warnings": [HOSTILE], "provenance": prov})


def _figure(title: str):
    fig = new_figure(figsize=(3, 2))
    ax = fig.subplots()
    ax.plot([0, 1, 2], [0, 1, 4], marker="o")
    ax.set_title(title)
    return fig


def test_page_is_balanced_self_contained_and_shows_every_check():
    rep = _report()
    text = report_html(rep, {"a": _figure(HOSTILE), "b": _figure("b")})
    check_report_html(text, json.loads(dumps_artefact(rep)), figures=2)
    assert "<script>" not in text and HOSTILE not in text  # every text escaped
    assert text.count("FAILED") >= 1 and 'class="banner fail"' in text
    assert "2 of 4 checks pass" in text  # V2's failing PM and the bandwidth fail
    assert "ab" * 32 in text and np.__version__ in text


def test_figures_on_one_page_share_no_id():
    text = report_html(_report(), {"a": _figure("a"), "b": _figure("a")})
    ids = re.findall(r'\bid="([^"]+)"', text)
    assert len(ids) == len(set(ids)) and len(ids) > 10
    refs = set(re.findall(r'(?:href="#|url\(#)([^")]+)', text))
    assert refs and refs <= set(ids)  # every internal reference resolves on the page


def test_inline_svg_is_reproducible():
    # no creation date, ids salted by the prefix only: the same figure, the same text
    assert inline_svg(_figure("x"), "f1") == inline_svg(_figure("x"), "f1")
    assert inline_svg(_figure("x"), "f1").startswith("<svg")


# issue 27 item 6: a phone's width, captions that say what a figure shows, no machine paths


def test_page_reads_at_phone_width():
    text = report_html(_report(), {"loop_bode": _figure("a"), "nyquist": _figure("b")})
    check_phone_layout(text)


def test_captions_say_what_each_figure_shows():
    figs = {"loop_bode": _figure("a"), "plant2_tracking_pid_ff_dob_cutting": _figure("b"),
            "form_error_pid": _figure("c"), "mine": _figure("d")}
    text = report_html(_report(), figs, captions={"mine": "My own figure of the loop."})
    caps = re.findall(r"<figcaption>(.*?)</figcaption>", text)
    assert caps[0].startswith("Figure 1. Bode plot of the loop L = C P as it runs")
    assert caps[1].startswith("Figure 2. Plant 2: Simulated tracking of the cutting")
    assert "with PID + FF + DOB" in caps[1]
    assert "Form error y - r of the machined surface with PID," in caps[2]
    assert caps[3] == "Figure 4. My own figure of the loop."
    # a name the verification does not make is shown as it is (nothing invented)
    assert figure_caption("something_else") == "something_else"


def _with_paths(tmp_path):
    inside, outside = str(tmp_path / "run" / "plant.json"), "/elsewhere/deep/controller.json"
    prov = Provenance(tool_version="0", created_utc="2025-01-01T00:00:00Z",
                      command=["/opt/venv/bin/fts", "verify", inside, outside,
                               f"--plots={tmp_path / 'run' / 'plots'}", "-q"],
                      inputs={inside: "ab" * 32, outside: "cd" * 32})
    rep = _report()
    check = Check(name="gain_margin", value=2.0, limit=1.5, unit="abs", passed=True,
                  plant=inside, detail=f"on {inside}: sampled loop")
    return rep.model_copy(update={
        "provenance": prov, "checks": [*rep.checks, check],
        "warnings": [f"the controller was designed on {outside} (m/s, 1/Ms kept)"]}), inside


def test_paths_are_relative_to_the_working_directory(tmp_path):
    rep, inside = _with_paths(tmp_path)
    text = report_html(rep, {}, cwd=tmp_path)
    assert absolute_paths_shown(text) == []
    assert str(tmp_path) not in text and "/elsewhere" not in text and "/opt" not in text
    assert "<td>run/plant.json</td>" in text  # the input, relative to the directory
    assert "…/controller.json" in text  # outside it: the file's name only
    assert "…/fts verify run/plant.json …/controller.json --plots=run/plots -q" in text
    assert "on run/plant.json: sampled loop" in text and "(m/s, 1/Ms kept)" in text
    check_phone_layout(text)


def test_absolute_paths_when_asked(tmp_path):
    rep, inside = _with_paths(tmp_path)
    text = report_html(rep, {}, cwd=tmp_path, absolute_paths=True)
    assert f"<td>{inside}</td>" in text and "/elsewhere/deep/controller.json" in text
    assert "/opt/venv/bin/fts" in text


def test_shown_path():
    assert shown_path("/a/b/c.json", "/a") == "b/c.json"
    assert shown_path("/a", "/a") == "."
    assert shown_path("/x/c.json", "/a") == "…/c.json"
    assert shown_path("rel/c.json", "/a") == "rel/c.json"
