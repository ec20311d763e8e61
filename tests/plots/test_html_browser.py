"""``report.html`` laid out by a real headless browser at a phone's width (issue 27, item 6).

Chromium's headless shell (Debian's ``chromium-headless-shell``, which .ci/run installs) loads
the page with a small script that measures, after layout, every element outside a table's
scroll box against the viewport, and writes the result into the DOM that ``--dump-dom``
prints. Before the fix the page was 938 px wide at a 375 px window (the checks table pushed
the result column off the screen). Skipped when no such browser is installed, unless
``FTS_REQUIRE_BROWSER=1`` (CI) makes that a failure.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
from pathlib import Path
from typing import Any

import pytest

from fts_tool.plots import new_figure
from fts_tool.plots.html import report_html

from .test_html import _figure, _report

BROWSERS = ("chromium-headless-shell", "chromium", "chromium-browser", "google-chrome")
BROWSER = next((b for b in map(shutil.which, BROWSERS) if b), None)

if BROWSER is None and os.environ.get("FTS_REQUIRE_BROWSER") == "1":
    raise RuntimeError("FTS_REQUIRE_BROWSER=1 but no headless Chromium is installed")
pytestmark = pytest.mark.skipif(BROWSER is None, reason="no headless Chromium installed")

MEASURE = """<script>
window.addEventListener("load", function () {
  var width = document.documentElement.clientWidth, out = [], boxes = [];
  document.querySelectorAll("body *").forEach(function (el) {
    var box = el.closest(".scroll");
    if (box && box !== el) return;  /* inside a table's own scroll box */
    var r = el.getBoundingClientRect();
    if (r.right > width + 0.5 || r.left < -0.5)
      out.push(el.tagName + "." + el.className + " " + Math.round(r.left) + ".." +
               Math.round(r.right));
  });
  document.querySelectorAll(".scroll").forEach(function (el) {
    boxes.push([el.clientWidth, el.scrollWidth]);
  });
  var pre = document.createElement("pre");
  pre.id = "layout";
  pre.textContent = JSON.stringify({width: width,
    pageWidth: document.documentElement.scrollWidth, overflowing: out, boxes: boxes});
  document.body.appendChild(pre);
});
</script>"""


def layout_at(page: str, tmp_path: Path, width_px: int = 375) -> dict[str, Any]:
    """The measurements of ``page`` rendered in a ``width_px`` wide window."""
    path = tmp_path / "page.html"
    path.write_text(page.replace("</body>", MEASURE + "</body>"), encoding="utf-8")
    assert BROWSER is not None
    proc = subprocess.run(
        [BROWSER, "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars",
         f"--window-size={width_px},800", "--virtual-time-budget=5000", "--dump-dom",
         path.as_uri()], capture_output=True, text=True, timeout=120)
    m = re.search(r'<pre id="layout">(.*?)</pre>', proc.stdout, re.S)
    assert m, f"the browser printed no layout (exit {proc.returncode}): {proc.stderr[-500:]}"
    return dict(json.loads(m.group(1).replace("&quot;", '"').replace("&amp;", "&")))


def _page() -> str:
    # a figure as wide as the verification's Bode plot (7 in at 72 pt/in = 504 pt = 672 px)
    wide = new_figure(figsize=(7, 6))
    wide.subplots().plot([0, 1], [0, 1])
    return report_html(_report(), {"loop_bode": wide, "nyquist": _figure("n")},
                       title="fts demo: the FTS paper's system, end to end")


def test_nothing_leaves_a_phone_screen(tmp_path):
    got = layout_at(_page(), tmp_path)
    assert got["width"] <= 375
    assert got["pageWidth"] <= got["width"], got  # no horizontal scrolling of the page
    assert got["overflowing"] == [], got["overflowing"]
    # the checks table is wider than the phone: it scrolls inside its own box
    assert any(scroll > client for client, scroll in got["boxes"]), got["boxes"]


def test_a_desktop_width_needs_no_scrolling_at_all(tmp_path):
    got = layout_at(_page(), tmp_path, width_px=1400)
    assert got["pageWidth"] <= got["width"] and got["overflowing"] == []
    assert all(scroll <= client for client, scroll in got["boxes"]), got["boxes"]
