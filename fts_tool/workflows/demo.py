"""``run_demo``: the whole FTS chain on the FTS paper's system (the function behind
``fts demo``).

1. ``optimize`` the flexure (paper's config, seeded) -> mechanism.json;
2. a measurement of the FTS paper's identified plant (Eq. 19) simulated like the paper's
   sweep: 1 V linear chirp 10 Hz -> 5 kHz at 50 kHz, ZOH, 0.5 % output noise and 10 %
   Bouc-Wen hysteresis -> sweep.csv;
3. ``identify`` Eq. 8 (+ delay) from it -> plant.json;
4. ``tune`` the LP-PID with DOB and feedforward (paper's specs) -> controller.json (+ C header);
5. ``check`` on the identified plant against the paper's requirements (GM 1.5, PM 50 deg,
   crossover 500 Hz, 100 Hz / 5 um tracking) -> report.json, junit.xml, plots, report.md,
   report.html (the whole run on one self-contained page).

Every file is written at the end, in one transaction (:class:`fts_tool._files.OutputSet`).
"""

from __future__ import annotations

import hashlib
import json
import os
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..progress import Progress
from .reproduction.plant import EQ19, eq19_plant  # Eq. 19's parameters, defined there once

__all__ = ["run_demo", "DEMO_STEPS", "EQ19", "DemoSummary"]

DEMO_STEPS = ("optimize", "measure", "identify", "tune", "verify", "report")
REQUIREMENTS = {"gain_margin_min": 1.5, "phase_margin_min_deg": 50.0, "crossover_min_hz": 500.0,
                "tracking_error_max_m": 0.3e-6}


@dataclass
class DemoSummary:
    """The figures of the chain (display units as the names say)."""

    stroke_um: float
    f1_hz: float
    k_out_n_per_um: float
    identified_f0_hz: float
    identified_zeta: float
    identified_gain_um_per_v: float
    kp_v_per_um: float
    ki_v_per_um_s: float
    kd_v_s_per_um: float
    gain_margin: float | None
    gain_margin_db: float | None
    phase_margin_deg: float | None
    crossover_hz: float | None
    bandwidth_pid_hz: float | None
    bandwidth_full_hz: float | None
    error_pid_um: float
    error_pid_ff_um: float
    error_pid_ff_dob_um: float
    passed: bool
    seconds: float
    timings: dict[str, float] = field(default_factory=dict)
    warnings: list[str] = field(default_factory=list)
    files: list[str] = field(default_factory=list)
    phase_margin_hz: float | None = None  # the crossover the PM is taken at


def _sha(text: str) -> str:
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def _chain(root: Path, command: list[str] | None, step: Callable[[str], None],
           timings: dict[str, float], progress: Progress | None = None) -> dict[str, Any]:
    """Steps 1-5 in memory; returns every artefact and result. Provenance names the files
    the artefacts will be written to, with the sha256 of their final text."""
    from ..artefacts import dumps_artefact, make_provenance, with_provenance
    from ..ident.identify import IdentifyOptions, identify
    from ..ident.measure import simulate_measurement
    from ..io import TimeSeries, csv_text
    from ..mechanism.run import optimize
    from ..sim import chirp
    from ..systems import plant_model
    from ..tuning.pid import tune_pid
    from ..verify.requirements import Requirements
    from ..verify.run import check

    out: dict[str, Any] = {}

    def mark(name: str) -> float:
        step(name)
        return time.perf_counter()

    s = mark("optimize")
    out["opt"] = optimize(seed=0, progress=progress)
    out["mechanism"] = with_provenance(out["opt"].artefact, make_provenance(command))
    timings["optimize"] = time.perf_counter() - s
    s = mark("measure")
    fs = 50e3
    out["true"] = eq19_plant()
    t, u = chirp(10, 5000, 2.0, fs, 1.0, tail_s=0.1)
    y, _ = simulate_measurement(plant_model(out["true"]), u, fs, noise=0.005,
                                noise_relative=True, hysteresis=0.10, seed=0)
    out["sweep"] = csv_text(["t", "u", "y"], np.column_stack([t, u, y]))
    timings["measure"] = time.perf_counter() - s
    s = mark("identify")
    ident = identify(TimeSeries(fs, u, y), IdentifyOptions(model="fts3", fmin=10, fmax=5000))
    out["plant"] = with_provenance(ident.artefact, make_provenance(
        command, digests={str(root / "sweep.csv"): _sha(out["sweep"])}))
    plant_digest = {str(root / "plant.json"): _sha(dumps_artefact(out["plant"]))}
    timings["identify"] = time.perf_counter() - s
    s = mark("tune")
    out["design"] = tune_pid(out["plant"])
    out["controller"] = with_provenance(out["design"].artefact,
                                        make_provenance(command, digests=plant_digest))
    timings["tune"] = time.perf_counter() - s
    s = mark("verify")
    req = Requirements(**REQUIREMENTS, source="fts demo (FTS paper specs)")  # type: ignore[arg-type]
    out["result"] = check(out["plant"], out["controller"], req)
    out["report"] = with_provenance(out["result"].artefact, make_provenance(command, digests={
        **plant_digest,
        str(root / "controller.json"): _sha(dumps_artefact(out["controller"]))}))
    out["result"].artefact = out["report"]
    timings["verify"] = time.perf_counter() - s
    return out


def _summary(c: dict[str, Any], seconds: float, timings: dict[str, float]) -> DemoSummary:
    p, q = c["mechanism"].performance, c["plant"].model.params
    ctrl, report = c["controller"], c["report"]
    m, tr = report.metrics, report.metrics.tracking
    assert q is not None and ctrl.pid is not None

    def err(name: str) -> float:
        v = tr[name]["sine"].max_abs_error_m
        return float(v) * 1e6 if v is not None else float("nan")

    return DemoSummary(
        stroke_um=p.stroke_m * 1e6, f1_hz=p.f1_hz, k_out_n_per_um=p.k_out_n_per_m / 1e6,
        identified_f0_hz=q.f0_hz, identified_zeta=q.zeta, identified_gain_um_per_v=q.gain * 1e6,
        kp_v_per_um=ctrl.pid.kp * 1e-6, ki_v_per_um_s=ctrl.pid.ki * 1e-6,
        kd_v_s_per_um=ctrl.pid.kd * 1e-6, gain_margin=m.loop.gain_margin,
        gain_margin_db=m.loop.gain_margin_db, phase_margin_deg=m.loop.phase_margin_deg,
        crossover_hz=m.loop.crossover_hz, bandwidth_pid_hz=m.closed_loop["pid"].bandwidth_hz,
        bandwidth_full_hz=m.bandwidth_hz, error_pid_um=err("pid"), error_pid_ff_um=err("pid+ff"),
        error_pid_ff_dob_um=err("pid+ff+dob"), passed=report.passed, seconds=seconds,
        timings=timings, phase_margin_hz=m.loop.phase_margin_hz,
        warnings=list(c["plant"].fit.warnings if c["plant"].fit else []) + list(report.warnings))


# what the chain's own figures show (the verification's are captioned by
# fts_tool.plots.verify.figure_caption)
DEMO_CAPTIONS = {
    "convergence": "Flexure optimisation: the best objective O (Eq. 3, normalised) of each "
                   "differential-evolution generation.",
    "mode": "The optimised flexure: undeformed outline, static deflection under the piezo "
            "actuator, and the first mode shape (scaled).",
    "bode": "Identification: magnitude and phase of the measured FRF and of the fitted model "
            "(Eq. 8), with the coherence.",
    "nyquist": "Tuning: Nyquist curve of the designed loop L = C P with the unit circle and "
               "the LP design's lines l1 (gain and phase margin) and l2 (crossover), Eq. 11.",
}


def _files(c: dict[str, Any], s: DemoSummary) -> dict[str, str | bytes]:
    """Every file of the demo directory, by name."""
    from ..artefacts import dumps_artefact
    from ..plots import figure_bytes
    from ..plots.html import report_html
    from ..plots.ident import ident_bode
    from ..plots.mechanism import convergence, mode_shape
    from ..plots.nyquist import pid_nyquist
    from ..plots.verify import report_markdown, verify_figures
    from ..tuning.export_c import controller_c_header
    from ..verify.junit import report_junit_xml

    files: dict[str, str | bytes] = {
        "mechanism.json": dumps_artefact(c["mechanism"]),
        "plant_eq19.json": dumps_artefact(c["true"]),
        "sweep.csv": c["sweep"],
        "plant.json": dumps_artefact(c["plant"]),
        "controller.json": dumps_artefact(c["controller"]),
        "controller.h": controller_c_header(c["controller"]),
        "report.json": dumps_artefact(c["report"]),
        "junit.xml": report_junit_xml(c["report"]),
    }
    demo_figs = {"convergence": convergence(c["opt"].history), "mode": mode_shape(c["opt"]),
                 "bode": ident_bode(c["plant"]), "nyquist": pid_nyquist(c["design"])}
    files.update({f"{k}.png": figure_bytes(f) for k, f in demo_figs.items()})
    names = []
    vfigs = verify_figures(c["result"])
    for name, fig in vfigs.items():
        files[f"verify/{name}.png"] = figure_bytes(fig)
        names.append(f"{name}.png")
    files["verify/report.md"] = report_markdown(c["report"], names)
    files["report.md"] = markdown(s, c["report"])
    figs = {**demo_figs, **{f"verify/{k}": f for k, f in vfigs.items()}}
    files["report.html"] = report_html(c["report"], figs,
                                       title="fts demo: the FTS paper's system, end to end",
                                       summary=_rows(s), captions=DEMO_CAPTIONS)
    return files


# the files of the demo directory (and of its verify/ directory: figures and report.md)
DEMO_FILES = ("mechanism.json", "plant_eq19.json", "sweep.csv", "plant.json", "controller.json",
              "controller.h", "report.json", "junit.xml", "report.md", "report.html",
              "convergence.png", "mode.png", "bode.png", "nyquist.png", "verify")


def run_demo(out: str | os.PathLike[str], *, command: list[str] | None = None,
             progress: Progress | None = None,
             summary_to: str | os.PathLike[str] | None = None) -> DemoSummary:
    """Run the chain and write every artefact, figure and report into the directory ``out``.

    Parameters
    ----------
    out : path
        The directory (it may exist; its parent must).
    command : list of str, optional
        The command recorded in the artefacts' provenance (default ``sys.argv``).
    progress : callable, optional
        ``progress(stage, done, total)`` (:mod:`fts_tool.progress`) follows the
        :data:`DEMO_STEPS` ("fts demo: tune", 3, 6) and the optimisation's generations.
    summary_to : path, optional
        Also write the summary as JSON there ("-": standard output), in the same
        transaction as the directory's files.

    Returns
    -------
    DemoSummary

    Raises
    ------
    InputError
        ``out`` or ``summary_to`` cannot be written; checked before the work. Every output
        is written at the end, so a failed run leaves the directory as it was.
    """
    from .._files import OutputSet

    outs = OutputSet()
    root = outs.declare_dir(out, what="demo directory", names=DEMO_FILES)
    verify_dir = outs.declare_dir(root / "verify", what="demo plots directory",
                                  names=("report.md",), suffixes=(".png",))
    summary_t = None if summary_to is None else outs.declare(summary_to, what="summary")
    t0 = time.perf_counter()
    timings: dict[str, float] = {}
    report = progress or (lambda stage, done, total: None)

    def step(name: str) -> None:
        done = DEMO_STEPS.index(name) if name in DEMO_STEPS else len(DEMO_STEPS)
        report(f"fts demo: {name}", done, len(DEMO_STEPS))

    c = _chain(root, command, step, timings, progress)
    step("report")
    summary = _summary(c, time.perf_counter() - t0, timings)
    files = _files(c, summary)
    for name, data in files.items():
        d, base = (verify_dir, name.split("/", 1)[1]) if name.startswith("verify/") else \
            (root, name)
        outs.add_in(d, base, data)
    summary.files = sorted(files)
    if summary_t is not None:
        outs.set(summary_t, json.dumps(asdict(summary), indent=2, default=str) + "\n")
    outs.commit()
    step("done")
    return summary


NONE = "none"  # a missing figure, as report.html shows one (infinite or not measurable)


def _fig(v: float | None, spec: str) -> str:
    """``v`` formatted with ``spec``, or :data:`NONE` for None or a non-finite value."""
    return NONE if v is None or not np.isfinite(v) else format(v, spec)


def _figs(values: list[tuple[float | None, str]], unit: str) -> str:
    """Figures joined by " / " with their common unit (dropped when every one is missing)."""
    parts = [_fig(v, spec) for v, spec in values]
    return " / ".join(parts) + (f" {unit}" if any(x != NONE for x in parts) else "")


def _rows(s: DemoSummary) -> list[tuple[str, str]]:
    """The chain's figures, (quantity, value) in display units (report.md, report.html); an
    optional figure that is None (or NaN) reads ``none``."""
    gm = NONE if s.gain_margin is None else \
        f"{s.gain_margin:.2f} ({_figs([(s.gain_margin_db, '.1f')], 'dB')})"
    pm = _fig(s.phase_margin_deg, ".1f")
    if pm != NONE:
        pm += "°" + ("" if s.phase_margin_hz is None else f" at {s.phase_margin_hz:.0f} Hz")
    return [
        ("mechanism stroke", f"{s.stroke_um:.2f} µm"),
        ("mechanism f1", f"{s.f1_hz:.0f} Hz"),
        ("mechanism k_out", f"{s.k_out_n_per_um:.2f} N/µm"),
        ("identified f0 / ζ / ε", f"{s.identified_f0_hz:.1f} Hz / {s.identified_zeta:.5f}"
         f" / {s.identified_gain_um_per_v:.4f} µm/V"),
        ("PID ρ1 / ρ2 / ρ3", f"{s.kp_v_per_um:.3f} V/µm / {s.ki_v_per_um_s:.0f} V/(µm·s) "
         f"/ {s.kd_v_s_per_um:.3e} V·s/µm"),
        ("gain margin", gm),
        ("phase margin", pm),
        ("gain crossover (lowest)", _figs([(s.crossover_hz, ".0f")], "Hz")),
        ("−3 dB bandwidth PID / PID+FF",
         _figs([(s.bandwidth_pid_hz, ".0f"), (s.bandwidth_full_hz, ".0f")], "Hz")),
        ("100 Hz, 5 µm tracking, max error PID / +FF / +FF+DOB",
         _figs([(s.error_pid_um, ".3f"), (s.error_pid_ff_um, ".3f"),
                (s.error_pid_ff_dob_um, ".3f")], "µm")),
    ]


def markdown(s: DemoSummary, report: Any) -> str:
    """``report.md`` of the demo.

    Parameters
    ----------
    s : DemoSummary
        The chain's figures; an optional figure (margins, crossovers, bandwidths) that is None
        reads ``none`` (infinite or not measurable, as in ``report.html``).
    report : Report
        The verification report artefact of the ``check`` step; its ``checks`` become the
        second table (name, value, limit with unit, pass/FAIL).

    Returns
    -------
    str
        Markdown: the PASSED/FAILED verdict with the total time, the table of figures in
        display units (µm, Hz, N/µm, V/µm; ``none`` for a missing figure, with a note
        under the table), the checks table, the list of artefacts, the plot
        images (``convergence.png``, ``mode.png``, ``bode.png``, ``nyquist.png``,
        ``verify/tracking_pid_ff_dob_sine.png``, as relative links) and any warnings.
    """
    rows = _rows(s)
    lines = ["# fts demo: the FTS paper's system, end to end", "",
             f"Verification: **{'PASSED' if s.passed else 'FAILED'}** "
             f"({s.seconds:.1f} s in all).", "", "| quantity | value |", "|---|---|"]
    lines += [f"| {a} | {b} |" for a, b in rows]
    lines += ["", f"{NONE} = infinite (e.g. no phase crossing) or not measurable."]
    lines += ["", "| check | value | limit | result |", "|---|---|---|---|"]
    lines += [f"| {c.name} | {c.value} | {c.limit} {c.unit} | {'pass' if c.passed else 'FAIL'} |"
              for c in report.checks]
    lines += ["", "Artefacts: `mechanism.json`, `sweep.csv`, `plant.json`, `controller.json`, "
              "`controller.h`, `report.json`, `junit.xml`.", "",
              "![convergence](convergence.png)", "", "![mode](mode.png)", "",
              "![identification](bode.png)", "", "![nyquist](nyquist.png)", "",
              "![tracking](verify/tracking_pid_ff_dob_sine.png)", ""]
    if s.warnings:
        lines += ["Warnings:", ""] + [f"- {w}" for w in s.warnings] + [""]
    return "\n".join(lines)

