"""Figures and the markdown report of a verification (``fts verify``'s plot directory)."""

from __future__ import annotations

import os
from typing import Any

import numpy as np

from ..artefacts import Report
from ..verify.common import PlantResult, VerifyResult
from . import new_figure
from .bode import loop_bode
from .html import output_scale, shown_path

__all__ = ["verify_figures", "report_markdown", "figure_caption"]


def _nyquist(result: PlantResult) -> Any:
    L, m = result.loop, result.margins
    fig = new_figure(figsize=(6, 6))
    ax = fig.subplots()
    t = np.linspace(0, 2 * np.pi, 400)
    ax.plot(np.cos(t), np.sin(t), color="0.6", lw=0.8, label="unit circle")
    sm = m.stability_margin
    ms = 1 / sm if sm > 0 else np.inf  # a loop through -1 (sm = 0): Ms is infinite
    ax.plot(-1 + sm * np.cos(t), sm * np.sin(t), "r--", lw=0.8,
            label=f"|1+L| = {sm:.2f} (Ms = {ms:.2f})")
    if result.continuous_loop is not None:
        Lc = result.continuous_loop
        ax.plot(Lc.real, Lc.imag, color="0.5", lw=0.8, ls="--", label="continuous design")
    ax.plot(L.real, L.imag, color="C0", lw=1.2, label="L (loop that runs)")
    ax.plot([-1], [0], "kx")
    ax.set_xlim(-3, 2)
    ax.set_ylim(-3, 2)
    ax.set_aspect("equal")
    ax.grid(True, lw=0.3)
    ax.set_xlabel("Re L")
    ax.set_ylabel("Im L")
    ax.legend(fontsize=8, loc="lower right")
    return fig


def _closed_loop(result: PlantResult) -> Any:
    w = result.omega
    fig = new_figure(figsize=(7, 4))
    ax = fig.subplots()
    for name, T in result.closed_loop.items():
        ax.semilogx(w / (2 * np.pi), 20 * np.log10(np.abs(T) / np.abs(T[0])), label=name)
    ax.axhline(-3, color="0.5", lw=0.8, ls=":")
    ax.set_xlabel("frequency (Hz)")
    ax.set_ylabel("|T| r → y (dB)")
    ax.set_ylim(-40, 15)
    ax.grid(True, which="both", lw=0.3)
    ax.legend(fontsize=8)
    return fig


def _tracking(name: str, sc: str, res: Any, unit: str = "m") -> Any:
    fig = new_figure(figsize=(7, 5))
    a1, a2 = fig.subplots(2, 1, sharex=True)
    k, shown = output_scale(unit)  # the traces are in the plant's output unit
    a1.plot(res.t * 1e3, res.r * k, "k--", lw=0.8, label="reference")
    a1.plot(res.t * 1e3, res.y[0] * k, lw=1, label="output")
    a1.set_ylabel(f"{'position' if unit == 'm' else 'output'} ({shown})")
    a1.legend(fontsize=8)
    a2.plot(res.t * 1e3, res.error[0] * k, lw=1, color="C3")
    a2.set_ylabel(f"error ({shown})")
    a2.set_xlabel("time (ms)")
    a1.set_title(f"{name}, {sc}", fontsize=10)
    for ax in (a1, a2):
        ax.grid(True, lw=0.3)
    return fig


def _form_error_map(name: str, trace: Any, unit: str = "m") -> Any:
    """The machined surface's form error y - r by angle and radius (or revolution)."""
    fm, sc = trace.form_map, trace.scenario
    fig = new_figure(figsize=(7, 4.5))
    ax = fig.subplots()
    k, shown = output_scale(unit, 1e9, "nm")
    err = fm.error_m * k
    steady = err[-sc.steady_revolutions:]
    lim = float(np.nanmax(np.abs(steady))) if np.any(np.isfinite(steady)) else 1.0
    lim = lim if lim > 0 else 1.0
    if fm.radius_m is not None:
        rows, label = fm.radius_m * 1e3, "radius (mm)"
    else:
        rows, label = fm.revolution.astype(float), "revolution"
    mesh = ax.pcolormesh(np.degrees(fm.angle_rad), rows, err, cmap="RdBu_r", vmin=-lim,
                         vmax=lim, shading="nearest")
    fig.colorbar(mesh, ax=ax, label=f"form error y − r ({shown})")
    ax.set_xlabel("angle (deg)")
    ax.set_ylabel(label)
    ax.set_title(f"{name}: form error of the machined surface\n(colour clipped at "
                 f"±{lim:.3g} {shown}, the steady state's largest)", fontsize=9)
    return fig


def _convergence(traces: dict[str, Any], unit: str = "m") -> Any:
    """max |error| of every revolution, each configuration."""
    fig = new_figure(figsize=(7, 4))
    ax = fig.subplots()
    k, shown = output_scale(unit, 1e9, "nm")
    for name, tr in traces.items():
        per = tr.per_revolution_max_m
        ax.semilogy(np.arange(1, per.size + 1), per * k, marker=".", lw=1, label=name)
    ax.set_xlabel("revolution")
    ax.set_ylabel(f"max |error| per revolution ({shown})")
    ax.grid(True, which="both", lw=0.3)
    ax.legend(fontsize=8)
    return fig


def _plant_figures(result: PlantResult, prefix: str, label: str) -> dict[str, Any]:
    figs = {f"{prefix}loop_bode": loop_bode(result.omega, result.loop, result.margins,
                                            title=f"{label}: loop L = C P (as it runs)"),
            f"{prefix}nyquist": _nyquist(result), f"{prefix}closed_loop": _closed_loop(result)}
    for name, by_scenario in result.traces.items():
        for sc, res in by_scenario.items():
            if res.diverged[0]:
                continue  # nothing to draw past the divergence; the report says so
            figs[f"{prefix}tracking_{name.replace('+', '_')}_{sc}"] = _tracking(
                name, sc, res, result.output_unit)
    if result.periodic:
        figs[f"{prefix}periodic_convergence"] = _convergence(result.periodic,
                                                             result.output_unit)
        for name, tr in result.periodic.items():
            if not tr.result.diverged[0]:
                figs[f"{prefix}form_error_{name.replace('+', '_')}"] = _form_error_map(
                    name, tr, result.output_unit)
    return figs


_SCENARIO_WORDS = {"sine": "sine", "triangle": "triangle", "step": "step",
                   "cutting": "cutting (micro-grid surface with cutting disturbance)"}


def _configuration(text: str) -> str:
    """``pid_ff_dob`` (a figure name's form of ``pid+ff+dob``) as ``PID + FF + DOB``."""
    return " + ".join(p.upper() for p in text.split("_") if p)


def figure_caption(name: str) -> str:
    """What a figure of :func:`verify_figures` shows, from its name.

    Parameters
    ----------
    name : str
        A key of :func:`verify_figures` (``loop_bode``, ``plant2_nyquist``,
        ``tracking_pid_ff_sine``, ``form_error_pid_ff``, ...).

    Returns
    -------
    str
        One sentence for a caption; the name itself for one this module does not make.
    """
    plant, rest = "", name
    head, sep, tail = name.partition("_")
    if sep and head.startswith("plant") and head[5:].isdigit():
        plant, rest = f"Plant {head[5:]}: ", tail
    fixed = {
        "loop_bode": "Bode plot of the loop L = C P as it runs (magnitude and phase), with "
                     "the gain and phase crossovers marked.",
        "nyquist": "Nyquist plot of the loop that runs, with the unit circle, the circle "
                   "|1 + L| = 1/Ms around -1 and (dashed, when there is one) the continuous "
                   "design's loop.",
        "closed_loop": "Closed-loop magnitude |T| from reference to output of each "
                       "configuration, relative to its low-frequency value; the dotted line "
                       "is the -3 dB bandwidth level.",
        "periodic_convergence": "Periodic scenario: largest tracking error of each revolution, "
                                "per configuration (convergence of the repetitive controller).",
    }
    if rest in fixed:
        return plant + fixed[rest]
    if rest.startswith("tracking_") and rest.count("_") >= 2:
        config, _, scenario = rest.removeprefix("tracking_").rpartition("_")
        return (f"{plant}Simulated tracking of the {_SCENARIO_WORDS.get(scenario, scenario)} "
                f"scenario with {_configuration(config)}: reference and output (top), "
                "tracking error (bottom), over ms, in µm for a length output (else in the "
                "plant's output unit).")
    if rest.startswith("form_error_"):
        config = _configuration(rest.removeprefix("form_error_"))
        return (f"{plant}Form error y - r of the machined surface with {config}, by angle and "
                "radius (or revolution), in nm for a length output (else in the plant's "
                "output unit).")
    return name


def verify_figures(result: VerifyResult, *, absolute_paths: bool = False,
                   cwd: str | os.PathLike[str] | None = None) -> dict[str, Any]:
    """Name -> Figure: Bode of L, Nyquist with the 1/Ms circle, closed loops, tracking, the
    periodic scenario's convergence and form-error maps (per plant, prefixed ``plant<i>_``
    when there are several).

    Parameters
    ----------
    result : VerifyResult
        A verification (:func:`fts_tool.check`).
    absolute_paths : bool
        Title a plant named by an absolute file path with that path; by default it is
        shown relative to ``cwd`` (``…/name`` outside it), as :func:`fts_tool.plots.html.
        report_html` shows paths.
    cwd : str or os.PathLike, optional
        The directory paths are shown relative to (default: the working directory).

    Returns
    -------
    dict of str to matplotlib.figure.Figure
        The figures in the order a report shows them.
    """
    figs: dict[str, Any] = {}
    many = len(result.plants) > 1
    for i, pr in enumerate(result.plants):
        label = pr.name if absolute_paths else shown_path(pr.name, cwd)
        figs.update(_plant_figures(pr, f"plant{i + 1}_" if many else "", label))
    return figs


def _md_cell(value: Any, show: Any) -> str:
    """A table cell: None as ``none`` (as the HTML report), paths shown by ``show`` (None:
    as given), ``|`` escaped and the text on one line, so no value can break the table."""
    text = "none" if value is None else str(value)
    if show is not None:
        text = show(text)
    return " ".join(text.replace("|", "\\|").split())


def report_markdown(report: Report, figure_files: list[str], *, absolute_paths: bool = False,
                    cwd: str | os.PathLike[str] | None = None) -> str:
    """``report.md``: the checks table, the warnings and the figures.

    Parameters
    ----------
    report : Report
        The verification report: its loop settings, checks (``none`` for a None value:
        infinite or not measurable), block stability and warnings are listed.
    figure_files : list of str
        File names of the figures, relative to the report's directory; each is embedded as an
        image whose alt text is the name without its extension.
    absolute_paths : bool
        Show paths (plant names that are file paths, paths in warnings) as the report records
        them; by default an absolute path is shown relative to ``cwd`` (``…/name`` outside
        it), as :func:`fts_tool.plots.html.report_html` shows them.
    cwd : str or os.PathLike, optional
        The directory paths are shown relative to (default: the working directory).

    Returns
    -------
    str
        The Markdown document, ending with a newline.
    """
    from .html import _PathPolicy

    show = None if absolute_paths else _PathPolicy(cwd)

    def cell(value: Any) -> str:
        return _md_cell(value, show)

    lines = ["# fts verify report", "", f"**{'PASSED' if report.passed else 'FAILED'}**", "",
             f"Loop: {report.settings.loop}, {report.settings.sample_rate_hz} Hz, "
             f"{report.settings.computation_delay_samples} sample(s) of computation delay.", "",
             "| plant | check | kind | value | limit | unit | result |",
             "|---|---|---|---|---|---|---|"]
    for c in report.checks:
        lines.append(f"| {cell(c.plant or '')} | {cell(c.name)} | {cell(c.kind)} | "
                     f"{cell(c.value)} | {cell(c.limit)} | "
                     f"{cell(c.unit)} | {'pass' if c.passed else '**FAIL**'} |")
    if report.blocks:
        lines += ["", "| block | stable | max pole | note |", "|---|---|---|---|"]
        lines += [f"| {cell(b.name)} | {cell(b.stable)} | {cell(b.max_pole_magnitude)} | "
                  f"{cell(b.note or '')} |" for b in report.blocks]
    if report.warnings:
        lines += ["", "Warnings:", ""] + [
            f"- {show(x) if show is not None else x}" for x in report.warnings]
    lines.append("")
    for name in figure_files:
        lines += [f"![{name.rsplit('.', 1)[0]}]({name})", ""]
    return "\n".join(lines)
