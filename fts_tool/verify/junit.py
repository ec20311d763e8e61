"""JUnit XML of a verification report: one test case per check, so CI shows failures natively.

With several plants each case is named ``check [plant]``; a default gate says so in its text.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET

from ..artefacts import Report

__all__ = ["report_junit_xml"]


def _fmt(v: float | bool | None) -> str:
    if v is None:
        return "inf"
    if isinstance(v, bool):
        return str(v).lower()
    return f"{v:.6g}"


def report_junit_xml(report: Report, suite: str = "fts verify") -> str:
    """JUnit XML of a report: one test case per check.

    Each case (class name ``fts.verify``) is named after its check (``check [plant]`` when the
    report has several plants) and carries ``name = value unit, limit limit unit`` (``inf`` for
    a None value), " (default gate)" for a gate and the check's detail; a failed check is a
    ``<failure>`` whose type is the check's kind, a passed one writes the text to
    ``<system-out>``. The report's warnings go to the suite's ``<system-err>``.

    Parameters
    ----------
    report : Report
        The verification report.
    suite : str
        Name of the ``<testsuites>`` and ``<testsuite>`` elements.

    Returns
    -------
    str
        The XML document, with its declaration and a final newline.
    """
    failures = sum(not c.passed for c in report.checks)
    root = ET.Element("testsuites", name=suite, tests=str(len(report.checks)),
                      failures=str(failures))
    ts = ET.SubElement(root, "testsuite", name=suite, tests=str(len(report.checks)),
                       failures=str(failures), errors="0", skipped="0")
    many = len(report.plants) > 1
    for c in report.checks:
        name = f"{c.name} [{c.plant}]" if many and c.plant else c.name
        tc = ET.SubElement(ts, "testcase", classname="fts.verify", name=name)
        unit = f" {c.unit}" if c.unit else ""
        text = f"{c.name} = {_fmt(c.value)}{unit}, limit {_fmt(c.limit)}{unit}"
        if c.kind == "gate":
            text += " (default gate)"
        if c.detail:
            text += f"; {c.detail}"
        if not c.passed:
            ET.SubElement(tc, "failure", message=text, type=c.kind).text = text
        else:
            ET.SubElement(tc, "system-out").text = text
    if report.warnings:
        ET.SubElement(ts, "system-err").text = "\n".join(report.warnings)
    return ET.tostring(root, encoding="unicode", xml_declaration=True) + "\n"
