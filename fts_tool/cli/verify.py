"""``fts verify``: closed-loop verification with pass/fail for CI."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

import typer

from . import app
from .common import JsonOpt, OutputOpt, QuietOpt, boundary, console, emit_artefact, fmt


@app.command("verify")
@boundary
def verify_cmd(
    plant_path: Path = typer.Argument(..., metavar="PLANT", help="plant.json"),
    controller_path: Path = typer.Argument(..., metavar="CONTROLLER", help="controller.json"),
    output: Path = OutputOpt,
    spec: Path = typer.Option(None, "--spec", help="requirements.toml ([requirements] table)."),
    gain_margin_min: float = typer.Option(None, "--gain-margin-min", help="Absolute."),
    gain_margin_min_db: float = typer.Option(None, "--gain-margin-min-db", help="dB."),
    phase_margin_min_deg: float = typer.Option(None, "--phase-margin-min-deg", help="deg."),
    crossover_min_hz: float = typer.Option(None, "--crossover-min-hz", help="Hz."),
    bandwidth_min_hz: float = typer.Option(None, "--bandwidth-min-hz", help="Hz."),
    stability_margin_min: float = typer.Option(None, "--stability-margin-min",
                                               help="min |1+L| (= 1/Ms)."),
    tracking_error_max: str = typer.Option(None, "--tracking-error-max",
                                           help="Max |error|, e.g. 0.5um (default unit m)."),
    use_frf: bool = typer.Option(False, "--use-frf", help="Analyse on the plant's measured FRF."),
    open_loop_unstable_poles: int = typer.Option(None, "--open-loop-unstable-poles",
                                                 help="Unstable plant poles (FRF-only plants)."),
    scenario: list[str] = typer.Option(["sine"], "--scenario",
                                       help="sine, triangle, step, cutting (repeatable)."),
    frequency_hz: float = typer.Option(100.0, "--frequency-hz", help="Scenario frequency, Hz."),
    amplitude: str = typer.Option("5um", "--amplitude", help="Scenario amplitude, e.g. 5um."),
    duration_s: float = typer.Option(None, "--duration-s", help="Simulated time, s."),
    hysteresis: float = typer.Option(0.12, "--hysteresis", help="Bouc-Wen strength, fraction "
                                     "of span (0 = none)."),
    saturation: float = typer.Option(None, "--saturation", help="Command limit, plant input "
                                     "units (default 10 for V inputs; 0 = none)."),
    noise: str = typer.Option("0", "--noise", help="Sensor noise RMS, e.g. 2nm."),
    computation_delay: bool = typer.Option(False, "--computation-delay",
                                           help="Apply each command one sample late."),
    monte_carlo: int = typer.Option(0, "--monte-carlo", help="Number of plant samples."),
    seed: int = typer.Option(0, "--seed", help="Random seed (Monte-Carlo, noise)."),
    junit: Path = typer.Option(None, "--junit", help="Write JUnit XML, one case per check."),
    plots: Path = typer.Option(None, "--plots", help="Directory for figures and report.md."),
    plot_format: str = typer.Option("png", "--plot-format", help="png or svg."),
    json_out: bool = JsonOpt,
    quiet: bool = QuietOpt,
) -> None:
    """Verify CONTROLLER on PLANT; exit 0 if every check passes, 1 if one fails."""
    from ..artefacts import (
        file_sha256,
        load_artefact,
        make_provenance,
        with_provenance,
        write_text_atomic,
    )
    from ..errors import InputError
    from ..units import parse_quantity
    from ..verify.requirements import Requirements, load_requirements, requirements_from_specs
    from ..verify.run import VerifyOptions, verify

    if plot_format not in ("png", "svg"):
        raise InputError(f"unknown plot format {plot_format!r}; expected png or svg",
                         where="--plot-format")
    if monte_carlo < 0:
        raise InputError(f"expected a non-negative sample count, found {monte_carlo}",
                         where="--monte-carlo")
    output = output or Path("report.json")
    plant = load_artefact(plant_path, "plant")
    controller = load_artefact(controller_path, "controller")
    warnings: list[str] = []
    inputs = getattr(controller, "provenance", None)
    if inputs is not None and inputs.inputs:
        digest = file_sha256(plant_path)
        if digest not in inputs.inputs.values():
            warnings.append(f"{controller_path} was designed for another plant (provenance "
                            f"hash differs from {plant_path})")
    req: Requirements = (load_requirements(spec) if spec is not None
                         else requirements_from_specs(dict(controller.specs),  # type: ignore
                                                      controller.strategy))  # type: ignore
    req = req.merged(
        gain_margin_min=gain_margin_min, gain_margin_min_db=gain_margin_min_db,
        phase_margin_min_deg=phase_margin_min_deg, crossover_min_hz=crossover_min_hz,
        bandwidth_min_hz=bandwidth_min_hz, stability_margin_min=stability_margin_min,
        tracking_error_max_m=None if tracking_error_max is None else parse_quantity(
            tracking_error_max, default_unit="m", where="--tracking-error-max"))
    opts = VerifyOptions(
        use_frf=use_frf, open_loop_unstable_poles=open_loop_unstable_poles,
        scenarios=tuple(scenario), frequency_hz=frequency_hz,
        amplitude=parse_quantity(amplitude, default_unit="m", where="--amplitude"),
        duration_s=duration_s, hysteresis=hysteresis, saturation=saturation,
        noise_rms=parse_quantity(noise, default_unit="m", where="--noise"),
        computation_delay=computation_delay, monte_carlo=monte_carlo, seed=seed)
    if not (quiet or json_out) and monte_carlo:
        console().print(f"verifying with {monte_carlo} Monte-Carlo samples ...")
    result = verify(plant, controller, req, opts, where=str(controller_path))  # type: ignore
    report = result.report
    if warnings:
        report = report.model_copy(update={"warnings": [*warnings, *report.warnings]})
    report = with_provenance(report, make_provenance(
        sys.argv, {"plant": plant_path, "controller": controller_path,
                   **({"spec": spec} if spec else {})}))
    junit_text = None
    if junit is not None:
        from ..verify.junit import report_junit_xml

        junit_text = report_junit_xml(report)
    emit_artefact(report, output, json_out=json_out)
    if junit_text is not None:
        write_text_atomic(junit, junit_text)
    if plots is not None:
        from ..plots.verify import write_verify_plots

        result.report = report
        write_verify_plots(result, plots, plot_format)
    if not (quiet or json_out):
        _summary(report, output)
    for w in warnings:
        sys.stderr.write(f"warning: {w}\n")
    if not report.passed:
        for c in report.checks:
            if not c.passed:
                sys.stderr.write(f"FAILED {c.name}: {c.value} (limit {c.limit} {c.unit})\n")
        raise typer.Exit(1)


def _summary(report: Any, output: Path) -> None:
    from rich.table import Table

    out = console()
    m = report.metrics
    t = Table(title="fts verify", header_style="bold")
    for col in ("quantity", "value", "unit"):
        t.add_column(col, justify="right" if col == "value" else "left")
    t.add_row("gain margin", f"{fmt(m.get('gain_margin'), '.3f')} "
              f"({fmt(m.get('gain_margin_db'), '.2f')} dB)", "abs (dB)")
    t.add_row("phase margin", fmt(m.get("phase_margin_deg"), ".2f"), "deg")
    t.add_row("gain crossover (lowest)", fmt(m.get("crossover_hz"), ".1f"), "Hz")
    t.add_row("delay margin", fmt((m.get("delay_margin_s") or 0) * 1e6 if m.get(
        "delay_margin_s") is not None else None, ".2f"), "µs")
    t.add_row("stability margin 1/Ms", fmt(m.get("stability_margin"), ".3f"), "")
    t.add_row("closed loop stable", str(m.get("closed_loop_stable")), "")
    if "dob_loop" in m:
        d = m["dob_loop"]
        t.add_row("with DOB, at plant input: GM / PM",
                  f"{fmt(d.get('gain_margin'), '.3f')} / {fmt(d.get('phase_margin_deg'), '.1f')}",
                  "abs / deg")
    for name, bw in m.get("closed_loop", {}).items():
        t.add_row(f"-3 dB bandwidth ({name})", fmt(bw.get("bandwidth_hz"), ".1f"), "Hz")
    for name, by in m.get("tracking", {}).items():
        for sc, v in by.items():
            t.add_row(f"max |error| ({name}, {sc})",
                      f"{fmt(v['max_abs_error_m'] * 1e6, '.3f')} "
                      f"({fmt(v['max_abs_error_pct'], '.2f')} %)", "µm (% span)")
    mc = m.get("monte_carlo")
    if mc:
        t.add_row("Monte-Carlo stable fraction", f"{mc['stable_fraction']:.3f}", "")
        t.add_row("Monte-Carlo worst PM", fmt(mc["phase_margin_deg"]["worst"], ".2f"), "deg")
        e = mc["tracking"]["max_abs_error_m"]["worst"]
        t.add_row("Monte-Carlo worst max |error|", fmt(e * 1e6 if e else None, ".3f"), "µm")
    out.print(t)
    for c in report.checks:
        value = c.value if isinstance(c.value, bool) else fmt(c.value)
        out.print(f"{'PASS' if c.passed else 'FAIL'} {c.name}: {value} "
                  f"(limit {c.limit} {c.unit})")
    for w in report.warnings:
        out.print(f"warning: {w}")
    out.print(f"{'PASSED' if report.passed else 'FAILED'}; wrote {output}")
