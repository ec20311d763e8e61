"""``run_demo``: the whole FTS chain on the FTS paper's system (issue #8).

1. ``optimize`` the flexure (paper's config, seeded) -> mechanism.json;
2. a measurement of the FTS paper's identified plant (Eq. 19) simulated like the paper's
   sweep: 1 V linear chirp 10 Hz -> 5 kHz at 50 kHz, ZOH, 0.5 % output noise and 10 %
   Bouc-Wen hysteresis -> sweep.csv;
3. ``identify`` Eq. 8 (+ delay) from it -> plant.json;
4. ``tune`` the LP-PID with DOB and feedforward (paper's specs) -> controller.json (+ C header);
5. ``verify`` on the identified plant against the paper's requirements (GM 1.5, PM 50 deg,
   crossover 500 Hz, 100 Hz / 5 um tracking) -> report.json, junit.xml, plots, report.md.
"""

from __future__ import annotations

import io
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["run_demo", "DEMO_STEPS", "EQ19"]

DEMO_STEPS = ("optimize", "measure", "identify", "tune", "verify", "report")
EQ19 = {"gain": 1.1013e-6, "f0_hz": 3215.0, "zeta": 0.008, "tau_s": 1.5e-4}
REQUIREMENTS = {"gain_margin_min": 1.5, "phase_margin_min_deg": 50.0, "crossover_min_hz": 500.0,
                "tracking_error_max_m": 0.3e-6}


def run_demo(out: Path, *, command: list[str] | None = None,
             progress: Callable[[str], None] | None = None) -> dict[str, Any]:
    """Run the chain into ``out``; return the summary figures."""
    from .artefacts import make_provenance, save_artefact, with_provenance, write_text_atomic
    from .artefacts.models import Fts3Params, Plant, PlantModel
    from .ident.excite import chirp, simulate_measurement
    from .ident.identify import IdentifyOptions, identify
    from .io.readers import TimeSeries
    from .mechanism.optimize import OptimizeConfig
    from .mechanism.run import run_optimize
    from .plots.ident import save_ident_bode
    from .plots.mechanism import save_convergence, save_mode_shape
    from .plots.verify import write_verify_plots
    from .tuning.export_c import controller_c_header
    from .tuning.pid import tune_pid
    from .verify.junit import report_junit_xml
    from .verify.requirements import Requirements
    from .verify.run import verify

    out.mkdir(parents=True, exist_ok=True)
    step = progress or (lambda _: None)
    t0 = time.perf_counter()
    timings: dict[str, float] = {}

    def mark(name: str, start: float) -> None:
        timings[name] = time.perf_counter() - start

    # 1. mechanism
    step("optimize")
    s = time.perf_counter()
    cfg = OptimizeConfig()
    opt = run_optimize(cfg, seed=0)
    mech = with_provenance(opt.artefact, make_provenance(command))
    save_artefact(mech, out / "mechanism.json")
    save_convergence(opt.history, out / "convergence.png")
    save_mode_shape(opt.mechanism, opt.shapes, out / "mode.png")
    mark("optimize", s)

    # 2. simulated measurement of the prototype's plant (Eq. 19)
    step("measure")
    s = time.perf_counter()
    fs = 50e3
    true_plant = Plant(model=PlantModel(structure="fts3", params=Fts3Params(**EQ19)))
    save_artefact(with_provenance(true_plant, make_provenance(command)),
                  out / "plant_eq19.json")
    t, u = chirp(10, 5000, 2.0, fs, 1.0)
    y, _ = simulate_measurement(true_plant, u, fs, noise=0.005, noise_relative=True,
                                hysteresis=0.10, seed=0)
    buf = io.StringIO()
    buf.write("t,u,y\n")
    np.savetxt(buf, np.column_stack([t, u, y]), delimiter=",", fmt="%.9g")
    write_text_atomic(out / "sweep.csv", buf.getvalue())
    mark("measure", s)

    # 3. identification
    step("identify")
    s = time.perf_counter()
    ident = identify(TimeSeries(fs, u, y), IdentifyOptions(fmin=10, fmax=5000))
    plant = with_provenance(ident.plant, make_provenance(command, {"data": out / "sweep.csv"}))
    save_artefact(plant, out / "plant.json")
    save_ident_bode(plant, out / "bode.png")
    mark("identify", s)

    # 4. controller
    step("tune")
    s = time.perf_counter()
    design = tune_pid(plant)
    ctrl = with_provenance(design.controller,
                           make_provenance(command, {"plant": out / "plant.json"}))
    save_artefact(ctrl, out / "controller.json")
    write_text_atomic(out / "controller.h", controller_c_header(ctrl))
    design.save_plot(out / "nyquist.png")
    mark("tune", s)

    # 5. verification
    step("verify")
    s = time.perf_counter()
    req = Requirements(**REQUIREMENTS, source="fts demo (FTS paper specs)")  # type: ignore[arg-type]
    result = verify(plant, ctrl, req)
    report = with_provenance(result.report, make_provenance(
        command, {"plant": out / "plant.json", "controller": out / "controller.json"}))
    save_artefact(report, out / "report.json")
    write_text_atomic(out / "junit.xml", report_junit_xml(report))
    result.report = report
    write_verify_plots(result, out / "verify")
    mark("verify", s)

    step("report")
    m = report.metrics
    tr = m["tracking"]
    p = mech.performance
    q = plant.model.params  # type: ignore[union-attr]
    assert q is not None and ctrl.pid is not None
    summary = {
        "stroke_um": p.stroke_m * 1e6, "f1_hz": p.f1_hz, "k_out_n_per_um": p.k_out_n_per_m / 1e6,
        "identified_f0_hz": q.f0_hz, "identified_zeta": q.zeta,
        "identified_gain_um_per_v": q.gain * 1e6, "kp_v_per_um": ctrl.pid.kp * 1e-6,
        "ki_v_per_um_s": ctrl.pid.ki * 1e-6, "kd_v_s_per_um": ctrl.pid.kd * 1e-6,
        "gain_margin": m["gain_margin"], "gain_margin_db": m["gain_margin_db"],
        "phase_margin_deg": m["phase_margin_deg"], "crossover_hz": m["crossover_hz"],
        "bandwidth_pid_hz": m["closed_loop"]["pid"]["bandwidth_hz"],
        "bandwidth_full_hz": m["bandwidth_hz"],
        "error_pid_um": tr["pid"]["sine"]["max_abs_error_m"] * 1e6,
        "error_pid_ff_um": tr["pid+ff"]["sine"]["max_abs_error_m"] * 1e6,
        "error_pid_ff_dob_um": tr["pid+ff+dob"]["sine"]["max_abs_error_m"] * 1e6,
        "passed": report.passed, "seconds": time.perf_counter() - t0, "timings": timings,
        "warnings": list(plant.fit.warnings if plant.fit else []) + list(report.warnings),
    }
    write_text_atomic(out / "report.md", _markdown(summary, report))
    return summary


def _markdown(s: dict[str, Any], report: Any) -> str:
    rows = [
        ("mechanism stroke", f"{s['stroke_um']:.2f} µm"),
        ("mechanism f1", f"{s['f1_hz']:.0f} Hz"),
        ("mechanism k_out", f"{s['k_out_n_per_um']:.2f} N/µm"),
        ("identified f0 / ζ / ε", f"{s['identified_f0_hz']:.1f} Hz / {s['identified_zeta']:.5f}"
         f" / {s['identified_gain_um_per_v']:.4f} µm/V"),
        ("PID ρ1 / ρ2 / ρ3", f"{s['kp_v_per_um']:.3f} V/µm / {s['ki_v_per_um_s']:.0f} V/(µm·s) "
         f"/ {s['kd_v_s_per_um']:.3e} V·s/µm"),
        ("gain margin", f"{s['gain_margin']:.2f} ({s['gain_margin_db']:.1f} dB)"),
        ("phase margin", f"{s['phase_margin_deg']:.1f}°"),
        ("gain crossover", f"{s['crossover_hz']:.0f} Hz"),
        ("−3 dB bandwidth PID / PID+FF", f"{s['bandwidth_pid_hz']:.0f} / "
         f"{s['bandwidth_full_hz']:.0f} Hz"),
        ("100 Hz, 5 µm tracking, max error PID / +FF / +FF+DOB",
         f"{s['error_pid_um']:.3f} / {s['error_pid_ff_um']:.3f} / "
         f"{s['error_pid_ff_dob_um']:.3f} µm"),
    ]
    lines = ["# fts demo: the FTS paper's system, end to end", "",
             f"Verification: **{'PASSED' if s['passed'] else 'FAILED'}** "
             f"({s['seconds']:.1f} s in all).", "", "| quantity | value |", "|---|---|"]
    lines += [f"| {a} | {b} |" for a, b in rows]
    lines += ["", "| check | value | limit | result |", "|---|---|---|---|"]
    lines += [f"| {c.name} | {c.value} | {c.limit} {c.unit} | {'pass' if c.passed else 'FAIL'} |"
              for c in report.checks]
    lines += ["", "Artefacts: `mechanism.json`, `sweep.csv`, `plant.json`, `controller.json`, "
              "`controller.h`, `report.json`, `junit.xml`.", "",
              "![convergence](convergence.png)", "", "![mode](mode.png)", "",
              "![identification](bode.png)", "", "![nyquist](nyquist.png)", "",
              "![tracking](verify/tracking_pid_ff_dob_sine.png)", ""]
    if s["warnings"]:
        lines += ["Warnings:", ""] + [f"- {w}" for w in s["warnings"]] + [""]
    return "\n".join(lines)
