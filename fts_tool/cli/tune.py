"""``fts tune``: controller synthesis (LP-PID + DOB + feedforward, or IFF)."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

import typer

from . import app
from .common import JsonOpt, OutputOpt, QuietOpt, boundary, console, emit_artefact, fmt

STRATEGIES = ("pid", "iff")


@app.command("tune")
@boundary
def tune_cmd(
    plant_path: Path = typer.Argument(..., metavar="PLANT", help="plant.json (fts.plant/1), or "
                                      "mechanism.json for its predicted plant."),
    output: Path = OutputOpt,
    strategy: str = typer.Option("pid", "--strategy", help="pid (FTS paper) or iff (IFF paper)."),
    gain_margin: float = typer.Option(1.5, "--gain-margin", help="Minimum gain margin "
                                      "(absolute; PID)."),
    phase_margin: float = typer.Option(None, "--phase-margin", help="Minimum phase margin, "
                                       "deg (default 50 for pid, 60 for iff)."),
    crossover_hz: float = typer.Option(500.0, "--crossover-hz", help="Minimum gain crossover, "
                                       "Hz (PID)."),
    derivative_pole: float = typer.Option(5e4, "--derivative-pole-rad-s",
                                          help="Pole of the derivative filter, rad/s (Eq. 9)."),
    dob_cutoff_hz: float = typer.Option(800.0, "--dob-cutoff-hz", help="DOB Q cut-off, Hz."),
    no_dob: bool = typer.Option(False, "--no-dob", help="No disturbance observer."),
    ff_cutoff_hz: float = typer.Option(2000.0, "--ff-cutoff-hz", help="Feedforward Q_c "
                                       "cut-off, Hz."),
    no_ff: bool = typer.Option(False, "--no-ff", help="No feedforward."),
    sample_rate_hz: float = typer.Option(50e3, "--sample-rate-hz", help="Sample rate of the "
                                         "discrete controller, Hz."),
    grid_points: int = typer.Option(4000, "--grid-points", help="Log-spaced design grid size "
                                    "(refined around resonances)."),
    use_frf: bool = typer.Option(False, "--use-frf", help="Design on the plant's measured FRF."),
    discretization: str = typer.Option("tustin", "--discretization",
                                       help="tustin (pre-warped at crossover) or zoh."),
    damping: float = typer.Option(0.707, "--damping", help="Target damping ratio (IFF)."),
    classical: bool = typer.Option(False, "--classical", help="Classical IFF, beta = 0 (IFF)."),
    beta: float = typer.Option(None, "--beta", help="Feed-through beta instead of the one from "
                               "--damping (IFF; K_a(v-1) < beta < 0)."),
    integral_gain: float = typer.Option(None, "--integral-gain", help="K_t1 of the plain "
                                        "integral tracking loop reported for comparison (IFF)."),
    gain_margin_db: float = typer.Option(6.0, "--gain-margin-db",
                                         help="Minimum gain margin of the tracking loop, dB "
                                         "(IFF)."),
    plot: Path = typer.Option(None, "--plot", help="Write the Nyquist figure (PNG/SVG/PDF)."),
    export_c: Path = typer.Option(None, "--export-c", help="Write a C header with the "
                                  "discrete blocks as second-order sections."),
    json_out: bool = JsonOpt,
    quiet: bool = QuietOpt,
) -> None:
    """Synthesise a controller for PLANT and write controller.json."""
    from ..artefacts import load_artefact, make_provenance, with_provenance
    from ..errors import InputError

    if strategy not in STRATEGIES:
        raise InputError(f"unknown strategy {strategy!r}; expected one of: "
                         f"{', '.join(STRATEGIES)}", where="--strategy")
    output = output or Path("controller.json")
    loaded = load_artefact(plant_path)
    kind = getattr(loaded, "schema_", "")
    if kind == "fts.mechanism/1":
        plant = loaded.predicted_plant  # type: ignore[attr-defined]  # design before hardware
    elif kind == "fts.plant/1":
        plant = loaded
    else:
        raise InputError(f"expected a plant or mechanism artefact, found {kind!r}",
                         where=str(plant_path))
    if strategy == "pid":
        from ..tuning.pid import tune_pid

        design = tune_pid(
            plant,  # type: ignore[arg-type]
            gain_margin=gain_margin,
            phase_margin_deg=50.0 if phase_margin is None else phase_margin,
            crossover_hz=crossover_hz, derivative_pole_rad_s=derivative_pole,
            dob_cutoff_hz=None if no_dob else dob_cutoff_hz,
            ff_cutoff_hz=None if no_ff else ff_cutoff_hz,
            sample_rate_hz=sample_rate_hz, grid_points=grid_points, use_frf=use_frf,
            discretization=discretization, where=str(plant_path))
    else:
        from ..tuning.iff import tune_iff

        design = tune_iff(
            plant,  # type: ignore[arg-type]
            damping=damping, classical=classical, beta=beta,
            phase_margin_deg=60.0 if phase_margin is None else phase_margin,
            gain_margin_db=gain_margin_db, integral_gain=integral_gain,
            sample_rate_hz=sample_rate_hz,
            discretization=discretization, where=str(plant_path))
    controller = with_provenance(design.controller,
                                 make_provenance(sys.argv, {"plant": plant_path}))
    header = None
    if export_c is not None:
        from ..tuning.export_c import controller_c_header

        header = controller_c_header(controller)
    emit_artefact(controller, output, json_out=json_out)
    if header is not None:
        from ..artefacts import write_text_atomic

        write_text_atomic(export_c, header)
    if plot is not None:
        design.save_plot(plot)
    if not (quiet or json_out):
        _summary(controller, output, [export_c, plot])


def _summary(c: Any, output: Path, extra: list[Path | None]) -> None:
    from rich.table import Table

    out = console()
    p = c.predicted
    table = Table(title=f"fts tune ({c.strategy})", show_header=True, header_style="bold")
    table.add_column("quantity")
    table.add_column("value", justify="right")
    table.add_column("unit")
    u_in = c.plant_units.input if c.plant_units else "in"
    u_out = c.plant_units.output if c.plant_units else "out"
    if c.pid is not None:
        table.add_row("kp (rho1)", fmt(c.pid.kp), f"{u_in}/{u_out}")
        table.add_row("ki (rho2)", fmt(c.pid.ki), f"{u_in}/({u_out}·s)")
        table.add_row("kd (rho3)", fmt(c.pid.kd), f"{u_in}·s/{u_out}")
        table.add_row("derivative pole", fmt(c.pid.derivative_pole_rad_s), "rad/s")
    if c.iff is not None:
        table.add_row("IFF beta", fmt(c.iff.beta), "N/m")
        table.add_row("IFF gain K_d (K/s gain)",
                      f"{fmt(c.iff.gain)} ({fmt(c.iff.integrator_gain)})", "rad/s")
        table.add_row("extra real pole p", fmt(c.iff.extra_pole_rad_s), "rad/s")
        table.add_row("damping (target / achieved)",
                      f"{fmt(c.iff.damping_target, '.3f')} / {c.iff.damping_achieved:.3f}", "")
        table.add_row("classical IFF: K_d1 / zeta_max",
                      f"{c.iff.classical.gain:.4g} / {c.iff.classical.damping_max:.4f}", "")
    if c.tracking is not None:
        table.add_row(f"tracking gain ({c.tracking.kind})", fmt(c.tracking.gain), "")
        i = c.tracking.integral
        if i:
            table.add_row("  plain integral (Eq. 19): gain, GM, bandwidth",
                          f"{i['gain']:.4g}, {fmt(i.get('gain_margin_db'), '.1f')} dB, "
                          f"{i['bandwidth_hz']:.0f} Hz", "")
    if p is not None:
        table.add_row("gain margin", f"{fmt(p.gain_margin, '.3f')} "
                      f"({fmt(p.gain_margin_db, '.2f')} dB)", "abs (dB)")
        table.add_row("phase margin", fmt(p.phase_margin_deg, ".2f"), "deg")
        table.add_row("gain crossover", fmt(p.crossover_hz, ".1f"), "Hz")
        table.add_row("delay margin", fmt(p.delay_margin_s * 1e6 if p.delay_margin_s else None,
                                          ".2f"), "µs")
        table.add_row("closed-loop -3 dB bandwidth", fmt(p.bandwidth_hz, ".1f"), "Hz")
        if p.bandwidth_with_ff_hz:
            table.add_row("  with feedforward", fmt(p.bandwidth_with_ff_hz, ".1f"), "Hz")
        table.add_row("closed loop stable", str(p.closed_loop_stable), "")
    if c.dob is not None:
        table.add_row("DOB Q cut-off", fmt(c.dob.cutoff_hz, ".0f"), "Hz")
    if c.feedforward is not None:
        table.add_row("feedforward Q_c cut-off", fmt(c.feedforward.cutoff_hz, ".0f"), "Hz")
    if c.solver is not None:
        table.add_row("LP solver", f"{c.solver.name} {c.solver.status}, "
                      f"{c.solver.iterations} it, {c.solver.solve_time_s * 1e3:.1f} ms", "")
    out.print(table)
    for w in c.warnings:
        out.print(f"warning: {w}")
    written = ", ".join(str(p) for p in [output, *extra] if p is not None)
    out.print(f"wrote {written}")
