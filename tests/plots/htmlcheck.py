"""Checks of a ``report.html`` shared by the tests of ``fts verify --plots`` and ``fts demo``."""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from html.parser import HTMLParser
from typing import Any

from fts_tool.plots.html import shown_path

VOID = {"area", "base", "br", "col", "embed", "hr", "img", "input", "link", "meta", "source",
        "track", "wbr"}


class _Balance(HTMLParser):
    """Every start tag closed by its own end tag, in order (void elements excepted)."""

    def __init__(self) -> None:
        super().__init__(convert_charrefs=True)
        self.stack: list[str] = []
        self.errors: list[str] = []
        self.svgs = 0

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        self.svgs += tag == "svg"
        if tag not in VOID:
            self.stack.append(tag)

    def handle_startendtag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        self.svgs += tag == "svg"  # <x/>: opened and closed

    def handle_endtag(self, tag: str) -> None:
        if not self.stack or self.stack[-1] != tag:
            self.errors.append(f"</{tag}> closes <{self.stack[-1] if self.stack else None}>")
        else:
            self.stack.pop()


def _same(shown: str, value: Any) -> bool:
    """The table's text of a check value: none, true/false, or the number to 6 digits."""
    if value is None or isinstance(value, bool):
        return shown == {None: "none", True: "true", False: "false"}[value]
    return abs(float(shown) - value) <= 1e-5 * abs(value)


def check_report_html(text: str, report: dict[str, Any], *, figures: int) -> None:
    """``text`` is one balanced, well-formed, self-contained page that shows every check of
    ``report`` (the decoded report.json) with its state, and ``figures`` inline SVGs."""
    p = _Balance()
    p.feed(text)
    p.close()
    assert p.errors == [] and p.stack == [], (p.errors, p.stack)
    assert p.svgs == figures
    root = ET.fromstring(text)  # also well-formed XML
    assert root.tag == "html"
    # nothing fetched: no src, no external href, no script, style sheet link or CSS import
    assert not re.search(r"\bsrc\s*=", text)
    assert not re.search(r"""href\s*=\s*["'](?!#)""", text)
    assert not re.search(r"<(script|link|img|iframe|object)\b", text, re.I)
    assert "@import" not in text and "url(http" not in text
    table = next(t for t in root.iter("table") if t.get("id") == "checks")
    head, *rows = table.findall("tr")
    cols = ["".join(c.itertext()) for c in head]
    got = [dict(zip(cols, ("".join(c.itertext()) for c in r), strict=True)) for r in rows]
    assert len(got) == len(report["checks"])
    for row, c in zip(got, report["checks"], strict=True):
        assert row["check"] == c["name"]
        assert row["result"] == ("PASS" if c["passed"] else "FAIL")
        # a plant named by its file is shown as the page shows paths (issue 27)
        assert row["plant"] == shown_path(c["plant"] or "") and row["kind"] == c["kind"]
        assert row["unit"] == c["unit"]
        for key in ("value", "limit"):
            assert _same(row[key], c[key]), (key, row[key], c[key])
    for r, c in zip(table.findall("tr")[1:], report["checks"], strict=True):
        assert r.get("class") == ("pass" if c["passed"] else "fail")


def css_rules(text: str) -> dict[str, dict[str, str]]:
    """selector -> {property: value} of the page's ``<style>`` (the top level and inside
    ``@media`` blocks merged; enough for the few rules the report has)."""
    style = re.search(r"<style>(.*?)</style>", text, re.S)
    assert style, "no <style>"
    css = re.sub(r"@media[^{]*\{", "", style.group(1))
    out: dict[str, dict[str, str]] = {}
    for selectors, body in re.findall(r"([^{}]+)\{([^{}]*)\}", css):
        decls = dict((k.strip(), v.strip()) for k, _, v in
                     (d.partition(":") for d in body.split(";") if ":" in d))
        for sel in selectors.split(","):
            out.setdefault(" ".join(sel.split()), {}).update(decls)
    return out


def check_phone_layout(text: str) -> None:
    """What keeps the page readable at 375 px without a browser to measure it: a viewport
    meta tag, every table in a box that scrolls horizontally, every figure (inline SVG or
    image) scaled to the width, no fixed width wider than a phone, captions in words."""
    root = ET.fromstring(text)
    metas = [m.get("content", "") for m in root.iter("meta") if m.get("name") == "viewport"]
    assert metas and "width=device-width" in metas[0], metas
    rules = css_rules(text)
    assert rules.get(".scroll", {}).get("overflow-x") == "auto", rules.get(".scroll")
    parent = {c: p for p in root.iter() for c in p}
    tables = list(root.iter("table"))
    assert tables
    for t in tables:
        box = parent[t]
        assert box.tag == "div" and "scroll" in box.get("class", "").split(), box.tag
    svg_tag = "{http://www.w3.org/2000/svg}svg"
    figures = list(root.iter("figure"))
    for fig in figures:
        (media,) = [c for c in fig if c.tag in (svg_tag, "svg", "img")]
        assert media.get("viewBox") or media.tag == "img"  # scales with its width
    for sel in ("figure svg", "img"):
        assert rules.get(sel, {}).get("max-width") == "100%", (sel, rules.get(sel))
        assert rules[sel].get("height") == "auto"
    assert rules.get("figure", {}).get("max-width") == "100%"
    assert rules["figure"].get("min-width") == "0"  # a flex item may shrink below its SVG
    # no fixed width wider than the phone
    for sel, decls in rules.items():
        for prop in ("width", "min-width"):
            m = re.fullmatch(r"([\d.]+)(px|pt|em|rem)", decls.get(prop, ""))
            if m:
                px = float(m.group(1)) * {"px": 1, "pt": 4 / 3, "em": 16, "rem": 16}[m.group(2)]
                assert px <= 375, (sel, prop, decls[prop])
    for cap in root.iter("figcaption"):
        words = "".join(cap.itertext()).split()
        assert len(words) >= 6, words  # a sentence, not a file name


_ABSOLUTE = re.compile(r"(?<![\w.~:/-])/[\w.+-]+/")


def absolute_paths_shown(text: str) -> list[str]:
    """Absolute POSIX paths in the page's text (the SVG figures' markup left out)."""
    body = re.sub(r"<svg\b.*?</svg>", "", text, flags=re.S)
    return _ABSOLUTE.findall(body)
