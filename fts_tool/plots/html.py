"""``report.html``: a verification on one self-contained page (in ``fts verify``'s plot
directory and ``fts demo``'s output directory).

The page carries the checks table (pass/fail coloured), the key numbers of the report's metrics,
the figures as inline SVG with a caption saying what each shows, and the provenance the report
artefact records. It needs nothing else: no external style sheet, font, image or script. Every
text is escaped (:func:`html.escape`); the markup is also well-formed XML, so ``xml.etree`` can
read it.

It reads on a phone (issue 27): a viewport meta tag, every table in its own horizontally
scrolling box (a wide table scrolls, the page does not), figures scaled to the width of the
screen. Absolute paths (the provenance's command and inputs, plant names that are file
paths, paths in messages) are shown relative to the working directory, and as ``…/name``
outside it, unless ``absolute_paths=True``: a report shared as a CI artefact does not carry the
directory layout of the machine it ran on.
"""

from __future__ import annotations

import contextvars
import html
import io
import os
import re
import shlex
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

from ..artefacts import Report
from ..artefacts.report import LoopMetrics, PeriodicMetrics, PlantVerification, TrackingMetrics

__all__ = ["report_html", "inline_svg", "shown_path", "output_scale"]

_STYLE = """
*, *::before, *::after { box-sizing: border-box; }
body { font-family: sans-serif; margin: 2em auto; padding: 0 1em; max-width: 75em; color: #222;
       overflow-wrap: break-word; }
.scroll { max-width: 100%; overflow-x: auto; margin: 0.5em 0 1.5em 0; }
table { border-collapse: collapse; }
th, td { border: 1px solid #bbb; padding: 0.2em 0.6em; text-align: left; vertical-align: top; }
th { background: #eee; }
td.num { text-align: right; font-variant-numeric: tabular-nums; white-space: nowrap; }
tr.pass td.state, .banner.pass { background: #d4edda; color: #155724; font-weight: bold; }
tr.fail td.state, .banner.fail { background: #f8d7da; color: #721c24; font-weight: bold; }
tr.fail td { background: #fdf0f1; }
.banner { display: inline-block; padding: 0.3em 1em; border-radius: 0.3em; }
.figures { display: flex; flex-wrap: wrap; gap: 1em; }
figure { flex: 1 1 28em; min-width: 0; max-width: 100%; margin: 0; }
figure svg, img { display: block; max-width: 100%; height: auto; }
figcaption { font-size: 90%; margin-top: 0.3em; }
code { font-size: 90%; word-break: break-all; }
@media (max-width: 40em) {
  body { margin: 0.5em auto; padding: 0 0.5em; }
  th, td { padding: 0.15em 0.35em; }
}
"""

# How a path in the page's text is shown (set by report_html for the page it builds: every
# text reaches the page through _e, so this one place decides for all of them).
_SHOW_PATHS: contextvars.ContextVar[_PathPolicy | None] = contextvars.ContextVar(
    "_SHOW_PATHS", default=None)
# an absolute POSIX path of at least two parts, inside free text ("/home/a/plant.json: ...");
# not a ratio (m/s, 1/Ms: the slash follows a word character) nor a URL (://)
_ABS_PATH = re.compile(r"(?<![\w.~/:-])/(?:[^\s/\"'<>()\[\],;:]+/)+[^\s/\"'<>()\[\],;:]*")


def shown_path(path: str, cwd: str | os.PathLike[str] | None = None) -> str:
    """An absolute path as the page shows it: relative to ``cwd`` (default: the working
    directory) when it is inside it, else ``…/`` and its file name.

    Parameters
    ----------
    path : str
        A path as an artefact records it; a relative one is returned as it is.
    cwd : str or os.PathLike, optional
        The directory paths are made relative to.

    Returns
    -------
    str
        The path to show (``.`` for ``cwd`` itself).
    """
    if not os.path.isabs(path):
        return path
    base = Path(os.path.realpath(cwd if cwd is not None else os.getcwd()))
    for candidate in (Path(path), Path(os.path.realpath(path))):
        try:
            return str(candidate.relative_to(base)) or "."
        except ValueError:
            continue
    return f"…/{Path(path).name}" if Path(path).name else "…"


class _PathPolicy:
    """Paths shown relative to ``cwd``: one path (:meth:`path`) or those inside a text."""

    def __init__(self, cwd: str | os.PathLike[str] | None):
        self.cwd = cwd

    def path(self, path: str) -> str:
        return shown_path(path, self.cwd)

    def __call__(self, text: str) -> str:
        return _ABS_PATH.sub(lambda m: self.path(m.group(0)), text)


_ID = re.compile(r'\bid="([^"]+)"')
_REF = re.compile(r'(href="#|url\(#)([^")]+)')


def _e(text: Any) -> str:
    show = _SHOW_PATHS.get()
    value = str(text)
    return html.escape(show(value) if show is not None else value, quote=True)


def inline_svg(fig: Any, prefix: str) -> str:
    """The figure as an ``<svg>`` element to place in a page.

    The XML prologue is dropped, the creation date is left out (the same figure gives the same
    text) and every ``id`` and reference is prefixed with ``prefix`` so that several figures on
    one page do not share ids. Text is drawn as paths, so no font is needed.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure to render.
    prefix : str
        Unique on the page (``"fig1"``, ``"fig2"``, ...): prefixes every id and is the SVG
        hash salt, so the output is deterministic.

    Returns
    -------
    str
        The ``<svg>`` element's markup.
    """
    import matplotlib

    buf = io.BytesIO()
    with matplotlib.rc_context({"svg.hashsalt": prefix, "svg.fonttype": "path"}):
        fig.savefig(buf, format="svg", metadata={"Date": None})
    svg = buf.getvalue().decode("utf-8")
    svg = svg[svg.index("<svg"):]
    svg = _ID.sub(lambda m: f'id="{prefix}-{m.group(1)}"', svg)
    return _REF.sub(lambda m: f"{m.group(1)}{prefix}-{m.group(2)}", svg)


def _num(v: Any, spec: str = ".4g", scale: float = 1.0) -> str:
    """A figure for display: ``none`` for None (infinite or not measurable)."""
    if v is None:
        return "none"
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int | float):
        return format(v * scale, spec)
    return str(v)


Cell = str | tuple[str, str]


def _cell(c: Cell, numeric: bool) -> str:
    text, cls = c if isinstance(c, tuple) else (c, "num" if numeric else "")
    return f'<td class="{cls}">{text}</td>' if cls else f"<td>{text}</td>"


def _table(head: Sequence[str], rows: Iterable[Sequence[Cell]], *, cls: Sequence[str] = (),
           table_id: str | None = None, num_cols: Sequence[int] = ()) -> str:
    """A table of already-escaped cells; a cell may be (text, class). ``cls``: one class per
    row, or none. The table scrolls in its own box (a narrow screen keeps the page's width)."""
    out = ['<div class="scroll">', f'<table id="{table_id}">' if table_id else "<table>",
           "<tr>" + "".join(f"<th>{h}</th>" for h in head) + "</tr>"]
    classes = list(cls)
    for i, row in enumerate(rows):
        attr = f' class="{classes[i]}"' if i < len(classes) and classes[i] else ""
        cells = "".join(_cell(c, j in num_cols) for j, c in enumerate(row))
        out.append(f"<tr{attr}>{cells}</tr>")
    out.append("</table>")
    out.append("</div>")
    return "\n".join(out)


def _checks(report: Report) -> str:
    rows: list[list[Cell]] = []
    cls = []
    for c in report.checks:
        state = "PASS" if c.passed else "FAIL"
        rows.append([_e(c.plant or ""), _e(c.name), _e(c.kind), _e(_num(c.value, ".6g")),
                     _e(_num(c.limit, ".6g")), _e(c.unit), (state, "state"), _e(c.detail or "")])
        cls.append("pass" if c.passed else "fail")
    table = _table(["plant", "check", "kind", "value", "limit", "unit", "result", "detail"],
                   rows, cls=cls, table_id="checks", num_cols=(3, 4))
    return (table + "\n<p>none = infinite (e.g. no phase crossing) or not measurable (e.g. a "
            "diverged simulation); a gate is a sanity check made whatever the requirements.</p>")


def _loop_rows(label: str, lp: LoopMetrics | None) -> list[tuple[str, str, str]]:
    if lp is None:
        return []
    where = f"{label} (sampled)" if lp.loop == "sampled" else label
    dm = lp.delay_margin_s
    return [(f"{where}: gain margin", f"{_num(lp.gain_margin)} ({_num(lp.gain_margin_db, '.2f')}"
             " dB)", "abs (dB)"),
            (f"{where}: phase margin", _num(lp.phase_margin_deg, ".2f"), "deg"),
            (f"{where}: lowest gain crossover", _num(lp.crossover_hz, ".1f"), "Hz"),
            (f"{where}: delay margin", _num(dm, ".2f", 1e6) if dm is not None else "none", "µs"),
            (f"{where}: 1/Ms = min |1+L|", _num(lp.stability_margin, ".3f"), ""),
            (f"{where}: closed loop stable", _num(lp.closed_loop_stable), "")]


def output_scale(unit: str, per_metre: float = 1e6, shown: str = "µm") -> tuple[float, str]:
    """How a value in the plant's output unit is shown: a length (``"m"``) times
    ``per_metre`` in ``shown`` (µm by default), any other unit as it is.

    Parameters
    ----------
    unit : str
        The plant's output unit (``plant.units.output``; SI inside fts).
    per_metre : float
        Factor from metres to the unit a length is shown in.
    shown : str
        That unit's label.

    Returns
    -------
    factor : float
        What a value is multiplied by (1.0 for an output that is not a length).
    label : str
        The unit shown (``unit`` itself for an output that is not a length).
    """
    return (per_metre, shown) if unit == "m" else (1.0, unit)


def _output_unit(report: Report, pv: PlantVerification) -> str:
    """The plant's output unit: the report has no field for it, but each error gate carries
    it (``error_within_span[...]``, in the plant's output unit); "m" without one."""
    for c in report.checks:
        if c.name.startswith("error_within_span[") and c.plant in (pv.name, None) and c.unit:
            return c.unit
    return "m"


def _tracking_rows(name: str, sc: str, v: TrackingMetrics, unit: str = "m"
                   ) -> list[tuple[str, str, str]]:
    label = f"tracking ({name}, {sc})"
    if v.diverged:
        return [(f"{label}: max |error|", "diverged", "")]
    k, shown = output_scale(unit)  # the errors are in the output unit, not always m
    digits = ".4f" if unit == "m" else ".4g"
    rows = [(f"{label}: max |error|", f"{_num(v.max_abs_error_m, digits, k)} "
             f"({_num(v.max_abs_error_pct, '.2f')} %)", f"{shown} (% span)"),
            (f"{label}: rms error", _num(v.rms_error_m, digits, k), shown),
            (f"{label}: peak command", _num(v.u_peak, ".4g"), "plant input units")]
    if v.step is not None:
        s = v.step
        rows += [(f"{label}: step overshoot", _num(s.overshoot_pct, ".2f"), "%"),
                 (f"{label}: step rise / settling time", f"{_num(s.rise_time_s, '.4g', 1e3)} / "
                  f"{_num(s.settling_time_s, '.4g', 1e3)}",
                  f"ms ({s.settling_band_pct:g} % band)")]
    return rows


def _periodic_rows(name: str, v: PeriodicMetrics, unit: str = "m"
                   ) -> list[tuple[str, str, str]]:
    label = f"periodic ({name}, {v.revolutions} revolutions at {v.frequency_hz:.4g} Hz)"
    if v.diverged:
        return [(f"{label}: max |error|", "diverged", "")]
    k, shown = output_scale(unit, 1e9, "nm")
    digits = ".4f" if unit == "m" else ".4g"
    rows = [(f"{label}: steady-state max |error|", _num(v.max_abs_error_m, digits, k), shown),
            (f"{label}: steady-state rms error", _num(v.rms_error_m, digits, k), shown),
            (f"{label}: form error PV / RMS", f"{_num(v.form_error_pv_m, digits, k)} / "
             f"{_num(v.form_error_rms_m, digits, k)}", shown),
            (f"{label}: converged from revolution", _num(v.converged_revolution), "")]
    if v.error_ratio is not None:
        rows.append((f"{label}: max |error| / without the repetitive controller",
                     _num(v.error_ratio, ".4g"), ""))
    return rows


def _metric_rows(pv: PlantVerification, unit: str = "m") -> list[tuple[str, str, str]]:
    m = pv.metrics
    rows = _loop_rows("loop", m.loop) + _loop_rows("continuous design", m.continuous_loop) \
        + _loop_rows("with DOB at plant input", m.dob_loop) \
        + _loop_rows("with DOB, continuous", m.dob_continuous_loop) \
        + _loop_rows("IFF damping loop", m.damping_loop)
    if m.damping is not None:
        rows.append(("IFF damping loop: first-mode ζ", _num(m.damping, ".4f"), ""))
    for name, cl in m.closed_loop.items():
        rows.append((f"-3 dB bandwidth ({name})", _num(cl.bandwidth_hz, ".1f"), "Hz"))
    rows.append((f"-3 dB bandwidth, full configuration ({m.full_configuration})",
                 _num(m.bandwidth_hz, ".1f"), "Hz"))
    for name, by in m.tracking.items():
        for sc, v in by.items():
            rows += _tracking_rows(name, sc, v, unit)
    for name, pm in (m.periodic or {}).items():
        rows += _periodic_rows(name, pm, unit)
    mc = m.monte_carlo
    if mc is not None:
        rows += [(f"Monte-Carlo ({mc.samples} samples, seed {mc.seed}): stable fraction",
                  _num(mc.stable_fraction, ".3f"), ""),
                 ("Monte-Carlo: worst gain margin", _num(mc.gain_margin.worst, ".3f"), "abs"),
                 ("Monte-Carlo: worst phase margin", _num(mc.phase_margin_deg.worst, ".2f"),
                  "deg"),
                 (f"Monte-Carlo: worst max |error| ({mc.tracking.scenario})",
                  _num(mc.tracking.max_abs_error_m.worst, ".4f" if unit == "m" else ".4g",
                       output_scale(unit)[0]), output_scale(unit)[1])]
    return rows


def _metrics(report: Report) -> str:
    parts = []
    for pv in report.plants:
        state = "passed" if pv.passed else "FAILED"
        parts.append(f"<h3>{_e(pv.name)}: {state}</h3>")
        parts.append(_table(["quantity", "value", "unit"],
                            [[_e(a), _e(b), _e(c)]
                             for a, b, c in _metric_rows(pv, _output_unit(report, pv))],
                            num_cols=(1,)))
    return "\n".join(parts)


def _settings(report: Report) -> str:
    s = report.settings
    hyst = s.hysteresis.strength if s.hysteresis is not None else None
    rows = [("strategy", s.strategy, ""), ("requirements", s.requirements_source, ""),
            ("loop", s.loop, ""), ("sample rate", _num(s.sample_rate_hz, "g"), "Hz"),
            ("computation delay", str(s.computation_delay_samples), "samples"),
            ("hold delay of the plant model", _num(s.hold_delay_s, "g"), "s"),
            ("scenarios", ", ".join(s.scenarios) or "none", ""),
            ("scenario frequency", _num(s.frequency_hz, "g"), "Hz"),
            ("scenario amplitude", _num(s.amplitude, "g"), "plant output units"),
            ("simulated duration", _num(s.duration_s, "g"), "s"),
            ("Bouc-Wen hysteresis strength", _num(hyst, "g"), "fraction of span"),
            ("sensor noise rms", _num(s.noise_rms, "g"), "plant output units"),
            ("command limit", _num(s.saturation, "g"), "plant input units")]
    out = [_table(["setting", "value", "unit"], [[_e(a), _e(b), _e(c)] for a, b, c in rows])]
    if report.blocks:
        out.append(_table(["block", "stable", "max |pole|", "note"],
                          [[_e(b.name), _e(_num(b.stable)), _e(_num(b.max_pole_magnitude, ".6g")),
                            _e(b.note or "")] for b in report.blocks], num_cols=(2,)))
    return "\n".join(out)


def _shown_token(token: str, show: _PathPolicy) -> str:
    """A command-line token with its path shown as the page shows paths (an option's
    ``name=/a/b`` form too)."""
    opt, eq, value = token.partition("=") if token.startswith("-") else ("", "", token)
    if not eq and opt:
        return token
    return opt + eq + show.path(value) if os.path.isabs(value) else token


_SAFE_TOKEN = re.compile(r"[\w@%+=:,./…-]+")


def _command_line(tokens: Sequence[str]) -> str:
    """The command as a shell would take it (quoted where needed; ``…`` needs no quotes)."""
    return " ".join(t if _SAFE_TOKEN.fullmatch(t) else shlex.quote(t) for t in tokens)


def _provenance(report: Report) -> str:
    p = report.provenance
    if p is None:
        return "<p>The report records no provenance.</p>"
    show = _SHOW_PATHS.get()
    command = [_shown_token(t, show) for t in p.command] if show is not None else p.command
    out = [_table(["record", "value"], [["tool", _e(f"{p.tool} {p.tool_version}")],
                             ["created (UTC)", _e(p.created_utc)],
                             ["command", f"<code>{_e(_command_line(command))}</code>"]])]
    if p.inputs:
        out.append(_table(["input", "sha256"], [[_e(k), f"<code>{_e(v)}</code>"]
                                                for k, v in p.inputs.items()]))
    if p.libraries:
        out.append(_table(["library", "version"], [[_e(k), _e(v)]
                                                   for k, v in p.libraries.items()]))
    return "\n".join(out)


def _default_caption(name: str) -> str:
    from .verify import figure_caption

    return figure_caption(name.rsplit("/", 1)[-1])


def report_html(report: Report, figures: Mapping[str, Any], *,
                title: str = "fts verify report",
                summary: Sequence[tuple[str, str]] = (),
                captions: Mapping[str, str] | None = None,
                absolute_paths: bool = False,
                cwd: str | os.PathLike[str] | None = None) -> str:
    """The page of a verification.

    Parameters
    ----------
    report : Report
        The report artefact as written (its provenance is shown).
    figures : mapping of str to matplotlib Figure
        Name -> figure, embedded in this order as inline SVG.
    title : str
        Heading and ``<title>``.
    summary : sequence of (str, str)
        Extra (quantity, value) rows shown first (``fts demo``: the chain's figures).
    captions : mapping of str to str, optional
        Name -> caption saying what the figure shows; a figure of
        :func:`fts_tool.plots.verify.verify_figures` not named here gets
        :func:`~fts_tool.plots.verify.figure_caption`'s.
    absolute_paths : bool
        Show paths as the artefact records them; by default an absolute path is shown
        relative to ``cwd`` (``…/name`` outside it).
    cwd : str or os.PathLike, optional
        The directory paths are shown relative to (default: the working directory).

    Returns
    -------
    str
        The HTML document (UTF-8 text, well-formed XML).
    """
    token = _SHOW_PATHS.set(None if absolute_paths else _PathPolicy(cwd))
    try:
        return _page(report, figures, title, summary, captions or {})
    finally:
        _SHOW_PATHS.reset(token)


def _page(report: Report, figures: Mapping[str, Any], title: str,
          summary: Sequence[tuple[str, str]], captions: Mapping[str, str]) -> str:
    state = "PASSED" if report.passed else "FAILED"
    body = [f"<h1>{_e(title)}</h1>",
            f'<p class="banner {"pass" if report.passed else "fail"}">{state}: '
            f"{sum(c.passed for c in report.checks)} of {len(report.checks)} checks pass</p>"]
    if summary:
        body += ["<h2>Summary</h2>",
                 _table(["quantity", "value"], [[_e(a), _e(b)] for a, b in summary])]
    body += ["<h2>Checks</h2>", _checks(report), "<h2>Key numbers</h2>", _metrics(report),
             "<h2>Settings and blocks</h2>", _settings(report)]
    if report.warnings:
        body += ["<h2>Warnings</h2>", "<ul>"] + [f"<li>{_e(w)}</li>" for w in report.warnings] \
            + ["</ul>"]
    if figures:
        body += ["<h2>Figures</h2>", '<div class="figures">']
        for i, (name, fig) in enumerate(figures.items()):
            caption = captions.get(name) or _default_caption(name)
            body.append(f'<figure id="figure-{_e(name.replace("/", "-"))}">'
                        f"{inline_svg(fig, f'fig{i + 1}')}"
                        f"<figcaption>Figure {i + 1}. {_e(caption)}</figcaption></figure>")
        body.append("</div>")
    body += ["<h2>Provenance</h2>", _provenance(report)]
    return "\n".join(['<!DOCTYPE html>', '<html lang="en">', "<head>",
                      '<meta charset="utf-8"/>',
                      '<meta name="viewport" content="width=device-width, initial-scale=1"/>',
                      f"<title>{_e(title)}</title>",
                      f"<style>{_STYLE}</style>", "</head>", "<body>", *body, "</body>",
                      "</html>", ""])
